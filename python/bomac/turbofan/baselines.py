"""The two baselines on the paper's turbofan case, as ``bomac`` controllers.

Used by :mod:`bomac.presets` (``make_controller("lmi-ogsc" | "mu-synthesis", condition)``).
It sits above :mod:`bomac.baselines`, which knows nothing of the turbofan, and
below the presets; the optional design packages are imported only when a
design is run.

* ``"lmi-ogsc"`` — :func:`~bomac.baselines.design_lmi_gain_scheduled` over the
  three flight conditions (A·s, B·s with s = δₜ/√θₜ from ISA), frozen at the
  requested condition's s: a gain-scheduled controller knows its flight condition.
* ``"mu-synthesis"`` — one :func:`~bomac.baselines.design_mu` on the SLC
  nominal plant, used unchanged at every condition (a robust design, not scheduled).

Designs are computed once per process; the μ design (10–20 s of D–K iteration)
is also cached on disk (:mod:`bomac.baselines.design_cache`), so a second run
reads it back.
"""

from __future__ import annotations

import importlib.util
import sys
from typing import Any

from ..baselines.statespace import LtiController
from ..controllers import StateSpaceController
from ..errors import invalid
from .atmosphere import similarity_scale
from .model import CONDITIONS, TURBOFAN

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
    """The names in :data:`KNOWN` whose optional packages are installed (no import).

    Returns
    -------
    tuple of str
        A subset of :data:`KNOWN`, in its order: ``"lmi-ogsc"`` needs cvxpy,
        ``"mu-synthesis"`` needs python-control, slycot, cvxpy and dkpy.

    Examples
    --------
    >>> from bomac.turbofan.baselines import KNOWN, available
    >>> KNOWN
    ('lmi-ogsc', 'mu-synthesis')
    >>> set(available()) <= set(KNOWN)
    True
    """
    return tuple(k for k in KNOWN if all(_installed(p) for p in _NEEDS[k]))


def _check_kind(kind: Any) -> str:
    if kind not in KNOWN:
        raise invalid("controller", f"must be one of {list(KNOWN)}, got {kind!r}")
    return kind


def turbofan_design(kind: str, condition: str = "slc") -> LtiController:
    """The baseline's :class:`LtiController` for the turbofan case at a condition.

    Parameters
    ----------
    kind : {"lmi-ogsc", "mu-synthesis"}
        Which baseline.
    condition : str, default "slc"
        A key of :data:`bomac.presets.CONDITIONS`: the scheduling point of
        ``"lmi-ogsc"`` (``"mu-synthesis"`` is the same at every condition).

    Returns
    -------
    LtiController
        Input [r; x], output v. Designs are cached per process.

    Raises
    ------
    InvalidInputError
        Unknown ``kind`` or ``condition``.
    MissingDependencyError
        The baseline's optional packages are not installed.

    Examples
    --------
    >>> from bomac.turbofan.baselines import turbofan_design
    >>> c = turbofan_design("lmi-ogsc", "ma0.5-h5")
    >>> c.name, c.n_states, c.info["design_point"], round(c.info["schedule_value"], 3)
    ('lmi-ogsc', 2, 'ma0.5-h5', 0.655)

    ``turbofan_design("mu-synthesis")`` runs :func:`~bomac.baselines.design_mu`
    (10–20 s) on first use and returns its order-3 controller.
    """

    _check_kind(kind)
    if condition not in CONDITIONS:
        raise invalid("condition", f"must be one of {sorted(CONDITIONS)}, got {condition!r}")
    A, B = TURBOFAN["A"], TURBOFAN["B"]
    if kind == "lmi-ogsc":
        from ..baselines.lmi import design_lmi_gain_scheduled

        gs = _CACHE.get("lmi-ogsc")
        if gs is None:
            conds = {}
            for name, (mach, alt) in CONDITIONS.items():
                s = similarity_scale(mach, alt)
                conds[name] = (s * A, s * B, s)
            gs = design_lmi_gain_scheduled(conds, name="lmi-ogsc")
            _CACHE["lmi-ogsc"] = gs
        return gs.at(similarity_scale(*CONDITIONS[condition]))
    c = _CACHE.get("mu-synthesis")
    if c is None:
        from ..baselines.design_cache import cached_design

        def design() -> LtiController:
            from ..baselines.mu import design_mu

            return design_mu(A, B, name="mu-synthesis")

        c = cached_design("mu-synthesis", design, [A, B], _NEEDS["mu-synthesis"])
        _CACHE["mu-synthesis"] = c
    return c


def turbofan_controller(kind: str, condition: str = "slc"):
    """The baseline as a :class:`bomac.StateSpaceController` (reference model Aₘ, Bₘ
    of the paper, used only to record x_m and e).

    Parameters
    ----------
    kind : {"lmi-ogsc", "mu-synthesis"}
        Which baseline.
    condition : str, default "slc"
        Flight condition, as in :func:`turbofan_design`.

    Returns
    -------
    bomac.StateSpaceController
        Named ``kind``; ready for :func:`bomac.simulate`.

    Examples
    --------
    >>> import bomac
    >>> from bomac.turbofan.baselines import turbofan_controller
    >>> ctrl = turbofan_controller("lmi-ogsc", "slc")
    >>> ctrl.label, ctrl.sizes
    ('lmi-ogsc', (2, 2, 2))
    >>> case = bomac.presets.turbofan("slc", controller=ctrl, t_end=1.0)
    >>> case.simulate().controller
    'lmi-ogsc'

    The μ controller is designed on first use (10–20 s), so it is not run
    here; it is a :class:`bomac.StateSpaceController` of the same sizes:

    >>> mu = turbofan_controller("mu-synthesis")  # doctest: +SKIP
    >>> mu.label, mu.sizes  # doctest: +SKIP
    ('mu-synthesis', (2, 2, 2))
    """
    c = turbofan_design(kind, condition)
    return StateSpaceController(
        c.A_c, c.B_c, c.C_c, c.D_c, Am=TURBOFAN["Am"], Bm=TURBOFAN["Bm"], name=kind
    )
