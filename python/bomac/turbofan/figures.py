"""Figures of the nonlinear engine's steady states (docs/engine.md): the
(N_f, N_c) region it can hold at each flight condition, with fan and HPC
surge-margin contours, its working line and the mission's idle. Our model,
not the paper's engine.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from . import engine, presets

__all__ = ["reachable_region"]

#: Default grids: N_f as a fraction of design, A₈/A₈d.
N_F_GRID = np.arange(0.60, 1.0001, 0.02)
A8_GRID = np.arange(0.56, 1.4001, 0.04)


def reachable_region(
    conditions: Sequence[str] | None = None,
    N_f: np.ndarray | None = None,
    A_8: np.ndarray | None = None,
    *,
    ax: Any = None,
) -> Figure:
    """The steady states the engine can hold, one panel per condition.

    Every grey point is a trim of the engine (:func:`bomac.engine.reachable_region`)
    at a fan speed of ``N_f`` and a nozzle area of ``A_8``; contours give the fan
    and HPC surge margins; the black line is the working line (A₈ on its
    schedule), the dot the mission's idle, the cross the previous, infeasible
    idle (N_c 85 %).

    Parameters
    ----------
    conditions : sequence of str, optional
        Names of :data:`bomac.presets.CONDITIONS` (default: all three).
    N_f, A_8 : ndarray, optional
        The grids, fractions of design (defaults ``N_F_GRID``, ``A8_GRID``).
    ax : sequence of Axes, optional
        One per condition, instead of a new figure.

    Examples
    --------
    >>> fig = reachable_region(["slc"], N_f=np.array([0.7, 1.0]), A_8=np.array([0.9, 1.0]))
    >>> len(fig.axes)
    1
    """
    conds = list(presets.CONDITIONS) if conditions is None else list(conditions)
    nf_grid = N_F_GRID if N_f is None else np.asarray(N_f, dtype=float)
    a8_grid = A8_GRID if A_8 is None else np.asarray(A_8, dtype=float)
    if ax is None:
        fig = Figure(figsize=(5.2 * len(conds), 4.8))
        axes = fig.subplots(1, len(conds), sharey=True, squeeze=False)[0]
    else:
        axes = np.asarray(ax, dtype=object).ravel()
        if axes.size != len(conds):
            raise ValueError(f"ax: expected {len(conds)} Axes (one per condition), got {axes.size}")
        fig = axes[0].figure
    design_nc = engine.trim()["N_c"]
    for ax, cond in zip(axes, conds):
        mach, alt = presets.CONDITIONS[cond]
        _panel(ax, engine.reachable_region(mach, alt, nf_grid, a8_grid), nf_grid, design_nc)
        ax.set_title(f"{cond}: Ma {mach:g}, {alt / 1000:g} km")
    axes[0].set_ylabel("N_c (% of design)")
    axes[0].plot([], [], color="tab:blue", label="fan SM (%)")
    axes[0].plot([], [], color="tab:red", label="HPC SM (%)")
    axes[0].legend(fontsize=7, loc="lower right")
    if ax is None:
        fig.suptitle(
            f"Steady states the engine can hold (A₈ {a8_grid.min():.2f}–{a8_grid.max():.2f}·A₈d); "
            "our model, not the paper's engine"
        )
        fig.tight_layout()
    return fig


def _panel(ax, reg, nf_grid: np.ndarray, design_nc: float) -> None:  # type: ignore[no-untyped-def]
    """One condition's trims, margin contours, working line and idles."""
    x, y = 100 * reg.N_f, 100 * reg.N_c
    ok = np.isfinite(y)
    ax.scatter(x[ok], y[ok], s=4, c="0.75", label="a trim (N_f, A₈ grid)")
    if x.shape[0] >= 2 and x.shape[1] >= 2:  # contours need a 2-D grid
        for field, color, levels in (
            ("fan_surge_margin", "tab:blue", [5, 10, 15, 25, 35, 50]),
            ("hpc_surge_margin", "tab:red", [15, 20, 25, 30]),
        ):
            z = np.where(ok, getattr(reg, field), np.nan)
            if np.isfinite(z).sum() >= 4:
                cs = ax.contour(x, y, z, levels=levels, colors=color, linewidths=0.9)
                ax.clabel(cs, fmt="%g %%", fontsize=7)
    mach, alt = reg.mach, reg.altitude_m
    line = []
    for n in nf_grid:
        try:
            line.append((100 * n, 100 * engine.working_line_trim(float(n), mach, alt)["N_c"]))
        except ValueError:  # no trim at this speed and condition
            continue
    if line:
        xs, ys = zip(*line)
        ax.plot(xs, np.asarray(ys) / design_nc, "k-", lw=1.6, label="working line (A₈ on schedule)")
    idle = engine.working_line_trim(engine.IDLE_N_F, mach, alt)
    ax.plot(100 * engine.IDLE_N_F, 100 * idle["N_c"] / design_nc, "ko", ms=7, label="idle")
    legacy = 100 * (1 + presets.LEGACY_IDLE[1])
    ax.plot(100 * engine.IDLE_N_F, legacy, "kx", ms=8, mew=2, label="previous idle (85 %)")
    ax.set_xlabel("N_f (% of design)")
    ax.grid(alpha=0.3)
