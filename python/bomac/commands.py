"""Command signals r(t) sampled on the integration grid: breakpoint profiles,
steps and ramps. Each returns ``(t, r)`` with t of shape (N+1,) and r of
shape (N+1, q), ready for :func:`bomac.simulate`."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ._checks import GRID_TOL, as_array, as_hold, as_positive, whole_steps
from .errors import invalid

__all__ = ["profile", "step", "ramp", "grid"]


#: The most steps a command grid may have (10⁹ samples are 8 GB per channel).
MAX_STEPS = 1e9


def grid(dt: Any, t_end: Any) -> np.ndarray:
    """0, dt, …, t_end; ``t_end`` must be a whole number of steps.

    Examples
    --------
    >>> grid(0.25, 1.0).tolist()
    [0.0, 0.25, 0.5, 0.75, 1.0]
    """
    dt = as_positive("dt", dt)
    t_end = as_positive("t_end", t_end)
    if t_end / dt > MAX_STEPS:
        raise invalid(
            "t_end",
            f"is {t_end / dt:.3g} steps of dt = {dt:g} s, more than {MAX_STEPS:.0e}: "
            "shorten the run or lengthen dt",
        )
    steps = whole_steps(t_end, dt)
    if steps is None:
        raise invalid("t_end", f"must be a whole number of steps dt = {dt}, got {t_end}")
    return np.arange(steps + 1) * dt


def profile(
    points: Sequence[tuple[float, Any]], dt: Any, t_end: Any = None, hold: str = "linear"
) -> tuple[np.ndarray, np.ndarray]:
    """A command through breakpoints ``[(t0, r0), (t1, r1), …]``.

    Between breakpoints the command ramps linearly (``hold="linear"``) or
    keeps the earlier value (``hold="zero"``, as :func:`bomac.simulate` names it;
    ``"step"`` is its former name here, still accepted); after the last it holds. Two
    breakpoints at the same time make a jump there (a step), in either mode.

    Parameters
    ----------
    points : sequence of (t, r)
        Times (s, non-decreasing, the first at 0) and values (a scalar, or
        one value per command).
    dt : float
        Sample step, s.
    t_end : float, optional
        End of the command (default: the last breakpoint's time).
    hold : {"linear", "zero"}
        How the command moves between breakpoints.

    Returns
    -------
    t : (N+1,) ndarray
    r : (N+1, q) ndarray

    Examples
    --------
    >>> t, r = profile([(0, 0.0), (1, 0.0), (2, 1.0)], dt=0.5, t_end=3)
    >>> r[:, 0].tolist()
    [0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0]
    >>> t, r = profile([(0, [0, 0]), (1, [0, 0]), (1, [1, -1])], dt=0.5, t_end=2)
    >>> r.tolist()
    [[0.0, 0.0], [0.0, 0.0], [1.0, -1.0], [1.0, -1.0], [1.0, -1.0]]
    """
    hold = as_hold("zero" if isinstance(hold, str) and hold == "step" else hold)
    times, values = _breakpoints(points)
    t = grid(dt, times[-1] if t_end is None else t_end)
    if t[-1] < times[-1] - 1e-12:
        raise invalid("t_end", f"must not end before the last breakpoint ({times[-1]:g} s)")
    return t, _interpolate(t, times, values, linear=hold == "linear")


def step(
    dt: Any, t_end: Any, t_step: Any, amplitude: Any, initial: Any = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """``initial`` until ``t_step``, then ``initial + amplitude``.

    Examples
    --------
    >>> t, r = step(dt=0.5, t_end=2, t_step=1, amplitude=[0.1, -0.2])
    >>> r.tolist()
    [[0.0, 0.0], [0.0, 0.0], [0.1, -0.2], [0.1, -0.2], [0.1, -0.2]]
    """
    r0, amp = _with_initial(initial, "amplitude", amplitude)
    ts = float(as_positive("t_step", t_step))
    return profile([(0.0, r0), (ts, r0), (ts, r0 + amp)], dt, t_end, hold="linear")


def ramp(
    dt: Any, t_end: Any, t_start: Any, t_stop: Any, target: Any, initial: Any = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """``initial``, then a linear ramp over [t_start, t_stop] to ``target``, then hold.

    Examples
    --------
    >>> t, r = ramp(dt=0.5, t_end=2, t_start=0.5, t_stop=1.5, target=1.0)
    >>> r[:, 0].tolist()
    [0.0, 0.0, 0.5, 1.0, 1.0]
    """
    r0, r1 = _with_initial(initial, "target", target)
    t0 = float(as_array("t_start", t_start))
    t1 = float(as_array("t_stop", t_stop))
    if not 0 <= t0 < t1:
        raise invalid("t_stop", f"must be after t_start >= 0, got t_start={t0}, t_stop={t1}")
    return profile([(0.0, r0), (t0, r0), (t1, r1)], dt, t_end)


def _values(name: str, value: Any) -> np.ndarray:
    arr = np.atleast_1d(as_array(name, value))
    if arr.ndim != 1:
        raise invalid(name, f"must be a scalar or one value per command, got shape {arr.shape}")
    return arr


def _with_initial(initial: Any, name: str, value: Any) -> tuple[np.ndarray, np.ndarray]:
    """``initial`` and the argument ``name``'s values, a scalar initial spread
    over the commands; the two must agree in length."""
    r0 = _values("initial", initial)
    v = _values(name, value)
    r0 = np.broadcast_to(r0, v.shape) if r0.size == 1 else r0
    if r0.shape != v.shape:
        raise invalid(name, f"has {v.size} values but initial has {r0.size}")
    return r0, v


def _breakpoints(points: Any) -> tuple[np.ndarray, np.ndarray]:
    try:
        pairs = [(t, v) for t, v in points]
    except (TypeError, ValueError):
        raise invalid("points", "must be a sequence of (t, r) pairs") from None
    if not pairs:
        raise invalid("points", "needs at least one (t, r) pair")
    times = as_array("points", [float(p[0]) for p in pairs])
    values = [_values("points", p[1]) for p in pairs]
    q = values[0].size
    if any(v.size != q for v in values):
        raise invalid("points", f"every r must have the same number of values ({q})")
    if abs(times[0]) > 1e-12:
        raise invalid("points", f"the first breakpoint must be at t = 0, got {times[0]:g}")
    if np.any(np.diff(times) < 0):
        raise invalid("points", "breakpoint times must not decrease")
    return times, np.vstack(values)


def _interpolate(t: np.ndarray, times: np.ndarray, values: np.ndarray, linear: bool) -> np.ndarray:
    """Each sample on the segment of the last breakpoint at or before it: a
    repeated time is a jump (its later value holds from that sample on).

    The linear form is NumPy's ``interp`` formula, slope·(t − tᵢ) + rᵢ, so
    a profile without jumps equals ``np.interp`` bit for bit.
    """
    if not linear:
        tol = GRID_TOL * max(1.0, float(t[-1]))
        return values[np.searchsorted(times, t + tol, side="right") - 1]
    idx = np.searchsorted(times, t, side="right") - 1
    nxt = np.minimum(idx + 1, times.size - 1)
    span = times[nxt] - times[idx]
    moving = span > 0
    slope = np.zeros_like(values[idx])
    slope[moving] = (values[nxt] - values[idx])[moving] / span[moving][:, None]
    return slope * (t - times[idx])[:, None] + values[idx]
