"""Whole closed-loop runs: fixed-step RK4 of plant, actuator, reference model
and controller (docs/theory.md, "Integration")."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from typing import Any, cast

import numpy as np

from . import _native
from ._checks import as_array, as_hold, as_int, as_positive, as_vector
from .controllers import Controller
from .errors import SimulationDiverged, invalid
from .loop import rk4_step_bound
from .plant import ActuatedPlant
from .premises import check_pair, warn_if_violated
from .results import SimulationResult

__all__ = ["SimulationResult", "simulate", "as_command", "counting_runs", "RunCount"]

#: Default bound on |state| beyond which a run counts as diverged.
DIVERGENCE_BOUND: float = _native.DEFAULT_DIVERGENCE_BOUND


def as_command(r: Any, q: int) -> np.ndarray:
    """The command as a (N+1, q) float array; 1-D input is accepted when q = 1.

    Parameters
    ----------
    r : (N+1, q) array_like, or (N+1,) when q = 1
        Command samples, one row per time step.
    q : int
        Number of commands (columns) the controller expects.

    Returns
    -------
    (N+1, q) ndarray
        C-contiguous float array.

    Raises
    ------
    InvalidInputError
        Wrong number of columns or fewer than 2 samples.

    Examples
    --------
    >>> as_command([0.0, 0.5, 1.0], 1).tolist()
    [[0.0], [0.5], [1.0]]
    >>> as_command([[0, 1], [2, 3]], 2).dtype.name
    'float64'
    >>> try:
    ...     as_command([[0.0, 1.0]], 2)
    ... except ValueError as exc:
    ...     print(exc)
    r: needs at least 2 samples (one step), got 1
    """
    arr = as_array("r", r)
    if arr.ndim == 1 and q == 1:
        arr = arr[:, None]
    if arr.ndim != 2 or arr.shape[1] != q:
        raise invalid("r", f"expected shape (N+1, {q}) (one column per command), got {arr.shape}")
    if arr.shape[0] < 2:
        raise invalid("r", f"needs at least 2 samples (one step), got {arr.shape[0]}")
    return np.ascontiguousarray(arr)


def _cancel_tokens(cancel: Any) -> list[_native.CancelToken]:
    """``cancel`` (None or a :class:`bomac.CancelToken`), checked, as the core's list."""
    if cancel is None:
        return []
    if not isinstance(cancel, _native.CancelToken):
        raise invalid("cancel", f"must be a bomac.CancelToken or None, got {type(cancel).__name__}")
    return [cancel]


class RunCount:
    """How many runs :func:`simulate` made inside a :func:`counting_runs`
    block (``runs``): every run it started, finished or diverged."""

    def __init__(self) -> None:
        self.runs = 0


_COUNTERS: ContextVar[tuple[RunCount, ...]] = ContextVar("bomac_run_counters", default=())


@contextmanager
def counting_runs() -> Iterator[RunCount]:
    """Counts the runs :func:`simulate` makes in this block (and thread);
    blocks nest, each counting its own.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-20.0, eps=0.1)
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> with counting_runs() as made:
    ...     for _ in range(3):
    ...         _ = simulate(plant, ctrl, np.ones((11, 1)), dt=0.01)
    >>> made.runs
    3
    """
    count = RunCount()
    token = _COUNTERS.set((*_COUNTERS.get(), count))
    try:
        yield count
    finally:
        _COUNTERS.reset(token)


#: A run that diverges within its first max(EARLY_STEPS, EARLY_FRACTION·N)
#: steps at a dt above RK4's bound for the loop is told dt may be the cause.
EARLY_STEPS = 50
EARLY_FRACTION = 0.01


def _dt_hint(plant: Any, controller: Any, dt: float, step: int, r: np.ndarray) -> str:
    """The hint "dt = … may be too large …" for a run that diverged early at
    a step above :func:`bomac.loop.rk4_step_bound`, else ""."""
    steps = r.shape[0] - 1
    if step > max(EARLY_STEPS, EARLY_FRACTION * steps):
        return ""
    try:
        bound, rate = rk4_step_bound(plant, controller)
    except Exception:  # noqa: BLE001 - a hint only: never hide the divergence itself
        return ""
    if not dt > bound:
        return ""
    return (
        f"; dt = {dt:g} s may be too large for this plant (its fastest linear mode, "
        f"{rate:.3g} 1/s, needs dt < {bound:.3g} s for RK4 to be stable; "
        "bomac.suggest_dt(plant, controller, r, dt, tol=...) finds a step for an accuracy)"
    )


#: The checked (plant, controller) pair and its sizes (n, m, q); its owner is
#: bomac.premises, which checks the pair before its premises.
_check_pair = check_pair


