"""Every Examples section of the public modules runs and prints what it says."""

import doctest
import importlib

import pytest

MODULES = [
    "bomac",
    "bomac.accuracy",
    "bomac.analysis",
    "bomac.atmosphere",
    "bomac.bench",
    "bomac.casefile",
    "bomac.controllers",
    "bomac.design",
    "bomac.metrics",
    "bomac.plant",
    "bomac.plot",
    "bomac.presets",
    "bomac.realtime",
    "bomac.report",
    "bomac.simulate",
    "bomac.sweep",
    "bomac.monte_carlo",
    "bomac.case",
    "bomac.commands",
    "bomac.engine",
    "bomac.engine_protection",
    "bomac.protection",
    "bomac.plot_engine",
    "bomac.equality",
    "bomac.errors",
    "bomac.files",
    "bomac.interop",
    "bomac.nonlinear",
    "bomac.refmodel",
    "bomac.report_engine",
    "bomac.report_format",
    "bomac.report_text",
    "bomac.report_theory",
    "bomac.results",
    "bomac.signals",
    "bomac.turbofan_baselines",
    "bomac.turbofan_model",
    "bomac.turbofan_units",
    "bomac.validation",
    "bomac.baselines",
    "bomac.baselines._deps",
    "bomac.baselines.lmi",
    "bomac.baselines.mu",
    "bomac.baselines.statespace",
    "bomac.baselines.design_cache",
]


#: Modules whose examples need an optional extra's packages.
NEEDS = {
    "bomac.baselines": ("cvxpy", "control", "slycot", "dkpy"),
    "bomac.baselines.lmi": ("cvxpy",),
    "bomac.baselines.mu": ("cvxpy", "control", "slycot", "dkpy"),
    "bomac.turbofan_baselines": ("cvxpy", "control", "slycot", "dkpy"),
    "bomac.baselines.statespace": ("control",),
    "bomac.baselines._deps": (),
    "bomac.interop": ("control",),
}


@pytest.mark.parametrize(
    "name",
    [
        pytest.param(name, marks=[pytest.mark.requires(*NEEDS[name])] if NEEDS.get(name) else [])
        for name in MODULES
    ],
)
def test_examples(name):
    mod = importlib.import_module(name)
    result = doctest.testmod(mod, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed in {name}"
