"""How accurate is a run at a given step, and which step is accurate enough
(docs/theory.md, "Integration" and "Choosing dt").

The closed loop is integrated by classic RK4, of order 4. Step doubling gives
the global error of a run at ``dt`` from a second run of the same mission at
``dt/2``: with y_h − y ≈ C·h⁴,

    y_dt − y ≈ (y_dt − y_{dt/2}) · 2⁴ / (2⁴ − 1)

at the samples both runs share (Richardson). Both runs must fly the same
command, so the samples of ``r`` (and of ``d``) are refined to dt/2 exactly as
the run interprets them between samples: midpoints on the straight line for
``hold="linear"``, each sample repeated for ``hold="zero"``. Sampling the
command afresh at dt/2 would not do: with a zero-order hold the staircase
itself changes by O(dt), and the difference of the two runs would be that
first-order change of mission, not the integration error.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from . import _native
from ._checks import as_array, as_hold, as_positive, whole_number
from ._simulate import _check_pair, as_command, simulate
from .controllers import Controller
from .errors import SimulationDiverged, invalid
from .plant import ActuatedPlant
from .results import SimulationResult
from .signals import Signals

__all__ = [
    "ErrorEstimate",
    "DtChoice",
    "estimate_error",
    "suggest_dt",
    "refine_command",
    "RK4_ORDER",
    "DT_LADDER",
]

#: Global order of the classic RK4 the core integrates with.
RK4_ORDER = 4

#: Candidate steps of :func:`suggest_dt`, s: 1–2–5 from 0.1 s down to 0.1 ms.
DT_LADDER = (0.1, 0.05, 0.02, 0.01, 0.005, 0.002, 0.001, 5e-4, 2e-4, 1e-4)

#: The recorded arrays compared by :func:`estimate_error`: every float signal
#: the core records except the time.
SIGNALS = tuple(
    f for f in _native.RECORDED_FIELDS if f not in ("t", "u_at_limit", "u_rate_limited")
)

#: Keyword arguments of :func:`bomac.simulate` the estimates pass through.
SIMULATE_KWARGS = ("hold", "x0", "record_every", "divergence_bound", "d")


@dataclass(frozen=True, repr=False)
class ErrorEstimate:
    """Estimated global error of one run at step ``dt``.

    Attributes
    ----------
    dt : float
        The step of the run whose error is estimated, s.
    hold : str
        How the command was read between samples.
    outputs : Signals
        Names, units and scales of the tracked outputs.
    output_error : (q,) ndarray
        Largest estimated absolute error of each tracked output over the samples,
        in its physical units (normalised × design value).
    t_worst : (q,) ndarray
        Time of that largest error, s.
    signals : dict of str to ndarray
        Every recorded signal (``"x"``, ``"u"``, ``"dK_x"``, …) → largest
        estimated absolute error per entry, normalised units, shaped like one sample.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc")  # the 30 s mission
    >>> est = bomac.estimate_error(case.plant, case.controller, case.r, dt=case.dt)
    >>> list(est.as_dict()), est.units
    (['N_f', 'N_c'], ('rpm', 'rpm'))
    >>> bool(est.meets(1e-3)), est.signals["dK_x"].shape
    (True, (2, 2))
    """

    dt: float
    hold: str
    outputs: Signals
    output_error: np.ndarray
    t_worst: np.ndarray
    signals: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def units(self) -> tuple[str, ...]:
        """Unit of each entry of :attr:`output_error`."""
        return self.outputs.units

    def as_dict(self) -> dict[str, float]:
        """Output name → largest estimated absolute error, physical units."""
        return {n: float(e) for n, e in zip(self.outputs.names, self.output_error)}

    def meets(self, tol: Any) -> bool:
        """Whether every output's estimated error is at most ``tol`` (a
        scalar, or one value per output, in the outputs' units)."""
        return bool(np.all(self.output_error <= _tolerance(tol, len(self.output_error))))

    def __iter__(self) -> Iterator[str]:
        return iter(self.outputs.names)

    def __getitem__(self, name: str) -> float:
        return self.as_dict()[name]

    def __repr__(self) -> str:
        parts = ", ".join(
            f"{n} {e:.3g} {u}" for n, e, u in zip(self.outputs.names, self.output_error, self.units)
        )
        return f"ErrorEstimate(dt={self.dt:g} s: {parts})"


