"""The report's sections on the theory: Remark 5's γ × κ trade-off, Theorem 1
along a run, and the known causes of claims that fail on our plant.

Each runs its own short study on the paper's case at SLC and returns the
section's Markdown lines, with its figures written under ``out/figures``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..metrics import hold_steady_state_errors
from ..turbofan import presets
from .format import g

#: The γ and κ of the Remark 5 grid (the paper's 0.005 among them).
REMARK5_VALUES = (0.0, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05)

#: The scenario of the Remark 5 grid: uncertainty gives the adaptation work.
REMARK5_SCENARIO = "uncertain"


def _save(fig: Any, path: Path) -> None:
    from ..files import save_figure

    save_figure(fig, path, dpi=110)
    fig.clear()


# ----------------------------------------------------------------------------
# Remark 5
# ----------------------------------------------------------------------------
def remark5_grid(
    dt: float, t_end: float, values: Sequence[float] = REMARK5_VALUES
) -> dict[str, np.ndarray]:
    """Tracking and predictor MAE of N_f (rpm) over a γ × κ grid at SLC.

    Returns ``{"gamma", "kappa"}`` (the axes) and ``{"tracking", "predictor"}``
    of shape (len(kappa), len(gamma)): MAE of y − r and of the predictor error
    x̂ − x, first output, over the 100 Hz samples of the record (NaN where a
    run diverged).
    """
    from .._simulate import simulate
    from ..errors import SimulationDiverged

    case = presets.turbofan("slc", REMARK5_SCENARIO, dt=dt, t_end=t_end)
    every = max(1, int(round(0.01 / dt)))
    scale = float(case.design_x[0])
    vals = np.asarray(values, dtype=float)
    track = np.full((vals.size, vals.size), np.nan)
    pred = np.full_like(track, np.nan)
    for i, kappa in enumerate(vals):
        for j, gamma in enumerate(vals):
            ctrl = case.controller.replace(gamma=float(gamma), kappa=float(kappa))
            try:
                res = simulate(case.plant, ctrl, case.r, dt=dt, record_every=every)
            except SimulationDiverged:
                continue
            track[i, j] = scale * float(np.mean(np.abs(res.y[:, 0] - res.r[:, 0])))
            pred[i, j] = scale * float(np.mean(np.abs(res.e_P[:, 0])))
    return dict(gamma=vals, kappa=vals.copy(), tracking=track, predictor=pred)


def _monotone_share(grid: np.ndarray, axis: int) -> tuple[int, int]:
    """(steps where the index grows, steps) along one axis of the grid."""
    d = np.diff(grid, axis=axis)
    ok = np.isfinite(d)
    return int(np.sum(d[ok] > 0)), int(np.sum(ok))


def remark5_section(
    out: Path, conds: Sequence[str], ctrls: Sequence[str], dt: float, t_end: float
) -> list[str]:
    """The γ × κ grid, its heat maps and whether Remark 5's trade-off shows."""
    if "slc" not in conds or "bomac" not in ctrls:
        return []
    from ..plot import grid_heatmap

    grid = remark5_grid(dt, t_end)
    L = [
        "## Remark 5: the γ × κ trade-off",
        "",
        "Remark 5 says raising γ and/or κ buys robustness at the cost of tracking. We ran "
        f"BOMAC at SLC, {REMARK5_SCENARIO} scenario, over γ, κ ∈ "
        f"{{{', '.join(g(v) for v in REMARK5_VALUES)}}} ({len(REMARK5_VALUES) ** 2} runs, "
        "ours; the paper's point is γ = κ = 0.005) and measured the MAE of N_f against the "
        "command (tracking) and of the predictor error x̂ − x (rpm, 100 Hz samples).",
        "",
    ]
    for key, what in (
        ("tracking", "tracking MAE of N_f, |y − r|"),
        ("predictor", "predictor MAE of N_f, |x̂ − x|"),
    ):
        rel = f"figures/remark5_{key}.png"
        _save(
            grid_heatmap(
                grid["gamma"],
                grid["kappa"],
                grid[key],
                "γ",
                "κ",
                f"{what} (rpm)",
                title=f"Remark 5 grid: {what}; SLC, {REMARK5_SCENARIO} scenario",
            ),
            out / rel,
        )
        vals = grid[key][np.isfinite(grid[key])]
        up_g, n_g = _monotone_share(grid[key], axis=1)
        up_k, n_k = _monotone_share(grid[key], axis=0)
        L += [
            f"**{what}** ranges {g(float(vals.min()), 4)}–{g(float(vals.max()), 4)} rpm; "
            f"it grows with γ in {up_g} of {n_g} grid steps and with κ in {up_k} of "
            f"{n_k}.",
            "",
            f"![{what}]({rel})",
            "",
        ]
    up_g, n_g = _monotone_share(grid["tracking"], axis=1)
    up_k, n_k = _monotone_share(grid["tracking"], axis=0)
    shows = n_g and n_k and up_g >= 0.8 * n_g and up_k >= 0.8 * n_k
    L += [
        "The paper's trade-off "
        + (
            "**shows** on our plant: tracking gets worse as γ or κ "
            "grows (in at least 80 % of the grid steps along each)."
            if shows
            else "does **not** clearly show on our plant: tracking does not get worse with γ and κ "
            "in at least 80 % of the grid steps along each."
        ),
        "",
    ]
    return L


# ----------------------------------------------------------------------------
# known causes of failing claims
# ----------------------------------------------------------------------------
def _share(with_mod: float, without: float) -> str:
    """How much of a residual the modification terms account for, in words."""
    if not (with_mod > 0 and math.isfinite(without)):
        return "an unknown part"
    return f"{max(0.0, 1.0 - without / with_mod):.0%}"


