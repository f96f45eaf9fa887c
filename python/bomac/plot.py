"""Figures of a case's runs (the paper's turbofan study or your own plant).

Every function returns a :class:`matplotlib.figure.Figure` built directly
(``matplotlib.figure.Figure``, no pyplot and no global state), so it works the
same in a script, a notebook (the figure displays as the cell's value) or a
headless server; save it with ``fig.savefig("name.png")``.

The figures of runs share one signature, ``f(result, case=None, *, ax=None,
…)``: the result (or, for :func:`comparison` and :func:`monitored`, several),
optionally the :class:`~bomac.Case` it ran (for the title and the
controller's nominal actuator), and keywords. ``ax`` draws on Axes of your own
instead of a new figure.

Signals are drawn with their own names and units (the plant's ``outputs``
and ``inputs``, which every result carries): a signal as trim + scale·y in
its unit (:meth:`bomac.signals.Signals.to_physical`; for a signal without a
trim, such as an angle, scale·y around 0), an error as scale·(y − r); a
signal without units is the deviation y itself; time in s.

========================  =====================================================
function                  the paper's figure
========================  =====================================================
:func:`response`          Figs 3/4 (SLC), 8–11 (altitude): outputs and errors
:func:`actuators`         Figs 5/6, 12–15: actuators commanded (v) and actual (u)
:func:`adaptation`        Figs 7, 16, 17: norms of errors and adaptive parameters
:func:`comparison`        Figs 18/19: outputs and errors for several runs
:func:`summary`           (ours) indices across conditions, scenarios, controllers
========================  =====================================================

A run that stopped (:class:`bomac.SimulationDiverged`: its partial result's
``meta`` has ``"diverged_at"``, ``"diverged_step"`` and ``"diverged_reason"``)
is drawn up to where it stopped, with a vertical line there and the label
"stopped at t = … s: reason".
"""

from __future__ import annotations

import math
import re
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from .signals import NORMALISED, Signals

__all__ = [
    "actuator_reference",
    "display_name",
    "response",
    "actuators",
    "adaptation",
    "comparison",
    "summary",
    "sweep_heatmap",
    "grid_heatmap",
    "monitored",
    "lyapunov",
]

#: Names shown in legends, by controller kind.
DISPLAY_NAMES: dict[str, str] = {
    "bomac": "BOMAC",
    "ocm": "OCM",
    "mrac": "MRAC",
    "fixed": "fixed gain",
    "lmi-ogsc": "LMI-OGSC",
    "mu-synthesis": "μ-synthesis",
}

#: Fixed colours per controller so every figure uses the same one.
_COLOURS: dict[str, str] = {
    "bomac": "tab:red",
    "ocm": "tab:blue",
    "mrac": "tab:purple",
    "fixed": "tab:green",
    "lmi-ogsc": "tab:orange",
    "mu-synthesis": "tab:brown",
}
_SPARE_COLOURS = ("tab:cyan", "tab:olive", "tab:pink", "tab:gray", "gold", "navy")
_LINESTYLES = ("--", "-", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))

_TEX = {"N_f": "$N_f$", "N_c": "$N_c$", "W_f": "$W_f$", "A_8": "$A_8$"}

#: Similarity-model flight conditions, for titles.
_CONDITION_TITLES = {
    "slc": "SLC (sea level, Ma 0)",
    "ma0.5-h5": "Ma 0.5, H 5 km",
    "ma1.0-h10": "Ma 1.0, H 10 km",
}


def display_name(kind: str) -> str:
    """The legend name of a controller kind.

    Parameters
    ----------
    kind : str
        Controller kind or report name, e.g. ``"bomac"``.

    Returns
    -------
    str
        ``"BOMAC"``, ``"LMI-OGSC"``, … or ``kind`` itself when unknown.

    Examples
    --------
    >>> display_name("bomac"), display_name("mu-synthesis"), display_name("mine")
    ('BOMAC', 'μ-synthesis', 'mine')
    """
    return DISPLAY_NAMES.get(kind, kind)


