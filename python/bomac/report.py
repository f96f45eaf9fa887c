"""Reproduce the paper's turbofan study: runs, indices, figures and a report.

:func:`reproduce` runs the FTS → idle → FTS mission (section IV of the paper) at every flight
condition, in every scenario, with every controller, and writes to ``out_dir``:

* ``metrics.json`` and ``metrics.csv`` — one row per condition × scenario ×
  controller × output with the keys of :data:`ROW_KEYS`;
* ``figures/*.png`` — the equivalents of the paper's Figs 3–19 and a summary;
* ``report.md`` — what was run, the figures, our indices beside the paper's
  Tables 1–2 and the paper's claims checked against our runs.

A run that diverges (:class:`bomac.SimulationDiverged`) gets NaN indices and
``diverged=True``; the report says when it stopped and goes on.

Our plant is the paper's linear model (47) scaled by flight-condition
similarity, not the paper's nonlinear engine, so the numbers differ from the
paper's; nothing is adjusted to match.
"""

from __future__ import annotations

import csv
import json
import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Iterable, Mapping, Sequence

import numpy as np

from . import plot, presets
from .errors import SimulationDiverged, invalid
from .metrics import INDEX_NAMES, tracking_indices
from .paper import CLAIMS, TABLES

__all__ = [
    "ROW_KEYS",
    "CLAIM_GROUPS",
    "CLAIM_LABELS",
    "claim_checks",
    "reproduce",
    "write_rows",
]

#: Keys of every row of ``metrics.json`` / ``metrics.csv``, in column order.
ROW_KEYS: tuple[str, ...] = ("plant", "condition", "scenario", "controller", "output",
                             *INDEX_NAMES, "diverged")

#: Which of the paper's claim sets (:data:`bomac.paper.CLAIMS`) applies to a condition.
CLAIM_GROUPS: dict[str, str] = {
    "slc": "slc",
    "ma0.5-h5": "high-altitude",
    "ma1.0-h10": "high-altitude",
}

#: Words used for the claimed indices in the report's claim table.
CLAIM_LABELS: dict[str, str] = {
    "steady_state_error_pct": "steady-state error",
    "max_dynamic_error_pct": "max dynamic error",
    "overshoot_pct": "max overshoot",
}

#: The paper's figure numbers of each of our per-condition figures.
_PAPER_FIGS: dict[str, dict[str, str]] = {
    "slc": {"N_f": "3", "N_c": "4", "actuators": "5 (W_f), 6 (A_8)", "adaptation": "7"},
    "ma0.5-h5": {"N_f": "8", "N_c": "10", "actuators": "12 (W_f), 14 (A_8)",
                 "adaptation": "16"},
    "ma1.0-h10": {"N_f": "9", "N_c": "11", "actuators": "13 (W_f), 15 (A_8)",
                  "adaptation": "17"},
}

_CONTROLLER_NOTES: dict[str, str] = {
    "bomac": "the paper's bi-objective optimal modification adaptive law (43) on the "
             "reduced model (16), all the paper's parameters",
    "ocm": "the paper's optimal control modification (24) on the reduced model, sgnΛ = I, "
           "Γ_Θ = blockdiag(Γ_x, Γ_r) (ours: the paper does not simulate it; docs/theory.md, "
           "Adaptive laws); the paper's Γ_x, Γ_r, γ",
    "mrac": "conventional MRAC that ignores the slow actuator (our baseline, docs/theory.md, Adaptive laws): B "
            "in place of B_P, no ε, P from A_mᵀP + PA_m = −Q, Λ̂ = I, γ = 0; the paper's "
            "Γ_x, Γ_r, Γ_Ω",
    "fixed": "the fixed gains K_x, K_r of (18)–(19) alone, no adaptation",
    "lmi-ogsc": "the paper's LMI-optimised gain-scheduled state feedback baseline, our "
                "design (bomac.baselines; weights ours) on the nominal plant with a fast "
                "actuator",
    "mu-synthesis": "the paper's μ-synthesis baseline, our design (bomac.baselines, D–K "
                    "iteration; weights ours) on the nominal plant with a fast actuator",
}


@dataclass
class _Run:
    condition: str
    scenario: str
    controller: str
    diverged_at: float | None = None
    step: int | None = None
    message: str = ""
    plant: str = "linear"


# ----------------------------------------------------------------------------
# argument checking
# ----------------------------------------------------------------------------
def _names(arg: str, given: Iterable[str] | str | None, allowed: Sequence[str],
           hint: str = "") -> list[str]:
    if given is None:
        return list(allowed)
    items = [given] if isinstance(given, str) else list(given)
    if not items:
        raise invalid(arg, "must name at least one entry")
    out: list[str] = []
    for item in items:
        if not isinstance(item, str) or item not in allowed:
            raise invalid(arg, f"must be among {list(allowed)}{hint}, got {item!r}")
        if item not in out:
            out.append(item)
    return out


