"""Step-by-step use: the closed loop one RK4 step at a time, and the
controller alone inside a real-time (hardware-in-the-loop) loop.

Both are thin subclasses of Rust classes: ``step`` goes straight to Rust, with
no Python code on the per-call path. A 1-D float64 array argument is read in
place (no conversion); ``out=`` takes the result into an array of the
caller's, so a step allocates nothing. See ``RealTimeController`` for what a
hardware-in-the-loop rig should do.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from . import _native
from ._checks import as_positive, as_vector
from ._simulate import DIVERGENCE_BOUND, _check_pair
from .controllers import Controller
from .errors import invalid
from .plant import ActuatedPlant

__all__ = ["ClosedLoop", "RealTimeController"]


class ClosedLoop(_native.ClosedLoopCore):
    """The closed loop (plant, actuator, reference model, controller), stepped by hand.

    ``step(r, out=None)`` advances one RK4 step of length ``dt`` with the
    command held at ``r`` (zero-order hold) and returns x: a new array, or
    ``out`` itself, written in place (a writeable C-contiguous float64 array
    of shape (n,); anything else raises ``InvalidInputError`` naming ``out``,
    before the step). N calls reproduce ``simulate(..., hold="zero")``
    exactly. For a tight loop pass ``r`` as a float64 array and an ``out``
    allocated once (see ``RealTimeController``).

    Parameters
    ----------
    plant : Plant
    controller : Controller
    dt : float
        Step, s.
    x0 : (n,) array_like, optional
        Initial state (default 0).
    divergence_bound : float
        A state entry beyond this (or non-finite) raises ``SimulationDiverged``
        (with ``t`` and ``step`` of the failed step); that step is undone
        (state and sensor-noise draws), so the loop keeps its last good state
        and time, and a retry repeats the same step.

    Attributes
    ----------
    t, x, u, x_m, state, adaptive
        Current time (s), plant state, actuator output, reference state, the
        whole closed-loop state, and a dict of the adaptive parameters
        (``x_hat``, ``dK_x``, ``dK_r``, ``Omega_P``, ``Lambda_hat``; None for
        non-adaptive controllers).

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc")
    >>> loop = bomac.ClosedLoop(case.plant, case.controller, dt=1e-3)
    >>> for _ in range(100):
    ...     x = loop.step([-0.1, -0.05])
    >>> round(loop.t, 6), x.shape
    (0.1, (2,))
    """

    plant: ActuatedPlant
    controller: Controller

    def __new__(
        cls,
        plant: ActuatedPlant,
        controller: Controller,
        dt: float,
        x0: Any = None,
        divergence_bound: float = DIVERGENCE_BOUND,
    ) -> ClosedLoop:
        n, _, _ = _check_pair(plant, controller)
        dt = as_positive("dt", dt)
        bound = as_positive("divergence_bound", divergence_bound)
        x0_arr = np.zeros(n) if x0 is None else as_vector("x0", x0, n)
        obj = cast(
            "ClosedLoop", super().__new__(cls, plant._core(), controller._core(), dt, x0_arr, bound)
        )
        obj.plant, obj.controller = plant, controller
        return obj


class RealTimeController(_native.RealTimeCore):
    """The controller alone, for a real-time or hardware-in-the-loop loop.

    ``step(x_measured, r, out=None)`` returns the actuator command v for the
    measured state and the current command, then integrates the reference
    model, predictor and adaptive parameters over one step ``dt`` (RK4) with x
    and r held. Send v to the actuator until the next call. v is a new array,
    or ``out`` itself, written in place: a writeable C-contiguous float64
    array of shape (m,) (anything else raises ``InvalidInputError`` naming
    ``out``, before the step; ``out`` may be ``x``, which is read first).

    Every call checks its arguments (x of n and r of q finite values, else
    ``InvalidInputError`` naming ``x`` or ``r``) and takes lists, tuples and
    other real dtypes too; a 1-D float64 array is read in place, any stride.
    The GIL stays held during a step (a step is shorter than releasing it).

    In a real-time or hardware-in-the-loop rig:

    - allocate x, r and v once as float64 arrays (``np.zeros(n)``, …), write
      the measurement into x in place (``x[:] = ...``) and call
      ``ctrl.step(x, r, out=v)``: the call then allocates nothing, neither in
      Python nor in Rust;
    - before the loop, ``gc.collect(); gc.freeze(); gc.disable()`` (the
      collector otherwise runs on the loop's other allocations, a pause of
      tens of µs to ms), and ``gc.enable()`` after;
    - pin the process to one core (``os.sched_setaffinity(0, {cpu})``);
    - a ``SimulationDiverged`` leaves the controller in its last good state
      and ``out`` untouched: keep the last command or fall back.

    ``benches/realtime_latency.py`` measures the per-call distribution.

    Parameters
    ----------
    controller : Controller
    dt : float
        Control period, s.
    x0 : (n,) array_like, optional
        Initial reference/predictor state (default 0).
    divergence_bound : float
        A controller-state entry beyond this (or non-finite) raises
        ``SimulationDiverged`` (with ``t`` and ``step`` of the failed step);
        that step is undone, so the controller keeps its last good state and
        the next call goes on from there.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc")
    >>> ctrl = bomac.RealTimeController(case.controller, dt=1e-3)
    >>> v = ctrl.step([0.0, 0.0], [-0.1, -0.05])
    >>> v.shape
    (2,)
    >>> import numpy as np
    >>> x, r, out = np.zeros(2), np.array([-0.1, -0.05]), np.empty(2)
    >>> ctrl.step(x, r, out=out) is out
    True
    """

    controller: Controller

    def __new__(
        cls,
        controller: Controller,
        dt: float,
        x0: Any = None,
        divergence_bound: float = DIVERGENCE_BOUND,
    ) -> RealTimeController:
        if not isinstance(controller, Controller):
            raise invalid(
                "controller", f"must be a bomac controller, got {type(controller).__name__}"
            )
        n, _, _ = controller.sizes
        dt = as_positive("dt", dt)
        bound = as_positive("divergence_bound", divergence_bound)
        x0_arr = np.zeros(n) if x0 is None else as_vector("x0", x0, n)
        obj = cast(
            "RealTimeController", super().__new__(cls, controller._core(), dt, x0_arr, bound)
        )
        obj.controller = controller
        return obj