def _colour(kind: str, index: int) -> str:
    return _COLOURS.get(kind, _SPARE_COLOURS[index % len(_SPARE_COLOURS)])


def _tex(name: str) -> str:
    return _TEX.get(name, name)


def _case_title(case: Any) -> str:
    cond = getattr(case, "condition", None)
    scen = getattr(case, "scenario", None)
    parts = []
    if cond is not None:
        parts.append(_CONDITION_TITLES.get(cond, str(cond)))
    if scen is not None:
        parts.append(f"{scen} scenario")
    return ", ".join(parts)


def _diverged_at(result: Any) -> float | None:
    meta = getattr(result, "meta", None) or {}
    t = meta.get("diverged_at")
    return None if t is None else float(t)


def _unstable_at(result: Any) -> float | None:
    """When a run went unstable (``meta["unstable_at"]``, set by the report
    from :func:`bomac.verdicts.stability`), or diverged; None if it is stable."""
    meta = getattr(result, "meta", None) or {}
    t = meta.get("unstable_at")
    return _diverged_at(result) if t is None else float(t)


def _label(name: str, result: Any) -> str:
    t = _diverged_at(result)
    if t is not None:
        return f"{name} (diverged at {t:.3g} s)"
    u = _unstable_at(result)
    return f"{name} (unstable from {u:.3g} s, clipped)" if u is not None else name


