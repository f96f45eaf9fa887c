"""The stability verdict of a run (docs/theory.md, "Stability verdict").

Four words, from worst to best:

* ``"diverged"``: the run stopped (its result's ``meta["diverged_at"]``) or
  holds non-finite samples;
* ``"unstable"``: the loop grows. For a loop that is LTI (a linear plant
  without limits or protection under a state-space controller, e.g. fixed
  gains) a closed-loop eigenvalue with positive real part decides; for every
  other loop, an exponential growth rate fitted to the tracking error over
  the second half of a hold above :data:`GROWTH_RATE_PER_S`; or the error is
  outside the envelope over the run's last second;
* ``"recovered"``: the error left the envelope and came back;
* ``"stable"``: none of the above.

The tracking error is the model-following error y − y_m (so a large step
of the command, followed by the reference model, is not instability), in %
of each output's reference value.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np

from ._checks import as_real
from .errors import invalid
from .loop import EIGENVALUE_TOL, closed_loop_matrix, is_lti
from .metrics import (
    HOLD_TOL,
    _check_positive,
    _check_run,
    _check_signal,
    _check_tol,
    _holds,
    _output_names,
)
from .plant import ActuatedPlant

#: Envelope on the magnitude of y − y_m in % of each output's reference value.
ENVELOPE_PCT = 20.0
#: Fitted growth rate above which a hold's error grows, 1/s (×1.03 per second).
GROWTH_RATE_PER_S = math.log(1.03)
#: A growing error smaller than this (% of the reference value) at the end of
#: its hold is not counted: numerical noise around zero has no trend to fit.
FLOOR_PCT = 0.05
#: The shortest stretch of a hold the growth rate is fitted on, s.
MIN_FIT_S = 2.0
#: Windows a fitted stretch is cut into; the error's peak in each is fitted.
FIT_WINDOWS = 8

VERDICTS = ("stable", "recovered", "unstable", "diverged")


class Stability(NamedTuple):
    """A run's stability verdict (:func:`stability`).

    Attributes
    ----------
    stable : bool
        True for ``"stable"`` and ``"recovered"``.
    t_unstable : float
        When the run went unstable, diverged or (``"recovered"``) first left
        the envelope, s; NaN if stable.
    reason : str
        Why ("" if stable).
    verdict : str
        One of :data:`VERDICTS`.
    growth_rate : float
        The growth rate fitted over the last hold long enough to fit, 1/s
        (NaN if none is): whether the error still grows at the run's end.
    spectral_abscissa : float
        The largest real part of the closed-loop eigenvalues, 1/s, for an LTI
        loop whose plant and controller were given; NaN otherwise.
    hold_growth_rates : tuple of (float, float, float)
        (start, end, rate) of every fitted stretch: the second half of each
        hold of the command, s, s, 1/s.
    """

    stable: bool
    t_unstable: float
    reason: str
    verdict: str = "stable"
    growth_rate: float = math.nan
    spectral_abscissa: float = math.nan
    hold_growth_rates: tuple[tuple[float, float, float], ...] = ()


def growth_rate(t, err, *, min_fit_s=MIN_FIT_S, windows=FIT_WINDOWS):
    """The exponential growth rate of ``err`` over ``t``, 1/s.

    ``t`` is cut into ``windows`` equal windows; the logarithm of the peak
    of the magnitude of ``err`` in each (over all columns) is fitted by least squares against
    the windows' mid-times, and the slope returned. NaN if ``t`` spans less
    than ``min_fit_s`` or the error is zero throughout.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 10001)
    >>> round(growth_rate(t, 1e-3 * np.exp(0.1 * t) * np.sin(4.0 * t)), 2)
    0.1
    >>> growth_rate(t, np.exp(-t)) < 0
    True
    """
    t = np.asarray(t, dtype=float)
    a = np.abs(np.asarray(err, dtype=float)).reshape(t.shape[0], -1).max(axis=1)
    if t.shape[0] < 2 * windows or t[-1] - t[0] < min_fit_s - 1e-9:
        return math.nan
    edges = np.linspace(t[0], t[-1], windows + 1)
    cut = np.searchsorted(t, edges[1:-1])
    peaks = np.array([p.max() for p in np.split(a, cut)])
    if not np.all(peaks > 0):
        return math.nan if not np.any(peaks > 0) else -math.inf
    mids = 0.5 * (edges[1:] + edges[:-1])
    return float(np.polyfit(mids, np.log(peaks), 1)[0])


def stability(
    run: Any,
    y: Any = None,
    r: Any = None,
    *,
    y_m: Any = None,
    plant: Any = None,
    controller: Any = None,
    envelope_pct: float = ENVELOPE_PCT,
    growth_rate_per_s: float = GROWTH_RATE_PER_S,
    floor_pct: float = FLOOR_PCT,
    min_fit_s: float = MIN_FIT_S,
    output_names: Any = None,
    tol: float = HOLD_TOL,
) -> Stability:
    """Is the run stable? The verdict of docs/theory.md, "Stability verdict".

    Parameters
    ----------
    run : SimulationResult or array_like
        A result (its ``t``, ``y``, ``y_m``, ``r``, its outputs' scales and
        reference values, and ``meta["diverged_at"]`` if it stopped), or the
        sample times ``t`` of the array form ``stability(t, y, r, y_m=...)``.
    y, r : array_like, shape (N+1, q), optional
        The array form's outputs and command, normalised; percentages are
        ``100·|error|``.
    y_m : array_like, shape (N+1, q), optional
        The array form's reference-model outputs. Without them the error is
        y − r, and the envelope is checked only where the growth rate is
        fitted (the second half of each hold, after the command's own
        transient).
    plant, controller : optional
        The loop that made the run. When it is LTI (:func:`is_lti`), its
        closed-loop eigenvalues decide between stable and unstable.
    envelope_pct, growth_rate_per_s, floor_pct, min_fit_s : float
        The thresholds (:data:`ENVELOPE_PCT`, :data:`GROWTH_RATE_PER_S`,
        :data:`FLOOR_PCT`, :data:`MIN_FIT_S`).
    output_names : sequence of str, optional
        Names used in ``reason`` (default the result's, or ``y1``, ``y2``, ...).
    tol : float
        Equality tolerance used to find holds of ``r``.

    Returns
    -------
    Stability

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 10.0, 1001)
    >>> r = np.zeros(1001)
    >>> stability(t, 0.01 * np.exp(-t), r).verdict
    'stable'
    >>> v = stability(t, 1e-2 * np.exp(0.1 * t) * np.cos(3.0 * t), r)
    >>> v.verdict, round(v.growth_rate, 2)
    ('unstable', 0.09)
    >>> stability(t, 1e-3 * np.exp(0.1 * t) * np.cos(3.0 * t), r).verdict  # ends below 0.05 %
    'stable'
    """
    thresholds = dict(
        envelope=_check_positive("envelope_pct", envelope_pct),
        rate=as_real("growth_rate_per_s", growth_rate_per_s),
        floor=_check_positive("floor_pct", floor_pct),
        min_fit=_check_positive("min_fit_s", min_fit_s),
    )
    tol = _check_tol(tol)
    if hasattr(run, "t") and hasattr(run, "y"):
        if y is not None or r is not None or y_m is not None:
            raise invalid("y", "must not be given with a SimulationResult (it has its own)")
        return _of_result(run, plant, controller, thresholds, output_names, tol)
    if y is None or r is None:
        raise invalid("y", "and r are needed with sample times t (or pass a SimulationResult)")
    t, y, r = _check_run(run, y, r)
    ym = None if y_m is None else _check_signal("y_m", y_m, t.shape[0])
    if ym is not None and ym.shape != r.shape:
        raise invalid("y_m", f"must have the same shape as r {r.shape}, got shape {ym.shape}")
    names = _output_names(output_names, r.shape[1])
    err = 100.0 * (y - (r if ym is None else ym))
    return _verdict(t, err, r, ym is not None, names, math.nan, thresholds, tol)


def _of_result(res, plant, controller, th, output_names, tol):
    names = tuple(output_names) if output_names is not None else tuple(res.outputs.names)
    stop = res.meta.get("diverged_at")
    if stop is not None:
        why = res.meta.get("diverged_reason", "the run stopped")
        return Stability(False, float(stop), f"diverged at t = {stop:.4g} s: {why}", "diverged")
    t = np.asarray(res.t, dtype=float)
    y, r = np.asarray(res.y, dtype=float), np.asarray(res.r, dtype=float)
    ym = np.asarray(res.y_m, dtype=float)
    has_ym = ym.shape == y.shape
    bad = ~np.isfinite(y).all(axis=1)
    if has_ym:
        bad |= ~np.isfinite(ym).all(axis=1)
    if bad.any():
        k = int(np.argmax(bad))
        return Stability(False, float(t[k]), f"non-finite output at t = {t[k]:.4g} s", "diverged")
    out = res.outputs
    per_unit = 100.0 * np.asarray(out.scale, dtype=float) / np.asarray(out.reference, dtype=float)
    err = (y - (ym if has_ym else r)) * per_unit
    abscissa = math.nan
    if plant is not None or controller is not None:
        _check_loop_of(res, plant, controller)
    if plant is not None and controller is not None and is_lti(plant, controller):
        abscissa = float(np.max(np.linalg.eigvals(closed_loop_matrix(plant, controller)).real))
    return _verdict(t, err, r, has_ym, names, abscissa, th, tol)


def _check_loop_of(res, plant, controller):
    """``plant`` and ``controller``, when given, are bomac ones of the result's sizes."""
    if plant is not None and not isinstance(plant, ActuatedPlant):
        raise invalid("plant", f"must be a bomac plant, got {type(plant).__name__}")
    if controller is not None and not hasattr(controller, "sizes"):
        raise invalid("controller", f"must be a bomac controller, got {type(controller).__name__}")
    n, m = np.shape(res.x)[-1], np.shape(res.u)[-1]
    for name, obj in (("plant", plant), ("controller", controller)):
        sizes = (
            None if obj is None else tuple(obj.sizes if name == "controller" else (obj.n, obj.m))
        )
        if sizes is not None and tuple(sizes[:2]) != (n, m):
            raise invalid(name, f"has n={sizes[0]}, m={sizes[1]} but the result has n={n}, m={m}")


