"""Figures of a sweep: an index over one or two swept parameters."""

from __future__ import annotations

from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..signals import NORMALISED


def sweep_heatmap(
    result: Any,
    x_param: str,
    y_param: str,
    index: str = "MAE",
    output: int = 0,
    unit: str | None = None,
    *,
    ax: Any = None,
) -> Figure:
    """Heatmap of one index over a two-parameter grid sweep.

    Parameters
    ----------
    result : SweepResult
        From :func:`bomac.sweep` with a two-name ``grid``.
    x_param, y_param : str
        The swept names for the horizontal and vertical axes.
    index : str
        One of :data:`bomac._sweep.SWEEP_INDICES` (the names of
        :func:`bomac.metrics.tracking_indices`).
    output : int
        Output column.
    unit : str, optional
        Unit of the output's error (e.g. "rpm"; default the sweep's own, or
        normalised); IAE and ITAE show it times s and s², the ``*_pct``
        indices are in %.
    ax : Axes, optional
        Draw here instead of on a new figure.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", t_end=0.5)
    >>> res = bomac.sweep(case.plant, case.controller, case.r, case.dt, progress=False,
    ...                   grid={"controller.gamma": [0.001, 0.01],
    ...                         "controller.kappa": [0.001, 0.01, 0.02]})
    >>> fig = bomac.plot.sweep_heatmap(res, "controller.gamma", "controller.kappa")
    >>> len(fig.axes)
    2
    """
    xs = np.unique(np.asarray(result.params[x_param], dtype=float))
    ys = np.unique(np.asarray(result.params[y_param], dtype=float))
    grid = np.full((ys.size, xs.size), np.nan)
    px = np.asarray(result.params[x_param], dtype=float)
    py = np.asarray(result.params[y_param], dtype=float)
    vals = result.metrics[index][:, output]
    for i in range(len(vals)):
        grid[np.searchsorted(ys, py[i]), np.searchsorted(xs, px[i])] = vals[i]
    name = result.output_names[output] if output < len(result.output_names) else str(output)
    if unit is None:
        units = getattr(result, "output_units", ())
        unit = units[output] if output < len(units) else NORMALISED
    if index.endswith("_pct"):
        unit = "%"
    else:
        unit = {"ITAE": f"{unit}·s²", "IAE": f"{unit}·s"}.get(index, unit)
    fig = grid_heatmap(
        xs,
        ys,
        grid,
        x_param.replace("controller.", "").replace("plant.", "plant "),
        y_param.replace("controller.", "").replace("plant.", "plant "),
        f"{index} of {name} ({unit})",
        title=f"{index} of {name} over the sweep ({len(vals)} cases)",
        ax=ax,
    )
    bad = np.asarray(result.diverged, dtype=bool)
    if bad.any():
        # grid_heatmap's axes are spaced by index: a marker goes on its cell's index.
        a = fig.axes[0] if ax is None else ax
        cols, rows = np.searchsorted(xs, px[bad]), np.searchsorted(ys, py[bad])
        a.plot(cols, rows, "x", color="red", ms=9, mew=2, ls="none", label="diverged")
        a.legend(loc="upper right")
    return fig


def grid_heatmap(
    xs: Any,
    ys: Any,
    values: Any,
    x_label: str,
    y_label: str,
    label: str,
    title: str = "",
    *,
    ax: Any = None,
) -> Figure:
    """Heatmap of ``values[i, j]`` at (``xs[j]``, ``ys[i]``), its range in the title.

    The axes are evenly spaced by index (grids such as γ ∈ {0, 0.001, 0.01}
    are not uniform), ticked with the values: cell (i, j) is centred at
    x = j, y = i. NaN cells (e.g. diverged runs) stay blank. ``ax`` draws on
    an Axes of your own (the colour bar beside it).

    Examples
    --------
    >>> import numpy as np, bomac.plot
    >>> fig = bomac.plot.grid_heatmap([0.0, 0.1], [1.0, 2.0, 3.0], np.arange(6.0).reshape(3, 2),
    ...                               "γ", "κ", "MAE (rpm)", title="demo")
    >>> fig.axes[0].get_title()
    'demo\\nrange 0–5 MAE (rpm)'
    """
    xs, ys = np.asarray(xs, dtype=float), np.asarray(ys, dtype=float)
    values = np.asarray(values, dtype=float)
    if values.shape != (ys.size, xs.size):
        raise ValueError(f"values: must have shape ({ys.size}, {xs.size}), got {values.shape}")
    if ax is None:
        fig = Figure(figsize=(6.4, 5.0), layout="constrained")
        ax = fig.add_subplot()
    else:
        fig = ax.figure
    mesh = ax.pcolormesh(
        np.arange(xs.size), np.arange(ys.size), values, shading="nearest", cmap="viridis"
    )
    ax.set_xticks(np.arange(xs.size), [f"{v:g}" for v in xs])
    ax.set_yticks(np.arange(ys.size), [f"{v:g}" for v in ys])
    fig.colorbar(mesh, ax=ax, label=label)
    fin = values[np.isfinite(values)]
    rng = f"range {fin.min():.4g}–{fin.max():.4g} {label}" if fin.size else "no finite value"
    ax.set_xlabel(x_label)
    ax.set_ylabel(y_label)
    ax.set_title(f"{title}\n{rng}" if title else rng)
    return fig