def _axes_grid(
    ax: Any, rows: int, cols: int, figsize: tuple[float, float], sharex: bool = True
) -> tuple[Figure, np.ndarray]:
    """Axes (rows, cols): new ones on a new Figure, or the user's reshaped."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        axes = np.asarray(fig.subplots(rows, cols, sharex=sharex, squeeze=False), dtype=object)
        return fig, axes
    axes = np.asarray(ax, dtype=object).ravel()
    if axes.size != rows * cols:
        raise ValueError(
            f"ax: expected {rows * cols} Axes ({rows} rows × {cols} columns), got {axes.size}"
        )
    return axes[0].figure, axes.reshape(rows, cols)


def _check_case(case: Any, func: str) -> None:
    """Refuses Axes passed where the case goes (``f(result, axes)``): Axes are ``ax=``."""
    first = case
    if isinstance(case, np.ndarray) and case.dtype == object and case.size:
        first = case.flat[0]
    elif isinstance(case, (list, tuple)) and case:
        first = case[0]
    if hasattr(first, "get_figure") and hasattr(first, "plot"):
        raise TypeError(
            f"{func}(result, case=None, *, ax=None, ...): Axes go in ax=, not in the "
            "second argument (the case)"
        )


def _signals(case: Any, kind: str, result: Any = None) -> Signals:
    """The output or input signals (names, units, scales): the case's, else
    the result's (every result carries its plant's)."""
    for source in (case, result):
        sig = getattr(source, kind, None)
        if isinstance(sig, Signals):
            return sig
    count = len(getattr(case, "output_names" if kind == "outputs" else "input_names", ()))
    return Signals.make(kind[:-1], count)


def _value(sig: Signals, i: int, s: np.ndarray) -> np.ndarray:
    """Signal i in its physical unit, trim + scale·s (the deviation s itself
    for a signal with the default trim 0 and scale 1)."""
    return sig.to_physical(s, i)


def _pick_outputs(sig: Signals, output: str | Sequence[str] | None) -> list[int]:
    names = list(sig.names)
    if output is None:
        return list(range(len(names)))
    wanted = [output] if isinstance(output, str) else list(output)
    idx = []
    for w in wanted:
        if w not in names:
            raise ValueError(f"output: must be one of {names}, got {w!r}")
        idx.append(names.index(w))
    return idx


def _nominal_actuator(case: Any) -> tuple[float, Any] | None:
    """ε and M of the actuator reference: the controller's nominal ones, else
    the case's plant's (a controller without a model of the actuator, such as
    fixed gains); None when the case has neither."""
    ctrl: Any = getattr(case, "controller", None)
    params: Mapping[str, Any] = ctrl.params() if hasattr(ctrl, "params") else {}
    if "eps" in params and "M" in params:
        return float(params["eps"]), params["M"]
    plant = getattr(case, "plant", None)
    if plant is not None and hasattr(plant, "eps") and hasattr(plant, "M"):
        return float(plant.eps), plant.M
    return None


def _stop(result: Any) -> tuple[float, str] | None:
    """(t, "stopped at t = … s: reason") of a run that stopped, else None."""
    t = _diverged_at(result)
    if t is None:
        return None
    meta = getattr(result, "meta", None) or {}
    reason = str(meta.get("diverged_reason", "") or "")
    # The core's message starts "simulation diverged/stopped at t = … (step k): ".
    reason = re.sub(r"^simulation (diverged|stopped) at t = [^:]*:\s*", "", reason)
    return t, f"stopped at t = {t:.4g} s" + (f": {reason}" if reason else "")


def _mark_stop(a: Any, result: Any, color: str = "black", text: bool = True) -> None:
    """A vertical line where a stopped run stopped, and (``text``) its label."""
    stop = _stop(result)
    if stop is None:
        return
    t, label = stop
    a.axvline(t, color=color, lw=1.0, ls="--", alpha=0.8)
    if text:
        a.annotate(
            textwrap.fill(label, 60),
            (t, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-3, -3),
            textcoords="offset points",
            ha="right",
            va="top",
            fontsize=7,
            color=color,
        )


def _runs(results: Any, func: str) -> list[tuple[str, str, Any]]:
    """(label, kind, result) per run: a mapping label → result, a sequence of
    results, or one result. A sequence's labels come from each result:
    ``meta["label"]`` if set, else its controller's display name, numbered
    where repeated."""
    if isinstance(results, Mapping):
        items = [(str(k), v) for k, v in results.items()]
        runs = [
            (display_name(k), k if k in _COLOURS else str(getattr(v, "controller", k)), v)
            for k, v in items
        ]
    else:
        seq = [results] if hasattr(results, "t") else list(results)
        runs = []
        for res in seq:
            kind = str(getattr(res, "controller", "controller"))
            meta = getattr(res, "meta", None) or {}
            runs.append((str(meta.get("label") or display_name(kind)), kind, res))
        seen: dict[str, int] = {}
        for lab, _, _ in runs:
            seen[lab] = seen.get(lab, 0) + 1
        count: dict[str, int] = {}
        for j, (lab, kind, res) in enumerate(runs):
            if seen[lab] > 1:
                count[lab] = count.get(lab, 0) + 1
                runs[j] = (f"{lab} ({count[lab]})", kind, res)
    if not runs:
        raise ValueError(f"results: {func} needs at least one result")
    return runs


def _run_colours(runs: list[tuple[str, str, Any]]) -> list[str]:
    """A colour per run: its kind's, or a spare one for a kind already drawn."""
    used: set[str] = set()
    out = []
    spare = 0
    for _, kind, _ in runs:
        if kind in _COLOURS and kind not in used:
            out.append(_COLOURS[kind])
        else:
            out.append(_SPARE_COLOURS[spare % len(_SPARE_COLOURS)])
            spare += 1
        used.add(kind)
    return out