# ----------------------------------------------------------------------------
# rows
# ----------------------------------------------------------------------------
def _rows_for(case: Any, result: Any, run: _Run) -> list[dict[str, Any]]:
    if run.diverged_at is None:
        idx = tracking_indices(result.t, result.y, result.r, case.design_x, case.output_names)
    else:
        idx = {name: {k: math.nan for k in INDEX_NAMES} for name in case.output_names}
    rows = []
    for name in case.output_names:
        row: dict[str, Any] = dict(plant=run.plant, condition=run.condition,
                                   scenario=run.scenario, controller=run.controller, output=name)
        row.update({k: float(idx[name][k]) for k in INDEX_NAMES})
        row["diverged"] = run.diverged_at is not None
        rows.append(row)
    return rows


def write_rows(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> tuple[Path, Path]:
    """Write rows to ``metrics.json`` and ``metrics.csv`` in ``out_dir``.

    JSON has no NaN, so a NaN index (a diverged run) is written as ``null``
    in ``metrics.json`` and as ``nan`` in ``metrics.csv``. Floats are written
    with full precision (they read back bit-identical).

    Parameters
    ----------
    rows : sequence of dict
        Rows with the keys of :data:`ROW_KEYS`.
    out_dir : str or Path
        Existing directory.

    Returns
    -------
    (Path, Path)
        The JSON and CSV paths.

    Examples
    --------
    >>> import tempfile, json, bomac.report
    >>> row = dict(plant="linear", condition="slc", scenario="nominal", controller="bomac",
    ...            output="N_f",
    ...            MAE=1.0, RMSE=2.0, ITAE=3.0, max_dynamic_error_pct=0.1,
    ...            overshoot_pct=float("nan"), steady_state_error_pct=0.0, diverged=False)
    >>> d = tempfile.mkdtemp()
    >>> js, _ = bomac.report.write_rows([row], d)
    >>> json.loads(js.read_text())[0]["overshoot_pct"] is None
    True
    """
    out = Path(out_dir)
    clean = []
    for row in rows:
        missing = set(ROW_KEYS) - set(row)
        if missing:
            raise invalid("rows", f"a row lacks the key(s) {sorted(missing)}")
        clean.append({k: (None if isinstance(row[k], float) and math.isnan(row[k]) else row[k])
                      for k in ROW_KEYS})
    from .files import write_atomic, write_text

    js = write_text(out / "metrics.json", json.dumps(clean, indent=2, allow_nan=False) + "\n")

    def write_csv(f: Any) -> None:
        w = csv.DictWriter(f, fieldnames=list(ROW_KEYS), lineterminator="\r\n")
        w.writeheader()
        for row in rows:
            w.writerow({k: (repr(row[k]) if isinstance(row[k], float) else row[k])
                        for k in ROW_KEYS})

    cs = write_atomic(out / "metrics.csv", write_csv)
    return js, cs


# ----------------------------------------------------------------------------
# claims
# ----------------------------------------------------------------------------
def _holds(value: float, bound: float, inclusive: bool) -> bool:
    if not math.isfinite(value):
        return False
    return value <= bound if inclusive else value < bound


def claim_checks(rows: Sequence[Mapping[str, Any]], controller: str = "bomac"
                 ) -> list[dict[str, Any]]:
    """The paper's claims (:data:`bomac.paper.CLAIMS`) checked against rows.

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
    ...              steady_state_error_pct=0.005, max_dynamic_error_pct=0.9,
    ...              overshoot_pct=0.2, diverged=False)]
    >>> [(c["index"], c["holds"]) for c in claim_checks(rows)]
    [('steady_state_error_pct', True), ('max_dynamic_error_pct', True), ('overshoot_pct', False)]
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
            out.append(dict(condition=row["condition"], scenario=row["scenario"],
                            output=row["output"], index=index, bound=bound,
                            inclusive=inclusive, value=value,
                            holds=_holds(value, bound, inclusive),
                            diverged=bool(row.get("diverged", False))))
    return out


# ----------------------------------------------------------------------------
# formatting
# ----------------------------------------------------------------------------
def _g(v: float, digits: int = 6) -> str:
    return f"{v:.{digits}g}".replace("-", "−")


def _fmt_matrix(a: Any) -> str:
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return _g(float(a))
    if a.ndim == 2 and a.shape[0] == a.shape[1] and np.allclose(a, np.diag(np.diag(a))):
        d = np.diag(a)
        if np.all(d == d[0]):
            return f"{_g(d[0])}·I"
        return "diag(" + ", ".join(_g(v) for v in d) + ")"
    rows = ["[" + ", ".join(_g(v) for v in row) + "]" for row in np.atleast_2d(a)]
    return "[" + ", ".join(rows) + "]"


def _num(v: float, fmt: str) -> str:
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "NaN"
    return format(v, fmt)


def _md_table(header: Sequence[str], body: Iterable[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(header) + " |",
             "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in body]
    return lines


def _bound_text(bound: float, inclusive: bool) -> str:
    return f"{'≤' if inclusive else '<'} {bound:g} %"


def _condition_line(cond: str) -> tuple[str, str, str, str]:
    mach, alt = presets.CONDITIONS[cond]
    from .atmosphere import similarity_scale
    return (f"`{cond}`", f"{mach:g}", f"{alt / 1000:g}", f"{similarity_scale(mach, alt):.4f}")


# ----------------------------------------------------------------------------
# the report
# ----------------------------------------------------------------------------
def _write_report(path: Path, rows: list[dict[str, Any]], runs: list[_Run],
                  figures: list[tuple[str, str, str]], conditions: list[str],
                  scenarios: list[str], controllers: list[str], dt: float, t_end: float,
                  elapsed: float, extra: Sequence[str] = ()) -> None:
    from . import __version__
    P = presets.TURBOFAN
    L: list[str] = []
    a = L.append
    n_runs = len(runs)
    a("# BOMAC turbofan study: our reproduction")
    a("")
    a(f"Generated by `bomac reproduce` (bomac {__version__}): {n_runs} runs "
      f"({len(conditions)} flight conditions × {len(scenarios)} scenarios × "
      f"{len(controllers)} controllers), dt = {dt:g} s, mission length {t_end:g} s; "
      f"runs, figures and report took {elapsed:.1f} s.")
    a("")
    a("> **Read this first.** Our plant is the paper's *linear* model (47) — the "
      "sea-level A, B of (47) — scaled to the other flight conditions by "
      "corrected-parameter similarity (A·s, B·s with s = δₜ/√θₜ). It is **not** the "
      "paper's nonlinear turbofan engine model, which the paper does not publish, and our "
      "mission timing is ours. So our numbers differ from the paper's. They are shown "
      "beside the paper's, labelled, and were never adjusted to match. Where a claim of "
      "the paper does not hold on our plant, the tables below say so.")
    a("")
    a("> **ITAE** here is the usual definition (docs/theory.md, Indices), ∫ t·|e(t)| dt with e in rpm and t in s from "
      "the start of the mission (unit rpm·s², trapezoid rule). The paper does not define "
      "its ITAE, normalisation or time origin, so our ITAE values are not on the same "
      "scale as its Tables 1–2; compare ratios between controllers, not the numbers.")
    a("")

    # -- what was run ---------------------------------------------------------
    a("## What was run")
    a("")
    b0, b1, b2, b3 = (b * t_end / 35.0 for b in (5.0, 10.0, 20.0, 25.0))
    a("**Mission (ours; the paper gives no numbers for it).** FTS → idle → FTS: hold the "
      f"full-thrust state 0–{b0:g} s, ramp to idle over {b0:g}–{b1:g} s, hold to {b2:g} s, "
      f"ramp back over {b2:g}–{b3:g} s, hold to {t_end:g} s. Idle is N_f = "
      f"{100 * (1 + presets.IDLE[0]):g} %, N_c = {100 * (1 + presets.IDLE[1]):g} % of the "
      f"design speeds (r = ({presets.IDLE[0]:g}, {presets.IDLE[1]:g})). Classic RK4 with "
      f"fixed step dt = {dt:g} s, command linear between samples, x(0) = 0 (trim), "
      "x_m(0) = x̂(0) = 0, ΔK_x = ΔK_r = Ω_P = 0, Λ̂(0) = I. "
      + ("(The breakpoints are the default 5/10/20/25 s of a 35 s mission scaled to the "
         f"{t_end:g} s run.)" if abs(t_end - 35.0) > 1e-12 else ""))
    a("")
    a("**Physical units (the paper's scaling).** N_f = 10065·(1 + x₁) rpm, "
      "N_c = 12832·(1 + x₂) rpm, W_f = 1.144·(1 + u₁) kg/s, A_8 = 0.298058·(1 + u₂) m²; "
      "trim is the full-thrust state.")
    a("")
    a("**Flight conditions (our model).** The controller is always designed at sea level "
      "(SLC). The true plant at altitude is A·s, B·s with s = δₜ/√θₜ from the ISA "
      "total-pressure and total-temperature ratios at flight Mach and altitude:")
    a("")
    a("\n".join(_md_table(["condition", "Mach", "H (km)", "scale s"],
                          [_condition_line(c) for c in conditions])))
    a("")
    a("**Scenarios (ours).**")
    a("")
    A0, B0 = P["A"], P["B"]
    Om = presets.uncertainty_omega(A0, B0)
    eig_nom = np.linalg.eigvals(A0)
    eig_unc = np.linalg.eigvals(A0 + B0 @ Om.T)
    sd = presets.UNCERTAINTY_SLOWDOWN
    scen_rows = []
    for s in scenarios:
        if s == "nominal":
            scen_rows.append([f"`{s}`", "true plant = design model (at the condition's scale): "
                              "Ω* = 0, Λ = I, εₜ = ε = 0.1"])
        elif s == "uncertain":
            scen_rows.append([f"`{s}`", f"matched uncertainty Ω*ᵀ = −{sd:g}·B⁺A "
                              f"(`presets.uncertainty_omega`), so A + BΩ*ᵀ = "
                              f"{1 - sd:g}·A; Ω* = {_fmt_matrix(Om)} at every condition "
                              "(B⁺A does not change with s)"])
        elif s == "degraded-actuator":
            scen_rows.append([f"`{s}`", f"true actuator εₜ = {presets.DEGRADED_EPS:g} (twice "
                              f"as slow) while the controller assumes ε = {P['eps']:g}"])
        else:
            scen_rows.append([f"`{s}`", "see bomac.presets"])
    a("\n".join(_md_table(["scenario", "true plant"], scen_rows)))
    a("")
    if "uncertain" in scenarios:
        a(f"*Why this Ω\\*:* it is matched (it enters through B, as the paper's (1) "
          f"requires) and physically plain: the rotors respond 1/(1 − {sd:g}) = "
          f"{1 / (1 - sd):.2f} times slower and the static gain from fuel flow and nozzle "
          f"area grows by the same factor ({100 * (1 / (1 - sd) - 1):.0f} % more), while the "
          "open-loop plant stays stable (eigenvalues of A: "
          + ", ".join(_g(float(e.real), 4) for e in sorted(eig_nom.real))
          + "; of A + BΩ*ᵀ: "
          + ", ".join(_g(float(e.real), 4) for e in sorted(eig_unc.real))
          + " 1/s at SLC). It is large enough to be plainly visible in the open-loop step "
          "response; the fixed gains, designed for the nominal model, no longer match it "
          "(compare their steady-state error in the tables below with the adaptive laws').")
        a("")
    a("**Controllers.**")
    a("")
    a("\n".join(_md_table(["controller", "what it is"],
                          [[f"`{c}` ({plot.display_name(c)})",
                            _CONTROLLER_NOTES.get(c, "see bomac.presets")]
                           for c in controllers])))
    a("")
    a("**Parameters.** The paper's (section IV, eqs. (47)–(50)) unless marked ours:")
    a("")
    prow = [
        ("A (nominal, SLC)", _fmt_matrix(P["A"]), "paper (47)"),
        ("B (nominal, SLC)", _fmt_matrix(P["B"]), "paper (47)"),
        ("ε", _g(P["eps"]), "paper (48)"),
        ("M", _fmt_matrix(P["M"]), "paper (48)"),
        ("A_m, B_m", f"{_fmt_matrix(P['Am'])}, {_fmt_matrix(P['Bm'])}", "paper (49)"),
        ("Q, W", f"{_fmt_matrix(P['Q'])}, {_fmt_matrix(P['W'])}", "paper (50)"),
        ("Γ_x, Γ_r", f"{_fmt_matrix(P['Gamma_x'])}, {_fmt_matrix(P['Gamma_r'])}",
         "paper (50)"),
        ("Γ_Ω", _fmt_matrix(P["Gamma_Omega"]), "paper (50)"),
        ("Γ_Λ", _fmt_matrix(P["Gamma_Lambda"]), "paper (50)"),
        ("γ, κ", f"{_g(P['gamma'])}, {_g(P['kappa'])}", "paper (50)"),
        ("design values N_f, N_c, W_f, A_8", "10065 rpm, 12832 rpm, 1.144 kg/s, "
         "0.298058 m²", "paper"),
        ("mission, idle", f"see above, r_idle = {presets.IDLE}", "ours"),
        ("dt, t_end", f"{dt:g} s, {t_end:g} s", "ours"),
        ("flight-condition model", "A·s, B·s, s = δₜ/√θₜ (ISA)", "ours"),
        ("uncertain scenario", f"Ω*ᵀ = −{sd:g}·B⁺A", "ours"),
        ("degraded-actuator scenario", f"εₜ = {presets.DEGRADED_EPS:g}", "ours"),
        ("Λ̂(0), x(0)", "I, 0", "ours (the package's defaults)"),
        ("MRAC γ", "0", "ours"),
        ("divergence bound", "any |state| > 1e6 or non-finite", "ours"),
        ("steady-state window", "last 1 s of each hold", "ours (docs/theory.md, Indices)"),
    ]
    a("\n".join(_md_table(["parameter", "value", "source"], prow)))
    a("")

    # -- divergence -----------------------------------------------------------
    a("## Divergence")
    a("")
    div = [r for r in runs if r.diverged_at is not None]
    if not div:
        a(f"No run diverged (all {n_runs} stayed finite and within the bound).")
    else:
        a(f"{len(div)} of {n_runs} runs diverged; their indices are NaN (null in "
          "metrics.json) and `diverged` is true. The figures draw them up to where they "
          "stopped.")
        a("")
        a("\n".join(_md_table(
            ["condition", "scenario", "controller", "diverged at t (s)", "step", "message"],
            [[r.condition, r.scenario, r.controller, f"{r.diverged_at:.4g}", str(r.step),
              r.message.replace("|", "\\|").replace("\n", " ")] for r in div])))
    a("")

    # -- figures --------------------------------------------------------------
    a("## Figures")
    a("")
    for rel, caption, _kind in figures:
        a(f"**{caption}**")
        a("")
        a(f"![{caption}]({rel})")
        a("")

    # -- tables 1–2 -----------------------------------------------------------
    a("## Tables 1–2: our indices beside the paper's (SLC, nominal)")
    a("")
    table = {(r["condition"], r["scenario"], r["controller"], r["output"]): r for r in rows}
    if "slc" in conditions and "nominal" in scenarios:
        a("Ours: our linear plant at SLC, nominal scenario, our mission. Paper: its "
          "Tables 1–2 (its nonlinear engine, its mission). MAE and RMSE in rpm, ITAE in "
          "rpm·s² (definitions differ, see above). '—': the paper does not report it; "
          "'not run': the controller is not available here.")
        a("")
        for out in ("N_f", "N_c"):
            names = list(controllers) + [c for c in TABLES.get(out, {}) if c not in controllers]
            body = []
            for c in names:
                row = table.get(("slc", "nominal", c, out))
                pap = TABLES.get(out, {}).get(c)
                cells = [plot.display_name(c)]
                for k in ("MAE", "RMSE", "ITAE"):
                    ours = ("not run" if row is None else
                            _num(row[k], ".2f") + (" (diverged)" if row["diverged"] else ""))
                    cells += [ours, f"{pap[k]:.2f}" if pap else "—"]
                body.append(cells)
            a(f"**Table {1 if out == 'N_f' else 2} equivalent: {out}**")
            a("")
            a("\n".join(_md_table(["controller", "MAE ours", "MAE paper", "RMSE ours",
                                   "RMSE paper", "ITAE ours", "ITAE paper"], body)))
            a("")
            ran = [(c, table[("slc", "nominal", c, out)]["MAE"]) for c in controllers
                   if ("slc", "nominal", c, out) in table
                   and math.isfinite(table[("slc", "nominal", c, out)]["MAE"])]
            if ran:
                order = sorted(ran, key=lambda cv: cv[1])
                a(f"Ranking by our {out} MAE: "
                  + " < ".join(f"{plot.display_name(c)} ({v:.2f})" for c, v in order) + ".")
                paper_rank = [c for c in ("bomac", "lmi-ogsc", "mu-synthesis")
                              if c in dict(ran)]
                if "bomac" in dict(ran) and len(paper_rank) > 1:
                    best = all(dict(ran)["bomac"] <= dict(ran)[c] for c in paper_rank)
                    a(f"The paper's finding that BOMAC has a smaller MAE than its baselines "
                      f"({', '.join(plot.display_name(c) for c in paper_rank[1:])}) "
                      f"{'holds' if best else 'does NOT hold'} on our plant for {out}.")
                a("")
    else:
        a("(Not run: needs the `slc` condition and the `nominal` scenario.)")
        a("")

    # -- claims ---------------------------------------------------------------
    a("## The paper's claims for BOMAC, checked on our runs")
    a("")
    checks = claim_checks(rows, "bomac")
    if not checks:
        a("(Not checked: BOMAC was not run, or no condition with claims was run.)")
        a("")
    else:
        a("The paper claims these bounds for BOMAC from its Figs 3–4 (SLC) and 8–11 "
          "(Ma 0.5/H 5 km and Ma 1.0/H 10 km, 'high altitude'). Ours: the same index on "
          "our run in %, with 'yes' where our value is within the paper's bound and "
          "'**no**' where it is not. The claims are the paper's for its own engine model; "
          "our nominal scenario is the closest setting to it, the uncertain and "
          "degraded-actuator scenarios are ours (harder), shown for completeness.")
        a("")
        by_key = {(c["condition"], c["output"], c["index"], c["scenario"]): c for c in checks}
        scen_run = [s for s in scenarios if any(c["scenario"] == s for c in checks)]
        header = ["condition", "output", "claim", "paper"]
        for s in scen_run:
            header += [f"{s}: ours (%)", f"{s}: holds"]
        body = []
        for cond in conditions:
            group = CLAIM_GROUPS.get(cond)
            if group is None:
                continue
            for out, claims in CLAIMS[group].items():
                for index, bound, inclusive in claims:
                    cells = [cond, out, CLAIM_LABELS.get(index, index),
                             _bound_text(bound, inclusive)]
                    present = False
                    for s in scen_run:
                        chk = by_key.get((cond, out, index, s))
                        if chk is None:
                            cells += ["not run", "—"]
                            continue
                        present = True
                        if chk["diverged"]:
                            cells += ["diverged", "**no**"]
                        else:
                            cells += [f"{chk['value']:.4f}", "yes" if chk["holds"] else "**no**"]
                    if present:
                        body.append(cells)
        a("\n".join(_md_table(header, body)))
        a("")
        for s in scen_run:
            sub = [c for c in checks if c["scenario"] == s]
            held = sum(c["holds"] for c in sub)
            def name(c: Mapping[str, Any]) -> str:
                return f"{c['condition']} {c['output']} {CLAIM_LABELS.get(c['index'])}"
            failed = [name(c) for c in sub if not c["holds"]]
            passed = [name(c) for c in sub if c["holds"]]
            line = f"- {s}: {held} of {len(sub)} claims hold on our plant"
            if not failed:
                line += "."
            elif len(passed) >= len(failed):
                line += "; not holding: " + ", ".join(failed) + "."
            elif passed:
                line += "; holding: " + ", ".join(passed) + "."
            else:
                line += "."
            a(line)
        a("")

    # -- all indices ----------------------------------------------------------
    a("## All indices")
    a("")
    a("Also in `metrics.json` / `metrics.csv`. MAE, RMSE in rpm; ITAE in rpm·s²; the rest "
      "in % of the design speed.")
    a("")
    run_of = {(r.condition, r.scenario, r.controller): r for r in runs}
    body = []
    for r in rows:
        run = run_of.get((r["condition"], r["scenario"], r["controller"]))
        dv = (f"yes, at t = {run.diverged_at:.4g} s" if run and run.diverged_at is not None
              else "no")
        body.append([r["condition"], r["scenario"], plot.display_name(r["controller"]),
                     r["output"], _num(r["MAE"], ".2f"), _num(r["RMSE"], ".2f"),
                     _num(r["ITAE"], ".1f"), _num(r["max_dynamic_error_pct"], ".4f"),
                     _num(r["overshoot_pct"], ".4f"), _num(r["steady_state_error_pct"], ".4f"),
                     dv])
    a("\n".join(_md_table(["condition", "scenario", "controller", "output", "MAE", "RMSE",
                           "ITAE", "max dyn. err. %", "overshoot %", "steady-state err. %",
                           "diverged"], body)))
    a("")
    L.extend(extra)
    from .files import write_text
    write_text(path, "\n".join(L))


def _save(fig: Any, path: Path) -> None:
    from .files import save_figure
    save_figure(fig, path, dpi=110)
    fig.clear()


def _run_one(condition: str, scenario: str, controller: str, dt: float, t_end: float,
             plant: str = "linear") -> tuple[Any, Any, _Run]:
    case = presets.turbofan(condition=condition, scenario=scenario, controller=controller,
                            dt=dt, t_end=t_end, plant=plant)
    run = _Run(condition, scenario, controller, plant=plant)
    try:
        result = case.simulate()
    except SimulationDiverged as err:
        result = err.result
        run.diverged_at = float(err.t)
        run.step = int(err.step)
        run.message = str(err)
        if result is not None:
            result.meta["diverged_at"] = run.diverged_at
    return case, result, run


def reproduce(out_dir: str | Path, conditions: Iterable[str] | None = None,
              scenarios: Iterable[str] | None = None,
              controllers: Iterable[str] | None = None, dt: float = 1e-3,
              t_end: float = 35.0, progress: bool = True,
              plants: Iterable[str] | None = None) -> list[dict[str, Any]]:
    """Run the paper's turbofan study and write metrics, figures and a report.

    For every flight condition × scenario × controller, the FTS → idle → FTS
    mission of :func:`bomac.presets.mission` is simulated on
    :func:`bomac.presets.turbofan`; the tracking indices of
    :func:`bomac.metrics.tracking_indices` are computed per output. Written to
    ``out_dir`` (created if needed):

    * ``metrics.json``, ``metrics.csv`` — the rows (see Returns);
    * ``figures/response_<output>_<condition>.png`` (the paper's Figs 3/4,
      8–11), ``figures/actuators_<condition>.png`` (Figs 5/6, 12–15),
      ``figures/adaptation_<condition>.png`` (Figs 7, 16, 17) — for BOMAC in
      the nominal scenario (or the first controller/scenario run, if those are
      not); ``figures/comparison_<condition>_<scenario>.png`` (Figs 18/19) and
      ``figures/summary.png``;
    * ``report.md`` — parameters (the paper's and ours), figures, our indices
      beside the paper's Tables 1–2 and the paper's claims checked;
    * ``manifest.json`` — what this run wrote, written last (a directory
      without it holds an unfinished run).

    Every file is written to a temporary name and renamed into place, and the
    run holds ``out_dir/.bomac.lock``: a second run into the same directory
    fails at once instead of mixing its files with this one's.

    Parameters
    ----------
    out_dir : str or Path
        Output directory.
    conditions : iterable of str, optional
        Among ``bomac.presets.CONDITIONS``; default all three.
    scenarios : iterable of str, optional
        Among ``bomac.presets.SCENARIOS``; default all three.
    controllers : iterable of str, optional
        Among :func:`bomac.presets.available_controllers` (the LMI and μ
        baselines join when ``bomac[baselines]`` is installed); default all.
    dt : float, default 1e-3
        RK4 step, s.
    t_end : float, default 35.0
        Mission length, s (a shorter mission keeps the shape, scaled).
    progress : bool, default True
        Show a tqdm progress bar of the runs.
    plants : iterable of str, optional
        Among ``"linear"`` (the paper's (47), scaled by flight-condition
        similarity) and ``"nonlinear"`` (our component-level engine, with
        "degraded-engine" in place of "uncertain"); default both. The engine
        runs add ``figures/comparison_engine_<condition>_<scenario>.png``,
        ``figures/engine_limits_<condition>_<scenario>.png`` (T₄, thrust and
        surge margins) and a report section beside the linear study.

    Returns
    -------
    list of dict
        One row per plant × condition × scenario × controller × output, in
        that order, with the keys :data:`ROW_KEYS`: ``plant``, ``condition``, ``scenario``,
        ``controller``, ``output`` (str), ``MAE``, ``RMSE`` (rpm), ``ITAE``
        (rpm·s²), ``max_dynamic_error_pct``, ``overshoot_pct``,
        ``steady_state_error_pct`` (%, float; NaN for a diverged run) and
        ``diverged`` (bool).

    Raises
    ------
    InvalidInputError
        Unknown condition, scenario or controller name, or bad dt/t_end.

    Examples
    --------
    >>> import tempfile, bomac.report
    >>> rows = bomac.report.reproduce(tempfile.mkdtemp(), conditions=["slc"],
    ...                               scenarios=["nominal"], controllers=["bomac"],
    ...                               dt=2e-3, t_end=3.5, progress=False,
    ...                               plants=["linear"])
    >>> [(r["plant"], r["output"], r["diverged"]) for r in rows]
    [('linear', 'N_f', False), ('linear', 'N_c', False)]
    """
    t_start = time.perf_counter()
    conds = _names("conditions", conditions, list(presets.CONDITIONS))
    scens = _names("scenarios", scenarios, list(presets.SCENARIOS))
    ctrls = _names("controllers", controllers, list(presets.available_controllers()),
                   " (the LMI and μ baselines need `pip install 'bomac[baselines]'`)")
    kinds = _names("plants", plants, list(presets.PLANTS))
    presets.mission(dt=dt, t_end=t_end)  # checks dt and t_end before any run
    from .files import exclusive, output_dir
    out = output_dir(out_dir, "out_dir")   # checked before any work is done
    output_dir(out / "figures", "out_dir")
    with exclusive(out, "out_dir"):
        return _reproduce_into(out, conds, scens, ctrls, kinds, dt, t_end, progress, t_start)


def _reproduce_into(out: Path, conds: list[str], scens: list[str], ctrls: list[str],
                    kinds: list[str], dt: float, t_end: float, progress: bool,
                    t_start: float) -> list[dict[str, Any]]:
    """The study, written into ``out`` (which this run holds exclusively)."""
    from tqdm.auto import tqdm

    from .files import write_manifest
    (out / "manifest.json").unlink(missing_ok=True)  # written last: absent = unfinished
    wall_start = time.time()

    main_ctrl = "bomac" if "bomac" in ctrls else ctrls[0]
    main_scen = "nominal" if "nominal" in scens else scens[0]
    rows: list[dict[str, Any]] = []
    runs: list[_Run] = []
    figures: list[tuple[str, str, str]] = []
    comparison_figs: list[tuple[str, str, str]] = []
    total = len(conds) * len(scens) * len(ctrls) * len(kinds)
    bar = tqdm(total=total, desc="bomac reproduce", unit="run", disable=not progress)
    try:
        for cond in (conds if "linear" in kinds else []):
            for scen in scens:
                results: dict[str, Any] = {}
                cases: dict[str, Any] = {}
                for ctrl in ctrls:
                    bar.set_postfix_str(f"{cond} {scen} {ctrl}")
                    case, result, run = _run_one(cond, scen, ctrl, dt, t_end)
                    rows += _rows_for(case, result, run)
                    runs.append(run)
                    if result is not None and len(result) >= 2:
                        results[ctrl] = result
                        cases[ctrl] = case
                    bar.update(1)
                    if run.diverged_at is not None:
                        bar.write(f"bomac reproduce: {cond} {scen} {ctrl} diverged at "
                                  f"t = {run.diverged_at:.4g} s")
                if not results:
                    continue
                ref_case = cases.get(main_ctrl) or next(iter(cases.values()))
                rel = f"figures/comparison_{cond}_{scen}.png"
                _save(plot.comparison(results, ref_case), out / rel)
                comparison_figs.append((rel, "Controller comparison, N and ΔN (paper's Figs "
                                        f"18/19 equivalent): {cond}, {scen}", "comparison"))
                if scen == main_scen and main_ctrl in results:
                    res, case = results[main_ctrl], cases[main_ctrl]
                    pf = _PAPER_FIGS.get(cond, {})
                    name = plot.display_name(main_ctrl)
                    for out_name in case.output_names:
                        rel = f"figures/response_{out_name}_{cond}.png"
                        _save(plot.response(res, case, output=out_name), out / rel)
                        figures.append((rel, f"{name} {out_name} and Δ{out_name} (paper's "
                                        f"Fig. {pf.get(out_name, '—')}): {cond}, {scen}",
                                        "response"))
                    rel = f"figures/actuators_{cond}.png"
                    _save(plot.actuators(res, case), out / rel)
                    figures.append((rel, f"{name} actuators W_f, A_8, commanded and actual "
                                    f"(paper's Figs {pf.get('actuators', '—')}): {cond}, "
                                    f"{scen}", "actuators"))
                    rel = f"figures/adaptation_{cond}.png"
                    _save(plot.adaptation(res), out / rel)
                    figures.append((rel, f"{name} error and adaptive-parameter norms "
                                    f"(paper's Fig. {pf.get('adaptation', '—')}): {cond}, "
                                    f"{scen}", "adaptation"))
                del results, cases
        engine_rows, extra = ([], []) if "nonlinear" not in kinds else _engine_study(
            out, conds, scens, ctrls, dt, t_end, bar, rows)
    finally:
        bar.close()

    if rows:
        rel = "figures/summary.png"
        _save(plot.summary(rows), out / rel)
        figures = figures + comparison_figs + [
            (rel, "Summary: MAE and max dynamic error per condition, scenario and controller "
                  "(ours)", "summary")]
    written = list(write_rows(rows + engine_rows, out))
    _write_report(out / "report.md", rows, runs, figures, conds, scens, ctrls, dt, t_end,
                  time.perf_counter() - t_start, extra=extra)
    written.append(out / "report.md")
    # This run's figures (an earlier run's, e.g. of other conditions, stay out of it).
    written += sorted(p for p in (out / "figures").glob("*.png")
                      if p.stat().st_mtime >= wall_start - 1.0)
    write_manifest(out, written, conditions=conds, scenarios=scens, controllers=ctrls,
                   plants=kinds, dt=dt, t_end=t_end)
    return rows + engine_rows


def _engine_study(out: Path, conds: list[str], scens: list[str], ctrls: list[str], dt: float,
                  t_end: float, bar: Any, linear_rows: Sequence[Mapping[str, Any]]
                  ) -> tuple[list[dict[str, Any]], list[str]]:
    """The engine's runs: rows, and the report section (figures written), with
    the linear study's rows beside them."""
    from .report_engine import engine_scenario, engine_section

    rows: list[dict[str, Any]] = []
    failures: list[tuple[str, str]] = []
    figures: list[tuple[str, str]] = []
    for cond in conds:
        for scen in [engine_scenario(s) for s in scens]:
            results: dict[str, Any] = {}
            case = None
            for ctrl in ctrls:
                bar.set_postfix_str(f"engine {cond} {scen} {ctrl}")
                case, result, run = _run_one(cond, scen, ctrl, dt, t_end, plant="nonlinear")
                rows += _rows_for(case, result, run)
                if run.diverged_at is not None:
                    failures.append((f"{cond} {scen} {plot.display_name(ctrl)}", run.message))
                if result is not None and len(result) >= 2:
                    results[ctrl] = result
                bar.update(1)
            if results and case is not None:
                for kind, make, what in (("comparison_engine", plot.comparison, "N and ΔN"),
                                         ("engine_limits", plot.monitored,
                                          "T₄, thrust and surge margins")):
                    rel = f"figures/{kind}_{cond}_{scen}.png"
                    _save(make(results, case), out / rel)
                    figures.append((rel, f"Engine (ours), {what}: {cond}, {scen}"))
    return rows, engine_section(rows + list(linear_rows), failures, figures, conds)
