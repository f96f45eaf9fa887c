"""Optional-dependency handling for the baseline controllers.

The baselines need packages that the core of ``bomac`` does not (cvxpy for the
LMI design; python-control, slycot, cvxpy and dkpy for the μ design).  They are
imported only inside the design functions, through :func:`require`, so that
``bomac.baselines`` itself imports with numpy alone.
"""

from __future__ import annotations

import importlib
from collections.abc import Iterable
from types import ModuleType
from typing import overload

from ..errors import MissingDependencyError

__all__ = ["MissingDependencyError", "require", "INSTALL_HINT"]

INSTALL_HINT = "pip install 'bomac[baselines]'"


# One class for every optional extra, defined with the other errors.


@overload
def require(extra_pkgs: str, what: str = ...) -> ModuleType: ...  # type: ignore[overload-overlap]
@overload
def require(extra_pkgs: Iterable[str], what: str = ...) -> list[ModuleType]: ...


def require(
    extra_pkgs: str | Iterable[str], what: str = "this baseline"
) -> ModuleType | list[ModuleType]:
    """Import optional packages, or raise :class:`MissingDependencyError`.

    Parameters
    ----------
    extra_pkgs : str or iterable of str
        One importable module name, or several.
    what : str, optional
        Who needs them, for the message (e.g. ``"the LMI baseline"``).

    Returns
    -------
    module or list of module
        The imported module (a single name was given) or the list of modules.

    Raises
    ------
    MissingDependencyError
        Naming every missing package and how to install them, e.g.
        ``the LMI baseline needs cvxpy: pip install 'bomac[baselines]'``.

    Examples
    --------
    >>> from bomac.baselines import require
    >>> require("math").__name__
    'math'
    >>> [m.__name__ for m in require(["json", "numpy"], "the demo")]
    ['json', 'numpy']
    >>> try:
    ...     require(["json", "no_such_package_xyz"], "the demo")
    ... except ImportError as exc:
    ...     print(exc.missing)
    ('no_such_package_xyz',)
    """
    single = isinstance(extra_pkgs, str)
    names: list[str] = [extra_pkgs] if isinstance(extra_pkgs, str) else list(extra_pkgs)
    modules: list[ModuleType] = []
    missing: list[str] = []
    reasons: list[str] = []
    for name in names:
        try:
            modules.append(importlib.import_module(name))
        except ImportError as exc:  # includes ModuleNotFoundError
            missing.append(name)
            reasons.append(f"{name}: {exc}")
    if missing:
        msg = (
            f"{what} needs {', '.join(missing)}: {INSTALL_HINT}"
            f" (import failed: {'; '.join(reasons)})"
        )
        raise MissingDependencyError(msg, tuple(missing))
    return modules[0] if single else modules