def actuator_reference(t: Any, r: Any, eps: float = 0.1, M: Any = -20.0) -> np.ndarray:
    """The command passed through the slow actuator alone: ẏ = εM(y − r), y(0) = r(0).

    The paper's "actuator reference" (its Figs 3, 4, 8–11, after its eq. (48)):
    what the outputs would do if they followed the actuator with no plant
    dynamics. Integrated exactly for a command linear between samples
    (:func:`scipy.signal.lsim`).

    Parameters
    ----------
    t : (N+1,) array_like
        Sample times, s, increasing (uniform spacing is fastest).
    r : (N+1, q) array_like
        Command samples (normalised deviations from trim).
    eps : float, default 0.1
        Actuator time-scale ratio ε > 0 (the controller's nominal value).
    M : (q, q) array_like or float, default −20
        Hurwitz actuator matrix; a scalar means scalar·I.

    Returns
    -------
    (N+1, q) ndarray
        y at the sample times, in the units of ``r``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 5.0, 501)
    >>> y = actuator_reference(t, np.ones((501, 1)) * (t > 0)[:, None])
    >>> round(float(y[-1, 0]), 4)   # time constant 1/(0.1·20) = 0.5 s
    1.0
    """
    from scipy import signal

    t = np.asarray(t, dtype=float)
    r = np.asarray(r, dtype=float)
    if r.ndim == 1:
        r = r[:, None]
    if t.ndim != 1 or r.ndim != 2 or r.shape[0] != t.shape[0]:
        raise ValueError(f"r: expected shape ({t.shape[0]}, q) matching t, got {r.shape}")
    q = r.shape[1]
    Mm = np.asarray(M, dtype=float)
    Mm = Mm * np.eye(q) if Mm.ndim == 0 else Mm
    if Mm.shape != (q, q):
        raise ValueError(f"M: expected a scalar or shape ({q}, {q}), got {Mm.shape}")
    if not eps > 0:
        raise ValueError(f"eps: must be > 0, got {eps}")
    if t.shape[0] < 2:
        return r.copy()
    F = eps * Mm
    t0 = t - t[0]
    _, y, _ = signal.lsim((F, -F, np.eye(q), np.zeros((q, q))), r, t0, X0=r[0])
    return np.asarray(y, dtype=float).reshape(t.shape[0], q)


def response(
    result: Any,
    case: Any = None,
    *,
    ax: Any = None,
    output: str | Sequence[str] | None = None,
) -> Figure:
    """Tracked outputs and their errors: the paper's Figs 3/4 (SLC) and 8–11.

    Top row: command, the controller's response, the reference model y_m and
    the actuator reference (:func:`actuator_reference`, with the controller's
    nominal ε, M), each output in its own unit. Bottom row: response −
    command, for the same three.

    Parameters
    ----------
    result : SimulationResult
        A run (e.g. ``case.simulate()``); its outputs' names, units, trims
        and scales label the figure.
    case : Case, optional
        The case it ran: the title, and the ε, M of the actuator reference
        (the controller's nominal ones, or the plant's for a controller
        without them); without a case the actuator reference is left out.
    ax : sequence of Axes, optional
        Draw here instead of on a new figure: 2·k Axes for k outputs, laid out
        as ``fig.subplots(2, k)`` (row 0 responses, row 1 errors).
    output : str or sequence of str, optional
        Names of the outputs to draw (e.g. the first output alone, as in
        Fig. 3); default all.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, bomac, bomac.plot
    >>> plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1,
    ...                     output_names=["level", "temperature"], output_units=["mm", "degC"])
    >>> ctrl = bomac.Fixed(A=-np.eye(2), B=np.eye(2), Am=-2 * np.eye(2), Bm=2 * np.eye(2))
    >>> res = bomac.simulate(plant, ctrl, np.full((301, 2), 0.1), dt=0.01)
    >>> fig = bomac.plot.response(res, output="level")
    >>> len(fig.axes), fig.axes[0].get_ylabel()
    (2, 'level (mm)')
    """
    _check_case(case, "response")
    sig = _signals(case, "outputs", result)
    outs = _pick_outputs(sig, output)
    k = len(outs)
    fig, axes = _axes_grid(ax, 2, k, (6.4 * k, 6.4))
    t, x, r, xm = result.t, result.y, result.r, result.y_m
    actuator = _nominal_actuator(case)
    # The actuator reference passes the command through the actuator: only
    # meaningful with one actuator per command.
    y = None
    if actuator is not None:
        eps, M = actuator
        if np.ndim(M) == 0 or np.shape(M)[0] == r.shape[1]:
            y = actuator_reference(t, r, eps, M)
    dv = np.asarray(sig.scale, dtype=float)
    name = display_name(getattr(result, "controller", "controller"))
    for col, i in enumerate(outs):
        out = sig.names[i]
        unit = sig.units[i]
        top, bot = axes[0, col], axes[1, col]
        phys = lambda s: _value(sig, i, s[:, i])  # noqa: E731
        top.plot(t, phys(r), color="black", lw=1.6, label="command")
        top.plot(t, phys(x), color="tab:red", ls="--", lw=1.6, label=_label(name, result))
        top.plot(t, phys(xm), color="tab:blue", ls=":", lw=1.8, label="reference model $y_m$")
        if y is not None:
            top.plot(t, phys(y), color="tab:green", ls="-.", lw=1.4, label="actuator reference")
        top.set_ylabel(f"{_tex(out)} ({unit})")
        top.set_title(f"(a) {_tex(out)}" if k == 1 else _tex(out))
        top.legend(loc="best", fontsize="small")
        err = lambda s: dv[i] * (s[:, i] - r[:, i])  # noqa: E731
        bot.axhline(0.0, color="black", lw=0.8)
        bot.plot(t, err(x), color="tab:red", ls="--", lw=1.4, label=name)
        bot.plot(t, err(xm), color="tab:blue", ls=":", lw=1.6, label="reference model")
        if y is not None:
            bot.plot(t, err(y), color="tab:green", ls="-.", lw=1.2, label="actuator reference")
        bot.set_ylabel(f"Δ{_tex(out)} = response − command ({unit})")
        bot.set_xlabel("time (s)")
        bot.set_title(f"(b) Δ{_tex(out)}" if k == 1 else f"Δ{_tex(out)}")
        bot.legend(loc="best", fontsize="small")
        for a in (top, bot):
            a.grid(True, alpha=0.3)
        _mark_stop(top, result)
        _mark_stop(bot, result, text=False)
    if ax is None:
        what = "rotor speeds" if getattr(case, "paper", False) else "tracked outputs"
        fig.suptitle(_title(f"{name}: {what}", case))
    return fig


