"""Tracking-performance indices (docs/theory.md, "Indices").

Pure numpy; imports only :mod:`bomac.errors` and, from the Rust core, the
names of the indices (their one owner: :func:`bomac.sweep` computes the same
indices there, sample by sample).

All signals are normalised deviations from trim, time first: ``y`` and ``r``
have shape ``(N+1, q)`` and ``t`` has shape ``(N+1,)``. Multiplied by the
output's scale (e.g. the turbofan's design value 10065 rpm) a deviation
``y_i - r_i`` is the error in physical units (the trim cancels); a
percentage is of the output's reference value, by default the scale, so a
deviation of 0.01 is then 1 %.

Definitions used here (per output ``i``):

* ``e_i(t) = (y_i - r_i) * design_values[i]`` (physical units; the
  ``design_values`` are the outputs' scales);
* ``MAE = mean |e_i|`` and ``RMSE = sqrt(mean e_i**2)`` over all samples;
* ``IAE = sum_k |e_i(t_k)| * dt`` over all N+1 samples, with ``dt`` the mean
  sample step (t_N - t_0)/N: a rectangle sum, as the paper's Tables 1-2 are
  computed (their "ITAE" column is this IAE of 100 Hz samples of a 30 s
  record; docs/theory.md, "Indices");
* ``ITAE = integral of t * |e_i| dt`` by the trapezoid rule (``t`` in s);
* ``max_dynamic_error_pct = 100 * max |y_i - r_i|`` over all samples;
* ``overshoot_pct``: for every hold of the command that follows a change
  of ``r_i``, ``100 * max(0, d_i * (y_i - r_i))`` over the hold, where
  ``d_i`` is the direction of travel of ``r_i`` as it arrived at the hold
  (+1 up, -1 down, 0 did not move); the max over such holds, 0 if none;
* steady-state error of a hold: ``100 * max |y_i - r_i|`` over its last
  ``steady_window`` seconds (the whole hold if it is shorter);
  :func:`hold_steady_state_errors` gives it for every hold,
  ``steady_state_error_pct`` is the worst over the holds and
  ``final_steady_state_error_pct`` the last hold's (where the paper's
  steady-state claims apply: back at full thrust); NaN if the command has no
  hold at all.

The ``*_pct`` indices are written for the default reference (the scale);
with ``reference_values`` each ``y_i - r_i`` in them is
``e_i / reference_values[i]``.

A run's stability verdict is :func:`bomac.verdicts.stability`, built on
the holds found here.

A *hold* is a maximal run of at least two consecutive samples over which the
command is constant in all channels jointly (to within ``tol``).
"""

from __future__ import annotations

import math

import numpy as np

from ._native import HOLD_TOL, STEADY_WINDOW_S
from ._native import INDEX_NAMES as _CORE_INDEX_NAMES
from .errors import invalid

__all__ = [
    "INDEX_NAMES",
    "PAPER_RATE_HZ",
    "at_rate",
    "hold_segments",
    "hold_steady_state_errors",
    "ramp_ends",
    "tracking_indices",
    "result_indices",
    "result_hold_segments",
    "result_ramp_ends",
    "result_hold_steady_state_errors",
    "result_at_rate",
    "limit_indices",
]

#: The indices :func:`tracking_indices` gives per output, in order (and
#: :func:`bomac.sweep` per case and output).
INDEX_NAMES: tuple[str, ...] = tuple(_CORE_INDEX_NAMES)

#: The sample rate of the paper's Tables 1–2 (3,001 samples over 30 s).
PAPER_RATE_HZ = 100.0


# --------------------------------------------------------------------------
# input checking
# --------------------------------------------------------------------------
def _real_array(name, a):
    """``a`` as a float array, refusing what would lose information quietly:
    complex values (the imaginary part), a masked array (the mask), text."""
    if isinstance(a, np.ma.MaskedArray):
        raise invalid(name, "must be a plain array of real numbers, not a masked array")
    if np.iscomplexobj(a):
        raise invalid(name, "must hold real numbers, got complex values")
    try:
        return np.asarray(a, dtype=float)
    except (TypeError, ValueError):
        raise invalid(name, f"must hold real numbers, got {type(a).__name__}") from None


