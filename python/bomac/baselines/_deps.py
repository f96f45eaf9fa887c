"""Optional-dependency handling for the baseline controllers.

The baselines need packages that the core of ``bomac`` does not (cvxpy for the
LMI design; python-control, slycot, cvxpy and dkpy for the μ design).  They are
imported only inside the design functions, through :func:`require`, so that
``bomac.baselines`` itself imports with numpy alone.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Iterable, Union, overload

__all__ = ["MissingDependencyError", "require", "INSTALL_HINT"]

INSTALL_HINT = "pip install 'bomac[baselines]'"


class MissingDependencyError(ImportError):
    """An optional package needed by a baseline controller is not installed."""

    def __init__(self, message: str, missing: tuple[str, ...] = ()):
        super().__init__(message)
        self.missing = tuple(missing)


@overload
def require(extra_pkgs: str, what: str = ...) -> ModuleType: ...  # type: ignore[overload-overlap]
@overload
def require(extra_pkgs: Iterable[str], what: str = ...) -> list[ModuleType]: ...


def require(
    extra_pkgs: Union[str, Iterable[str]], what: str = "this baseline"
) -> Union[ModuleType, list[ModuleType]]:
    """Import optional packages, or raise :class:`MissingDependencyError`.

    Parameters
    ----------
    extra_pkgs:
        One importable module name, or several.
    what:
        Who needs them, for the message (e.g. ``"the LMI baseline"``).

    Returns
    -------
    The imported module (a single name was given) or the list of modules.

    Raises
    ------
    MissingDependencyError
        Naming every missing package and how to install them, e.g.
        ``the LMI baseline needs cvxpy: pip install 'bomac[baselines]'``.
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