def actuators(result: Any, case: Any = None, *, ax: Any = None) -> Figure:
    """Actuator command v and actual u: the paper's Figs 5/6 (SLC) and 12–15.

    One panel per actuator input in its own physical unit, trim + scale·u,
    commanded (v, from the controller) and actual (u, after the slow
    actuator).

    Parameters
    ----------
    result : SimulationResult
        Its inputs' names, units, trims and scales label the figure.
    case : Case, optional
        The case it ran, for the title.
    ax : sequence of Axes, optional
        One Axes per actuator input.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import numpy as np, bomac, bomac.plot
    >>> plant = bomac.Plant(A=-np.eye(1), B=np.eye(1), M=-20.0, eps=0.1,
    ...                     input_names=["valve"], input_units=["%"], input_scale=[100.0])
    >>> ctrl = bomac.Fixed(A=-np.eye(1), B=np.eye(1), Am=-2 * np.eye(1), Bm=2 * np.eye(1))
    >>> res = bomac.simulate(plant, ctrl, np.full((301, 1), 0.1), dt=0.01)
    >>> [a.get_ylabel() for a in bomac.plot.actuators(res).axes]
    ['valve (%)']
    """
    _check_case(case, "actuators")
    sig = _signals(case, "inputs", result)
    names = list(sig.names)
    m = len(names)
    fig, axes = _axes_grid(ax, m, 1, (9.0, 3.2 * m))
    t = result.t
    name = display_name(getattr(result, "controller", "controller"))
    for j in range(m):
        a = axes[j, 0]
        a.plot(
            t,
            _value(sig, j, result.v[:, j]),
            color="tab:orange",
            lw=1.2,
            label=f"commanded $v$ ({name})",
        )
        a.plot(
            t,
            _value(sig, j, result.u[:, j]),
            color="black",
            ls="--",
            lw=1.6,
            label=_label("actual $u$ (after slow actuator)", result),
        )
        a.set_ylabel(f"{_tex(names[j])} ({sig.units[j]})")
        a.set_title({"W_f": "fuel flow rate", "A_8": "nozzle throat area"}.get(names[j], names[j]))
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
        _mark_stop(a, result, text=j == 0)
    axes[-1, 0].set_xlabel("time (s)")
    if ax is None:
        fig.suptitle(_title(f"{name}: actuators", case))
    return fig