def simulate(
    plant: ActuatedPlant,
    controller: Controller,
    r: Any,
    dt: float = 1e-3,
    hold: str = "linear",
    x0: Any = None,
    record_every: int = 1,
    divergence_bound: float = DIVERGENCE_BOUND,
    d: Any = None,
    cancel: _native.CancelToken | None = None,
) -> SimulationResult:
    """Simulate the closed loop with fixed-step RK4.

    Parameters
    ----------
    plant : Plant, FunctionPlant or engine plant
        The true plant and actuator.
    controller : Controller
        :class:`Bomac`, :class:`Ocm`, :class:`Mrac`, :class:`Fixed` or
        :class:`StateSpaceController`.
    r : (N+1, q) array_like
        Command samples at t_k = k·dt; N steps are run.
    dt : float
        Step, s.
    hold : {"linear", "zero"}
        Command inside a step: linear between samples, or held at r_k.
    x0 : (n,) array_like, optional
        Initial state (default 0); x_m(0) = x̂(0) = x0.
    record_every : int
        Record every k-th sample (1 = all).
    divergence_bound : float
        A state entry beyond this (or non-finite) stops the run.
    d : (N+1, m) array_like, optional
        Additive input disturbance, ẋ = A x + BΛ(u + d + Ωᵀx), sampled and held
        like ``r``.
    cancel : CancelToken, optional
        Another thread's way to stop the run: ``cancel.cancel()`` makes it
        raise :class:`bomac.Cancelled` at its next check (every step with a
        :class:`FunctionPlant`, every 4096 steps otherwise). Ctrl-C needs no
        token in the main thread; in any other thread it is the only way.

    Returns
    -------
    SimulationResult

    Raises
    ------
    InvalidInputError
        Bad argument (a ``ValueError``); the message names it.
    SimulationDiverged
        The run blew up (or a FunctionPlant's f or h returned a non-finite
        value); ``err.t``, ``err.step`` and ``err.result`` (the partial
        result) say when and keep what was computed.
    Cancelled
        ``cancel`` was cancelled; ``err.t`` and ``err.step`` say when.
    Exception
        Whatever a FunctionPlant's f or h raised, as itself, with a note of
        the time.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> case = bomac.presets.turbofan("slc", t_end=2.0)
    >>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt)
    >>> float(res.t[-1]), res.dK_x.shape
    (2.0, (2001, 2, 2))
    """
    n, m, q = _check_pair(plant, controller)
    warn_if_violated(plant, controller)
    dt = as_positive("dt", dt)
    hold = as_hold(hold)
    record_every = as_int("record_every", record_every, minimum=1)
    divergence_bound = as_positive("divergence_bound", divergence_bound)
    r_arr = as_command(r, q)
    # Beyond N + 1 every value records sample 0 alone: clamp, so a huge int
    # never has to fit Rust's usize.
    record_every = min(int(record_every), r_arr.shape[0])
    x0_arr = np.zeros(n) if x0 is None else as_vector("x0", x0, n)
    tokens = _cancel_tokens(cancel)
    d_arr = None
    if d is not None:
        d_arr = as_array("d", d)
        if d_arr.ndim == 1 and m == 1:
            d_arr = d_arr[:, None]
        if d_arr.shape != (r_arr.shape[0], m):
            raise invalid(
                "d",
                f"expected shape {(r_arr.shape[0], m)} (as many samples as r, "
                f"one column per actuator), got {d_arr.shape}",
            )
        d_arr = np.ascontiguousarray(d_arr)
    for counter in _COUNTERS.get():
        counter.runs += 1
    arrays, diverged = _native.simulate(
        plant._core(),
        controller._core(),
        r_arr,
        x0_arr,
        dt,
        hold,
        int(record_every),
        divergence_bound,
        d_arr,
        cancel=tokens,
    )
    if diverged is not None:
        # Fresh arrays of the recorded length: the run's buffers, sized for the
        # whole run and shrunk where they lie, are freed whole.
        arrays = {k: v.copy() for k, v in arrays.items()}
    count = arrays["t"].shape[0]
    r_rec = r_arr[::record_every][:count]
    if r_rec.size < r_arr.size:
        r_rec = r_rec.copy()  # a partial or thinned run keeps its samples, not all of r
    result = SimulationResult(
        **cast("dict[str, Any]", arrays),
        r=r_rec,
        dt=dt,
        hold=hold,
        controller=getattr(controller, "label", controller.kind),
        outputs=plant.outputs,
        inputs=plant.inputs,
        monitored=tuple(getattr(plant, "monitored_labels", ())),
        limiters=tuple(plant._core().limiter_names),
    )
    if diverged is not None:
        step, t, message = diverged
        # The partial result says it stopped, and when and why, wherever it
        # goes next (plots mark the stop; saved files keep it).
        result.meta.update(diverged_at=float(t), diverged_step=int(step), diverged_reason=message)
        err = SimulationDiverged(message + _dt_hint(plant, controller, dt, int(step), r_arr))
        err.t, err.step, err.result = t, step, result
        raise err
    return result
