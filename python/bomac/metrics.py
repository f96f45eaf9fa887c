"""Tracking-performance indices (docs/theory.md, "Indices").

Pure numpy; imports only :mod:`bomac.errors`.

All signals are normalised deviations from trim, time first: ``y`` and ``r``
have shape ``(N+1, q)`` and ``t`` has shape ``(N+1,)``. A deviation of
``y_i - r_i = 0.01`` is 1 % of the design value of output ``i``; multiplied by
the design value (e.g. 10065 rpm) it is the error in physical units.

Definitions used here (per output ``i``):

* ``e_i(t) = (y_i - r_i) * design_values[i]`` (physical units);
* ``MAE = mean |e_i|`` and ``RMSE = sqrt(mean e_i**2)`` over all samples;
* ``ITAE = integral of t * |e_i| dt`` by the trapezoid rule (``t`` in s);
* ``max_dynamic_error_pct = 100 * max |y_i - r_i|`` over all samples;
* ``overshoot_pct``: for every hold of the command that follows a change
  of ``r_i``, ``100 * max(0, d_i * (y_i - r_i))`` over the hold, where
  ``d_i`` is the direction of travel of ``r_i`` as it arrived at the hold
  (+1 up, -1 down, 0 did not move); the max over such holds, 0 if none;
* ``steady_state_error_pct = 100 * max |y_i - r_i|`` over the last
  ``steady_window`` seconds of each hold (the whole hold if it is shorter),
  max over holds; NaN if the command has no hold at all.

A *hold* is a maximal run of at least two consecutive samples over which the
command is constant in all channels jointly (to within ``tol``).
"""

from __future__ import annotations

import numpy as np

from .errors import invalid

__all__ = [
    "INDEX_NAMES",
    "hold_segments",
    "ramp_ends",
    "tracking_indices",
    "result_indices",
]

INDEX_NAMES = (
    "MAE",
    "RMSE",
    "ITAE",
    "max_dynamic_error_pct",
    "overshoot_pct",
    "steady_state_error_pct",
)


# --------------------------------------------------------------------------
# input checking
# --------------------------------------------------------------------------
def _check_t(t):
    t = np.asarray(t, dtype=float)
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
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        a = a[:, None]
    if a.ndim != 2:
        raise invalid(name, f"must have shape (N+1, q) or (N+1,), got shape {a.shape}"
        )
    if a.shape[0] != n_samples:
        raise invalid(name, f"must have {n_samples} rows (one per sample of t), "
            f"got shape {a.shape}"
        )
    if a.shape[1] < 1:
        raise invalid(name, f"must have at least one channel, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise invalid(name, f"must contain only finite values")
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


def hold_segments(t, r, tol=1e-12):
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


def ramp_ends(t, r, tol=1e-12):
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
    t, y, r, design_values, output_names=None, steady_window=1.0, tol=1e-12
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
        Design value of each output in physical units (e.g.
        ``(10065, 12832)`` rpm); finite and > 0.
    output_names : sequence of str, optional
        One name per output; default ``("y1", "y2", ...)``.
    steady_window : float, optional
        Length in s of the end-of-hold window for the steady-state error;
        finite and > 0. Default 1.0.
    tol : float, optional
        Equality tolerance used to find holds of ``r``. Default 1e-12.

    Returns
    -------
    dict
        ``{name: {index: value}}`` with the indices of :data:`INDEX_NAMES`,
        as floats: ``MAE`` and ``RMSE`` in the physical unit of the design
        value, ``ITAE`` in that unit times s², and the ``*_pct`` ones in % of
        the design value. ``steady_state_error_pct`` is NaN if ``r`` has no
        hold.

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
    {'MAE': 1.0, 'RMSE': 1.0, 'ITAE': 2.0, 'max_dynamic_error_pct': 1.0,
     'overshoot_pct': 0.0, 'steady_state_error_pct': 1.0}
    """
    t = _check_t(t)
    r = _check_signal("r", r, t.shape[0])
    y = _check_signal("y", y, t.shape[0])
    if y.shape != r.shape:
        raise invalid("y", f"must have the same shape as r {r.shape} (one tracked output per "
                           f"command: pass res.y, not res.x), got shape {y.shape}")
    q = r.shape[1]

    dv = np.asarray(design_values, dtype=float)
    if dv.ndim == 0:
        dv = dv.reshape(1)
    if dv.shape != (q,):
        raise invalid("design_values", f"must have shape ({q},) (one per output), "
            f"got shape {dv.shape}"
        )
    if not np.all(np.isfinite(dv)) or not np.all(dv > 0):
        raise invalid("design_values", f"must be finite and > 0, got {dv.tolist()}")

    if output_names is None:
        names = tuple(f"y{i + 1}" for i in range(q))
    else:
        if isinstance(output_names, str):
            raise invalid("output_names", "must be a sequence of strings, not a str")
        names = tuple(output_names)
        if len(names) != q:
            raise invalid("output_names", f"must have {q} entries (one per output), "
                f"got {len(names)}"
            )
        if not all(isinstance(s, str) for s in names):
            raise invalid("output_names", "must contain only strings")
        if len(set(names)) != q:
            raise invalid("output_names", "must be unique")

    try:
        steady_window = float(steady_window)
    except (TypeError, ValueError):
        raise invalid("steady_window", f"must be a real number, got {steady_window!r}"
        ) from None
    if not np.isfinite(steady_window) or steady_window <= 0:
        raise invalid("steady_window", f"must be finite and > 0, got {steady_window}")
    tol = _check_tol(tol)

    dev = y - r  # normalised deviation
    err = dev * dv  # physical units
    aerr = np.abs(err)
    dt = np.diff(t)

    mae = aerr.mean(axis=0)
    rmse = np.sqrt((err**2).mean(axis=0))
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

    if segments:
        steady = np.zeros(q)
        for i0, i1 in segments:
            # small slack so that a window of exactly k samples is not lost to
            # rounding in t (e.g. t = k * 1e-3)
            slack = 1e-9 * max(1.0, abs(t[i1]))
            j0 = i0 + int(np.searchsorted(t[i0 : i1 + 1], t[i1] - steady_window - slack))
            steady = np.maximum(steady, 100.0 * np.abs(dev[j0 : i1 + 1]).max(axis=0))
    else:
        steady = np.full(q, np.nan)

    out = {}
    for i, name in enumerate(names):
        out[name] = {
            "MAE": float(mae[i]),
            "RMSE": float(rmse[i]),
            "ITAE": float(itae[i]),
            "max_dynamic_error_pct": float(max_dyn[i]),
            "overshoot_pct": float(overshoot[i]),
            "steady_state_error_pct": float(steady[i]),
        }
    return out


def result_indices(result, steady_window=1.0, tol=1e-12):
    """:func:`tracking_indices` of a :class:`~bomac.SimulationResult`: its
    outputs ``y`` against ``r``, in the units and with the names of its plant.

    Examples
    --------
    >>> import bomac
    >>> res = bomac.presets.turbofan("slc", t_end=1.0).simulate()
    >>> idx = result_indices(res)
    >>> list(idx), round(idx["N_f"]["MAE"], 2) > 0
    (['N_f', 'N_c'], True)
    """
    out = result.outputs
    return tracking_indices(result.t, result.y, result.r, out.scale, out.names,
                            steady_window=steady_window, tol=tol)