def _title(head: str, case: Any) -> str:
    """A figure title: ``head`` and the case's condition and scenario, if any."""
    where = _case_title(case) if case is not None else ""
    return f"{head}, {where}" if where else head


def _norms(result: Any) -> list[tuple[str, np.ndarray]]:
    vec = lambda a: np.linalg.norm(a, axis=1)  # noqa: E731
    mat = lambda a: np.linalg.norm(a, ord=2, axis=(1, 2))  # noqa: E731
    return [
        (r"$\|e\|_2$,  $e = x_m - x$", vec(result.e)),
        (r"$\|e_P\|_2$,  $e_P = \hat{x} - x$", vec(result.e_P)),
        (r"$\|\Delta K_x\|_2$", mat(result.dK_x)),
        (r"$\|\Delta K_r\|_2$", mat(result.dK_r)),
        (r"$\|\Omega_P\|_2$", mat(result.Omega_P)),
        (r"$\|\hat{\Lambda}\|_2$", mat(result.Lambda_hat)),
    ]


def adaptation(result: Any, case: Any = None, *, ax: Any = None) -> Figure:
    """Norms of the errors and adaptive parameters: the paper's Figs 7, 16, 17.

    ‖e‖₂, ‖e_P‖₂ (Euclidean, normalised units) and the spectral norms
    ‖ΔK_x‖₂, ‖ΔK_r‖₂, ‖Ω_P‖₂, ‖Λ̂‖₂ over time; bounded curves are the
    simulation evidence of the paper's Theorem 1.

    Parameters
    ----------
    result : SimulationResult
    case : Case, optional
        The run's case: its condition and scenario go into the title.
    ax : sequence of 6 Axes, optional
        Laid out as ``fig.subplots(3, 2)``.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import bomac, bomac.plot
    >>> case = bomac.presets.turbofan("slc", t_end=3.5)
    >>> fig = bomac.plot.adaptation(case.simulate(), case)
    >>> len(fig.axes), fig.get_suptitle().split(", ")[-1]
    (6, 'nominal scenario')
    """
    _check_case(case, "adaptation")
    fig, axes = _axes_grid(ax, 3, 2, (11.0, 8.0))
    flat = axes.ravel()
    name = display_name(getattr(result, "controller", "controller"))
    for k, (label, values) in enumerate(_norms(result)):
        a = flat[k]
        a.plot(result.t, values, color="tab:red", lw=1.4)
        a.set_title(f"({'abcdef'[k]}) {label}")
        a.set_ylabel("normalised" if k < 2 else "norm")
        a.grid(True, alpha=0.3)
        a.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
        _mark_stop(a, result, text=k == 0)
    for a in axes[-1]:
        a.set_xlabel("time (s)")
    if ax is None:
        title = _title(f"{name}: tracking/predictor errors and adaptive parameters", case)
        if _diverged_at(result) is not None:
            title += f" (diverged at {_diverged_at(result):.3g} s)"
        fig.suptitle(title)
    return fig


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