def claim_causes(
    rows: Sequence[Mapping[str, Any]], dt: float, t_end: float
) -> dict[tuple[str, str, str], str]:
    """Why a BOMAC claim fails on the nominal scenario, where we measured the cause.

    The steady-state residual at idle: the modification terms act on the
    whole v, which is far from 0 at idle, so γ = κ = 0 should remove most of
    it; we rerun SLC nominal with γ = κ = 0 and state both numbers.
    """
    causes: dict[tuple[str, str, str], str] = {}
    failing = [
        r
        for r in rows
        if r["controller"] == "bomac" and r["scenario"] == "nominal" and r["plant"] == "linear"
    ]
    if not failing:
        return causes
    from .._simulate import simulate
    from ..errors import SimulationDiverged

    worst0: dict[str, np.ndarray] = {}
    for cond in sorted({r["condition"] for r in failing}):
        case = presets.turbofan(cond, dt=dt, t_end=t_end)
        try:
            res = simulate(case.plant, case.controller.replace(gamma=0.0, kappa=0.0), case.r, dt=dt)
        except SimulationDiverged:  # no residual to compare with (a squeezed mission)
            continue
        holds = hold_steady_state_errors(res.t, res.y, res.r)
        worst0[cond] = np.max([p for _, _, p in holds], axis=0)
    names = presets.turbofan("slc", t_end=1.0).output_names
    for row in failing:
        if row["condition"] not in worst0 or row.get("diverged"):
            continue
        w = float(worst0[row["condition"]][names.index(row["output"])])
        causes[(row["condition"], row["output"], "steady_state_error_pct")] = (
            f"the idle hold keeps a residual ({row['steady_state_error_pct']:.4f} %); the "
            "modification terms γεAₘ⁻ᵀPB_PΛ̂v and κεAₘ⁻ᵀUB_PΛ̂w act on the whole v, far from 0 "
            f"at idle, and the same run with γ = κ = 0 gives {w:.4f} %, so they account for "
            f"{_share(row['steady_state_error_pct'], w)} of it"
        )
    return causes


# ----------------------------------------------------------------------------
# Theorem 1
# ----------------------------------------------------------------------------
def theorem_section(
    out: Path, conds: Sequence[str], ctrls: Sequence[str], dt: float, t_end: float
) -> list[str]:
    """V(t) of (51) along BOMAC at SLC, nominal, with the bound (57) and the set (62)."""
    if "slc" not in conds or "bomac" not in ctrls:
        return []
    from .._simulate import simulate
    from ..analysis import lyapunov
    from ..errors import SimulationDiverged
    from ..plot import lyapunov as plot_lyapunov

    case = presets.turbofan("slc", "nominal", dt=dt, t_end=t_end)
    try:
        res = simulate(
            case.plant, case.controller, case.r, dt=dt, record_every=max(1, int(round(0.01 / dt)))
        )
    except SimulationDiverged as err:
        return ["## Theorem 1 along the paper's case", "", f"(Not analysed: {err}.)", ""]
    from ..controllers import Bomac
    from ..plant import Plant

    assert isinstance(case.controller, Bomac) and isinstance(case.plant, Plant)
    lv = lyapunov(res, case.controller, case.plant)
    rel = "figures/theorem1_slc_nominal.png"
    _save(plot_lyapunov(lv, case), out / rel)
    n_out = int(lv.outside.sum())
    bl = float(np.max(np.abs(lv.boundary_layer)))
    rise = float(np.max(lv.V_dot[lv.outside])) if n_out else float("nan")
    L = [
        "## Theorem 1 along the paper's case",
        "",
        "Theorem 1 rests on the Lyapunov function (51), the bound (57) on its derivative and "
        "the set (62) outside which V must decrease. `bomac.analysis.lyapunov` evaluates them "
        "along BOMAC's run at SLC, nominal scenario (100 Hz samples), with the ideal "
        "parameters of Remark 3 and (15)–(16) for the true plant (docs/theory.md, "
        "'Theorem 1 along a run', for the real-time forms and how the printed proof was "
        "read). Ours, measured:",
        "",
        f"- V goes from {g(float(lv.V[0]), 5)} to {g(float(lv.V[-1]), 5)} (max "
        f"{g(float(lv.V.max()), 5)}); the run is outside the set (62) at {n_out} of "
        f"{lv.outside.size} samples"
        + (f" (during the ramps), where dV/dt reaches {g(rise, 3)}/s." if n_out else "."),
        f"- The derivative of the reduced model (16), which the proof differentiates, obeys "
        f"(57) at every sample: {'yes' if lv.bound_holds else '**no**'}.",
        f"- The true loop adds the boundary-layer term dV/dt − ε·(53) (the actuator's fast "
        f"transient that (16) neglects), up to {g(bl, 3)}/s here.",
        "- V decreases wherever the run is outside (62): "
        + (
            "yes, so the run stays within what the theorem predicts."
            if lv.decreasing_outside
            else "**no**: at some samples outside the set V still rises"
            + (
                ", while the reduced model's derivative is negative there: the rise is "
                "the boundary-layer term, which the theorem's reduced model leaves out"
                if np.all(lv.V_dot_reduced[lv.outside] <= 0)
                else ""
            )
            + "; the run is not fully consistent with Theorem 1 on our plant."
        ),
        "",
        f"![Theorem 1 along the paper's case]({rel})",
        "",
    ]
    return L
