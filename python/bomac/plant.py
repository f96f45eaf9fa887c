"""The true plant with its slow actuator: the linear plant (1) and what every
plant shares (actuator (2), limits, sensor noise, signal names and units)."""

from __future__ import annotations

import abc
import copy
import dataclasses
from typing import Any

import numpy as np

from . import _native
from ._checks import as_float64, as_matrix
from .actuator import Actuator
from .equality import content_hash, values_equal
from .errors import invalid
from .signals import Signals

__all__ = ["Plant", "ActuatedPlant"]


#: The loose actuator arguments every plant kind takes, as :class:`Actuator` names them.
ACTUATOR_FIELDS = tuple(f.name for f in dataclasses.fields(Actuator))


def actuator_of(m: int, options: dict[str, Any]) -> Actuator:
    """The :class:`Actuator` of a plant of ``m`` inputs from its loose
    arguments: a number M is M·I (the plants' convention; an Actuator's own
    number M is 1×1)."""
    M = as_float64("M", options.get("M"))
    if M.ndim == 0:
        M = float(M) * np.eye(m)
    return Actuator(**{**options, "M": M})


#: The signal arguments of the plants whose names, units and scales are the user's.
SIGNAL_PARTS = ("names", "units", "scale", "trim", "reference")
SIGNAL_ARGUMENTS = tuple(f"{kind}_{part}" for kind in ("output", "input") for part in SIGNAL_PARTS)


def arguments_in(scope: dict[str, Any], names: tuple[str, ...]) -> dict[str, Any]:
    """The arguments ``names`` of a constructor's ``locals()``: passed on by
    name, so the signature is not typed out again at every call."""
    return {k: scope[k] for k in names}


