"""Nonlinear plants: a user's ẋ = f(t, x, u) in Python behind the slow
actuator (2), and linearisation of any plant for :func:`bomac.design`."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import _native
from ._checks import as_int, as_positive, as_vector
from .errors import InvalidInputError, invalid
from .plant import ACTUATOR_FIELDS, SIGNAL_ARGUMENTS, ActuatedPlant, Plant, arguments_in

__all__ = ["FunctionPlant", "Linearization", "linearize"]


#: The most states, inputs or outputs a FunctionPlant may have: far above
#: any plant a Python callback can drive, and small enough that a mistyped
#: size is named here rather than failing inside NumPy.
MAX_SIZE = 10_000


def _as_size(name: str, value: Any) -> int:
    return as_int(name, value, minimum=1, maximum=MAX_SIZE)


def returned(which: str, value: Any, size: int) -> np.ndarray:
    """What ``f`` or ``h`` returned, checked as the Rust loop checks it: a 1-D
    array of a real numeric dtype, or a list or tuple of real numbers, of
    ``size`` values, as a float array (finite or not: the caller judges).

    Bytes, strings, complex, object and masked arrays and other shapes are
    refused with an :class:`~bomac.InvalidInputError` naming ``which``.

    Examples
    --------
    >>> returned("f", [1, 2.5], 2).tolist()
    [1.0, 2.5]
    >>> try:
    ...     returned("f", b"ab", 2)
    ... except ValueError as exc:
    ...     print(exc)
    f: must return a 1-D float array (or a list) of 2 real numbers, got bytes
    """

    def refuse(what: str) -> InvalidInputError:
        return invalid(
            which, f"must return a 1-D float array (or a list) of {size} real numbers, got {what}"
        )

    if isinstance(value, np.ma.MaskedArray):
        raise refuse("a masked array (its mask would be ignored)")
    if isinstance(value, np.ndarray):
        arr, what = value, "an array"
    elif isinstance(value, (list, tuple)):
        try:
            arr, what = np.asarray(value), "a sequence"
        except (ValueError, TypeError):
            raise refuse(f"a {type(value).__name__} numpy cannot read as an array") from None
    else:
        raise refuse(type(value).__name__)
    if arr.dtype.kind not in "fiu":
        raise refuse(f"{what} of dtype {arr.dtype}")
    if arr.shape != (size,):
        raise refuse(f"{what} of shape {arr.shape}")
    return arr.astype(float)


class FunctionPlant(ActuatedPlant):
    """A plant ẋ = f(t, x, u), y = h(x, u) given as Python functions.

    The RK4 loop stays in Rust and calls ``f`` (NumPy arrays in, a NumPy
    array or sequence out) four times per step, taking the GIL only for the
    call; the slow actuator (2), its limits and the sensor noise are those of
    :class:`Plant`. An exception raised in ``f`` or ``h`` (KeyboardInterrupt
    and SystemExit included) stops the run, its step included, and surfaces
    as itself, with a note of the time it was raised at (and, in a sweep, of
    the case); it belongs to that run alone, so another run of the same
    plant, in this thread or another, never sees it. ``f`` and ``h`` must
    return a 1-D array of a real dtype (or a list or tuple of real numbers)
    of n and q values: anything else (bytes, complex, object or masked
    arrays, other shapes) stops the run with an ``InvalidInputError`` naming
    ``f`` or ``h``, and a non-finite value stops it as a divergence
    (``SimulationDiverged`` in :func:`simulate`, a diverged case in a sweep).

    Parameters
    ----------
    f : callable
        ``f(t, x, u) -> xdot`` with t in s, x (n,), u (m,) the actuator output
        after its limits (plus the disturbance), all in normalised units.
    n, m : int
        Numbers of states and inputs.
    M, eps
        The slow actuator, as in :class:`Plant`.
    h : callable, optional
        ``h(x, u) -> y`` (q values); default y = x.
    q : int, optional
        Number of tracked outputs (required with ``h``; default n).
    u_min, u_max, u_rate, noise_std, noise_seed
        As in :class:`Plant`.
    output_names, output_units, output_scale, output_trim, output_reference
        As in :class:`Plant`: physical value = trim + scale·y.
    input_names, input_units, input_scale, input_trim, input_reference
        As in :class:`Plant`.
    actuator : Actuator, optional
        The actuator as one :class:`bomac.Actuator` instead of M, eps, …, as
        in :class:`Plant`.

    Notes
    -----
    Each call crosses into Python and builds two small arrays, so a step
    costs a few microseconds (see the README's speed table) instead of
    ~0.15 µs for the Rust linear plant: write the model in NumPy-free scalar
    code if speed matters, or linearise it (:func:`linearize`) for design.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.FunctionPlant(lambda t, x, u: -x + u, n=1, m=1, M=-20.0, eps=0.1)
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> res = bomac.simulate(plant, ctrl, np.ones((101, 1)), dt=0.01)
    >>> round(float(res.y[-1, 0]), 3)   # on its way to 1 through the slow actuator
    0.7
    """

    def __init__(
        self,
        f: Callable[..., Any],
        n: int,
        m: int,
        M: Any = None,
        eps: Any = None,
        h: Callable[..., Any] | None = None,
        q: int | None = None,
        u_min: Any = None,
        u_max: Any = None,
        u_rate: Any = None,
        noise_std: Any = None,
        noise_seed: Any = None,
        output_names: Any = None,
        output_units: Any = None,
        output_scale: Any = None,
        input_names: Any = None,
        input_units: Any = None,
        input_scale: Any = None,
        output_trim: Any = None,
        input_trim: Any = None,
        output_reference: Any = None,
        input_reference: Any = None,
        actuator: Any = None,
    ) -> None:
        if not callable(f):
            raise invalid("f", f"must be callable f(t, x, u), got {type(f).__name__}")
        if h is not None and not callable(h):
            raise invalid("h", f"must be callable h(x, u) or None, got {type(h).__name__}")
        self.f, self.h = f, h
        self._n, self._m = _as_size("n", n), _as_size("m", m)
        if q is None:
            if h is not None:
                raise invalid("q", "is required with h (the number of outputs h returns)")
            q = self._n
        self._q = _as_size("q", q)
        if h is None and self._q != self._n:
            raise invalid("q", f"must equal n = {self._n} without h (then y = x), got {q}")
        self._init_actuator(
            self._n,
            self._m,
            actuator,
            arguments_in(locals(), ACTUATOR_FIELDS),
        )
        self._init_signals(
            self._q,
            self._m,
            arguments_in(locals(), SIGNAL_ARGUMENTS),
        )

    @property
    def n(self) -> int:  # type: ignore[override]
        return self._n

    @property
    def m(self) -> int:  # type: ignore[override]
        return self._m

    @property
    def q(self) -> int:  # type: ignore[override]
        return self._q

    def params(self) -> dict[str, Any]:
        """Constructor arguments, for :meth:`replace`."""
        return dict(f=self.f, h=self.h, n=self._n, m=self._m, q=self._q, **self._actuator_params())

    def _build_core(self) -> Any:
        return _native.PlantCore.function(
            self.f, self.h, self._n, self._m, self._q, self.actuator._core
        )

    def derivative(self, t: float, x: Any, u: Any) -> np.ndarray:
        """f(t, x, u) as an array (for :func:`linearize`), checked as a run checks it."""
        return returned("f", self.f(t, np.asarray(x, float), np.asarray(u, float)), self._n)

    def output(self, x: Any, u: Any) -> np.ndarray:
        """h(x, u) as an array (x itself without h), checked as a run checks it."""
        x = np.asarray(x, float)
        if self.h is None:
            return x.copy()
        return returned("h", self.h(x, np.asarray(u, float)), self._q)

    def __repr__(self) -> str:
        name = getattr(self.f, "__qualname__", type(self.f).__name__)
        return (
            f"FunctionPlant({name}, n={self._n}, m={self._m}, q={self._q}, eps={self.eps}, "
            f"outputs={list(self.outputs.names)})"
        )


@dataclass(frozen=True)
class Linearization:
    """ẋ ≈ A δx + B δu, y ≈ C δx + D δu about (x0, u0); also unpacks as (A, B, C, D)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    x0: np.ndarray
    u0: np.ndarray

    def __iter__(self):
        return iter((self.A, self.B, self.C, self.D))


def linearize(
    plant: Any, x0: Any = None, u0: Any = None, *, t: float = 0.0, step: float | None = None
) -> Linearization:
    """A, B, C, D of a plant about (x0, u0) by central differences.

    Parameters
    ----------
    plant : Plant, FunctionPlant, EnginePlant or any object with ``n``, ``m``,
        ``derivative(t, x, u)`` and ``output(x, u)``
        For a :class:`Plant` the exact matrices are returned. For an
        :class:`~bomac.engine.EnginePlant` at its trim (x0 and u0 omitted or
        zero) the core differentiates with the gas path re-solved at every
        perturbation; elsewhere its :meth:`~bomac.engine.EnginePlant.derivative`
        is differentiated here.
    x0, u0 : array_like, optional
        The operating point (default 0, i.e. trim in normalised units).
    t : float
        Time at which f is evaluated.
    step : float, optional
        Relative perturbation; each entry j is moved by ``±step·max(1, |x0_j|)``.
        Central differences have error O(step²)·f''' and round-off
        O(eps_mach/step), balanced near 1e-5…1e-6 for smooth models: default
        1e-6, and for the engine the 1e-4 of its own linearisation (its gas
        path is solved to a tolerance, not to round-off).

    Returns
    -------
    Linearization
        Unpacks as ``A, B, C, D``; :func:`bomac.design` takes A and B.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> f = lambda t, x, u: np.array([-x[0] ** 3 - x[0] + u[0]])
    >>> lin = bomac.linearize(bomac.FunctionPlant(f, n=1, m=1, M=-1.0, eps=1.0), [1.0], [2.0])
    >>> np.round(lin.A, 6).tolist(), np.round(lin.B, 6).tolist()
    ([[-4.0]], [[1.0]])
    """
    if isinstance(plant, Plant):
        return _linear_exact(plant)
    engine = hasattr(plant, "linearization")
    if engine:
        at_steady = _engine_steady_point(plant, x0, u0)
        if at_steady is not None:
            # The engine at a steady state: differences taken in Rust with the
            # gas path re-solved at every perturbation.
            x0a, u0a = at_steady
            delta = ENGINE_STEP if step is None else step
            A, B = plant.linearization(delta, u0=None if not np.any(u0a) else u0a)
            q, m = plant.q, plant.m
            return Linearization(A, B, np.eye(q, plant.n), np.zeros((q, m)), x0a, u0a)
    if step is None:
        step = ENGINE_STEP if engine else DEFAULT_STEP
    for attr in ("n", "m", "derivative", "output"):
        if not hasattr(plant, attr):
            raise invalid(
                "plant",
                f"must have n, m, derivative(t, x, u) and output(x, u); "
                f"{type(plant).__name__} has no {attr}",
            )
    n, m = int(plant.n), int(plant.m)
    x0a = np.zeros(n) if x0 is None else as_vector("x0", x0, n)
    u0a = np.zeros(m) if u0 is None else as_vector("u0", u0, m)
    step = as_positive("step", step)
    q = int(getattr(plant, "q", n))

    def call(which: str, size: int, fn: Callable[[], Any]) -> np.ndarray:
        try:
            return returned(which, fn(), size)
        except Exception as exc:
            if not isinstance(exc, InvalidInputError) and hasattr(exc, "add_note"):
                exc.add_note(
                    f"raised by the plant's function {which} at t = {t:.6f} s, linearising"
                )
            raise

    f = lambda x, u: call("f", n, lambda: plant.derivative(t, x, u))  # noqa: E731
    h = lambda x, u: call("h", q, lambda: plant.output(x, u))  # noqa: E731
    A, C = _jacobians(f, h, x0a, u0a, step, wrt="x")
    B, D = _jacobians(f, h, x0a, u0a, step, wrt="u")
    for name, jac in (("A", A), ("B", B), ("C", C), ("D", D)):
        bad = np.argwhere(~np.isfinite(jac))
        if bad.size:
            i, j = bad[0]
            raise invalid(
                "plant",
                f"the Jacobian {name}[{i}, {j}] = {jac[i, j]} is not finite: "
                f"{'f' if name in 'AB' else 'h'} is not finite near x0 = {x0a.tolist()}, "
                f"u0 = {u0a.tolist()} (step {step})",
            )
    return Linearization(A, B, C, D, x0a, u0a)


#: Default relative step of :func:`linearize`'s central differences.
DEFAULT_STEP = 1e-6

#: The engine's: the normalised perturbation of its own linearisation in the core.
ENGINE_STEP = 1e-4


#: How close (normalised) x0 must be to the engine's steady state at u0 for
#: :func:`linearize` to linearise there, at the steady state.
STEADY_TOL = 1e-6


def _engine_steady_point(plant: Any, x0: Any, u0: Any) -> tuple[np.ndarray, np.ndarray] | None:
    """(x0, u0) if it is a steady state of the engine (the trim, or x0 within
    :data:`STEADY_TOL` of what the engine holds at u0), else None."""
    n, m = int(plant.n), int(plant.m)
    x0a = np.zeros(n) if x0 is None else as_vector("x0", x0, n)
    u0a = np.zeros(m) if u0 is None else as_vector("u0", u0, m)
    if not np.any(u0a):
        return (x0a, u0a) if not np.any(x0a) else None
    try:
        held = plant.steady_state(u0a)
    except ValueError:  # no steady state at u0
        return None
    return (x0a, u0a) if np.max(np.abs(held - x0a)) <= STEADY_TOL else None


def _jacobians(
    f: Callable[..., np.ndarray],
    h: Callable[..., np.ndarray],
    x0: np.ndarray,
    u0: np.ndarray,
    step: float,
    wrt: str,
) -> tuple[np.ndarray, np.ndarray]:
    """∂f/∂v and ∂h/∂v for v = x or u, one central difference per column."""
    base = x0 if wrt == "x" else u0
    cols_f, cols_h = [], []
    for j in range(base.size):
        dv = step * max(1.0, abs(base[j]))
        hi, lo = base.copy(), base.copy()
        hi[j] += dv
        lo[j] -= dv
        args_hi = (hi, u0) if wrt == "x" else (x0, hi)
        args_lo = (lo, u0) if wrt == "x" else (x0, lo)
        cols_f.append((f(*args_hi) - f(*args_lo)) / (2 * dv))
        cols_h.append((h(*args_hi) - h(*args_lo)) / (2 * dv))
    return np.column_stack(cols_f), np.column_stack(cols_h)


def _linear_exact(plant: Plant) -> Linearization:
    """A linear plant is its own linearisation: A + BΛΩᵀ, BΛ, C, 0."""
    BL = plant.B @ plant.Lambda
    return Linearization(
        plant.A + BL @ plant.Omega.T,
        BL,
        np.array(plant.C),
        np.zeros((plant.q, plant.m)),
        np.zeros(plant.n),
        np.zeros(plant.m),
    )