def _check_t(t):
    t = _real_array("t", t)
    if t.ndim != 1:
        raise invalid("t", f"must be 1-D with shape (N+1,), got shape {t.shape}")
    if t.shape[0] < 2:
        raise invalid("t", f"must have at least 2 samples, got {t.shape[0]}")
    if not np.all(np.isfinite(t)):
        raise invalid("t", "must contain only finite values")
    if not np.all(np.diff(t) > 0):
        raise invalid("t", "must be strictly increasing")
    return t


def _check_signal(name, a, n_samples):
    a = _real_array(name, a)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise invalid(name, f"must have shape (N+1, q) or (N+1,), got shape {a.shape}")
    if a.shape[0] != n_samples:
        raise invalid(
            name, f"must have {n_samples} rows (one per sample of t), got shape {a.shape}"
        )
    if a.shape[1] < 1:
        raise invalid(name, f"must have at least one channel, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise invalid(name, "must contain only finite values")
    return a


def _check_tol(tol):
    try:
        tol = float(tol)
    except (TypeError, ValueError):
        raise invalid("tol", f"must be a real number, got {tol!r}") from None
    if not np.isfinite(tol) or tol < 0:
        raise invalid("tol", f"must be finite and >= 0, got {tol}")
    return tol


# --------------------------------------------------------------------------
# command structure
# --------------------------------------------------------------------------
def _holds(r, tol):
    """Holds of an already-checked 2-D command."""
    steady = np.all(np.abs(np.diff(r, axis=0)) <= tol, axis=1)  # (N,)
    edges = np.diff(np.concatenate(([0], steady.astype(np.int8), [0])))
    starts = np.nonzero(edges == 1)[0]  # first True of each run of steady
    stops = np.nonzero(edges == -1)[0]  # one past its last True
    # steady[k..j] all True  <=>  r[k] == ... == r[j+1]
    segments = [(int(a), int(b)) for a, b in zip(starts, stops)]
    return segments


def _ramp_ends(r, tol, segments):
    """(index, direction) for each hold preceded by a change of r."""
    ends = []
    prev_end = 0
    for i0, i1 in segments:
        # holds are maximal, so any hold not starting at sample 0 is preceded
        # by at least one change between prev_end and i0
        if i0 > 0:
            d = np.diff(r[prev_end : i0 + 1], axis=0)  # changes arriving at i0
            direction = np.zeros(r.shape[1], dtype=int)
            for ch in range(r.shape[1]):
                moved = np.nonzero(np.abs(d[:, ch]) > tol)[0]
                if moved.size:
                    direction[ch] = int(np.sign(d[moved[-1], ch]))
            ends.append((i0, direction))
        prev_end = i1
    return ends


def hold_segments(t, r, tol=HOLD_TOL):
    """Find the holds of a command: runs where it is constant.

    Parameters
    ----------
    t : array_like, shape (N+1,)
        Sample times in s, finite and strictly increasing.
    r : array_like, shape (N+1, q) or (N+1,)
        Command samples. All channels are considered jointly: a hold needs
        every channel to be constant.
    tol : float, optional
        Two consecutive samples count as equal when every channel differs by
        at most ``tol`` (absolute). Default 1e-12.

    Returns
    -------
    list of tuple of int
        ``(i0, i1)`` index ranges, inclusive at both ends, with ``i1 > i0``:
        the maximal runs of samples over which ``r`` is constant. A single
        sample between two changes is not a hold. In time order.

    Raises
    ------
    ValueError
        If ``t``, ``r`` or ``tol`` is malformed (the message names it).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(7.0)
    >>> r = np.array([0.0, 0.0, 0.0, 1.0, 2.0, 2.0, 3.0])
    >>> hold_segments(t, r)
    [(0, 2), (4, 5)]
    """
    t = _check_t(t)
    r = _check_signal("r", r, t.shape[0])
    tol = _check_tol(tol)
    return _holds(r, tol)


def ramp_ends(t, r, tol=HOLD_TOL):
    """Where a change of the command ends and a hold begins.

    Parameters
    ----------
    t : array_like, shape (N+1,)
        Sample times in s, finite and strictly increasing.
    r : array_like, shape (N+1, q) or (N+1,)
        Command samples.
    tol : float, optional
        Equality tolerance, as in :func:`hold_segments`. Default 1e-12.

    Returns
    -------
    list of tuple (int, numpy.ndarray)
        For every hold that is preceded by a change of ``r`` (i.e. every hold
        except one starting at sample 0): ``(i0, direction)``, where ``i0`` is
        the first sample of the hold and ``direction`` (shape (q,), int) is,
        per channel, the sign of the last change of that channel between the
        previous hold (or the start) and ``i0``: +1 if it arrived moving up,
        -1 moving down, 0 if that channel did not move.

    Raises
    ------
    ValueError
        If ``t``, ``r`` or ``tol`` is malformed (the message names it).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(8.0)
    >>> r = np.array([[0, 5], [0, 5], [1, 5], [2, 5], [2, 5],
    ...               [1, 6], [0, 7], [0, 7]], dtype=float)
    >>> [(i, d.tolist()) for i, d in ramp_ends(t, r)]
    [(3, [1, 0]), (6, [-1, 1])]
    """
    t = _check_t(t)
    r = _check_signal("r", r, t.shape[0])
    tol = _check_tol(tol)
    return _ramp_ends(r, tol, _holds(r, tol))


# --------------------------------------------------------------------------
# indices
# --------------------------------------------------------------------------
def tracking_indices(
    t,
    y,
    r,
    design_values,
    output_names=None,
    steady_window=STEADY_WINDOW_S,
    tol=HOLD_TOL,
    reference_values=None,
):
    """Tracking indices of every output y against its command r.

    Parameters
    ----------
    t : array_like, shape (N+1,)
        Sample times in s, finite and strictly increasing.
    y : array_like, shape (N+1, q) or (N+1,)
        Tracked outputs (``res.y``), normalised deviations from trim (same
        layout as ``r``).
    r : array_like, shape (N+1, q) or (N+1,)
        Commands, normalised deviations from trim.
    design_values : array_like, shape (q,)
        Scale of each output in physical units, the physical value of one
        normalised unit (e.g. the design values ``(10065, 12832)`` rpm);
        finite and > 0.
    output_names : sequence of str, optional
        One name per output; default ``("y1", "y2", ...)``.
    steady_window : float, optional
        Length in s of the end-of-hold window for the steady-state error;
        finite and > 0. Default 1.0.
    tol : float, optional
        Equality tolerance used to find holds of ``r``. Default 1e-12.
    reference_values : array_like, shape (q,), optional
        The value each output's percentages are of, in its physical unit;
        finite and > 0. Default ``design_values`` (then a percentage is
        ``100 * |y_i - r_i|``).

    Returns
    -------
    dict
        ``{name: {index: value}}`` with the indices of :data:`INDEX_NAMES`,
        as floats: ``MAE`` and ``RMSE`` in the physical unit of the design
        value, ``IAE`` in that unit times s, ``ITAE`` in that unit times s²,
        and the ``*_pct`` ones in % of the reference value
        (``100 * e_i / reference_values[i]``). The steady-state errors are
        NaN if ``r`` has no hold.

    Raises
    ------
    InvalidInputError
        If any argument is malformed (a ``ValueError``; the message names it): wrong shape,
        non-finite values, ``t`` not strictly increasing, non-positive design
        value or window.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.linspace(0.0, 2.0, 3)
    >>> r = np.zeros((3, 1))
    >>> y = r + 0.01
    >>> ind = tracking_indices(t, y, r, [100.0], output_names=["y"])
    >>> {k: round(v, 9) for k, v in ind["y"].items()}  # doctest: +NORMALIZE_WHITESPACE
    {'MAE': 1.0, 'RMSE': 1.0, 'IAE': 3.0, 'ITAE': 2.0, 'max_dynamic_error_pct': 1.0,
     'overshoot_pct': 0.0, 'steady_state_error_pct': 1.0,
     'final_steady_state_error_pct': 1.0}
    """
    t, y, r = _check_run(t, y, r)
    q = r.shape[1]
    dv = _check_design_values(design_values, q)
    names = _output_names(output_names, q)
    steady_window = _check_window(steady_window)
    tol = _check_tol(tol)

    dev = y - r  # normalised deviation
    err = dev * dv  # physical units
    aerr = np.abs(err)
    dt = np.diff(t)
    if reference_values is not None:
        ref = _check_design_values(reference_values, q, "reference_values")
        if not np.array_equal(ref, dv):
            dev = err / ref  # a fraction of the reference: the *_pct indices below

    mae = aerr.mean(axis=0)
    rmse = np.sqrt((err**2).mean(axis=0))
    iae = aerr.sum(axis=0) * (t[-1] - t[0]) / (t.shape[0] - 1)
    f = t[:, None] * aerr
    itae = (0.5 * (f[1:] + f[:-1]) * dt[:, None]).sum(axis=0)
    max_dyn = 100.0 * np.abs(dev).max(axis=0)

    segments = _holds(r, tol)
    by_start = {i0: i1 for i0, i1 in segments}

    overshoot = np.zeros(q)
    for i0, direction in _ramp_ends(r, tol, segments):
        i1 = by_start[i0]
        seg = dev[i0 : i1 + 1]  # r is the hold's (final) value on this range
        exc = 100.0 * np.max(direction[None, :] * seg, axis=0)
        overshoot = np.maximum(overshoot, np.where(direction != 0, exc, 0.0))

    per_hold = [_steady(t, dev, i0, i1, steady_window) for i0, i1 in segments]
    steady = np.max(per_hold, axis=0) if per_hold else np.full(q, np.nan)
    final = per_hold[-1] if per_hold else np.full(q, np.nan)

    values = {
        "MAE": mae,
        "RMSE": rmse,
        "IAE": iae,
        "ITAE": itae,
        "max_dynamic_error_pct": max_dyn,
        "overshoot_pct": overshoot,
        "steady_state_error_pct": steady,
        "final_steady_state_error_pct": final,
    }
    return {name: {k: float(values[k][i]) for k in INDEX_NAMES} for i, name in enumerate(names)}


def _steady(t, dev, i0, i1, window):
    """100·max|dev| per output over the last ``window`` s of the hold i0..i1."""
    # small slack so that a window of exactly k samples is not lost to
    # rounding in t (e.g. t = k * 1e-3)
    slack = 1e-9 * max(1.0, abs(t[i1]))
    j0 = i0 + int(np.searchsorted(t[i0 : i1 + 1], t[i1] - window - slack))
    return 100.0 * np.abs(dev[j0 : i1 + 1]).max(axis=0)


def _check_run(t, y, r):
    """Checked t, y, r: y with r's shape, one sample per t."""
    t = _check_t(t)
    r = _check_signal("r", r, t.shape[0])
    y = _check_signal("y", y, t.shape[0])
    if y.shape != r.shape:
        raise invalid(
            "y",
            f"must have the same shape as r {r.shape} (one tracked output per "
            f"command: pass res.y, not res.x), got shape {y.shape}",
        )
    return t, y, r


def _check_design_values(design_values, q, name="design_values"):
    dv = np.asarray(design_values, dtype=float)
    if dv.ndim == 0:
        dv = dv.reshape(1)
    if dv.shape != (q,):
        raise invalid(name, f"must have shape ({q},) (one per output), got shape {dv.shape}")
    if not np.all(np.isfinite(dv)) or not np.all(dv > 0):
        raise invalid(name, f"must be finite and > 0, got {dv.tolist()}")
    return dv


def _output_names(output_names, q):
    if output_names is None:
        return tuple(f"y{i + 1}" for i in range(q))
    if isinstance(output_names, str):
        raise invalid("output_names", "must be a sequence of strings, not a str")
    names = tuple(output_names)
    if len(names) != q:
        raise invalid("output_names", f"must have {q} entries (one per output), got {len(names)}")
    if not all(isinstance(s, str) for s in names):
        raise invalid("output_names", "must contain only strings")
    if len(set(names)) != q:
        raise invalid("output_names", "must be unique")
    return names


def _check_positive(name, value):
    # A string or a bool is not a number here, as everywhere else in bomac.
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise invalid(name, f"must be a real number, got {value!r}")
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise invalid(name, f"must be a real number, got {value!r}") from None
    if not np.isfinite(value) or value <= 0:
        raise invalid(name, f"must be finite and > 0, got {value}")
    return value


def _check_window(steady_window):
    return _check_positive("steady_window", steady_window)


def hold_steady_state_errors(t, y, r, steady_window=STEADY_WINDOW_S, tol=HOLD_TOL):
    """The steady-state error of every hold of the command.

    Parameters
    ----------
    t, y, r, steady_window, tol
        As in :func:`tracking_indices`.

    Returns
    -------
    list of tuple (float, float, numpy.ndarray)
        ``(t_start, t_end, pct)`` per hold, in time order: the hold's first
        and last sample times and, per output, ``100 * max |y_i - r_i|`` over
        its last ``steady_window`` seconds (% of the design value).

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(6.0)
    >>> r = np.array([0.0, 0.0, 0.0, 1.0, 1.0, 1.0])
    >>> y = r + np.array([0.0, 0.0, 0.02, 0.0, 0.0, 0.001])
    >>> [(a, b, p.round(3).tolist()) for a, b, p in hold_steady_state_errors(t, y, r)]
    [(0.0, 2.0, [2.0]), (3.0, 5.0, [0.1])]
    """
    t, y, r = _check_run(t, y, r)
    window = _check_window(steady_window)
    dev = y - r
    return [
        (float(t[i0]), float(t[i1]), _steady(t, dev, i0, i1, window))
        for i0, i1 in _holds(r, _check_tol(tol))
    ]


def result_indices(result, steady_window=STEADY_WINDOW_S, tol=HOLD_TOL):
    """:func:`tracking_indices` of a :class:`~bomac.SimulationResult`: its
    outputs ``y`` against ``r``, in the units and with the names of its plant
    (errors scale·(y − r), percentages of each output's reference value).

    A run that stopped (its ``meta["diverged_at"]``, set on the partial
    result of :class:`~bomac.SimulationDiverged`) has every index NaN, as in
    sweeps and the report: indices of a record cut short by a divergence
    would measure the loop before it was lost.

    Examples
    --------
    >>> import bomac
    >>> res = bomac.presets.turbofan("slc", t_end=1.0).simulate()
    >>> idx = result_indices(res)
    >>> list(idx), round(idx["N_f"]["MAE"], 2) > 0
    (['N_f', 'N_c'], True)
    """
    out = result.outputs
    if getattr(result, "meta", {}).get("diverged_at") is not None:
        return {name: dict.fromkeys(INDEX_NAMES, math.nan) for name in out.names}
    return tracking_indices(
        result.t,
        result.y,
        result.r,
        out.scale,
        out.names,
        steady_window=steady_window,
        tol=tol,
        reference_values=getattr(out, "reference", None),
    )


def result_hold_segments(result, tol=HOLD_TOL):
    """:func:`hold_segments` of a result's command: ``(i0, i1)`` index ranges
    of ``result.t`` over which ``result.r`` is constant.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-20.0, eps=0.1)
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> t, r = bomac.commands.step(dt=0.1, t_end=1.0, t_step=0.5, amplitude=1.0)
    >>> result_hold_segments(bomac.simulate(plant, ctrl, r, dt=0.1))
    [(0, 4), (5, 10)]
    """
    return hold_segments(result.t, result.r, tol)


def result_ramp_ends(result, tol=HOLD_TOL):
    """:func:`ramp_ends` of a result's command: ``(i0, direction)`` for every
    hold of ``result.r`` that a change of the command leads into.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-20.0, eps=0.1)
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> t, r = bomac.commands.step(dt=0.1, t_end=1.0, t_step=0.5, amplitude=1.0)
    >>> [(i, d.tolist()) for i, d in result_ramp_ends(bomac.simulate(plant, ctrl, r, dt=0.1))]
    [(5, [1])]
    """
    return ramp_ends(result.t, result.r, tol)


def result_hold_steady_state_errors(result, steady_window=STEADY_WINDOW_S, tol=HOLD_TOL):
    """:func:`hold_steady_state_errors` of a result: per hold of its command,
    ``(t_start, t_end, pct)`` with ``pct`` per output in % of that output's
    reference value (the ``*_pct`` convention of :func:`result_indices`).

    A run that stopped (``meta["diverged_at"]``) has NaN errors on every
    hold it reached, as :func:`result_indices` has NaN indices.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-20.0, eps=0.1, output_names=["level"],
    ...                     output_units=["mm"], output_scale=[50.0], output_reference=[100.0])
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> t, r = bomac.commands.step(dt=0.01, t_end=4.0, t_step=2.0, amplitude=0.1)
    >>> res = bomac.simulate(plant, ctrl, r, dt=0.01)
    >>> [(a, b, p.round(3).tolist()) for a, b, p in result_hold_steady_state_errors(res)]
    [(0.0, 1.99, [0.0]), (2.0, 4.0, [1.484])]
    """
    out = result.outputs
    holds = hold_steady_state_errors(result.t, result.y, result.r, steady_window, tol)
    ratio = np.asarray(out.scale, dtype=float) / np.asarray(out.reference, dtype=float)
    stopped = (getattr(result, "meta", None) or {}).get("diverged_at") is not None
    return [(a, b, np.full_like(p, math.nan) if stopped else p * ratio) for a, b, p in holds]


def result_at_rate(result, rate_hz):
    """A copy of a result with every k-th sample, for a sample rate ``rate_hz``
    (:func:`at_rate` of each of its time-first arrays): the paper's Tables
    1–2 are ``result_indices(result_at_rate(res, PAPER_RATE_HZ))``.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-20.0, eps=0.1)
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> res = bomac.simulate(plant, ctrl, np.ones((1001, 1)), dt=1e-3)
    >>> thin = result_at_rate(res, 100.0)
    >>> len(thin), thin.x.shape, float(thin.t[-1]), thin.dt
    (101, (101, 1), 1.0, 0.001)
    """
    import dataclasses

    t = np.asarray(result.t)
    names = [
        f.name
        for f in dataclasses.fields(result)
        if f.name != "t"
        and isinstance(getattr(result, f.name), np.ndarray)
        and getattr(result, f.name).shape[:1] == t.shape
    ]
    thinned = at_rate(t, rate_hz, *(getattr(result, name) for name in names))
    return dataclasses.replace(
        result,
        t=thinned[0],
        **dict(zip(names, thinned[1:])),
        meta=dict(result.meta),
    )


def at_rate(t, rate_hz, *signals):
    """Every k-th sample of ``t`` and the signals, for a sample rate ``rate_hz``.

    The paper's Tables 1–2 are indices of 100 Hz samples
    (:data:`PAPER_RATE_HZ`); a run recorded at 1 kHz gives them with
    ``tracking_indices(*at_rate(res.t, 100.0, res.y, res.r), ...)``.

    Parameters
    ----------
    t : array_like, shape (N+1,)
        Uniform sample times, s.
    rate_hz : float
        The rate wanted; ``1 / (rate_hz · Δt)`` must be a whole number k.
    *signals : array_like, shape (N+1, ...)

    Returns
    -------
    tuple of ndarray
        ``t[::k]`` and each signal's ``[::k]``.

    Examples
    --------
    >>> import numpy as np
    >>> t = np.arange(3001) * 1e-3
    >>> ts, ys = at_rate(t, 100.0, np.ones((3001, 2)))
    >>> ts.shape, ys.shape, float(ts[-1])
    ((301,), (301, 2), 3.0)
    """
    t = _check_t(t)
    rate = _check_positive("rate_hz", rate_hz)
    dt = (t[-1] - t[0]) / (t.shape[0] - 1)
    k = 1.0 / (rate * dt)
    if abs(k - round(k)) > 1e-6 * k or round(k) < 1:
        raise invalid(
            "rate_hz",
            f"must divide the sample rate {1 / dt:g} Hz into whole steps, got {rate:g} Hz",
        )
    step = int(round(k))
    out = [t[::step]]
    for i, sig in enumerate(signals):
        a = np.asarray(sig)
        if a.shape[:1] != t.shape:
            raise invalid(f"signals[{i}]", f"must have {t.shape[0]} samples, got shape {a.shape}")
        out.append(a[::step])
    return tuple(out)


def limit_indices(result, margin_threshold=10.0):
    """Margins and limit activity of a run, beside its tracking indices.

    For each monitored output (``result.monitored``, e.g. an engine's T₄
    and surge margins): its least and greatest value; for each monitored
    output whose label names a surge margin, the time it spent below
    ``margin_threshold``; and for each limiter of the plant's protection
    (``result.limiters``), the time it owned at least one input.

    Times are the number of recorded samples times the record step, so a
    run recorded every k steps is counted on its samples.

    Parameters
    ----------
    result : SimulationResult
    margin_threshold : float, default 10
        In the margins' units (%).

    Returns
    -------
    dict
        ``{"min": {label: value}, "max": {label: value},
        "time_below_margin_s": {label: s}, "limiter_time_s": {name: s},
        "margin_threshold": margin_threshold}``.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", plant="nonlinear")
    >>> res = case.simulate(record_every=10)
    >>> lim = limit_indices(res)
    >>> lim["min"]["fan surge margin (%)"] > 5, lim["max"]["T_4 (K)"] < 1810
    (True, True)
    >>> lim["limiter_time_s"]["acceleration schedule"] > 0
    True
    """
    z = np.asarray(result.z, dtype=float)
    labels = tuple(result.monitored)
    t = np.asarray(result.t, dtype=float)
    step = float(t[1] - t[0]) if t.size >= 2 else 0.0
    out = {
        "min": {},
        "max": {},
        "time_below_margin_s": {},
        "limiter_time_s": {},
        "margin_threshold": float(margin_threshold),
    }
    if z.ndim == 2 and z.shape[0] and len(labels) == z.shape[1]:
        for i, label in enumerate(labels):
            col = z[:, i]
            out["min"][label] = float(np.nanmin(col)) if np.isfinite(col).any() else math.nan
            out["max"][label] = float(np.nanmax(col)) if np.isfinite(col).any() else math.nan
            if "surge margin" in label:
                out["time_below_margin_s"][label] = float(np.sum(col < margin_threshold) * step)
    owners = np.asarray(result.limiter)
    for k, name in enumerate(result.limiters):
        active = (owners == k).any(axis=1) if owners.ndim == 2 else np.zeros(0, bool)
        out["limiter_time_s"][name] = float(np.sum(active) * step)
    return out
