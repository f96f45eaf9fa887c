"""The two baselines on the paper's turbofan case, as ``bomac`` controllers.

Used by :mod:`bomac.presets` (``make_controller("lmi-ogsc" | "mu-synthesis", condition)``).
The rest of ``bomac`` is imported only inside the functions, so that the
baseline design code itself stays independent of it.

* ``"lmi-ogsc"`` — :func:`~bomac.baselines.design_lmi_gain_scheduled` over the
  three flight conditions (A·s, B·s with s = δₜ/√θₜ from ISA), frozen at the
  requested condition's s: a gain-scheduled controller knows its flight condition.
* ``"mu-synthesis"`` — one :func:`~bomac.baselines.design_mu` on the SLC
  nominal plant, used unchanged at every condition (a robust design, not scheduled).

Designs are computed once per process and cached (the μ design takes ~10–20 s).
"""

from __future__ import annotations

import importlib.util
import sys
from typing import Any

from .statespace import BaselineInputError, LtiController

__all__ = ["KNOWN", "available", "turbofan_design", "turbofan_controller"]

#: Baseline controller names, in report order.
KNOWN = ("lmi-ogsc", "mu-synthesis")

_NEEDS = {
    "lmi-ogsc": ("cvxpy",),
    "mu-synthesis": ("control", "slycot", "cvxpy", "dkpy"),
}

_CACHE: dict = {}


def _installed(name: str) -> bool:
    if name in sys.modules:
        return sys.modules[name] is not None
    try:
        return importlib.util.find_spec(name) is not None
    except (ImportError, ValueError):
        return False


def available() -> tuple:
    """The names in :data:`KNOWN` whose optional packages are installed (no import)."""
    return tuple(k for k in KNOWN if all(_installed(p) for p in _NEEDS[k]))


def _check_kind(kind: Any) -> str:
    if kind not in KNOWN:
        raise BaselineInputError(f"controller must be one of {list(KNOWN)}, got {kind!r}")
    return kind


def turbofan_design(kind: str, condition: str = "slc") -> LtiController:
    """The baseline's :class:`LtiController` for the turbofan case at a condition."""
    from ..atmosphere import similarity_scale
    from ..presets import CONDITIONS, TURBOFAN

    _check_kind(kind)
    if condition not in CONDITIONS:
        raise BaselineInputError(f"condition must be one of {sorted(CONDITIONS)}, got {condition!r}")
    A, B = TURBOFAN["A"], TURBOFAN["B"]
    if kind == "lmi-ogsc":
        from .lmi import design_lmi_gain_scheduled

        gs = _CACHE.get("lmi-ogsc")
        if gs is None:
            conds = {}
            for name, (mach, alt) in CONDITIONS.items():
                s = similarity_scale(mach, alt)
                conds[name] = (s * A, s * B, s)
            gs = design_lmi_gain_scheduled(conds, name="lmi-ogsc")
            _CACHE["lmi-ogsc"] = gs
        return gs.at(similarity_scale(*CONDITIONS[condition]))
    from .mu import design_mu

    c = _CACHE.get("mu-synthesis")
    if c is None:
        c = design_mu(A, B, name="mu-synthesis")
        _CACHE["mu-synthesis"] = c
    return c


def turbofan_controller(kind: str, condition: str = "slc"):
    """The baseline as a :class:`bomac.StateSpaceController` (reference model Aₘ, Bₘ
    of the paper, used only to record x_m and e)."""
    from ..controllers import StateSpaceController
    from ..presets import TURBOFAN

    c = turbofan_design(kind, condition)
    return StateSpaceController(c.A_c, c.B_c, c.C_c, c.D_c, Am=TURBOFAN["Am"], Bm=TURBOFAN["Bm"],
                                name=kind)