@dataclass(frozen=True, repr=False)
class DtChoice:
    """The step :func:`suggest_dt` picked, with the evidence.

    Attributes
    ----------
    dt : float
        The largest candidate whose estimated error meets the tolerance, s.
    estimate : ErrorEstimate
        Its error estimate.
    tried : tuple of (float, ErrorEstimate or None, str)
        Every candidate looked at, largest first: its step, its estimate
        (None when not run) and why it was or was not taken.

    Examples
    --------
    ``float(choice)`` is the step:

    >>> import bomac
    >>> case = bomac.presets.turbofan("slc")  # the 30 s mission
    >>> choice = bomac.suggest_dt(case.plant, case.controller, case.r, case.dt,
    ...                           tol=1e-2, candidates=[0.02, 0.01, 0.005])
    >>> float(choice) in (0.02, 0.01, 0.005), choice.estimate.meets(1e-2)
    (True, True)
    """

    dt: float
    estimate: ErrorEstimate
    tried: tuple[tuple[float, ErrorEstimate | None, str], ...] = ()

    def __float__(self) -> float:
        return self.dt

    def __repr__(self) -> str:
        return f"DtChoice(dt={self.dt:g} s, {self.estimate!r})"


def refine_command(r: Any, hold: str = "linear", factor: int = 2) -> np.ndarray:
    """Command samples at dt/``factor`` that describe the same command as ``r`` at dt.

    Parameters
    ----------
    r : (N+1, q) array_like
        Samples at t_k = k·dt.
    hold : {"linear", "zero"}
        How a run reads the command between samples (see :func:`bomac.simulate`).
    factor : int, default 2
        Refinement, an integer ≥ 1.

    Returns
    -------
    (factor·N + 1, q) ndarray
        Linear: points on the straight lines between samples. Zero: each
        sample repeated ``factor`` times (the last one once), so a run at
        dt/factor holds the same value over the same interval.

    Examples
    --------
    >>> import numpy as np
    >>> refine_command(np.array([[0.0], [1.0]]), "linear").ravel().tolist()
    [0.0, 0.5, 1.0]
    >>> refine_command(np.array([[0.0], [1.0]]), "zero").ravel().tolist()
    [0.0, 0.0, 1.0]
    """
    arr = np.asarray(r, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 1:
        raise invalid("factor", f"must be an integer >= 1, got {factor!r}")
    hold = as_hold(hold)
    if hold == "zero":
        return np.repeat(arr, factor, axis=0)[: (arr.shape[0] - 1) * factor + 1]
    frac = np.arange(factor) / factor  # positions inside a step
    inner = arr[:-1, None, :] + frac[None, :, None] * (arr[1:] - arr[:-1])[:, None, :]
    return np.concatenate([inner.reshape(-1, arr.shape[1]), arr[-1:]], axis=0)


def estimate_error(
    plant: ActuatedPlant, controller: Controller, r: Any, dt: float, **simulate_kwargs: Any
) -> ErrorEstimate:
    """Estimated global error of :func:`bomac.simulate` at step ``dt``, by step doubling.

    Runs the mission at ``dt`` and at ``dt/2`` (three times the work of one run)
    and extrapolates: error ≈ (y_dt − y_{dt/2})·2⁴/(2⁴ − 1), RK4 being of order
    4, at the samples both share. The command (and ``d``) is refined to dt/2 as
    the run reads it between samples (:func:`refine_command`), so both runs fly
    the same mission; with ``hold="zero"`` that mission is the staircase, and
    the estimate is the integration error of flying it, not the difference from
    a smooth command.

    Parameters
    ----------
    plant, controller, r, dt
        As in :func:`bomac.simulate`; ``r`` is sampled at t_k = k·dt.
    **simulate_kwargs
        ``hold``, ``x0``, ``record_every``, ``divergence_bound``, ``d``, as in
        :func:`bomac.simulate`. With ``record_every=k`` the error is estimated
        at every k-th sample.

    Returns
    -------
    ErrorEstimate
        Largest estimated absolute error of each tracked output in its physical units,
        and of every recorded signal.

    Raises
    ------
    InvalidInputError
        A bad argument, an unknown keyword, or a plant with sensor noise (its
        draws are per step, so the two runs would see different noise).
    SimulationDiverged
        One of the two runs blew up.

    Notes
    -----
    The estimate is good where the error is dominated by its leading dt⁴
    term: not at steps near RK4's stability limit, and not at steps so small
    that round-off (about 1e-13 of the signal over 10⁶ steps) competes. Where
    the right-hand side is not smooth inside a step (active actuator limits, a
    projection bound being hit) the order drops and the estimate is optimistic.

    Examples
    --------
    The paper's case and mission: at 1 ms the outputs are within 1e-7 rpm of
    the exact solution, and at 20 ms the error is about 4⁴ = 256 times that at
    5 ms (order 4):

    >>> import bomac
    >>> case = bomac.presets.turbofan("slc")
    >>> est = bomac.estimate_error(case.plant, case.controller, case.r, dt=case.dt)
    >>> est.outputs.names, bool(est["N_f"] < 1e-7)
    (('N_f', 'N_c'), True)
    >>> e5, e20 = (bomac.estimate_error(case.plant, case.controller,
    ...                                 bomac.presets.mission(dt=h)[1], dt=h)
    ...            for h in (0.005, 0.02))
    >>> bool(150 < e20["N_f"] / e5["N_f"] < 400)
    True
    """
    _check_pair(plant, controller)
    dt = as_positive("dt", dt)
    kwargs = _simulate_kwargs(simulate_kwargs)
    if np.any(np.asarray(getattr(plant, "noise_std", 0.0)) > 0):
        raise invalid(
            "plant",
            "has sensor noise (noise_std > 0): its draws are per step, so runs at dt and "
            "dt/2 would not see the same noise; estimate the error without it",
        )
    hold = as_hold(kwargs.get("hold", "linear"))
    r_arr = as_command(r, controller.sizes[2])
    # simulate checks record_every (and the rest) on the first run.
    coarse = simulate(plant, controller, r_arr, dt=dt, **kwargs)
    fine_kwargs = dict(kwargs, record_every=2 * kwargs.get("record_every", 1))
    if kwargs.get("d") is not None:
        fine_kwargs["d"] = refine_command(as_array("d", kwargs["d"]), hold)
    fine = simulate(plant, controller, refine_command(r_arr, hold), dt=dt / 2, **fine_kwargs)
    return _richardson(coarse, fine, dt, hold)


def _richardson(
    coarse: SimulationResult, fine: SimulationResult, dt: float, hold: str
) -> ErrorEstimate:
    """The estimate from two runs recorded at the same times."""
    factor = 2.0**RK4_ORDER / (2.0**RK4_ORDER - 1.0)
    signals = {
        name: factor * np.max(np.abs(getattr(coarse, name) - getattr(fine, name)), axis=0)
        for name in SIGNALS
        if getattr(coarse, name).size
    }
    outputs = coarse.outputs
    assert outputs is not None  # filled in by SimulationResult itself
    dy = np.abs(coarse.y - fine.y) * outputs.scale_array[None, :]
    worst = np.argmax(dy, axis=0)
    return ErrorEstimate(
        dt=dt,
        hold=hold,
        outputs=outputs,
        output_error=factor * dy[worst, np.arange(dy.shape[1])],
        t_worst=coarse.t[worst],
        signals=signals,
    )


def suggest_dt(
    plant: ActuatedPlant,
    controller: Controller,
    r: Any,
    dt: float,
    tol: Any,
    candidates: Sequence[float] | None = None,
    **simulate_kwargs: Any,
) -> DtChoice:
    """The largest step of a ladder whose estimated error meets ``tol``.

    Tries the candidates from the largest down and returns the first whose
    :func:`estimate_error` is at most ``tol`` for every tracked output. A
    candidate is run on the same command: ``r`` (sampled at ``dt``) taken at
    every k-th sample when the candidate is k·dt, or refined
    (:func:`refine_command`) when it is dt/k. A coarser candidate that cannot
    describe the command (``r`` not on a straight line, or for ``hold="zero"``
    not constant, between its samples: a ramp's corner off its grid, say), or
    one that does not divide the mission, is skipped; one that diverges does
    not meet ``tol``.

    Parameters
    ----------
    plant, controller
        As in :func:`bomac.simulate`.
    r : (N+1, q) array_like
        The command, sampled at t_k = k·dt.
    dt : float
        The step of ``r``'s samples, s.
    tol : float or (q,) array_like
        Largest acceptable error of each tracked output, in its physical units.
    candidates : sequence of float, optional
        Steps to try, s (default :data:`DT_LADDER`, 0.1 s down to 0.1 ms).
    **simulate_kwargs
        As in :func:`estimate_error`.

    Returns
    -------
    DtChoice
        ``.dt`` (also ``float(choice)``), its ``.estimate`` and every
        candidate's outcome in ``.tried``.

    Raises
    ------
    InvalidInputError
        A bad argument, or no candidate meets ``tol`` (named ``tol``; the
        message gives the smallest candidate's estimate).

    Examples
    --------
    The paper's case and mission, to 0.01 rpm:

    >>> import bomac
    >>> case = bomac.presets.turbofan("slc")
    >>> choice = bomac.suggest_dt(case.plant, case.controller, case.r, case.dt, tol=0.01)
    >>> choice.dt, [(h, why) for h, _, why in choice.tried]  # doctest: +NORMALIZE_WHITESPACE
    (0.02, [(0.1, 'estimated error above tol'), (0.05, 'estimated error above tol'),
            (0.02, 'meets tol')])
    """
    n, m, q = _check_pair(plant, controller)
    dt = as_positive("dt", dt)
    kwargs = _simulate_kwargs(simulate_kwargs)
    hold = as_hold(kwargs.get("hold", "linear"))
    tol_arr = _tolerance(tol, plant.q)
    r_arr = as_command(r, q)
    d_arr = None if kwargs.get("d") is None else as_array("d", kwargs.pop("d"))
    ladder = _candidates(candidates)
    tried: list[tuple[float, ErrorEstimate | None, str]] = []
    last: ErrorEstimate | None = None
    for h in ladder:
        resampled = _resample(r_arr, d_arr, dt, h, hold)
        if isinstance(resampled, str):
            tried.append((h, None, resampled))
            continue
        r_h, d_h = resampled
        try:
            est = estimate_error(plant, controller, r_h, h, d=d_h, **kwargs)
        except SimulationDiverged as exc:
            tried.append((h, None, f"diverged at t = {exc.t:g} s"))
            continue
        last = est
        if est.meets(tol_arr):
            tried.append((h, est, "meets tol"))
            return DtChoice(dt=h, estimate=est, tried=tuple(tried))
        tried.append((h, est, "estimated error above tol"))
    detail = f"; the smallest that ran gives {last!r}" if last is not None else ""
    raise invalid("tol", f"no candidate step meets {tol!r}{detail}")


def _resample(
    r: np.ndarray, d: np.ndarray | None, dt: float, h: float, hold: str
) -> tuple[np.ndarray, np.ndarray | None] | str:
    """r and d on the grid of step h, or why h cannot carry them."""
    t_end = (r.shape[0] - 1) * dt
    if whole_number(t_end / h) is None:  # a whole number of steps h, ≥ 1
        return "does not divide the mission"
    up, down = whole_number(dt / h), whole_number(h / dt)
    if up is not None:
        return refine_command(r, hold, up), None if d is None else refine_command(d, hold, up)
    if down is None:
        return "not a multiple or a divisor of the command's step"
    k = down
    for arr in (r, d):
        if arr is not None and not _represents(arr, k, hold):
            return "cannot describe the command between its samples"
    return r[::k].copy(), None if d is None else d[::k].copy()


def _represents(arr: np.ndarray, k: int, hold: str) -> bool:
    """Whether every k-th sample, read with ``hold``, gives back all samples."""
    back = refine_command(arr[::k], hold, k)
    scale = max(1.0, float(np.max(np.abs(arr))))
    return bool(np.max(np.abs(back - arr)) <= 1e-12 * scale)


def _candidates(candidates: Sequence[float] | None) -> list[float]:
    if candidates is None:
        return list(DT_LADDER)
    arr = as_array("candidates", candidates)
    if arr.ndim != 1 or arr.size == 0 or np.any(arr <= 0):
        raise invalid("candidates", f"must be a non-empty list of steps > 0, got {candidates!r}")
    return sorted(set(arr.tolist()), reverse=True)


def _tolerance(tol: Any, q: int) -> np.ndarray:
    arr = as_array("tol", tol)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != q):
        raise invalid("tol", f"must be a scalar or {q} values (one per output), got {arr.shape}")
    if np.any(arr <= 0):
        raise invalid("tol", f"must be > 0, got {tol!r}")
    return np.broadcast_to(arr, (q,))


def _simulate_kwargs(kwargs: dict[str, Any]) -> dict[str, Any]:
    unknown = sorted(set(kwargs) - set(SIMULATE_KWARGS))
    if unknown:
        raise invalid(
            unknown[0],
            f"is not an argument of the runs (allowed: {', '.join(SIMULATE_KWARGS)})",
        )
    return dict(kwargs)
