"""Type stubs of the Rust extension ``bomac._core`` (hand-written).

Use the Python API (``bomac.simulate``, ``bomac.Plant``, …): it validates input
and builds these objects. The functions here expect float64 arrays of
consistent shapes; they check shapes and values again and raise
``InvalidInputError`` rather than panic.
"""

from collections.abc import Mapping
from typing import Any, final

import numpy as np
from numpy.typing import NDArray
from typing_extensions import disjoint_base

__all__ = [
    "InvalidInputError",
    "SimulationDiverged",
    "Cancelled",
    "CancelToken",
    "ActuatorCore",
    "PlantCore",
    "LawCore",
    "ClosedLoopCore",
    "RealTimeCore",
    "simulate",
    "sweep",
    "engine_a8_schedule",
    "engine_trim",
    "engine_linearize",
    "engine_derivative",
    "__version__",
    "DEFAULT_DIVERGENCE_BOUND",
    "MAX_THREADS",
    "INDEX_NAMES",
    "RECORDED_FIELDS",
    "HOLDS",
    "ERROR_SIGNALS",
    "MAX_LANE_WIDTH",
    "HOLD_TOL",
    "STEADY_WINDOW_S",
    "simd_kernel",
    "lane_width",
    "check_hold",
    "check_error_signal",
    "isa",
    "total_ratios",
]

__version__: str
#: Default bound on |state| beyond which a run counts as diverged.
DEFAULT_DIVERGENCE_BOUND: float
#: Upper bound on the worker threads of a sweep.
MAX_THREADS: int
#: The indices a sweep returns per case and output (``bomac.metrics.INDEX_NAMES``).
INDEX_NAMES: tuple[str, ...]
#: The arrays a simulate returns, in their order.
RECORDED_FIELDS: tuple[str, ...]
HOLDS: tuple[str, ...]
ERROR_SIGNALS: tuple[str, ...]
#: The most cases a sweep's lane group holds, of any kernel build (AVX-512's 8).
MAX_LANE_WIDTH: int
HOLD_TOL: float
STEADY_WINDOW_S: float

class InvalidInputError(ValueError):
    """An argument has the wrong shape, type or value; the message names it."""

    name: str | None
    kind: str
    facts: dict[str, Any]
    def __init__(
        self,
        message: str,
        *,
        name: str | None = None,
        kind: str = "custom",
        facts: Mapping[str, Any] | None = None,
    ) -> None: ...
    def __reduce__(self) -> tuple[type[InvalidInputError], tuple[str], dict[str, Any]]: ...

class SimulationDiverged(RuntimeError):
    """A run became non-finite or left the divergence bound."""

    t: float
    step: int
    result: Any

class Cancelled(Exception):
    """A run stopped early because a CancelToken it was given was cancelled."""

    t: float | None
    step: int | None

@final
class CancelToken:
    """A flag any thread can raise to stop the runs it was given to."""

    def __new__(cls) -> CancelToken: ...
    def cancel(self) -> None: ...
    @property
    def cancelled(self) -> bool: ...
    def __reduce__(self) -> tuple[type[CancelToken], tuple[()]]: ...

# pyo3 classes are final unless declared `subclass`; those are disjoint bases
# (their instances have no __dict__ to share a layout with another base).
@final
class ActuatorCore:
    # The options by name (u_min, u_max, u_rate, noise_std, noise_seed; None:
    # the default), so a new option needs no new signature; an unknown name
    # is refused (kind "choice"). pyo3 builds in __new__ (stubtest checks it).
    def __new__(cls, M: NDArray[np.float64], eps: float, **options: Any) -> ActuatorCore: ...
    @property
    def m(self) -> int: ...
    @property
    def options(self) -> dict[str, Any]: ...
    def for_plant(self, n: int, m: int) -> NDArray[np.float64]: ...

@final
class PlantCore:
    def __new__(
        cls,
        a: NDArray[np.float64],
        b: NDArray[np.float64],
        actuator: ActuatorCore,
        omega: NDArray[np.float64] | None = None,
        lambda_: NDArray[np.float64] | None = None,
        c: NDArray[np.float64] | None = None,
    ) -> PlantCore: ...
    @staticmethod
    def function(
        f: Any,
        h: Any,
        n: int,
        m: int,
        q: int,
        actuator: ActuatorCore,
    ) -> PlantCore: ...
    @staticmethod
    def engine(
        mach: float,
        altitude_m: float,
        health: tuple[float, float, float, float],
        n_f: float | None,
        w_f: float | None,
        a8: float,
        actuator: ActuatorCore,
        flag_limits: bool = False,
    ) -> PlantCore: ...
    def with_protection(
        self,
        regulators: list[tuple[str, int, int, float, bool, float, str]],
        schedules: list[
            tuple[str, int, int, int | None, list[float], list[float], float, float, str]
        ],
        hedge: bool,
    ) -> PlantCore: ...
    @property
    def limiter_names(self) -> list[str]: ...
    @property
    def sizes(self) -> tuple[int, int, int, int]: ...