#: How :func:`summary` writes a note on a bar: vertical, small, dark red, just above.
_BAR_NOTE: dict[str, Any] = dict(
    textcoords="offset points", rotation=90, ha="center", va="bottom", fontsize=7, color="darkred"
)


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
        One of :data:`bomac.sweep.SWEEP_INDICES` (the names of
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


def monitored(
    results: Mapping[str, Any] | Sequence[Any] | Any, case: Any = None, *, ax: Any = None
) -> Figure:
    """The monitored outputs of a plant (an engine's T₄, thrust and surge
    margins, …), one panel each, for one run or several.

    A panel whose label names a surge margin marks 0 %, where the engine
    would surge.

    Parameters
    ----------
    results : SimulationResult, sequence of them, or dict of str to SimulationResult
        Runs with monitored outputs (``result.z``, named by
        ``result.monitored``); labelled as in :func:`comparison`.
    case : Case, optional
        For the title.
    ax : sequence of Axes, optional
        One per monitored output.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import bomac, bomac.plot
    >>> case = bomac.presets.turbofan("slc", plant="nonlinear")
    >>> fig = bomac.plot.monitored(case.simulate(record_every=100), case)
    >>> [a.get_ylabel() for a in fig.axes][:2]
    ['T_4 (K)', 'thrust (kN)']
    """
    _check_case(case, "monitored")
    runs = _runs(results, "monitored")
    colours = _run_colours(runs)
    labels = list(getattr(runs[0][2], "monitored", ()))
    if not labels:
        raise ValueError("results: the plant has no monitored outputs (a linear plant)")
    k = len(labels)
    fig, axes = _axes_grid(ax, k, 1, (9.0, 2.6 * k))
    for j, label in enumerate(labels):
        a = axes[j, 0]
        for i, ((name, _, res), colour) in enumerate(zip(runs, colours)):
            a.plot(
                res.t,
                res.z[:, j],
                color=colour,
                lw=1.4,
                ls=_LINESTYLES[i % len(_LINESTYLES)],
                label=_label(name, res),
            )
            _mark_stop(a, res, color=colour, text=j == 0)
        if "surge margin" in label:
            a.axhline(0.0, color="red", lw=0.8, ls=":", label="surge")
        a.set_ylabel(label)
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
    axes[-1, 0].set_xlabel("time (s)")
    if ax is None:
        fig.suptitle(_title("Monitored outputs", case))
    return fig


def lyapunov(analysis: Any, case: Any = None, *, ax: Any = None) -> Figure:
    """V(t) of (51) and its derivative against the bound (57), shaded where the
    run is outside the set (62): :func:`bomac.analysis.lyapunov` drawn.

    Parameters
    ----------
    analysis : LyapunovAnalysis
    case : Case, optional
        For the title (flight condition and scenario).
    ax : sequence of 2 Axes, optional
        Laid out as ``fig.subplots(2, 1)``.

    Returns
    -------
    matplotlib.figure.Figure

    Examples
    --------
    >>> import bomac, bomac.analysis, bomac.plot
    >>> case = bomac.presets.turbofan("slc", t_end=1.0)
    >>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, record_every=10)
    >>> fig = bomac.plot.lyapunov(bomac.analysis.lyapunov(res, case.controller, case.plant), case)
    >>> len(fig.axes)
    2
    """
    _check_case(case, "lyapunov")
    fig, axes = _axes_grid(ax, 2, 1, (9.0, 6.4))
    top, bot = axes[0, 0], axes[1, 0]
    t = analysis.t
    # V is dominated by the constant part of the ideal-gain errors: its change reads better.
    top.plot(t, analysis.V - analysis.V[0], color="tab:red", lw=1.5, label="V(t) − V(0), (51)")
    top.set_ylabel("V(t) − V(0)")
    top.set_title(f"(a) the Lyapunov function (51) along the run, V(0) = {analysis.V[0]:.6g}")
    top.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useOffset=False)
    bot.plot(t, analysis.V_dot, color="tab:red", lw=1.3, label="dV/dt, the true loop")
    bot.plot(
        t,
        analysis.V_dot_reduced,
        color="tab:blue",
        lw=1.0,
        ls="--",
        label="ε·(53), the reduced model (16)",
    )
    bot.plot(t, analysis.bound, color="black", lw=1.0, ls=":", label="ε·(57), the bound")
    bot.axhline(0.0, color="grey", lw=0.6)
    bot.set_ylabel("dV/dt (1/s)")
    bot.set_xlabel("time (s)")
    bot.set_title("(b) its derivative and the bound (57)")
    for a in (top, bot):
        ymin, ymax = a.get_ylim()
        a.fill_between(
            t,
            ymin,
            ymax,
            where=analysis.outside,
            color="orange",
            alpha=0.2,
            lw=0,
            label="outside the set (62)",
        )
        a.set_ylim(ymin, ymax)
        a.grid(True, alpha=0.3)
        a.legend(loc="best", fontsize="small")
    if ax is None:
        where = _case_title(case) if case is not None else ""
        fig.suptitle("Theorem 1 along the run" + (f": {where}" if where else ""))
    return fig
