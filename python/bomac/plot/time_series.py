"""Figures of one run against time: outputs and errors, actuators, adaptation,
monitored outputs, and the Lyapunov function of Theorem 1."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ._style import (
    _LINESTYLES,
    _axes_grid,
    _case_title,
    _check_case,
    _diverged_at,
    _label,
    _mark_stop,
    _nominal_actuator,
    _pick_outputs,
    _run_colours,
    _runs,
    _signals,
    _tex,
    _value,
    display_name,
)


def actuator_reference(t: Any, r: Any, eps: float, M: Any) -> np.ndarray:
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
    eps : float
        Actuator time-scale ratio ε > 0 (the controller's nominal value).
    M : (q, q) array_like or float
        Hurwitz actuator matrix; a scalar means scalar·I.

    Returns
    -------
    (N+1, q) ndarray
        y at the sample times, in the units of ``r``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 5.0, 501)
    >>> y = actuator_reference(t, np.ones((501, 1)) * (t > 0)[:, None], eps=0.1, M=-20.0)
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