@final
class LawCore:
    @staticmethod
    def adaptive(
        kind: str,
        *,
        am: NDArray[np.float64],
        bm: NDArray[np.float64],
        a_c: NDArray[np.float64],
        b_c: NDArray[np.float64],
        eps_c: float,
        k_x: NDArray[np.float64],
        k_r: NDArray[np.float64],
        p: NDArray[np.float64],
        u: NDArray[np.float64],
        gamma_x: NDArray[np.float64],
        gamma_r: NDArray[np.float64],
        gamma_omega: NDArray[np.float64],
        gamma_lambda: NDArray[np.float64],
        gamma: float,
        kappa: float,
        lambda_hat0: NDArray[np.float64],
        theta_max: float | None = None,
        lambda_bounds: tuple[float, ...] | list[float] | None = None,
    ) -> LawCore: ...
    @staticmethod
    def state_space(
        a_c: NDArray[np.float64],
        b_c: NDArray[np.float64],
        c_c: NDArray[np.float64],
        d_c: NDArray[np.float64],
        am: NDArray[np.float64],
        bm: NDArray[np.float64],
    ) -> LawCore: ...
    @property
    def sizes(self) -> tuple[int, int, int]: ...
    def with_scalars(
        self, *, gamma: float | None = None, kappa: float | None = None
    ) -> LawCore: ...

def simulate(
    plant: PlantCore,
    law: LawCore,
    r: NDArray[np.float64],
    x0: NDArray[np.float64],
    dt: float,
    hold: str = "linear",
    record_every: int = 1,
    divergence_bound: float = ...,
    d: NDArray[np.float64] | None = None,
    cancel: list[CancelToken] | None = None,
) -> tuple[dict[str, NDArray[Any]], tuple[int, float, str] | None]: ...

# A (cases, outputs) array per name of INDEX_NAMES, "diverged" and "diverged_t";
# percentages of `reference` (None: of `scale`), the steady state over the last
# `steady_window` s of each hold of r (found to `tol`).
def sweep(
    cases: list[tuple[PlantCore, LawCore]],
    r: NDArray[np.float64],
    x0: NDArray[np.float64],
    dt: float,
    hold: str,
    scale: NDArray[np.float64],
    error: str,
    workers: int,
    divergence_bound: float = ...,
    reference: NDArray[np.float64] | None = None,
    steady_window: float = ...,
    tol: float = ...,
    case_offset: int = 0,
    cancel: list[CancelToken] | None = None,
) -> dict[str, NDArray[Any]]: ...

# Not a runtime class: the members both step-by-step classes have (in the
# Rust, reset, t and dt come from one macro).
class _SteppedCore:
    def reset(self, x0: NDArray[np.float64] | None = None) -> None: ...
    @property
    def t(self) -> float: ...
    @property
    def dt(self) -> float: ...
    @property
    def x_m(self) -> NDArray[np.float64]: ...
    @property
    def adaptive(self) -> dict[str, NDArray[np.float64]] | None: ...

@disjoint_base
class ClosedLoopCore(_SteppedCore):
    def __new__(
        cls,
        plant: PlantCore,
        law: LawCore,
        dt: float,
        x0: NDArray[np.float64],
        divergence_bound: float = ...,
    ) -> ClosedLoopCore: ...
    def step(self, r: Any, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]: ...
    @property
    def x(self) -> NDArray[np.float64]: ...
    @property
    def u(self) -> NDArray[np.float64]: ...
    @property
    def state(self) -> NDArray[np.float64]: ...

@disjoint_base
class RealTimeCore(_SteppedCore):
    def __new__(
        cls,
        law: LawCore,
        dt: float,
        x0: NDArray[np.float64],
        divergence_bound: float = ...,
    ) -> RealTimeCore: ...
    def step(
        self, x: Any, r: Any, out: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64]: ...

# The runtime signature shows health and delta as "..." (pyo3 cannot render a
# tuple or constant default); the defaults are health=(1.0, 1.0, 1.0, 1.0) and
# delta=1e-4.
def engine_a8_schedule() -> tuple[list[float], list[float]]: ...
def simd_kernel() -> str: ...

#: Cases per lane group of the build simd_kernel() names (8 on AVX-512, else 4).
def lane_width() -> int: ...
def check_hold(value: object) -> str: ...
def check_error_signal(value: object) -> str: ...
def isa(altitude_m: float) -> tuple[float, float]: ...
def total_ratios(mach: float, altitude_m: float) -> tuple[float, float]: ...
def engine_trim(
    mach: float,
    altitude_m: float,
    n_f: float | None = None,
    w_f: float | None = None,
    a8: float = 1.0,
    health: tuple[float, float, float, float] = ...,
) -> dict[str, float]: ...
def engine_linearize(
    mach: float,
    altitude_m: float,
    n_f: float | None = None,
    w_f: float | None = None,
    a8: float = 1.0,
    health: tuple[float, float, float, float] = ...,
    delta: float = ...,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]: ...
def engine_derivative(
    mach: float,
    altitude_m: float,
    x: NDArray[np.float64],
    u: NDArray[np.float64],
    n_f: float | None = None,
    w_f: float | None = None,
    a8: float = 1.0,
    health: tuple[float, float, float, float] = ...,
) -> NDArray[np.float64]: ...
