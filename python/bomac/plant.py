"""The true plant with its slow actuator."""

from __future__ import annotations

from typing import Any

import numpy as np

from . import _core
from .errors import invalid
from .validation import as_array, as_matrix, as_positive, require_hurwitz

__all__ = ["Plant"]


def _per_channel(name: str, value: Any, size: int, default: float) -> np.ndarray:
    """A per-channel vector; a scalar broadcasts, None means ``default``."""
    if value is None:
        return np.full(size, default)
    arr = as_array(name, value, allow_inf=True)
    if arr.ndim == 0:
        return np.full(size, float(arr))
    if arr.shape != (size,):
        raise invalid(name, f"expected a scalar or {size} values, got shape {arr.shape}")
    return arr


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
    u_min, u_max : (m,) array_like or float, optional
        Actuator position limits in the normalised units of u (default none,
        i.e. ∓inf). The plant sees u clipped to them and u stops at them.
        :func:`bomac.presets.actuator_limits` converts physical units.
    u_rate : (m,) array_like or float, optional
        Actuator rate limit |u̇| ≤ u_rate, normalised units per second.
    noise_std : (n,) array_like or float, optional
        Standard deviation of zero-mean Gaussian sensor noise on the x the
        controller measures (drawn once per step, held over it; default none).
    noise_seed : int
        Seed of the sensor noise.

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
                 Lambda: Any = None, u_min: Any = None, u_max: Any = None,
                 u_rate: Any = None, noise_std: Any = None, noise_seed: int = 0) -> None:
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
        self.u_min = _per_channel("u_min", u_min, m, -np.inf)
        self.u_max = _per_channel("u_max", u_max, m, np.inf)
        self.u_rate = _per_channel("u_rate", u_rate, m, np.inf)
        bad = np.flatnonzero(~(self.u_min < self.u_max))
        if bad.size:
            raise invalid("u_min", f"must be < u_max in every channel (channel {bad[0]}: "
                                   f"{self.u_min[bad[0]]} >= {self.u_max[bad[0]]})")
        if np.any(self.u_rate <= 0):
            raise invalid("u_rate", f"must be > 0, got {self.u_rate}")
        self.noise_std = _per_channel("noise_std", noise_std, n, 0.0)
        if not np.all(np.isfinite(self.noise_std)) or np.any(self.noise_std < 0):
            raise invalid("noise_std", f"must be finite and >= 0, got {self.noise_std}")
        if isinstance(noise_seed, bool) or not isinstance(noise_seed, (int, np.integer)) \
                or not 0 <= int(noise_seed) < 2**64:
            raise invalid("noise_seed", f"must be an integer in [0, 2**64), got {noise_seed!r}")
        self.noise_seed = int(noise_seed)
        for arr in (self.Omega, self.Lambda, self.u_min, self.u_max, self.u_rate, self.noise_std):
            arr.setflags(write=False)  # validated once, then built lazily: keep it as checked
        self._core_cache: _core.PlantCore | None = None

    @property
    def has_limits(self) -> bool:
        """Whether any position or rate limit is finite."""
        return bool(np.isfinite(self.u_min).any() or np.isfinite(self.u_max).any()
                    or np.isfinite(self.u_rate).any())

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
                    Lambda=self.Lambda, u_min=self.u_min, u_max=self.u_max, u_rate=self.u_rate,
                    noise_std=self.noise_std, noise_seed=self.noise_seed)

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
            raise invalid("plant", f"has no field(s) {sorted(unknown)}; "
                                   f"fields are {sorted(self.params())}")
        return Plant(**{**self.params(), **changes})

    def _core(self) -> _core.PlantCore:
        if self._core_cache is None:
            lim = self.has_limits
            noise = self.noise_std if np.any(self.noise_std > 0) else None
            self._core_cache = _core.PlantCore(
                self.A, self.B, self.M, self.eps, self.Omega, self.Lambda,
                self.u_min if lim else None, self.u_max if lim else None,
                self.u_rate if lim else None, noise, self.noise_seed)
        return self._core_cache

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_core_cache"] = None
        return state

    def __repr__(self) -> str:
        return f"Plant(n={self.n}, m={self.m}, eps={self.eps})"
