"""Sphinx configuration of the API reference (numpydoc docstrings).

Build: ``sphinx-build -W --keep-going -b html docs <outdir>`` with the package
and the ``docs`` extra installed.  Nothing here runs a simulation: the
docstrings' examples are shown, not executed (tests/test_docstrings.py runs
them).
"""

from __future__ import annotations

import importlib

from sphinx.util import logging

import bomac

project = "bomac"
author = "bomac contributors"
release = version = bomac.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.mathjax",
    "numpydoc",
    "myst_parser",
]
source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
exclude_patterns = ["_build"]

# Members follow each module's __all__; constants without a docstring are
# listed too, so the page covers every public name.
autodoc_default_options = {"members": True, "undoc-members": True}
autodoc_member_order = "bysource"
autodoc_typehints = "none"  # the numpydoc Parameters sections carry the types
# autodoc lists a class's members itself; numpydoc's own member tables would
# repeat them and want a page per attribute.
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

html_theme = "alabaster"
html_static_path: list[str] = []

#: The public submodules that have a page under api/ (the names of
#: bomac.__all__ and of each of these modules' __all__ must all be documented).
# The public submodules (the private _simulate, _sweep and _design hand their
# public names to bomac itself, which is checked above them).
SUBMODULES = ("presets", "commands", "metrics", "accuracy", "casefile", "engine", "plot", "report",
              "baselines", "monte_carlo", "results", "nonlinear", "realtime",
              "controllers", "plant", "signals", "turbofan.atmosphere")

_log = logging.getLogger(__name__)


def _check_coverage(app, env):
    """Warn (an error under -W) for a public name that no page documents."""
    objects = env.get_domain("py").objects
    wanted = {f"bomac.{name}" for name in bomac.__all__}
    for sub in SUBMODULES:
        mod = importlib.import_module(f"bomac.{sub}")
        for name in mod.__all__:
            # A name re-exported by bomac is documented there once.
            if name not in bomac.__all__:
                wanted.add(f"bomac.{sub}.{name}")
    for name in sorted(wanted - set(objects)):
        _log.warning("public name %s is not in the API reference", name)


def setup(app):
    app.connect("env-check-consistency", _check_coverage)
