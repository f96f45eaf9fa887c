"""bomac: bi-objective optimal modification adaptive control for plants with
slow actuators (Zhu et al., IEEE Access), with a Rust core.

Examples
--------
>>> import bomac
>>> case = bomac.presets.turbofan("slc", t_end=1.0)
>>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt)
>>> res.x.shape
(1001, 2)
"""

from . import accuracy, analysis, casefile, commands, engine, metrics, presets, protection
from ._core import __version__
from .accuracy import DtChoice, ErrorEstimate, estimate_error, suggest_dt
from .case import Case
from .casefile import load_case, loads_case
from .controllers import Bomac, Controller, Fixed, Mrac, Ocm, StateSpaceController
from .design import Design, design, ideal_gains
from .errors import (
    Cancelled,
    CancelToken,
    InvalidInputError,
    MatchingWarning,
    MissingDependencyError,
    SimulationDiverged,
)
from .monte_carlo import monte_carlo
from .nonlinear import FunctionPlant, Linearization, linearize
from .plant import Plant
from .premises import DesignCheck, DesignWarning, check_design
from .realtime import ClosedLoop, RealTimeController
from .refmodel import reference_model
from .results import SimulationResult, load_result
from .signals import Signals
from .simulate import simulate
from .sweep import SweepResult, sweep

__all__ = [
    "__version__",
    "accuracy",
    "analysis",
    "DtChoice",
    "ErrorEstimate",
    "estimate_error",
    "suggest_dt",
    "Bomac",
    "Cancelled",
    "CancelToken",
    "Case",
    "check_design",
    "DesignCheck",
    "DesignWarning",
    "casefile",
    "commands",
    "engine",
    "protection",
    "FunctionPlant",
    "Linearization",
    "linearize",
    "load_result",
    "MissingDependencyError",
    "reference_model",
    "Signals",
    "load_case",
    "loads_case",
    "plot",
    "report",
    "ClosedLoop",
    "RealTimeController",
    "SweepResult",
    "monte_carlo",
    "sweep",
    "Controller",
    "Design",
    "Fixed",
    "InvalidInputError",
    "MatchingWarning",
    "Mrac",
    "Ocm",
    "Plant",
    "SimulationDiverged",
    "SimulationResult",
    "StateSpaceController",
    "design",
    "ideal_gains",
    "metrics",
    "presets",
    "simulate",
]


def __getattr__(name: str):
    # plot and report load matplotlib (~0.7 s): import them on first use only.
    if name in ("plot", "report"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'bomac' has no attribute {name!r}")
