"""``report.md`` of ``bomac reproduce``: one function per section, each
reading the study's rows and runs and the presets, none retyping a number.

The sections, in order: what this is, what was run, the design matrices, the
runs' stability, the figures, the paper's Tables 1–2, its claims, Theorem 1
along a run, Remark 5's γ × κ trade-off, and every index.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import plot
from .. import verdicts as vd
from .._checks import whole_number
from .._simulate import DIVERGENCE_BOUND
from ..turbofan import presets
from ..turbofan.paper import CLAIMS, DESIGN, TABLE_RATE_HZ, TABLE_RECORD_S, TABLES
from .format import bound_text, condition_line, fmt_matrix, g, md_table, num


@dataclass
class Run:
    """One run of the study and how it ended."""

    condition: str
    scenario: str
    controller: str
    plant: str = "linear"
    diverged_at: float | None = None
    step: int | None = None
    message: str = ""
    #: When :func:`bomac.verdicts.stability` (or a divergence) found it unstable.
    unstable_at: float | None = None
    #: Why it is not "stable" (also for "recovered").
    unstable_reason: str = ""
    #: The verdict's word, its last hold's fitted growth rate (1/s) and, for
    #: an LTI loop, its closed-loop spectral abscissa (1/s; NaN otherwise).
    verdict: str = "stable"
    growth_rate: float = math.nan
    spectral_abscissa: float = math.nan


@dataclass
class Study:
    """What the report is written from."""

    rows: list[dict[str, Any]]
    runs: list[Run]
    figures: list[tuple[str, str, str]]
    conditions: list[str]
    scenarios: list[str]
    controllers: list[str]
    dt: float
    t_end: float
    elapsed: float
    #: Lines of sections computed elsewhere (Theorem 1, Remark 5, the engine).
    theorem: list[str] = field(default_factory=list)
    remark5: list[str] = field(default_factory=list)
    extra: Sequence[str] = ()
    #: The engine's rows (its section is in ``extra``).
    engine_rows: list[dict[str, Any]] = field(default_factory=list)
    #: The runs made, counted per part of the study: "linear", "engine",
    #: "stress" (the engine's stress missions), "theory" (Remark 5's grid,
    #: Theorem 1, the γ = κ = 0 reruns); empty when not counted.
    run_counts: dict[str, int] = field(default_factory=dict)
    #: Why a claim fails, where the cause is known: (condition, output, index) → text.
    causes: dict[tuple[str, str, str], str] = field(default_factory=dict)


CONTROLLER_NOTES: dict[str, str] = {
    "bomac": "the paper's bi-objective optimal modification adaptive law (43) on the "
    "reduced model (16), all the paper's parameters",
    "ocm": "the paper's optimal control modification (24) on the reduced model, sgnΛ = I, "
    "Γ_Θ = blockdiag(Γ_x, Γ_r) (ours: the paper does not simulate it; docs/theory.md, "
    "Adaptive laws); the paper's Γ_x, Γ_r, γ",
    "mrac": "conventional MRAC that ignores the slow actuator (our baseline, docs/theory.md, "
    "Adaptive laws): B in place of B_P, no ε, P from A_mᵀP + PA_m = −Q, Λ̂ = I, γ = 0; "
    "the paper's Γ_x, Γ_r, Γ_Ω",
    "fixed": "the fixed gains K_x, K_r of (18)–(19) alone, no adaptation",
    "lmi-ogsc": "the paper's LMI-optimised gain-scheduled state feedback baseline, our "
    "design (bomac.baselines; weights ours) on the nominal plant with a fast "
    "actuator",
    "mu-synthesis": "the paper's μ-synthesis baseline, our design (bomac.baselines, D–K "
    "iteration; weights ours) on the nominal plant with a fast actuator",
}

CLAIM_LABELS: dict[str, str] = {
    "final_steady_state_error_pct": "steady-state error (final hold)",
    "max_dynamic_error_pct": "max dynamic error",
    "overshoot_pct": "max overshoot",
}


#: Which of the paper's claim sets (:data:`bomac.turbofan.paper.CLAIMS`) applies to a condition.
CLAIM_GROUPS: dict[str, str] = {
    "slc": "slc",
    "ma0.5-h5": "high-altitude",
    "ma1.0-h10": "high-altitude",
}


def _holds(value: float, bound: float, inclusive: bool) -> bool:
    if not math.isfinite(value):
        return False
    return value <= bound if inclusive else value < bound


def claim_checks(
    rows: Sequence[Mapping[str, Any]], controller: str = "bomac"
) -> list[dict[str, Any]]:
    """The paper's claims (:data:`bomac.turbofan.paper.CLAIMS`) checked against rows.

    SLC claims apply to ``"slc"``, the high-altitude ones to ``"ma0.5-h5"``
    and ``"ma1.0-h10"`` (:data:`CLAIM_GROUPS`). A claim holds when our value
    is below the bound (at or below for the paper's "no larger than"); a
    diverged run (NaN) never holds.

    Parameters
    ----------
    rows : sequence of dict
        Rows as returned by :func:`reproduce`.
    controller : str, default "bomac"
        Whose rows to check (the claims are the paper's for BOMAC).

    Returns
    -------
    list of dict
        One per (condition, scenario, output, index) present in ``rows``,
        with keys ``condition, scenario, output, index, bound, inclusive,
        value, holds, diverged``.

    Examples
    --------
    >>> rows = [dict(condition="slc", scenario="nominal", controller="bomac", output="N_c",
    ...              final_steady_state_error_pct=0.005, max_dynamic_error_pct=0.9,
    ...              overshoot_pct=0.2, diverged=False)]
    >>> [(c["index"], c["holds"]) for c in claim_checks(rows)]  # doctest: +NORMALIZE_WHITESPACE
    [('final_steady_state_error_pct', True), ('max_dynamic_error_pct', True),
     ('overshoot_pct', False)]
    """
    out = []
    for row in rows:
        if row["controller"] != controller:
            continue
        group = CLAIM_GROUPS.get(row["condition"])
        if group is None:
            continue
        for index, bound, inclusive in CLAIMS[group].get(row["output"], []):
            value = row[index]
            value = math.nan if value is None else float(value)
            out.append(
                dict(
                    condition=row["condition"],
                    scenario=row["scenario"],
                    output=row["output"],
                    index=index,
                    bound=bound,
                    inclusive=inclusive,
                    value=value,
                    holds=_holds(value, bound, inclusive),
                    diverged=bool(row.get("diverged", False)),
                )
            )
    return out


def _paper_rate_ok(s: Study) -> bool:
    """Whether the runs' record holds the paper's 100 Hz samples of 0–30 s."""
    k = 1.0 / (TABLE_RATE_HZ * s.dt)
    return whole_number(k) is not None and abs(s.t_end - TABLE_RECORD_S) < 1e-12


# ----------------------------------------------------------------------------
def _runs_made(s: Study, n_engine: int) -> str:
    """The runs the study made, in all and per part: the counted ones
    (``s.run_counts``), else the runs of its rows."""
    c = s.run_counts
    n_linear = c.get("linear", sum(r.plant == "linear" for r in s.runs))
    grid = (
        f"{len(s.conditions)} flight conditions × {len(s.scenarios)} scenarios × "
        f"{len(s.controllers)} controllers"
    )
    parts = [f"{n_linear} missions on the linear plant ({grid})"]
    n_engine = c.get("engine", n_engine)
    if n_engine:
        parts.append(f"{n_engine} on the engine")
    if c.get("stress"):
        parts.append(f"{c['stress']} stress missions on the engine")
    if c.get("theory"):
        parts.append(
            f"{c['theory']} for the theory sections (Remark 5's γ × κ grid, Theorem 1, "
            "the γ = κ = 0 reruns)"
        )
    total = sum(c.values()) if c else n_linear + n_engine
    listed = parts[0] if len(parts) == 1 else ", ".join(parts[:-1]) + " and " + parts[-1]
    return f"{total} runs: {listed}"


def header(s: Study) -> list[str]:
    from .._native import __version__

    n_engine = len({(r["condition"], r["scenario"], r["controller"]) for r in s.engine_rows})
    return [
        "# BOMAC turbofan study: our reproduction",
        "",
        f"Generated by `bomac reproduce` (bomac {__version__}): {_runs_made(s, n_engine)}, "
        f"dt = {s.dt:g} s, mission length {s.t_end:g} s; "
        f"runs, figures and report took {s.elapsed:.1f} s.",
        "",
        "> **Read this first: two plants, both ours.** "
        + (
            "The first section flies the paper's controller (designed on (47)) on **our "
            "nonlinear component-level engine** (`bomac.engine`, docs/engine.md), with "
            "FADEC-style limit protection and a hedged adaptive law; every number there is "
            "ours. "
            if n_engine
            else ""
        )
        + "The sections after it fly the paper's *linear* model (47) — the sea-level A, B of "
        "(47) — scaled to the other flight conditions by corrected-parameter similarity "
        "(A·s, B·s with s = δₜ/√θₜ). Neither is the paper's nonlinear turbofan engine model, "
        "which the paper does not publish, and our mission timing is ours. So our numbers "
        "differ from the paper's. They are shown beside the paper's, labelled, and were never "
        "adjusted to match. Where a claim of the paper does not hold on our plant, the "
        "tables say so.",
        "",
        '> **Indices.** The paper\'s Tables 1–2 head a column "ITAE", but it is not a '
        "time-weighted integral: it is 30.01 times the MAE in all six rows (rounding allows "
        "30.0094–30.0102), which a time weighting cannot give for controllers with such "
        "different error histories, while Σ|e_k|·Δt over mean|e_k| on 3,001 samples at "
        "100 Hz (0–30 s) is exactly 30.01. So the paper's tables are MAE, RMSE and **IAE** "
        "(rpm·s) of a 30 s record sampled at 100 Hz, and ours beside them are computed the "
        "same way, on every 10th sample of our 1 kHz run (docs/theory.md, Indices). Our true "
        "ITAE, ∫ t·|e| dt (rpm·s², trapezoid), is in the last table, labelled.",
        "",
    ]


def what_was_run(s: Study) -> list[str]:
    b0, b1, b2, b3 = presets.mission_breakpoints(s.t_end)
    idle = presets.idle_command()
    L = [
        "## What was run",
        "",
        "**Mission (ours; the paper gives no numbers for it).** FTS → idle → FTS: hold the "
        f"full-thrust state 0–{b0:g} s, ramp to idle over {b0:g}–{b1:g} s, hold to {b2:g} s, "
        f"ramp back over {b2:g}–{b3:g} s, hold to {s.t_end:g} s. Idle is N_f = "
        f"{100 * (1 + idle[0]):.0f} % of design with N_c the plant's own steady state there "
        "(ours, computed, not typed: bomac.presets.idle_command): on (47) with the nozzle "
        f"at trim, N_c = {100 * (1 + idle[1]):.1f} % (r = ({idle[0]:.2f}, {idle[1]:.4f}); "
        "the same at every condition, as the scale s cancels); on the engine, its trim at "
        "70 % fan speed with A₈ on its schedule (table below). The previous default, "
        "N_c = 85 %, is not a steady state of the engine. Classic RK4 with fixed step "
        f"dt = {s.dt:g} s, "
        "command linear between samples, x(0) = 0 (trim), x_m(0) = x̂(0) = 0, "
        "ΔK_x = ΔK_r = Ω_P = 0, Λ̂(0) = I.",
        "",
        *idle_table(s.conditions),
        "",
        "**Physical units (the paper's scaling).** Physical value = trim + scale·(normalised "
        "value), error = scale·(y − r): "
        + ", ".join(
            f"{name} = {trim:g} + {scale:g}·{sym} {unit}"
            for name, trim, scale, sym, unit in _scalings()
        )
        + "; the trim is the full-thrust state, so each is design·(1 + deviation). "
        "Percentages are of the scale (the design value).",
        "",
        "**Flight conditions (our model).** The controller is always designed at sea level "
        "(SLC). The true plant at altitude is A·s, B·s with s = δₜ/√θₜ from the ISA "
        "total-pressure and total-temperature ratios at flight Mach and altitude:",
        "",
    ]
    L += md_table(
        ["condition", "Mach", "H (km)", "scale s"], [condition_line(c) for c in s.conditions]
    )
    L += ["", "**Scenarios (ours).**", ""]
    L += md_table(
        ["scenario", "true plant"], [[f"`{sc}`", _scenario_text(sc)] for sc in s.scenarios]
    )
    L += [""] + (_uncertainty_note() if "uncertain" in s.scenarios else [])
    L += ["**Controllers.**", ""]
    L += md_table(
        ["controller", "what it is"],
        [
            [f"`{c}` ({plot.display_name(c)})", CONTROLLER_NOTES.get(c, "see bomac.presets")]
            for c in s.controllers
        ],
    )
    L += ["", "**Parameters.** The paper's (section IV, eqs. (47)–(50)) unless marked ours:", ""]
    L += md_table(["parameter", "value", "source"], _parameter_rows(s))
    return L + [""]


def idle_table(conditions: Sequence[str]) -> list[str]:
    """The mission's idle per plant and condition (ours), as a Markdown table."""
    from ..turbofan import engine

    rows = []
    for cond in conditions:
        mach, alt = presets.CONDITIONS[cond]
        lin = presets.idle_command(presets.turbofan(cond, t_end=1.0).plant)
        wl = engine.working_line_trim(engine.IDLE_N_F, mach, alt)
        design = engine.trim()
        rows.append(
            [
                cond,
                f"{100 * (1 + lin[1]):.1f} %",
                f"{100 * wl['N_c'] / design['N_c']:.1f} %",
                f"{wl['W_f']:.3f}",
                f"{wl['A_8_ratio']:.2f}",
                f"{wl['fan_surge_margin']:.0f} / {wl['hpc_surge_margin']:.0f} %",
            ]
        )
    return md_table(
        [
            "condition (idle N_f = 70 %, ours)",
            "N_c on (47)",
            "N_c on the engine",
            "engine W_f (kg/s)",
            "engine A₈/A₈d",
            "engine fan / HPC SM",
        ],
        rows,
    )


def _scalings() -> list[tuple[str, float, float, str, str]]:
    """(name, trim, scale, symbol, unit) of the linear case's outputs and inputs."""
    case = presets.turbofan("slc", t_end=presets.MISSION_T_END)
    rows = []
    for sig, sym in ((case.plant.outputs, "x"), (case.plant.inputs, "u")):
        for i, name in enumerate(sig.names):
            rows.append((name, sig.trim[i], sig.scale[i], f"{sym}{_sub(i)}", sig.units[i]))
    return rows


def _sub(i: int) -> str:
    return "₀₁₂₃₄₅₆₇₈₉"[i + 1] if i < 9 else str(i + 1)


def _scenario_text(sc: str) -> str:
    P = presets.TURBOFAN
    sd = presets.UNCERTAINTY_SLOWDOWN
    if sc == "nominal":
        return (
            f"true plant = design model (at the condition's scale): Ω* = 0, Λ = I, "
            f"εₜ = ε = {P['eps']:g}"
        )
    if sc == "uncertain":
        Om = presets.uncertainty_omega(P["A"], P["B"])
        return (
            f"matched uncertainty Ω*ᵀ = −{sd:g}·B⁺A (`presets.uncertainty_omega`), so "
            f"A + BΩ*ᵀ = {1 - sd:g}·A; Ω* = {fmt_matrix(Om)} at every condition "
            "(B⁺A does not change with s)"
        )
    if sc == "degraded-actuator":
        return (
            f"true actuator εₜ = {presets.DEGRADED_EPS:g} (twice as slow) while the "
            f"controller assumes ε = {P['eps']:g}"
        )
    return "see bomac.presets"


def _uncertainty_note() -> list[str]:
    P = presets.TURBOFAN
    A0, B0 = P["A"], P["B"]
    sd = presets.UNCERTAINTY_SLOWDOWN
    Om = presets.uncertainty_omega(A0, B0)
    eig = lambda M: ", ".join(g(float(e), 4) for e in sorted(np.linalg.eigvals(M).real))  # noqa: E731
    return [
        f"*Why this Ω\\*:* it is matched (it enters through B, as the paper's (1) "
        f"requires) and physically plain: the rotors respond 1/(1 − {sd:g}) = "
        f"{1 / (1 - sd):.2f} times slower and the static gain from fuel flow and nozzle "
        f"area grows by the same factor ({100 * (1 / (1 - sd) - 1):.0f} % more), while the "
        f"open-loop plant stays stable (eigenvalues of A: {eig(A0)}; of A + BΩ*ᵀ: "
        f"{eig(A0 + B0 @ Om.T)} 1/s at SLC). It is large enough to be plainly visible in "
        "the open-loop step response; the fixed gains, designed for the nominal model, no "
        "longer match it.",
        "",
    ]


def _parameter_rows(s: Study) -> list[tuple[str, str, str]]:
    P = presets.TURBOFAN
    sd = presets.UNCERTAINTY_SLOWDOWN

    return [
        ("A (nominal, SLC)", fmt_matrix(P["A"]), "paper (47)"),
        ("B (nominal, SLC)", fmt_matrix(P["B"]), "paper (47)"),
        ("ε", g(P["eps"]), "paper (48)"),
        ("M", fmt_matrix(P["M"]), "paper (48)"),
        ("A_m, B_m", f"{fmt_matrix(P['Am'])}, {fmt_matrix(P['Bm'])}", "paper (49)"),
        ("Q, W", f"{fmt_matrix(P['Q'])}, {fmt_matrix(P['W'])}", "paper (50)"),
        ("Γ_x, Γ_r", f"{fmt_matrix(P['Gamma_x'])}, {fmt_matrix(P['Gamma_r'])}", "paper (50)"),
        ("Γ_Ω", fmt_matrix(P["Gamma_Omega"]), "paper (50)"),
        ("Γ_Λ", fmt_matrix(P["Gamma_Lambda"]), "paper (50)"),
        ("γ, κ", f"{g(P['gamma'])}, {g(P['kappa'])}", "paper (50)"),
        ("mission, idle", "see above: each plant's steady state at N_f = 70 %", "ours"),
        ("dt, t_end", f"{s.dt:g} s, {s.t_end:g} s", "ours"),
        ("flight-condition model", "A·s, B·s, s = δₜ/√θₜ (ISA)", "ours"),
        ("uncertain scenario", f"Ω*ᵀ = −{sd:g}·B⁺A", "ours"),
        ("degraded-actuator scenario", f"εₜ = {presets.DEGRADED_EPS:g}", "ours"),
        ("Λ̂(0), x(0)", "I, 0", "ours (the package's defaults)"),
        ("divergence bound", f"any |state| > {DIVERGENCE_BOUND:g} or non-finite", "ours"),
        ("steady-state window", "last 1 s of each hold", "ours (docs/theory.md, Indices)"),
        (
            "stability verdict",
            "LTI loops: closed-loop eigenvalues; adaptive loops: the growth rate of "
            f"|y − y_m| fitted over the second half of each hold (unstable above "
            f"{vd.GROWTH_RATE_PER_S:.3g} 1/s = ×{math.exp(vd.GROWTH_RATE_PER_S):.3g} per s on the "
            f"last hold, above {vd.FLOOR_PCT:g} %); envelope ±{vd.ENVELOPE_PCT:g} % of design",
            "ours (docs/theory.md, Stability verdict)",
        ),
    ]


def design_table(s: Study) -> list[str]:
    from ..controllers import Bomac

    d = Bomac(**presets.TURBOFAN).design
    L = [
        "## The design matrices: ours against the paper's printed digits",
        "",
        "The one place where our numbers should match the paper's exactly: the design step "
        "(16), (19), (39) from the paper's A, B, M, ε, A_m, B_m, Q, W. 'Match' means within "
        "one unit of the last printed digit (the paper's printing is not always rounded: "
        "B_P[0, 1] = 6.16848… is printed 6.1684).",
        "",
    ]
    body = []
    for name, (printed, unit) in DESIGN.items():
        ours = np.asarray(getattr(d, name))
        diff = float(np.max(np.abs(ours - np.asarray(printed))))
        body.append(
            [
                name,
                fmt_matrix(np.round(ours, 6)),
                fmt_matrix(printed),
                g(diff, 3),
                "yes" if diff <= unit * (1 + 1e-9) else "**no**",
            ]
        )
    L += md_table(["matrix", "ours", "paper (printed)", "max |difference|", "match"], body)
    return L + [""]


def stability_section(s: Study) -> list[str]:
    L = ["## Stability of every run", ""]
    linear = [r for r in s.runs if r.plant == "linear"]
    n = len(linear)
    counts = {w: sum(r.verdict == w for r in linear) for w in vd.VERDICTS}
    L += [
        f"Of {n} runs: " + ", ".join(f"{counts[w]} {w}" for w in vd.VERDICTS) + ". The verdict "
        "(docs/theory.md, Stability verdict): an LTI loop (fixed gains, the baselines) is "
        "unstable if a closed-loop eigenvalue has a positive real part; an adaptive loop is "
        "unstable if the exponential growth rate of |y − y_m| fitted over the second half "
        "of the last hold is above the threshold, or its error is outside the envelope at "
        "the end; 'recovered' left the envelope (or grew over a hold) and came back. "
        "Indices of unstable runs are computed over the whole record as for any run (NaN "
        "where the run diverged and stopped); the comparison figures draw them clipped to "
        "the stable runs' axes.",
        "",
    ]
    shown = [r for r in linear if r.verdict != "stable"]
    if not shown:
        return L + [""]
    L += md_table(
        [
            "condition",
            "scenario",
            "controller",
            "verdict",
            "growth (1/s)",
            "eig. Re (1/s)",
            "from t (s)",
            "why",
        ],
        [
            [
                r.condition,
                r.scenario,
                plot.display_name(r.controller),
                r.verdict if r.verdict == "recovered" else f"**{r.verdict}**",
                num(r.growth_rate, ".3g"),
                num(r.spectral_abscissa, ".3g"),
                "" if r.unstable_at is None else f"{r.unstable_at:.4g}",
                (r.message if r.diverged_at is not None else r.unstable_reason)
                .replace("|", "\\|")
                .replace("\n", " "),
            ]
            for r in shown
        ],
    )
    return L + [""]


def figures_section(s: Study) -> list[str]:
    L = ["## Figures", ""]
    for rel, caption, _kind in s.figures:
        L += [f"**{caption}**", "", f"![{caption}]({rel})", ""]
    return L


def paper_tables(s: Study) -> list[str]:
    L = ["## Tables 1–2: our indices beside the paper's (SLC, nominal)", ""]
    if "slc" not in s.conditions or "nominal" not in s.scenarios:
        return L + ["(Not run: needs the `slc` condition and the `nominal` scenario.)", ""]
    if not _paper_rate_ok(s):
        L += [
            f"*This run's record ({s.t_end:g} s at dt = {s.dt:g} s) is not the paper's "
            f"{TABLE_RECORD_S:g} s at {TABLE_RATE_HZ:g} Hz, so the columns 'ours' are NaN; "
            "run with the defaults to fill them.*",
            "",
        ]
    L += [
        "Ours: our linear plant at SLC, nominal scenario, our mission, MAE, RMSE (rpm) and "
        f"IAE (rpm·s) on the {TABLE_RATE_HZ:g} Hz samples of the {TABLE_RECORD_S:g} s "
        "record. Paper: its Tables 1–2 (its nonlinear engine, its mission); its 'ITAE' "
        "column is this IAE (see the note at the top). '—': the paper does not report it; "
        "'not run': the controller is not available here.",
        "",
    ]
    table = {(r["condition"], r["scenario"], r["controller"], r["output"]): r for r in s.rows}
    for k, out in enumerate(("N_f", "N_c"), start=1):
        names = list(s.controllers) + [c for c in TABLES.get(out, {}) if c not in s.controllers]
        body = []
        for c in names:
            row = table.get(("slc", "nominal", c, out))
            pap = TABLES.get(out, {}).get(c)
            cells = [plot.display_name(c)]
            for ours_key, paper_key in (
                ("MAE_100Hz", "MAE"),
                ("RMSE_100Hz", "RMSE"),
                ("IAE_100Hz", "ITAE"),
            ):
                ours = (
                    "not run"
                    if row is None
                    else num(row[ours_key], ".2f")
                    + (" (unstable)" if row["stable"] is False else "")
                )
                cells += [ours, f"{pap[paper_key]:.2f}" if pap else "—"]
            if pap and row is not None and math.isfinite(row["MAE_100Hz"]):
                cells.append(f"{row['MAE_100Hz'] / pap['MAE']:.2f}")
            else:
                cells.append("—")
            body.append(cells)
        L += [f"**Table {k} equivalent: {out}**", ""]
        L += md_table(
            [
                "controller",
                "MAE ours",
                "MAE paper",
                "RMSE ours",
                "RMSE paper",
                "IAE ours",
                "paper's 'ITAE' (= IAE)",
                "MAE ours / paper",
            ],
            body,
        )
        L += [""] + _ranking(s, table, out)
    return L


def _ranking(s: Study, table: Mapping[tuple[str, str, str, str], Any], out: str) -> list[str]:
    ran = {
        c: table[("slc", "nominal", c, out)]["MAE_100Hz"]
        for c in s.controllers
        if ("slc", "nominal", c, out) in table
        and math.isfinite(table[("slc", "nominal", c, out)]["MAE_100Hz"])
    }
    if not ran:
        return []
    order = sorted(ran.items(), key=lambda cv: cv[1])
    L = [
        f"Ranking by our {out} MAE: "
        + " < ".join(f"{plot.display_name(c)} ({v:.2f})" for c, v in order)
        + "."
    ]
    rivals = [c for c in ("lmi-ogsc", "mu-synthesis") if c in ran]
    if "bomac" in ran and rivals:
        best = all(ran["bomac"] <= ran[c] for c in rivals)
        L.append(
            f"The paper's finding that BOMAC has a smaller MAE than its baselines "
            f"({', '.join(plot.display_name(c) for c in rivals)}) "
            f"{'holds' if best else 'does NOT hold'} on our plant for {out}."
        )
    return L + [""]


def claims_section(s: Study) -> list[str]:
    L = ["## The paper's claims for BOMAC, checked on our runs", ""]
    checks = claim_checks(s.rows, "bomac")
    if not checks:
        return L + ["(Not checked: BOMAC was not run, or no condition with claims was run.)", ""]
    L += [
        "The paper claims these bounds for BOMAC from its Figs 3–4 (SLC) and 8–11 "
        "(Ma 0.5/H 5 km and Ma 1.0/H 10 km, 'high altitude'). Its steady-state claims are "
        "about settling back at full thrust, so they are judged on the **final hold** of "
        "our mission; the worst hold (the idle hold) is in the last table. Ours: the same "
        "index on our run in %, 'yes' where it is within the paper's bound, '**no**' where "
        "it is not. The claims are the paper's for its own engine model; our nominal "
        "scenario is the closest setting to it, the uncertain and degraded-actuator "
        "scenarios are ours (harder), shown for completeness.",
        "",
    ]
    by_key = {(c["condition"], c["output"], c["index"], c["scenario"]): c for c in checks}
    scen_run = [sc for sc in s.scenarios if any(c["scenario"] == sc for c in checks)]
    header = ["condition", "output", "claim", "paper"]
    for sc in scen_run:
        header += [f"{sc}: ours (%)", f"{sc}: holds"]
    body = []
    for cond in s.conditions:
        group = CLAIM_GROUPS.get(cond)
        for out, claims in CLAIMS[group].items() if group else ():
            for index, bound, inclusive in claims:
                cells = [cond, out, CLAIM_LABELS.get(index, index), bound_text(bound, inclusive)]
                got = [by_key.get((cond, out, index, sc)) for sc in scen_run]
                for chk in got:
                    cells += (
                        ["not run", "—"]
                        if chk is None
                        else ["diverged", "**no**"]
                        if chk["diverged"]
                        else [f"{chk['value']:.4f}", "yes" if chk["holds"] else "**no**"]
                    )
                if any(chk is not None for chk in got):
                    body.append(cells)
    L += md_table(header, body) + [""]
    for sc in scen_run:
        sub = [c for c in checks if c["scenario"] == sc]
        failed = [c for c in sub if not c["holds"]]
        L.append(
            f"- {sc}: {len(sub) - len(failed)} of {len(sub)} claims hold on our plant"
            + (":" if failed else ".")
        )
        for c in failed:
            why = s.causes.get((c["condition"], c["output"], c["index"]), "")
            L.append(
                f"  - not holding: {c['condition']} {c['output']} "
                f"{CLAIM_LABELS.get(c['index'], c['index'])} ({c['value']:.4f} %)"
                + (f": {why}" if why and sc == "nominal" else "")
            )
    notes = [
        f"- {cond} {out}, worst hold (not a claim of the paper): {why}."
        for (cond, out, index), why in s.causes.items()
        if index == "steady_state_error_pct"
    ]
    return L + ([""] + notes if notes else []) + [""]


def all_indices(s: Study) -> list[str]:
    L = [
        "## All indices",
        "",
        "Also in `metrics.json` / `metrics.csv`. Over the whole record at the run's step: "
        "MAE, RMSE in rpm; IAE in rpm·s; ITAE (true, time-weighted) in rpm·s²; the rest in % "
        "of the design speed. Steady-state error: the worst hold and the final hold; "
        "`metrics.json` has every hold's.",
        "",
    ]
    run_of = {(r.condition, r.scenario, r.controller): r for r in s.runs if r.plant == "linear"}
    body = []
    for r in s.rows:
        run = run_of.get((r["condition"], r["scenario"], r["controller"]))
        verdict = (
            "stable"
            if run is None
            else f"diverged at {run.diverged_at:.4g} s"
            if run.diverged_at is not None
            else f"unstable from {run.unstable_at:.4g} s"
            if run.unstable_at is not None
            else run.verdict
        )
        body.append(
            [
                r["condition"],
                r["scenario"],
                plot.display_name(r["controller"]),
                r["output"],
                num(r["MAE"], ".2f"),
                num(r["RMSE"], ".2f"),
                num(r["IAE"], ".1f"),
                num(r["ITAE"], ".1f"),
                num(r["max_dynamic_error_pct"], ".4f"),
                num(r["overshoot_pct"], ".4f"),
                num(r["steady_state_error_pct"], ".4f"),
                num(r["final_steady_state_error_pct"], ".4f"),
                verdict,
            ]
        )
    L += md_table(
        [
            "condition",
            "scenario",
            "controller",
            "output",
            "MAE",
            "RMSE",
            "IAE",
            "ITAE",
            "max dyn. err. %",
            "overshoot %",
            "steady-state err. % (worst)",
            "steady-state err. % (final)",
            "stability",
        ],
        body,
    )
    return L + [""]


SECTIONS: tuple[Callable[[Study], list[str]], ...] = (
    header,
    what_was_run,
    lambda s: list(s.extra),  # the engine leads: the study the paper's method is for
    design_table,
    stability_section,
    figures_section,
    paper_tables,
    claims_section,
    lambda s: list(s.theorem),
    lambda s: list(s.remark5),
    all_indices,
)


def write_report(path: Path, study: Study) -> Path:
    """Write ``report.md`` (atomically) from the study, section by section."""
    from ..files import write_text

    lines: list[str] = []
    for section in SECTIONS:
        lines += section(study)
    return write_text(path, "\n".join(lines))
