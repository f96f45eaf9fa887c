"""Figures of several runs: their outputs and errors side by side, and the
indices across conditions, scenarios and controllers."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ._style import (
    _BAR_NOTE,
    _CONDITION_TITLES,
    _LINESTYLES,
    _axes_grid,
    _check_case,
    _colour,
    _diverged_at,
    _label,
    _mark_stop,
    _pick_outputs,
    _run_colours,
    _runs,
    _signals,
    _tex,
    _unstable_at,
    _value,
    display_name,
)
from .time_series import _title


def _robust_ylim(curves: list[np.ndarray], keep: list[bool]) -> tuple[float, float] | None:
    data = [c for c, k in zip(curves, keep) if k and c.size]
    if not data:
        return None
    lo = min(float(np.nanmin(c)) for c in data)
    hi = max(float(np.nanmax(c)) for c in data)
    pad = 0.06 * (hi - lo) if hi > lo else max(1.0, 0.05 * abs(hi))
    return lo - pad, hi + pad


def comparison(
    results: Mapping[str, Any] | Sequence[Any],
    case: Any = None,
    *,
    ax: Any = None,
    output: str | Sequence[str] | None = None,
    clip: float | None = 5.0,
) -> Figure:
    """Several runs of one mission: the paper's Figs 18 and 19.

    Top row: command and each run's response; bottom row: response −
    command, in the outputs' units. The axis limits come from the stable runs
    only: a run that stopped (``meta["diverged_at"]``) is drawn up to where it
    stopped, marked there, and an unstable one (``meta["unstable_at"]``, set
    from a stability verdict by :func:`bomac.report.reproduce`) is drawn
    clipped to the axes, its legend entry giving the time it went unstable.
    So that one poor stable run does not flatten the rest, an error curve
    whose peak is more than ``clip`` times the median peak is drawn off
    scale and its legend entry gives its peak.

    Parameters
    ----------
    results : sequence of SimulationResult, or dict of str to SimulationResult
        The runs. A sequence is labelled from each result (its
        ``meta["label"]`` if set, else its controller's name, numbered where
        repeated); a dict maps a label (e.g. a controller kind such as
        ``"bomac"``, drawn in that controller's colour) to a run.
    case : Case, optional
        The case the runs share, for the title (names and units come from
        the results).
    ax : sequence of Axes, optional
        2·k Axes for k outputs, laid out as ``fig.subplots(2, k)``.
    output : str or sequence of str, optional
        Names of the outputs to draw (one for each of the paper's Figs 18
        and 19); default all.
    clip : float or None, default 5.0
        Off-scale factor for the error panels; None draws every curve in full.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, bomac, bomac.plot
    >>> plant = bomac.Plant(A=-np.eye(1), B=np.eye(1), M=-20.0, eps=0.1)
    >>> runs = [bomac.simulate(plant, bomac.Fixed(A=-np.eye(1), B=np.eye(1), Am=[[-a]],
    ...                                           Bm=[[a]]), np.ones((301, 1)), dt=0.01)
    ...         for a in (1.0, 3.0)]
    >>> fig = bomac.plot.comparison(runs)
    >>> [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    ['command', 'fixed gain (1)', 'fixed gain (2)']
    """
    _check_case(case, "comparison")
    runs = _runs(results, "comparison")
    colours = _run_colours(runs)
    first = runs[0][2]
    sig = _signals(case, "outputs", first)
    outs = _pick_outputs(sig, output)
    k = len(outs)
    fig, axes = _axes_grid(ax, 2, k, (6.4 * k, 6.4))
    dv = np.asarray(sig.scale, dtype=float)
    # the command: the longest run's (a diverged run stops early)
    longest = max((res for _, _, res in runs), key=lambda res: len(res.t))
    t_r, r = longest.t, longest.r
    finished = [_unstable_at(res) is None for _, _, res in runs]
    for col, i in enumerate(outs):
        out, unit = sig.names[i], sig.units[i]
        top, bot = axes[0, col], axes[1, col]
        cmd = _value(sig, i, r[:, i])
        ys = [_value(sig, i, res.y[:, i]) for _, _, res in runs]
        es = [dv[i] * (res.y[:, i] - res.r[:, i]) for _, _, res in runs]
        peaks = [float(np.nanmax(np.abs(e))) if e.size else 0.0 for e in es]
        done = [p for p, f in zip(peaks, finished) if f]
        med = float(np.median(done)) if done else 0.0
        in_scale = [
            f and (clip is None or med <= 0 or p <= clip * med) for p, f in zip(peaks, finished)
        ]
        top.plot(t_r, cmd, color="black", lw=1.8, label="command")
        bot.axhline(0.0, color="black", lw=0.8)
        for j, ((name, _, res), colour, y, e, peak, ok) in enumerate(
            zip(runs, colours, ys, es, peaks, in_scale)
        ):
            style = dict(color=colour, ls=_LINESTYLES[j % len(_LINESTYLES)], lw=1.5)
            label = _label(name, res)
            top.plot(res.t, y, label=label, **style)
            if not ok:
                style.update(lw=1.0, alpha=0.5)
                if _unstable_at(res) is None:
                    label += f" (off scale: peak {peak:.3g} {unit})"
            bot.plot(res.t, e, label=label, **style)
            t_bad = _unstable_at(res)
            if t_bad is not None and _diverged_at(res) is None:
                for a in (top, bot):
                    a.axvline(t_bad, color=style["color"], lw=0.8, ls=":")
            _mark_stop(top, res, color=colour)
            _mark_stop(bot, res, color=colour, text=False)
        if not all(finished):
            lim = _robust_ylim([cmd] + ys, [True] + finished)
            if lim is not None:
                top.set_ylim(*lim)
        if not all(in_scale):
            lim = _robust_ylim([np.zeros(1)] + es, [True] + in_scale)
            if lim is not None:
                bot.set_ylim(*lim)
        top.set_ylabel(f"{_tex(out)} ({unit})")
        top.set_title(f"(a) {_tex(out)}" if k == 1 else _tex(out))
        bot.set_ylabel(f"Δ{_tex(out)} = response − command ({unit})")
        bot.set_title(f"(b) Δ{_tex(out)}" if k == 1 else f"Δ{_tex(out)}")
        bot.set_xlabel("time (s)")
        top.legend(loc="best", fontsize="small")
        bot.legend(loc="best", fontsize="small")
        for a in (top, bot):
            a.grid(True, alpha=0.3)
    if ax is None:
        fig.suptitle(_title("Comparison", case))
    return fig


_INDEX_LABELS = {
    "MAE": "MAE (rpm)",
    "RMSE": "RMSE (rpm)",
    "IAE": "IAE (rpm·s)",
    "ITAE": "ITAE (rpm·s²)",
    "max_dynamic_error_pct": "max dynamic error (%)",
    "overshoot_pct": "overshoot (%)",
    "steady_state_error_pct": "steady-state error, worst hold (%)",
    "final_steady_state_error_pct": "steady-state error, final hold (%)",
}


def _float(v: Any) -> float:
    """A row value as float; None (NaN written to JSON) is NaN."""
    return math.nan if v is None else float(v)


def _unique(seq: Sequence[Any]) -> list[Any]:
    seen: dict[Any, None] = {}
    for s in seq:
        seen.setdefault(s, None)
    return list(seen)


def _summary_panel(
    a: Any,
    table: Mapping[tuple, Mapping[str, Any]],
    groups: list,
    ctrls: list,
    out: str,
    ind: str,
    log: bool | None,
) -> None:
    """One panel of :func:`summary`: index ``ind`` of output ``out``, one
    slot per controller in each condition × scenario group."""
    bar_w = 0.8 / len(ctrls)
    xs = np.arange(len(groups))
    vals = np.array(
        [
            [
                _float(table[(g[0], g[1], c, out)][ind])
                if (g[0], g[1], c, out) in table
                else math.nan
                for g in groups
            ]
            for c in ctrls
        ]
    )
    finite = vals[np.isfinite(vals) & (vals > 0)]
    use_log = log if log is not None else (finite.size > 0 and finite.max() / finite.min() > 30.0)
    for j, c in enumerate(ctrls):
        pos = xs - 0.4 + bar_w * (j + 0.5)
        v = vals[j]
        if use_log:
            a.plot(
                pos,
                np.where(v > 0, v, np.nan),
                "o",
                ms=6,
                color=_colour(c, j),
                label=display_name(c),
            )
        else:
            a.bar(
                pos,
                np.where(np.isfinite(v), v, 0.0),
                width=bar_w * 0.95,
                color=_colour(c, j),
                label=display_name(c),
            )
        for p, val, g in zip(pos, v, groups):
            row = table.get((g[0], g[1], c, out))
            if row is None:
                continue
            if row.get("diverged") or not np.isfinite(val):
                # At the foot of the axes: a diverged run has no bar height.
                a.annotate(
                    "div.", (p, 0), xycoords=("data", "axes fraction"), xytext=(0, 2), **_BAR_NOTE
                )
            elif row.get("stable") is False:
                a.annotate("unst.", (p, val), xytext=(0, 3), **_BAR_NOTE)
    if use_log:
        a.set_yscale("log")
    a.set_xticks(xs)
    a.set_xticklabels(
        [f"{_CONDITION_TITLES.get(g[0], g[0]).split(' (')[0]}\n{g[1]}" for g in groups],
        fontsize=8,
    )
    a.set_ylabel(_INDEX_LABELS.get(ind, ind))
    a.set_title(f"{_tex(out)}: {_INDEX_LABELS.get(ind, ind)}")
    a.grid(True, axis="y", alpha=0.3, which="both")


def summary(
    rows: Sequence[Mapping[str, Any]],
    indices: Sequence[str] = ("MAE", "max_dynamic_error_pct"),
    log: bool | None = None,
) -> Figure:
    """Tracking indices across conditions, scenarios and controllers.

    One panel per index and output, stacked (index-major); along x one
    group per condition × scenario, one slot per controller. On a linear
    axis each value is a bar from 0; on a logarithmic one (values spanning
    decades) a marker at the value, since a bar would start at an arbitrary
    floor. Diverged runs (NaN) are marked "div." at the bottom of their slot,
    unstable ones (``stable`` false in the row) "unst." above their value.

    Parameters
    ----------
    rows : sequence of dict
        The rows of :func:`bomac.report.reproduce` (keys ``condition``,
        ``scenario``, ``controller``, ``output`` and the indices).
    indices : sequence of str, default ("MAE", "max_dynamic_error_pct")
        Index keys to show.
    log : bool, optional
        Logarithmic y axis; by default when a panel's values span more than a
        factor 30.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import bomac.plot
    >>> rows = [dict(condition="slc", scenario="nominal", controller=c, output=o,
    ...              MAE=v, max_dynamic_error_pct=v / 10, diverged=False)
    ...         for c, v in (("bomac", 40.0), ("fixed", 50.0)) for o in ("N_f", "N_c")]
    >>> len(bomac.plot.summary(rows).axes)
    4
    """
    rows = list(rows)
    if not rows:
        raise ValueError("rows: needs at least one row")
    for key in ("condition", "scenario", "controller", "output"):
        if any(key not in row for row in rows):
            raise ValueError(f"rows: every row needs the key {key!r}")
    indices = list(indices)
    for ind in indices:
        if any(ind not in row for row in rows):
            raise ValueError(f"indices: {ind!r} is missing from some rows")
    groups = _unique([(row["condition"], row["scenario"]) for row in rows])
    ctrls = _unique([row["controller"] for row in rows])
    outs = _unique([row["output"] for row in rows])
    table = {
        (row["condition"], row["scenario"], row["controller"], row["output"]): row for row in rows
    }
    n_panels = len(indices) * len(outs)
    width_in = min(16.0, max(8.0, 0.22 * len(groups) * (len(ctrls) + 1) + 2.5))
    fig = Figure(figsize=(width_in, 2.9 * n_panels + 0.6), layout="constrained")
    axes = np.asarray(fig.subplots(n_panels, 1, squeeze=False), dtype=object).reshape(
        len(indices), len(outs)
    )
    for ri, ind in enumerate(indices):
        for ci, out in enumerate(outs):
            _summary_panel(axes[ri, ci], table, groups, ctrls, out, ind, log)
    axes[0, 0].legend(
        loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize="small", title="controller"
    )
    fig.suptitle("Tracking indices per flight condition and scenario (FTS → idle → FTS)")
    return fig
