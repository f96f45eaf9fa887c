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

import sys as _sys

from . import accuracy, analysis, casefile, commands, metrics, protection, turbofan
from ._design import Design, check_model, design, ideal_gains, matching_gains
from ._design import lyapunov as solve_lyapunov
from ._native import __version__
from ._simulate import RunCount, counting_runs, simulate
from ._sweep import SWEEP_INDICES, SweepResult, expand_grid, sweep
from .accuracy import DtChoice, ErrorEstimate, estimate_error, suggest_dt
from .actuator import Actuator
from .case import Case
from .casefile import load_case, loads_case
from .controllers import Bomac, Controller, Fixed, Mrac, Ocm, StateSpaceController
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
from .turbofan import engine, presets

__all__ = [
    "__version__",
    "accuracy",
    "Actuator",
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
    "turbofan",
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
    "check_model",
    "matching_gains",
    "solve_lyapunov",
    "RunCount",
    "counting_runs",
    "SWEEP_INDICES",
    "expand_grid",
]


# The paper's engine and presets live in ``bomac.turbofan``; their public names
# ``bomac.engine`` and ``bomac.presets`` stay, as these very modules (so
# ``import bomac.presets`` and ``from bomac.engine import trim`` keep working).
for _name, _module in (("engine", engine), ("presets", presets)):
    _sys.modules[f"{__name__}.{_name}"] = _module
del _name, _module


def __getattr__(name: str):
    # plot and report load matplotlib (~0.7 s): import them on first use only.
    if name in ("plot", "report"):
        import importlib

        return importlib.import_module(f".{name}", __name__)
    raise AttributeError(f"module 'bomac' has no attribute {name!r}")
