"""Shared test configuration: the ``requires`` marker for optional extras.

``@pytest.mark.requires("cvxpy", "dkpy")`` skips a test unless each module
imports; the reason names the optional extra that installs it, so a skip in CI
is always an absent extra, never a broken build.  ``bomac`` itself is never a
"requirement": a missing compiled core is an error, not a skip.
"""

from __future__ import annotations

import importlib
import os

import pytest

#: Module -> the extras of ``pyproject.toml`` that install it.
EXTRA_OF = {
    "cvxpy": ("baselines",),
    "clarabel": ("baselines",),
    "slycot": ("baselines",),
    "dkpy": ("baselines",),
    "control": ("control", "baselines"),
    "distributed": ("distributed",),
    "dask": ("distributed",),
    "pandas": ("test",),
    "numba": ("bench",),
}

_importable: dict[str, bool] = {}


def _imports(module: str) -> bool:
    if module not in _importable:
        try:
            importlib.import_module(module)
        except ImportError:
            _importable[module] = False
        else:
            _importable[module] = True
    return _importable[module]


def pytest_configure(config: pytest.Config) -> None:
    config.addinivalue_line(
        "markers",
        "requires(*modules): skip unless each module imports (each belongs to an optional "
        "extra of bomac, listed in tests/conftest.py)",
    )
    config.addinivalue_line(
        "markers",
        "slow: a test of more than a few seconds; the README's test command leaves these "
        "out (pyproject.toml's addopts) and CI runs them in a pass of their own "
        "(python -m pytest -m slow)",
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    for item in items:
        for mark in item.iter_markers(name="requires"):
            unknown = [m for m in mark.args if m not in EXTRA_OF]
            if unknown or not mark.args:
                raise pytest.UsageError(
                    f"{item.nodeid}: requires({', '.join(map(repr, mark.args))}) names no "
                    f"module of an optional extra (known: {', '.join(sorted(EXTRA_OF))})"
                )
            missing = [m for m in mark.args if not _imports(m)]
            if missing:
                extras = sorted({f"bomac[{e}]" for m in missing for e in EXTRA_OF[m]})
                item.add_marker(
                    pytest.mark.skip(
                        reason=f"{', '.join(missing)} not installed: optional extra "
                        f"{' or '.join(extras)}"
                    )
                )


@pytest.fixture(autouse=True)
def _cold_caches_under_mutation():
    """Under mutmut, a test starts with empty design and gain caches.

    mutmut forks each mutant's test run from a process whose earlier tests
    already filled ``bomac``'s design and gain caches (built at import), so a
    mutant in the code behind a cache would never run and would survive. In a
    plain run the caches stay warm, as users see them.
    """
    if "MUTANT_UNDER_TEST" in os.environ:
        # By module path: ``bomac.design`` the attribute is the function.
        importlib.import_module("bomac._design")._DESIGN_CACHE.clear()
        importlib.import_module("bomac.controllers")._GAIN_CACHE.clear()
    yield
