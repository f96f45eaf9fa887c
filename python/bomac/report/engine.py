"""The nonlinear-engine part of ``bomac reproduce``: the paper's controller
(designed on (47)) flying our component-level engine at each condition's own
Mach and altitude, reported beside the linear study.

Everything about the engine is ours (docs/engine.md); the paper does not
publish its engine model.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from ..turbofan import presets

__all__ = ["engine_scenario", "linearization_table", "engine_section"]

#: The engine's counterpart of each linear scenario.
_SCENARIO_ON_ENGINE = {
    "nominal": "nominal",
    "uncertain": "degraded-engine",
    "degraded-actuator": "degraded-actuator",
}


def engine_scenario(linear_scenario: str) -> str:
    """The engine scenario that stands for a linear one ("uncertain" →
    "degraded-engine": a worn engine instead of a hand-picked Ω*)."""
    return _SCENARIO_ON_ENGINE[linear_scenario]


def linearization_table() -> list[str]:
    """Markdown: the engine's linearisation at SLC full thrust against (47)."""
    from ..turbofan.engine import EnginePlant

    A, B = EnginePlant().linearization()
    A47, B47 = presets.TURBOFAN["A"], presets.TURBOFAN["B"]
    lines = ["| entry | ours (engine) | (47), the paper's | difference |", "|---|---|---|---|"]
    for name, ours, theirs in (("A", A, A47), ("B", B, B47)):
        for i in range(2):
            for j in range(2):
                o, p = float(ours[i, j]), float(theirs[i, j])
                lines.append(
                    f"| {name}{i + 1}{j + 1} | {o:.4f} | {p:.4f} | "
                    f"{100 * (o - p) / abs(p):+.1f} % |"
                )
    ev_o = np.sort(np.linalg.eigvals(A).real)
    ev_p = np.sort(np.linalg.eigvals(A47).real)
    for k in range(2):
        lines.append(
            f"| λ{k + 1} | {ev_o[k]:.3f} | {ev_p[k]:.3f} | "
            f"{100 * (ev_o[k] - ev_p[k]) / abs(ev_p[k]):+.1f} % |"
        )
    return lines


def _trim_table(conditions: Sequence[str]) -> list[str]:
    from ..turbofan.engine import trim

    lines = [
        "| condition | N_c at FTS (rpm) | W_f at FTS (kg/s) | T₄ (K) | thrust (kN) | "
        "W_f at idle N_f = 70 % (kg/s) |",
        "|---|---|---|---|---|---|",
    ]
    for cond in conditions:
        mach, alt = presets.CONDITIONS[cond]
        fts = trim(mach, alt)
        try:
            idle = f"{trim(mach, alt, N_f=0.7 * presets.DESIGN_X[0])['W_f']:.3f}"
        except ValueError as exc:
            idle = f"no trim ({exc})"
        lines.append(
            f"| {cond} | {fts['N_c']:.0f} | {fts['W_f']:.3f} | {fts['T_4']:.0f} | "
            f"{fts['thrust_kN']:.1f} | {idle} |"
        )
    return lines


def _units_note() -> list[str]:
    """How the engine's normalised signals map to physical units."""
    from ..turbofan.engine import EnginePlant

    slc = EnginePlant()
    out, inp = slc.outputs, slc.inputs
    terms = [
        f"{sig.names[i]} = {sig.names[i]},trim + {sig.scale[i]:.6g}·{sym}{i + 1} {sig.units[i]}"
        for sig, sym in ((out, "x"), (inp, "u"))
        for i in range(len(sig))
    ]
    return [
        "**Units on the engine (ours).** The engine integrates deviations from its own trim "
        "at each condition (the table above), not from the paper's design point: "
        + ", ".join(terms)
        + f" (A₈d = {inp.scale[1]:.4g} m² is our engine's design nozzle area, not the "
        "paper's 0.298058 m²). Every engine figure and table shows these physical values; "
        "errors are scale·(y − r) and percentages are of the design speeds."
    ]


