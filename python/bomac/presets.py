"""The paper's turbofan case (its section IV): model (47), controller, mission,
flight conditions.

Everything here marked "ours" is a choice of this package, not the paper's:
the mission timing, the flight-condition model and the scenarios.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from . import commands, turbofan_baselines
from .atmosphere import similarity_scale
from .case import Case
from .controllers import Bomac, Controller, Fixed, Mrac, Ocm
from .errors import invalid
from .plant import Plant

# Re-exported: the turbofan's design values and signals are part of this module's API.
from .turbofan_model import CONDITIONS as CONDITIONS
from .turbofan_model import TURBOFAN as TURBOFAN
from .turbofan_units import DESIGN_U as DESIGN_U
from .turbofan_units import DESIGN_X as DESIGN_X
from .turbofan_units import INPUT_NAMES as INPUT_NAMES
from .turbofan_units import INPUT_UNITS as INPUT_UNITS
from .turbofan_units import OUTPUT_NAMES as OUTPUT_NAMES
from .turbofan_units import OUTPUT_UNITS as OUTPUT_UNITS
from .turbofan_units import SIGNALS as SIGNALS

__all__ = [
    "TURBOFAN",
    "CONDITIONS",
    "SCENARIOS",
    "TurbofanCase",
    "turbofan",
    "mission",
    "mission_breakpoints",
    "MISSION_T_END",
    "uncertainty_omega",
]

#: Idle command (ours): N_f = 70 %, N_c = 85 % of design.
IDLE = (-0.30, -0.15)

#: Scenarios (ours): the true plant relative to the design model. On the
#: engine, "degraded-engine" (fan and HPC efficiency and flow capacity 3 % down)
#: takes the place of "uncertain", the linear plant's hand-picked Ω*.
SCENARIOS = ("nominal", "uncertain", "degraded-actuator")
ENGINE_SCENARIOS = ("nominal", "degraded-engine", "degraded-actuator")

#: The true plants a case can fly: the linear model (47), or the nonlinear engine.
PLANTS = ("linear", "nonlinear")

#: The uncertain scenario makes A + BΩ*ᵀ = (1 − UNCERTAINTY_SLOWDOWN)·A.
UNCERTAINTY_SLOWDOWN = 0.4

#: True actuator ε in the degraded-actuator scenario (twice as slow as designed).
DEGRADED_EPS = 0.05


def uncertainty_omega(
    A: np.ndarray, B: np.ndarray, slowdown: float = UNCERTAINTY_SLOWDOWN
) -> np.ndarray:
    """The matched uncertainty Ω* of the "uncertain" scenario (ours).

    Ω*ᵀ = −slowdown · B⁺A, so A + BΩ*ᵀ = (1 − slowdown)·A when B is square:
    the rotors respond 1/(1 − slowdown) times slower and their static gain
    from fuel flow and nozzle area grows by the same factor. It stays Hurwitz
    (the eigenvalues only shrink toward 0) and is plainly visible in the
    open-loop step response. With slowdown = 0.4: 40 % slower, 67 % more
    static gain.

    Parameters
    ----------
    A : (n, n) ndarray
        Nominal plant matrix (at the flight condition).
    B : (n, m) ndarray
        Nominal input matrix.
    slowdown : float, default 0.4
        Fraction by which A + BΩ*ᵀ shrinks A.

    Returns
    -------
    Omega : (n, m) ndarray
        The matched uncertainty Ω*, as :class:`~bomac.Plant` takes it.

    Examples
    --------
    >>> import numpy as np
    >>> A, B = TURBOFAN["A"], TURBOFAN["B"]
    >>> Omega = uncertainty_omega(A, B)
    >>> Omega.shape, bool(np.allclose(A + B @ Omega.T, 0.6 * A))
    ((2, 2), True)
    >>> bool(np.allclose(uncertainty_omega(A, B, slowdown=0.0), 0.0))
    True
    """
    return (-slowdown * np.linalg.pinv(B) @ A).T


#: The mission's default length and the start and end of its two ramps, s.
MISSION_T_END = 30.0
MISSION_BREAKPOINTS = (5.0, 10.0, 20.0, 25.0)


def mission_breakpoints(t_end: float = MISSION_T_END) -> tuple[float, float, float, float]:
    """The ramps' start and end times of a mission of length ``t_end``.

    The default 5, 10, 20, 25 s for a mission of 30 s or longer (a longer
    one holds FTS longer at the end); scaled by ``t_end``/30 for a shorter
    one, so a short mission keeps the shape.

    Examples
    --------
    >>> mission_breakpoints(), mission_breakpoints(35.0), mission_breakpoints(3.0)
    ((5.0, 10.0, 20.0, 25.0), (5.0, 10.0, 20.0, 25.0), (0.5, 1.0, 2.0, 2.5))
    """
    if t_end >= MISSION_T_END:
        return MISSION_BREAKPOINTS
    b0, b1, b2, b3 = (b * t_end / MISSION_T_END for b in MISSION_BREAKPOINTS)
    return b0, b1, b2, b3


def mission(
    dt: float = 1e-3,
    t_end: float = MISSION_T_END,
    idle: tuple[float, ...] = IDLE,
    breakpoints: tuple[float, float, float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """FTS → idle → FTS command (ours; docs/theory.md, "The paper's turbofan case").

    Hold 0–5 s, ramp to idle over 5–10 s, hold to 20 s, ramp back over
    20–25 s, hold to 30 s: the 30 s record the paper's indices imply. A
    shorter ``t_end`` scales the breakpoints with it (unless given), so a
    short mission keeps the shape; a longer one holds FTS longer at the end.

    Parameters
    ----------
    dt : float, default 1e-3
        Sample step, s.
    t_end : float, default 30
        Mission length, s; a whole number of steps ``dt``.
    idle : tuple of float
        The idle command, one value per output (default ``IDLE``).
    breakpoints : (4,) tuple of float, optional
        Start and end of the ramp down, start and end of the ramp up, s
        (default :func:`mission_breakpoints` of ``t_end``).

    Returns
    -------
    t : (N+1,) ndarray
    r : (N+1, 2) ndarray
        Normalised deviation from trim.

    Examples
    --------
    >>> t, r = mission(dt=0.5)
    >>> float(t[-1]), r[t == 15.0].tolist()
    (30.0, [[-0.3, -0.15]])
    """
    if not dt > 0:
        raise invalid("dt", f"must be > 0, got {dt}")
    if not t_end > 0:
        raise invalid("t_end", f"must be > 0, got {t_end}")
    if breakpoints is None:
        breakpoints = mission_breakpoints(t_end)
    b0, b1, b2, b3 = breakpoints  # type: ignore[misc]
    if not (0 <= b0 < b1 <= b2 < b3):
        raise invalid("breakpoints", f"must increase, got {breakpoints}")
    # The fraction of the way to idle, as a breakpoint profile; r = frac·idle.
    t, frac = commands.profile([(0.0, 0.0), (b0, 0.0), (b1, 1.0), (b2, 1.0), (b3, 0.0)], dt, t_end)
    r = frac * np.asarray(idle, dtype=float)[None, :]
    return t, r


@dataclass(kw_only=True, repr=False)
class TurbofanCase(Case):
    """A ready-to-run turbofan case: a :class:`~bomac.Case` with a flight
    condition and a scenario.

    Attributes
    ----------
    plant : Plant
        The true plant at this condition and scenario, with the turbofan's
        names, units and design values (N_f, N_c in rpm; W_f in kg/s, A_8 in m²).
    controller : Controller
        Designed at sea level with the paper's parameters.
    dt : float
    t, r : ndarray
        Mission time and command (r sampled on t).
    condition, scenario : str
    scale : float
        Similarity scale s of the condition (1 at SLC).

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("ma0.5-h5", scenario="uncertain", t_end=1.0)
    >>> case.condition, case.scenario, round(case.scale, 3), case.r.shape
    ('ma0.5-h5', 'uncertain', 0.655, (1001, 2))
    >>> case.design_x.tolist(), case.output_names, case.outputs.units
    ([10065.0, 12832.0], ('N_f', 'N_c'), ('rpm', 'rpm'))
    >>> case.simulate(record_every=100).x.shape
    (11, 2)
    """

    paper: bool = True


#: Controllers built into the package (the baselines join when their extra is installed).
ADAPTIVE_AND_FIXED = ("bomac", "ocm", "mrac", "fixed")


def available_controllers() -> tuple[str, ...]:
    """Controller names :func:`turbofan` accepts here, in report order.

    The LMI and μ baselines are listed only when ``bomac[baselines]`` is
    installed.
    """
    return ADAPTIVE_AND_FIXED + turbofan_baselines.available()


def actuator_limits(
    W_f: tuple[float, float] | None = None,
    A_8: tuple[float, float] | None = None,
    W_f_rate: float | None = None,
    A_8_rate: float | None = None,
) -> dict[str, np.ndarray]:
    """Turbofan actuator limits in physical units → :class:`Plant` keywords.

    Parameters
    ----------
    W_f : (min, max) kg/s, optional
        Fuel-flow limits.
    A_8 : (min, max) m², optional
        Nozzle-area limits.
    W_f_rate : float, optional
        Fuel-flow rate limit, kg/s per s.
    A_8_rate : float, optional
        Nozzle-area rate limit, m² per s.

    Returns
    -------
    dict
        ``u_min``, ``u_max``, ``u_rate`` in normalised units (u = value/design − 1).

    Examples
    --------
    >>> lim = actuator_limits(W_f=(0.5, 1.2), W_f_rate=0.2)
    >>> [round(float(v), 4) for v in lim["u_min"]], [round(float(v), 4) for v in lim["u_rate"]]
    ([-0.5629, -inf], [0.1748, inf])
    """
    u_min = np.full(2, -np.inf)
    u_max = np.full(2, np.inf)
    u_rate = np.full(2, np.inf)
    for i, (pos, rate) in enumerate(((W_f, W_f_rate), (A_8, A_8_rate))):
        if pos is not None:
            lo, hi = pos
            u_min[i], u_max[i] = lo / DESIGN_U[i] - 1.0, hi / DESIGN_U[i] - 1.0
        if rate is not None:
            u_rate[i] = rate / DESIGN_U[i]
    return {"u_min": u_min, "u_max": u_max, "u_rate": u_rate}


def make_controller(kind: str = "bomac", condition: str = "slc", **overrides: Any) -> Controller:
    """The paper's controller of the given kind, designed at SLC.

    Gain-scheduled baselines use ``condition`` as their scheduling point.
    """
    p = {**TURBOFAN, **overrides}
    if kind == "bomac":
        return Bomac(**p)
    if kind == "ocm":
        return Ocm(
            **{
                k: p[k]
                for k in ("A", "B", "M", "eps", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "gamma")
            }
        )
    if kind == "mrac":
        return Mrac(
            **{k: p[k] for k in ("A", "B", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "Gamma_Omega")}
        )
    if kind == "fixed":
        return Fixed(A=p["A"], B=p["B"], Am=p["Am"], Bm=p["Bm"])
    if kind in turbofan_baselines.KNOWN:
        return turbofan_baselines.turbofan_controller(kind, condition)
    raise invalid("controller", f"must be one of {list(available_controllers())}, got {kind!r}")


def turbofan(
    condition: str = "slc",
    scenario: str = "nominal",
    controller: Any = "bomac",
    dt: float = 1e-3,
    t_end: float = MISSION_T_END,
    plant: str = "linear",
) -> TurbofanCase:
    """The paper's turbofan case at a flight condition.

    Parameters
    ----------
    condition : {"slc", "ma0.5-h5", "ma1.0-h10"}
        Flight condition; A, B scaled by s = δₜ/√θₜ (ISA), controller at SLC.
    scenario : {"nominal", "uncertain", "degraded-actuator"}
        The true plant: the design model; with the matched uncertainty of
        :func:`uncertainty_omega`; or with the actuator twice as slow (εₜ = 0.05).
    controller : str or Controller
        "bomac" (default), "ocm", "mrac", "fixed", or a controller object.
    dt, t_end : float
        Step and mission length, s.
    plant : {"linear", "nonlinear"}
        The true plant: the paper's (47), scaled by s at altitude; or the
        nonlinear engine (:class:`bomac.engine.EnginePlant`) trimmed at design
        fan speed at the condition's own Mach and altitude (no scale factor),
        with scenarios "nominal", "degraded-engine" and "degraded-actuator".
        The controller is the paper's, designed on (47) either way.

    Returns
    -------
    TurbofanCase

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan(condition="ma1.0-h10")
    >>> round(case.scale, 3), case.r.shape
    (0.512, (30001, 2))
    """
    if condition not in CONDITIONS:
        raise invalid("condition", f"must be one of {sorted(CONDITIONS)}, got {condition!r}")
    if plant not in PLANTS:
        raise invalid("plant", f"must be one of {list(PLANTS)}, got {plant!r}")
    allowed = SCENARIOS if plant == "linear" else ENGINE_SCENARIOS
    if scenario not in allowed:
        raise invalid(
            "scenario", f"must be one of {list(allowed)} on the {plant} plant, got {scenario!r}"
        )
    ctrl = (
        make_controller(controller, condition=condition)
        if isinstance(controller, str)
        else controller
    )
    t, r = mission(dt=dt, t_end=t_end)
    # What the linear and the engine case share.
    run: dict[str, Any] = dict(
        controller=ctrl, dt=dt, t=t, r=r, condition=condition, scenario=scenario
    )
    eps_true = DEGRADED_EPS if scenario == "degraded-actuator" else TURBOFAN["eps"]
    if plant == "nonlinear":
        from .engine import DEGRADED, EnginePlant

        mach, altitude = CONDITIONS[condition]
        true = EnginePlant(
            mach=mach,
            altitude_m=altitude,
            health=DEGRADED if scenario == "degraded-engine" else None,
            M=TURBOFAN["M"],
            eps=eps_true,
        )
        name = f"turbofan {condition} {scenario} (engine)"
        return TurbofanCase(plant=true, scale=1.0, name=name, **run)
    s = similarity_scale(*CONDITIONS[condition])
    A, B = TURBOFAN["A"] * s, TURBOFAN["B"] * s
    Omega = uncertainty_omega(A, B) if scenario == "uncertain" else None
    linear = Plant(A=A, B=B, M=TURBOFAN["M"], eps=eps_true, Omega=Omega, **SIGNALS)
    name = f"turbofan {condition} {scenario}"
    return TurbofanCase(plant=linear, scale=s, name=name, **run)
