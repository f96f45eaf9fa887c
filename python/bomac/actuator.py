"""The slow actuator (2) of every plant kind, as one value: M, ε, limits and
sensor noise (:class:`Actuator`).

The core checks it (``rust/src/python/actuator.rs``, ``ActuatorCore``) when
it is built; Python converts the arguments to numbers and arrays and checks
only what the core cannot see (M Hurwitz). A new option is a field here, its
parse in ``actuator.rs`` and a field of ``ActuatorParams`` in
``rust/src/plant/mod.rs`` (docs/development.md, "An actuator option").
"""

from __future__ import annotations

import dataclasses
import numbers
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _native
from ._checks import as_float64, require_hurwitz
from .equality import content_hash, values_equal

__all__ = ["Actuator"]


def _for_core(name: str, value: Any) -> Any:
    """A value as the core reads it: None and numbers (and what is not
    numeric, for the core to refuse by name) as they are, anything else a
    float64 array (its values unchecked: the core checks them)."""
    if value is None or isinstance(value, (numbers.Number, np.generic, str, bytes)):
        return value
    return as_float64(name, value)


@dataclasses.dataclass(frozen=True, eq=False, init=False, repr=False)
class Actuator:
    """The slow actuator u̇ = ε M (u − v) of (2), its limits and the sensor noise.

    A value: equal to another with the same values (arrays by value, NaN-aware,
    :mod:`bomac.equality`), hashable, its arrays read-only. Every plant kind
    takes one (``actuator=``) or builds one from the same loose arguments
    (``bomac.Plant(A, B, M=..., eps=..., u_min=...)``); ``plant.actuator`` is it.
    Bad input fails here, when it is built.

    Parameters
    ----------
    M : (m, m) array_like or float
        Hurwitz actuator matrix; a number is a 1×1 M (one input). The plants'
        loose ``M`` also takes a number for number·I of their m inputs.
    eps : float
        Actuator time-scale ratio ε > 0 (smaller is slower).
    u_min, u_max : (m,) array_like or float, optional
        Position limits in the normalised units of u, u_min < u_max per input
        (default none, i.e. ∓inf); a number is the same on every input.
    u_rate : (m,) array_like or float, optional
        Rate limit ``|u̇| ≤ u_rate`` > 0, normalised units per second (default
        none, inf).
    noise_std : (n,) array_like or float, optional
        Standard deviation, finite and ≥ 0, of zero-mean Gaussian sensor noise
        on the x the controller measures: one per state of the plant, or a
        number for every state (default 0, no noise).
    noise_seed : int
        Seed of the sensor noise, in [0, 2⁶⁴ − 1].

    Examples
    --------
    >>> import numpy as np, bomac
    >>> act = bomac.Actuator(M=-20.0 * np.eye(2), eps=0.1, u_rate=[1.0, 2.0])
    >>> act.m, act.u_rate, act.u_min
    (2, array([1., 2.]), array([-inf, -inf]))
    >>> plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), actuator=act)
    >>> plant.actuator == act, plant == bomac.Plant(
    ...     A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1, u_rate=[1.0, 2.0])
    (True, True)
    >>> act.replace(eps=0.05).eps
    0.05
    >>> bomac.Actuator(M=-1.0, eps=0.1, u_min=1.0, u_max=0.0)
    Traceback (most recent call last):
    ...
    bomac._core.InvalidInputError: u_min: channel 0: u_min = 1 must be < u_max = 0
    """

    M: np.ndarray
    eps: float
    u_min: np.ndarray
    u_max: np.ndarray
    u_rate: np.ndarray
    noise_std: Any
    noise_seed: int
    if TYPE_CHECKING:  # not a field: equality and pickling are of the fields
        #: The checked core, built once.
        _core: _native.ActuatorCore

    def __init__(
        self,
        M: Any,
        eps: Any,
        u_min: Any = None,
        u_max: Any = None,
        u_rate: Any = None,
        noise_std: Any = None,
        noise_seed: Any = 0,
    ) -> None:
        given = dict(u_min=u_min, u_max=u_max, u_rate=u_rate, noise_std=noise_std)
        options = {k: _for_core(k, v) for k, v in given.items()}
        matrix = as_float64("M", M)
        core = _native.ActuatorCore(
            matrix.reshape(1, 1) if matrix.ndim == 0 else matrix,
            _for_core("eps", eps),
            noise_seed=noise_seed,
            **options,
        )
        values = dict(core.options)
        if values["M"].size:
            require_hurwitz("M", values["M"])  # the one check the core leaves to NumPy
        for name, value in values.items():
            if isinstance(value, np.ndarray):
                value.setflags(write=False)
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_core", core)

    @property
    def m(self) -> int:
        """Number of inputs."""
        return int(self.M.shape[0])

    def options(self) -> dict[str, Any]:
        """Every field by name (M, eps and the options), as the constructor takes them."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def replace(self, **changes: Any) -> Actuator:
        """A copy with some fields changed (checked again)."""
        return Actuator(**{**self.options(), **changes})

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Actuator):
            return NotImplemented
        return values_equal(self.options(), other.options())

    def __hash__(self) -> int:
        return content_hash(("Actuator", self.options()))

    def __reduce__(self) -> tuple[type[Actuator], tuple[Any, ...]]:
        # Rebuilt (and checked) from its fields: the core does not pickle.
        return Actuator, tuple(self.options().values())

    def __repr__(self) -> str:
        parts = [f"m={self.m}", f"eps={self.eps}"]
        defaults = dict(u_min=-np.inf, u_max=np.inf, u_rate=np.inf, noise_std=0.0, noise_seed=0)
        for name, default in defaults.items():
            value = getattr(self, name)
            if not np.all(np.asarray(value) == default):
                shown = value.tolist() if isinstance(value, np.ndarray) else value
                parts.append(f"{name}={shown}")
        return f"Actuator({', '.join(parts)})"