class ActuatedPlant(abc.ABC):
    """What every plant shares: the slow actuator u̇ = ε M (u − v) of (2) with
    optional limits, sensor noise, and the names, units and scales of its
    outputs and inputs. Subclasses set ``n``, ``m``, ``q`` and build the core.
    """

    n: int
    m: int
    q: int

    def _init_actuator(
        self,
        n: int,
        m: int,
        actuator: Any,
        loose: dict[str, Any],
        defaults: dict[str, Any] | None = None,
    ) -> None:
        """``self.actuator``: ``actuator`` (an :class:`Actuator`), or the one
        of the loose arguments that are not None (over ``defaults``), not
        both; checked by the core against n states and m inputs."""
        given = {k: v for k, v in loose.items() if v is not None}
        if actuator is None:
            # M and eps are required: absent, they are refused by name.
            actuator = actuator_of(m, {"M": None, "eps": None, **(defaults or {}), **given})
        elif not isinstance(actuator, Actuator):
            got = type(actuator).__name__
            raise invalid(
                "actuator",
                f"must be a bomac.Actuator, got {got}",
                kind="type",
                facts={"expected": "a bomac.Actuator", "got": got},
            )
        elif given:
            # Custom: the one argument that stands for a group of others.
            raise invalid(
                "actuator",
                f"is given with {', '.join(sorted(given))}: give the actuator or its "
                "loose arguments, not both",
            )
        self.actuator: Actuator = actuator
        self._noise_std = actuator._core.for_plant(n, m)
        self._noise_std.setflags(write=False)
        self._core_cache: Any = None

    @property
    def M(self) -> np.ndarray:
        """The actuator matrix (m×m)."""
        return self.actuator.M

    @property
    def eps(self) -> float:
        """The actuator time-scale ratio ε."""
        return self.actuator.eps

    @property
    def u_min(self) -> np.ndarray:
        """Position limits, lower (m,): -inf for none."""
        return self.actuator.u_min

    @property
    def u_max(self) -> np.ndarray:
        """Position limits, upper (m,): inf for none."""
        return self.actuator.u_max

    @property
    def u_rate(self) -> np.ndarray:
        """Rate limits (m,): inf for none."""
        return self.actuator.u_rate

    @property
    def noise_std(self) -> np.ndarray:
        """Sensor noise std per state (n,): 0 for none."""
        return self._noise_std

    @property
    def noise_seed(self) -> int:
        """Seed of the sensor noise."""
        return self.actuator.noise_seed

    def _init_signals(self, q: int, m: int, given: dict[str, Any]) -> None:
        """``outputs`` and ``inputs`` from the :data:`SIGNAL_ARGUMENTS` in ``given``."""

        def make(kind: str, size: int) -> Signals:
            return Signals.make(kind, size, *(given[f"{kind}_{p}"] for p in SIGNAL_PARTS))

        self.outputs = make("output", q)
        self.inputs = make("input", m)

    def _actuator_params(self) -> dict[str, Any]:
        o, i = self.outputs, self.inputs
        # noise_std per state, as the plant sees it
        return dict(
            **{**self.actuator.options(), "noise_std": self.noise_std},
            output_names=o.names,
            output_units=o.units,
            output_scale=o.scale,
            output_trim=o.trim,
            output_reference=o.reference,
            input_names=i.names,
            input_units=i.units,
            input_scale=i.scale,
            input_trim=i.trim,
            input_reference=i.reference,
        )

    @property
    def has_limits(self) -> bool:
        """Whether any position or rate limit is finite."""
        return bool(
            np.isfinite(self.u_min).any()
            or np.isfinite(self.u_max).any()
            or np.isfinite(self.u_rate).any()
        )

    @property
    def output_names(self) -> tuple[str, ...]:
        """Names of the tracked outputs."""
        return self.outputs.names

    @abc.abstractmethod
    def params(self) -> dict[str, Any]:
        """Constructor arguments, for :meth:`replace` and case files."""

    def replace(self, **changes: Any) -> Any:
        """A copy with some constructor arguments changed (``actuator`` too,
        or any of its fields by name).

        Examples
        --------
        >>> import numpy as np, bomac
        >>> p = bomac.Plant(A=-np.eye(1), B=np.eye(1), M=-1.0, eps=0.1)
        >>> p.replace(eps=0.05).eps
        0.05
        """
        params = self.params()
        unknown = set(changes) - set(params) - {"actuator"}
        if unknown:
            raise invalid(
                "plant", f"has no field(s) {sorted(unknown)}; fields are {sorted(params)}"
            )
        # The actuator's fields go to the actuator (so every option it has
        # comes along), as one argument; given with `actuator`, the
        # constructor refuses them.
        loose = {k: changes.pop(k) for k in ACTUATOR_FIELDS if k in changes}
        if "actuator" not in changes:
            changes["actuator"] = actuator_of(self.m, {**self.actuator.options(), **loose})
            loose = {}
        base = {k: v for k, v in params.items() if k not in ACTUATOR_FIELDS}
        new = type(self)(**{**base, **changes, **loose})
        if self.protection is not None and "protection" not in self.params():
            new = new.with_protection(self.protection)
        return new

    #: Limit protection between controller and actuator (None: none).
    protection: Any = None

    def with_protection(self, protection: Any) -> Any:
        """A copy with limit protection (a :class:`bomac.protection.Protection`,
        or None for none) between the controller and the actuator.

        Examples
        --------
        >>> import bomac
        >>> p = bomac.engine.EnginePlant()
        >>> p.with_protection(None).protection is None
        True
        """
        from .protection import Protection

        if protection is not None and not isinstance(protection, Protection):
            raise invalid(
                "protection",
                f"must be a bomac.protection.Protection, got {type(protection).__name__}",
            )
        new = copy.copy(self)
        new.protection = protection
        new._core_cache = None
        if protection is not None:
            new._core()  # resolves names and checks against the plant now
        return new

    def _core(self) -> Any:
        if self._core_cache is None:
            core = self._build_core()
            if self.protection is not None:
                core = self.protection.apply_to(self, core)
            self._core_cache = core
        return self._core_cache

    @abc.abstractmethod
    def _build_core(self) -> Any:
        """The Rust plant (``_native.PlantCore``) this plant stands for."""

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_core_cache"] = None
        return state

    def _contents(self) -> tuple[dict[str, Any], Any]:
        """What equality and the hash compare: the constructor arguments (the
        validated, read-only copies) and the limit protection."""
        return self.params(), self.protection

    def __eq__(self, other: object) -> bool:
        """Equal when of the same class with equal constructor arguments and
        protection, arrays by value (NaN-aware), functions (a
        :class:`~bomac.FunctionPlant`'s f and h) by identity
        (:mod:`bomac.equality`)."""
        if not isinstance(other, ActuatedPlant):
            return NotImplemented
        return type(self) is type(other) and values_equal(self._contents(), other._contents())

    def __hash__(self) -> int:
        # A plant is immutable (read-only validated arrays, replace() for a
        # changed copy): its hash is of its contents, consistent with ==.
        return content_hash((type(self).__qualname__, self._contents()))


