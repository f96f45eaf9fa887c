"""The one door to the compiled core, ``bomac._core`` (Rust, ``rust/src/python``).

Every other module imports the core's names from here, so the boundary between
Python and Rust is one file: what the library takes from Rust is this list.
It is the bottom floor of the package; it imports nothing of bomac but the core.
"""

from ._core import (
    DEFAULT_DIVERGENCE_BOUND,
    INDEX_NAMES,
    MAX_THREADS,
    RECORDED_FIELDS,
    ActuatorCore,
    Cancelled,
    CancelToken,
    ClosedLoopCore,
    InvalidInputError,
    LawCore,
    PlantCore,
    RealTimeCore,
    SimulationDiverged,
    __version__,
    engine_a8_schedule,
    engine_derivative,
    engine_linearize,
    engine_trim,
    simulate,
    sweep,
)

__all__ = [
    "DEFAULT_DIVERGENCE_BOUND",
    "INDEX_NAMES",
    "MAX_THREADS",
    "RECORDED_FIELDS",
    "ActuatorCore",
    "Cancelled",
    "CancelToken",
    "ClosedLoopCore",
    "InvalidInputError",
    "LawCore",
    "PlantCore",
    "RealTimeCore",
    "SimulationDiverged",
    "__version__",
    "engine_a8_schedule",
    "engine_derivative",
    "engine_linearize",
    "engine_trim",
    "simulate",
    "sweep",
]
