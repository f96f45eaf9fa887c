"""Every Examples section of the public modules runs and prints what it says."""

import doctest
import importlib
import pkgutil

import pytest

import bomac

#: Every module of the package (the compiled core aside): a new module's
#: examples run without being listed.
MODULES = ["bomac"] + sorted(
    m.name for m in pkgutil.walk_packages(bomac.__path__, "bomac.") if m.name != "bomac._core"
)


#: Modules whose examples need an optional extra's packages.
NEEDS = {
    "bomac.baselines": ("cvxpy", "control", "slycot", "dkpy"),
    "bomac.baselines.lmi": ("cvxpy",),
    "bomac.baselines.mu": ("cvxpy", "control", "slycot", "dkpy"),
    "bomac.turbofan.baselines": ("cvxpy", "control", "slycot", "dkpy"),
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