class Plant(ActuatedPlant):
    """True plant ẋ = A x + B Λ (u + Ωᵀ x), y = C x, with slow actuator u̇ = ε M (u − v).

    Parameters
    ----------
    A : (n, n) array_like
        True state matrix.
    B : (n, m) array_like
        True input matrix.
    M : (m, m) array_like or float
        Hurwitz actuator matrix (scalar means scalar·I); required unless
        ``actuator`` is given.
    eps : float
        True actuator time-scale ratio ε > 0 (smaller is slower); required
        unless ``actuator`` is given.
    Omega : (n, m) array_like, optional
        Matched uncertainty Ω* (default 0).
    Lambda : (m, m) array_like or float, optional
        True input effectiveness Λ (default I).
    C : (q, n) array_like, optional
        Output matrix: the tracked outputs y = C x, one per command (default
        I, so y = x and q = n).
    u_min, u_max : (m,) array_like or float, optional
        Actuator position limits in the normalised units of u (default none,
        i.e. ∓inf). The plant sees u clipped to them and u stops at them.
        :func:`bomac.presets.actuator_limits` converts physical units.
    u_rate : (m,) array_like or float, optional
        Actuator rate limit ``|u̇| ≤ u_rate``, normalised units per second.
    noise_std : (n,) array_like or float, optional
        Standard deviation of zero-mean Gaussian sensor noise on the x the
        controller measures (drawn once per step, held over it; default none).
    noise_seed : int
        Seed of the sensor noise (default 0).
    output_names, output_units : sequence of str, optional
        Per tracked output (default ``y1…yq``, normalised units).
    output_scale : (q,) array_like, optional
        Physical value of one normalised unit of each output, > 0: physical
        value = trim + scale·y, error = scale·(y − r) (default 1).
    output_trim : (q,) array_like, optional
        Physical value of each output at the trim, y = 0 (default 0).
    output_reference : (q,) array_like, optional
        The value each output's percentages are of, > 0 (default the scale).
    input_names, input_units, input_scale, input_trim, input_reference
        The same for the actuator inputs (default ``u1…um``).
    actuator : Actuator, optional
        M, eps, the limits and the noise as one :class:`bomac.Actuator`,
        instead of the loose arguments (giving both is refused).
        ``plant.actuator`` is the plant's either way.

    Notes
    -----
    The true plant is only simulated, never inverted, so unlike the design
    model (see :func:`bomac.design`) its A need not be invertible nor its B of
    full column rank: a failed actuator channel is a legitimate true plant.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=-np.eye(3), B=np.ones((3, 2)), M=-20.0, eps=0.1,
    ...                     C=[[1.0, 0, 0], [0, 1.0, 0]])
    >>> plant.n, plant.m, plant.q, plant.output_names
    (3, 2, 2, ('y1', 'y2'))
    """

    def __init__(
        self,
        A: Any,
        B: Any,
        M: Any = None,
        eps: Any = None,
        Omega: Any = None,
        Lambda: Any = None,
        u_min: Any = None,
        u_max: Any = None,
        u_rate: Any = None,
        noise_std: Any = None,
        noise_seed: Any = None,
        C: Any = None,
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
        actuator: Actuator | None = None,
    ) -> None:
        A = as_matrix("A", A)
        n = A.shape[0]
        self.A = as_matrix("A", A, (n, n))
        self.B = as_matrix("B", B, (n, None))
        m = self.B.shape[1]
        self.Omega = np.zeros((n, m)) if Omega is None else as_matrix("Omega", Omega, (n, m))
        self.Lambda = (
            np.eye(m) if Lambda is None else as_matrix("Lambda", Lambda, (m, m), identity_size=m)
        )
        self.C = np.eye(n) if C is None else as_matrix("C", C, (None, n))
        if self.C.shape[0] == 0:
            raise invalid("C", "needs at least one row (one tracked output)")
        for arr in (self.Omega, self.Lambda, self.C):
            arr.setflags(write=False)
        self._init_actuator(
            n,
            m,
            actuator,
            arguments_in(locals(), ACTUATOR_FIELDS),
        )
        self._init_signals(
            self.C.shape[0],
            m,
            arguments_in(locals(), SIGNAL_ARGUMENTS),
        )

    @property
    def n(self) -> int:  # type: ignore[override]
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def m(self) -> int:  # type: ignore[override]
        """Number of actuator inputs."""
        return int(self.B.shape[1])

    @property
    def q(self) -> int:  # type: ignore[override]
        """Number of tracked outputs (rows of C)."""
        return int(self.C.shape[0])

    @classmethod
    def from_statespace(cls, sys: Any, M: Any, eps: Any, **kwargs: Any) -> Plant:
        """The plant of a ``control.StateSpace`` (A, B, C taken from it; D must be 0).

        Signal names come from the system's ``output_labels`` and
        ``input_labels`` unless given.

        Examples
        --------
        With the ``control`` extra installed (``tests/test_results.py`` runs this):

        >>> import control, numpy as np, bomac  # doctest: +SKIP
        >>> C = [[1.0, 1.0]]
        >>> sys = control.ss(-np.eye(2), np.eye(2), C, 0, outputs=["speed"])  # doctest: +SKIP
        >>> p = bomac.Plant.from_statespace(sys, M=-20.0, eps=0.1)  # doctest: +SKIP
        >>> p.q, p.output_names  # doctest: +SKIP
        (1, ('speed',))
        """
        from .interop import statespace_matrices

        A, B, C, out_labels, in_labels = statespace_matrices(sys)
        kwargs.setdefault("output_names", out_labels)
        kwargs.setdefault("input_names", in_labels)
        return cls(A=A, B=B, M=M, eps=eps, C=C, **kwargs)

    def params(self) -> dict[str, Any]:
        """Constructor arguments, for :meth:`replace` and case files."""
        return dict(
            A=self.A,
            B=self.B,
            Omega=self.Omega,
            Lambda=self.Lambda,
            C=self.C,
            **self._actuator_params(),
        )

    def _build_core(self) -> _native.PlantCore:
        C = None if self.q == self.n and np.array_equal(self.C, np.eye(self.n)) else self.C
        return _native.PlantCore(self.A, self.B, self.actuator._core, self.Omega, self.Lambda, c=C)

    def __repr__(self) -> str:
        omega = "" if not np.any(self.Omega) else ", Omega≠0"
        lim = ", limits" if self.has_limits else ""
        return (
            f"Plant(n={self.n}, m={self.m}, q={self.q}, eps={self.eps}{omega}{lim}, "
            f"outputs={list(self.outputs.names)})"
        )
