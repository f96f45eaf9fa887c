"""The true plant with its slow actuator."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .validation import as_matrix, as_positive, require_hurwitz

__all__ = ["Plant"]


class Plant:
    """True plant ẋ = A x + B Λ (u + Ωᵀ x) with slow actuator u̇ = ε M (u − v).

    Parameters
    ----------
    A : (n, n) array_like
        True state matrix.
    B : (n, m) array_like
        True input matrix.
    M : (m, m) array_like or float
        Hurwitz actuator matrix (scalar means scalar·I).
    eps : float
        True actuator time-scale ratio ε > 0 (smaller is slower).
    Omega : (n, m) array_like, optional
        Matched uncertainty Ω* (default 0).
    Lambda : (m, m) array_like or float, optional
        True input effectiveness Λ (default I).

    Notes
    -----
    The true plant is only simulated, never inverted, so unlike the design
    model (see :func:`bomac.design`) its A need not be invertible nor its B of
    full column rank: a failed actuator channel is a legitimate true plant.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1)
    >>> plant.n, plant.m
    (2, 2)
    """

    def __init__(self, A: Any, B: Any, M: Any, eps: Any, Omega: Any = None,
                 Lambda: Any = None) -> None:
        A = as_matrix("A", A)
        n = A.shape[0]
        self.A = as_matrix("A", A, (n, n))
        self.B = as_matrix("B", B, (n, None))
        m = self.B.shape[1]
        self.M = as_matrix("M", M, (m, m), identity_size=m)
        require_hurwitz("M", self.M)
        self.eps = as_positive("eps", eps)
        self.Omega = np.zeros((n, m)) if Omega is None else as_matrix("Omega", Omega, (n, m))
        self.Lambda = (np.eye(m) if Lambda is None
                       else as_matrix("Lambda", Lambda, (m, m), identity_size=m))
        self._core_cache: _core.PlantCore | None = None

    @property
    def n(self) -> int:
        """Number of states."""
        return int(self.A.shape[0])

    @property
    def m(self) -> int:
        """Number of actuator inputs."""
        return int(self.B.shape[1])

    def params(self) -> dict[str, Any]:
        """Constructor arguments, for :meth:`replace` and case files."""
        return dict(A=self.A, B=self.B, M=self.M, eps=self.eps, Omega=self.Omega,
                    Lambda=self.Lambda)

    def replace(self, **changes: Any) -> "Plant":
        """A copy with some constructor arguments changed.

        Examples
        --------
        >>> import numpy as np, bomac
        >>> p = bomac.Plant(A=-np.eye(1), B=np.eye(1), M=-1.0, eps=0.1)
        >>> p.replace(eps=0.05).eps
        0.05
        """
        unknown = set(changes) - set(self.params())
        if unknown:
            from .errors import invalid
            raise invalid("plant", f"has no field(s) {sorted(unknown)}; "
                                   f"fields are {sorted(self.params())}")
        return Plant(**{**self.params(), **changes})

    def _core(self) -> _core.PlantCore:
        if self._core_cache is None:
            self._core_cache = _core.PlantCore(self.A, self.B, self.M, self.eps, self.Omega,
                                               self.Lambda)
        return self._core_cache

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_core_cache"] = None
        return state

    def __repr__(self) -> str:
        return f"Plant(n={self.n}, m={self.m}, eps={self.eps})"