def _side_by_side(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """MAE per output, linear plant beside the engine, same controller and condition."""
    key = {
        (r["plant"], r["condition"], r["scenario"], r["controller"], r["output"]): r for r in rows
    }
    lines = [
        "| condition | linear scenario / engine scenario | controller | MAE N_f linear | "
        "MAE N_f engine | MAE N_c linear | MAE N_c engine |",
        "|---|---|---|---|---|---|---|",
    ]

    def cell(r: Mapping[str, Any] | None) -> str:
        if r is None:
            return "—"
        return "stopped" if r["diverged"] or math.isnan(r["MAE"]) else f"{r['MAE']:.1f}"

    seen = sorted(
        {(r["condition"], r["scenario"], r["controller"]) for r in rows if r["plant"] == "linear"},
        key=lambda c: (list(presets.CONDITIONS).index(c[0]), c[1], c[2]),
    )
    for cond, scen, ctrl in seen:
        eng = engine_scenario(scen)
        cells = []
        for out in ("N_f", "N_c"):
            cells += [
                cell(key.get(("linear", cond, scen, ctrl, out))),
                cell(key.get(("nonlinear", cond, eng, ctrl, out))),
            ]
        lines.append(f"| {cond} | {scen} / {eng} | {ctrl} | " + " | ".join(cells) + " |")
    return lines


def engine_section(
    rows: Sequence[Mapping[str, Any]],
    failures: Sequence[tuple[str, str]],
    figures: Sequence[tuple[str, str]],
    conditions: Sequence[str],
) -> list[str]:
    """Markdown lines of the report's engine section.

    ``failures`` are (run, reason) of engine runs that stopped; ``figures``
    (path, caption) of the engine figures.
    """
    lines = [
        "## On the nonlinear engine (ours)",
        "",
        "The paper designs BOMAC on the linearised model (47) and flies it on a nonlinear "
        "engine it does not publish. Here the same controller (the paper's, designed on (47)) "
        "flies **our** component-level two-spool mixed-flow turbofan (`bomac.engine`, "
        "`docs/engine.md`): ISA and ram inlet at each condition's own Mach and altitude, "
        "TASOPT-form fan and HPC maps (sloped fan speed lines, the design point mid-map, a "
        "surge line on a β line of the map), choked HPT, Stodola-type LPT, mixer and a "
        "variable-A₈ nozzle on a part-power schedule, quasi-steady gas path solved by Newton "
        "inside every RK4 stage: a dry F404-class engine (BPR 0.44, OPR 25.8, 49 kN, SFC "
        "0.82 lb/(lbf·h)). Its constants are calibrated (by `cargo run --release --example "
        "calibrate_engine`) so that its working line has fan and HPC surge margins of "
        "15–35 % at every condition and its linearisation at SLC full thrust matches (47) "
        "within 20 % in every entry but one: B₁₂ (A₈ → N_f) is about 41 % low, because "
        "sloped fan speed lines give the nozzle less authority over the fan than (47) says "
        "(the realistic fan was put first; docs/engine.md). Every number in this section is "
        "ours.",
        "",
        "**Linearisation at SLC, full thrust, against (47):**",
        "",
        *linearization_table(),
        "",
        "**Trims at the study's conditions (ours):**",
        "",
        *_trim_table(conditions),
        "",
        *_units_note(),
        "",
        "**Scenarios on the engine (ours):** nominal; *degraded-engine* (fan and HPC "
        "efficiency and flow capacity 3 % down, as engine-health studies use), the engine's "
        "counterpart of the linear plant's *uncertain*; *degraded-actuator* (ε halved). A run "
        "stops when the engine cannot follow the command: a surge margin below 0, flame-out "
        "fuel, or a gas path without solution.",
        "",
        "**MAE (rpm), linear plant beside the engine** (same controller, same mission; "
        "*stopped*: the run ended early, see below):",
        "",
        *_side_by_side(rows),
        "",
    ]
    lines += [
        "**Limit protection (ours).** Every engine run flies with the engine's default "
        'protection between the controller and the actuator (docs/engine.md, "Limit '
        'protection"): acceleration and deceleration schedules of W_f/P₃, regulators for '
        "T₄, HPC surge margin, core overspeed and the lean fuel–air ratio on fuel flow, and a "
        "fan-surge-margin regulator that opens the nozzle, with the adaptive law hedged "
        "against what they take (docs/theory.md). Margins and limit activity per run "
        "(a stopped run's up to its stop):",
        "",
        *_margins_table(rows),
        "",
        *_engine_claims(rows),
    ]
    if failures:
        lines += ["**Engine runs that stopped** (the reason the engine gave, and when):", ""]
        lines += [f"- {run}: {reason}" for run, reason in failures]
        lines.append("")
    else:
        lines += ["Every engine run finished.", ""]
    for path, caption in figures:
        lines += [f"![{caption}]({path})", "", f"*{caption}*", ""]
    return lines


def _margins_table(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """Per engine run: least surge margins, greatest T₄, least fuel–air
    ratio, time below the margin threshold, and the time each limiter owned an input."""
    lines = [
        "| condition | scenario | controller | min fan SM (%) | min HPC SM (%) | max T₄ (K) | "
        "min fuel–air ratio | SM < 10 % (s) | limiters active (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    seen = set()
    for r in rows:
        key = (r["condition"], r["scenario"], r["controller"])
        if r["plant"] != "nonlinear" or key in seen:
            continue
        seen.add(key)
        active = ", ".join(
            f"{name} {t:.1f}" for name, t in r.get("limiter_time_s", {}).items() if t > 0
        )
        cells = [
            f"{r.get(k, math.nan):.{d}f}"
            for k, d in (
                ("min_fan_surge_margin_pct", 1),
                ("min_hpc_surge_margin_pct", 1),
                ("max_T_4_K", 0),
                ("min_fuel_air_ratio", 4),
                ("time_below_margin_s", 2),
            )
        ]
        stopped = " (stopped)" if r["diverged"] else ""
        lines.append(
            f"| {r['condition']} | {r['scenario']} | {r['controller']}{stopped} | "
            + " | ".join(cells)
            + f" | {active or 'none'} |"
        )
    return lines


def _engine_claims(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    """The paper's claims for BOMAC checked on the engine's nominal runs."""
    from .format import bound_text
    from .sections import CLAIM_LABELS, claim_checks

    engine = [r for r in rows if r["plant"] == "nonlinear" and r["scenario"] == "nominal"]
    checks = claim_checks(engine, "bomac")
    if not checks:
        return []
    lines = [
        "**The paper's claims for BOMAC, checked on the engine** (nominal scenario, final "
        "hold; the claims are the paper's for its own engine, the values ours):",
        "",
        "| condition | output | claim | paper | ours (%) | holds |",
        "|---|---|---|---|---|---|",
    ]
    for c in checks:
        value = "stopped" if c["diverged"] else f"{c['value']:.4f}"
        lines.append(
            f"| {c['condition']} | {c['output']} | {CLAIM_LABELS.get(c['index'], c['index'])} | "
            f"{bound_text(c['bound'], c['inclusive'])} | {value} | "
            f"{'yes' if c['holds'] else '**no**'} |"
        )
    held = sum(c["holds"] for c in checks)
    return lines + ["", f"{held} of {len(checks)} claims hold on the engine.", ""]