def _verdict(t, err, r, model_error, names, abscissa, th, tol):
    """The verdict from the error in % (rows: samples), the holds of r and,
    for an LTI loop, the closed-loop spectral abscissa (NaN if not LTI)."""
    fits = _hold_fits(t, err, r, th["min_fit"], tol)
    aerr = np.abs(err)
    # A hold "grows" if its fitted rate is above the threshold and its error
    # ends above the floor; the last fitted hold says whether the run still
    # grows at its end (an earlier growth that later decays is an excursion).
    growing = [(i0, i1, g) for i0, i1, g in fits if g > th["rate"] and aerr[i1].max() > th["floor"]]
    keep = dict(
        growth_rate=fits[-1][2] if fits else math.nan,
        spectral_abscissa=abscissa,
        hold_growth_rates=tuple((float(t[a]), float(t[b]), float(g)) for a, b, g in fits),
    )
    lti = math.isfinite(abscissa)
    if lti and abscissa > EIGENVALUE_TOL:
        why = f"closed-loop eigenvalue with real part {abscissa:.4g} 1/s"
        return Stability(False, float(t[0]), why, "unstable", **keep)
    if not lti and growing and growing[-1] == fits[-1]:
        return Stability(
            False,
            float(t[growing[-1][0]]),
            _grows(t, aerr, names, *growing[-1]),
            "unstable",
            **keep,
        )
    checked = np.ones(t.shape[0], dtype=bool) if model_error else np.zeros(t.shape[0], bool)
    for i0, i1, _ in [] if model_error else fits:
        checked[i0 : i1 + 1] = True
    outside = np.any(aerr > th["envelope"], axis=1) & checked
    at_end = bool(outside[t >= t[-1] - 1.0].any())
    if at_end and not lti:
        k = int(np.argmax(outside))
        why = _left(t, aerr, names, k, th["envelope"]) + ", and is outside it at the end"
        return Stability(False, float(t[k]), why, "unstable", **keep)
    episodes = []
    if outside.any():
        k = int(np.argmax(outside))
        episodes.append((float(t[k]), _left(t, aerr, names, k, th["envelope"])))
    if growing and not lti:
        i0, i1, g = growing[0]
        episodes.append((float(t[i0]), _grows(t, aerr, names, i0, i1, g)))
    if not episodes:
        return Stability(True, math.nan, "", "stable", **keep)
    when, why = min(episodes)
    tail = "; the loop's eigenvalues are stable" if lti else ", and came back"
    return Stability(
        True, when, "; ".join(w for _, w in sorted(episodes)) + tail, "recovered", **keep
    )


def _left(t, aerr, names, k, envelope):
    i = int(np.argmax(aerr[k]))
    return f"{names[i]} left the ±{envelope:g} % envelope: {aerr[k, i]:.3g} % at t = {t[k]:.4g} s"


def _grows(t, aerr, names, i0, i1, g):
    i = int(np.argmax(aerr[i1]))
    return (
        f"{names[i]}'s error grows ×{math.exp(g):.3g} per s over the hold "
        f"{t[i0]:.4g}–{t[i1]:.4g} s (to {aerr[i1, i]:.3g} %)"
    )


def _hold_fits(t, err, r, min_fit, tol):
    """(i0, i1, growth rate) over the second half of each hold of r long
    enough to fit: the first half is the command's own transient."""
    fits = []
    for h0, h1 in _holds(r, tol):
        mid = 0.5 * (t[h0] + t[h1])
        i0 = h0 + int(np.searchsorted(t[h0 : h1 + 1], mid))
        if t[h1] - t[i0] < min_fit - 1e-9:
            continue
        g = growth_rate(t[i0 : h1 + 1], err[i0 : h1 + 1], min_fit_s=min_fit)
        if not math.isnan(g):
            fits.append((i0, h1, g))
    return fits
