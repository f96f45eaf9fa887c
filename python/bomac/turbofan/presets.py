"""The paper's turbofan case (its section IV): model (47), controller, mission,
flight conditions.

Everything here marked "ours" is a choice of this package, not the paper's:
the mission timing, the flight-condition model and the scenarios.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from .. import commands
from ..case import Case
from ..controllers import Bomac, Controller, Fixed, Mrac, Ocm
from ..errors import invalid
from ..plant import Plant
from ..signals import Signals
from . import baselines as turbofan_baselines
from .atmosphere import similarity_scale
from .health import HEALTH_RANGE as HEALTH_RANGE
from .health import health_monte_carlo as health_monte_carlo

# Re-exported: the turbofan's design values and signals are part of this module's API.
from .model import CONDITIONS as CONDITIONS
from .model import TURBOFAN as TURBOFAN
from .units import DESIGN_U as DESIGN_U
from .units import DESIGN_X as DESIGN_X
from .units import INPUT_NAMES as INPUT_NAMES
from .units import INPUT_UNITS as INPUT_UNITS
from .units import OUTPUT_NAMES as OUTPUT_NAMES
from .units import OUTPUT_UNITS as OUTPUT_UNITS
from .units import SIGNALS as SIGNALS

__all__ = [
    "TURBOFAN",
    "CONDITIONS",
    "SCENARIOS",
    "TurbofanCase",
    "turbofan",
    "mission",
    "mission_breakpoints",
    "idle_command",
    "check_mission",
    "Hold",
    "LEGACY_IDLE",
    "IDLE_N_F",
    "MISSION_T_END",
    "uncertainty_omega",
    "TURBOFAN_DRAW",
    "HEALTH_RANGE",
    "health_monte_carlo",
]

#: Idle power setting (ours): the fan at 70 % of its design speed. The idle
#: command is the plant's own steady state there (:func:`idle_command`).
IDLE_N_F = 0.70

#: The mission's previous idle command, N_f = 70 %, N_c = 85 % (ours), kept
#: only to reproduce results pinned with it. Not a steady state of the engine
#: (past the fold of its N_c(A₈) curve at 70 % fan speed), and (47) holds it
#: only with the nozzle closed to 62 %: never the default.
LEGACY_IDLE = (-0.30, -0.15)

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

#: The turbofan's Monte Carlo draws (ours), for :func:`bomac.monte_carlo`:
#: ``monte_carlo(case, n, seed, **TURBOFAN_DRAW)``. On top of the matched
#: uncertainty (entries within ±0.3·‖B⁺A‖₂) and the actuator (ε from half
#: the case's to the case's), each draw scales A and B by a flight-condition
#: similarity s ∈ (0.5, 1) (section IV's A·s, B·s, :func:`similarity_scale`),
#: which is this engine's and no other plant's.
TURBOFAN_DRAW: Mapping[str, Any] = MappingProxyType(
    {"omega_bound": 0.3, "eps_range": None, "scale_range": (0.5, 1.0)}
)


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


def _linear_idle(plant: Plant, N_f: float) -> tuple[float, ...]:
    """The linear plant's steady state with the first output at ``N_f − 1``
    and the second input at trim: y = C x, x = −(A + BΛΩᵀ)⁻¹ BΛ e₁ · k."""
    BL = plant.B @ plant.Lambda
    A_true = plant.A + BL @ plant.Omega.T
    try:
        direction = -np.linalg.solve(A_true, BL[:, 0])
    except np.linalg.LinAlgError:
        raise invalid("plant", "its A + BΛΩᵀ is singular: it has no working line") from None
    y = plant.C @ direction
    if not abs(y[0]) > 1e-12 * max(1.0, float(np.abs(y).max())):
        raise invalid("plant", "its first input does not move its first output in steady state")
    return tuple(float(v) for v in (N_f - 1.0) / y[0] * y)


@functools.lru_cache(maxsize=1)
def _paper_idle(N_f: float) -> tuple[float, ...]:
    return _linear_idle(Plant(A=TURBOFAN["A"], B=TURBOFAN["B"], M=TURBOFAN["M"], eps=1.0), N_f)


def idle_command(plant: Any = None, N_f: float = IDLE_N_F) -> tuple[float, ...]:
    """The idle command of a plant: its own steady state at fan speed ``N_f``.

    Ours: idle is the point of the plant's working line where the fan runs
    at ``N_f`` (a fraction of design), in the plant's normalised deviation
    units (r = 0 is the trim).

    * A linear :class:`~bomac.Plant` (such as (47), at any flight condition
      and scenario): the steady state of ẋ = A x + BΛ(u + Ωᵀx) with the
      nozzle (the second input) at trim, u = (δW_f, 0): x ∝ −(A + BΛΩᵀ)⁻¹BΛe₁,
      scaled so that the first output is ``N_f − 1``; y = C x. Scaling A and
      B by the flight-condition factor s leaves it unchanged.
    * An :class:`~bomac.engine.EnginePlant`: the engine's trim at ``N_f``
      with A₈ on its schedule (:func:`bomac.engine.working_line_trim`), as a
      deviation x = (N − N_trim)/N_design from the plant's trim.

    Parameters
    ----------
    plant : Plant or EnginePlant, optional
        Default: the paper's (47) at sea level.
    N_f : float, default 0.70
        Idle fan speed, fraction of design.

    Returns
    -------
    tuple of float
        One value per tracked output.

    Examples
    --------
    >>> import bomac
    >>> [round(v, 4) for v in idle_command()]  # (47): ΔN_c/ΔN_f ≈ 0.80
    [-0.3, -0.2409]
    >>> engine = bomac.engine.EnginePlant()
    >>> [round(v, 3) for v in idle_command(engine)]  # N_c 77.5 % at SLC
    [-0.3, -0.225]
    """
    N_f = float(N_f)
    if not 0.0 < N_f < 2.0:
        raise invalid("N_f", f"must be a fraction of design speed in (0, 2), got {N_f}")
    if plant is None:
        return _paper_idle(N_f)
    from .engine import EnginePlant, idle_deviation

    if isinstance(plant, EnginePlant):
        return tuple(float(v) for v in idle_deviation(plant, N_f))
    if isinstance(plant, Plant):
        return _linear_idle(plant, N_f)
    raise invalid(
        "plant", f"must be a bomac.Plant or bomac.engine.EnginePlant, got {type(plant).__name__}"
    )


@dataclass(frozen=True)
class Hold:
    """One hold of a command and whether the plant can keep it in steady state.

    Attributes
    ----------
    t_start, t_end : float
        When the hold starts and ends, s.
    r : tuple of float
        The held command.
    feasible : bool
    reason : str
        What holds it, or why it cannot be held.
    u : tuple of float
        The steady-state input that holds it (normalised units; NaN if none).
    """

    t_start: float
    t_end: float
    r: tuple[float, ...]
    feasible: bool
    reason: str
    u: tuple[float, ...]


def _holds(t: np.ndarray, r: np.ndarray) -> list[tuple[float, float, np.ndarray]]:
    """Maximal runs of two or more equal consecutive samples of r."""
    same = np.all(r[1:] == r[:-1], axis=1)
    out, k = [], 0
    while k < same.size:
        if not same[k]:
            k += 1
            continue
        j = k
        while j < same.size and same[j]:
            j += 1
        out.append((float(t[k]), float(t[j]), r[k]))
        k = j
    return out


def _fmt(v: Any) -> str:
    return "(" + ", ".join(f"{float(x):.4g}" for x in v) + ")"


def _limits_text(plant: Any, u: np.ndarray) -> str:
    """Why ``u`` is outside the plant's actuator limits, or ""."""
    names = plant.inputs.names
    for i, v in enumerate(u):
        if v < plant.u_min[i]:
            return f"needs {names[i]} u{i + 1} = {v:.4g}, below u_min = {plant.u_min[i]:.4g}"
        if v > plant.u_max[i]:
            return f"needs {names[i]} u{i + 1} = {v:.4g}, above u_max = {plant.u_max[i]:.4g}"
    return ""


def _check_hold(plant: Any, r: np.ndarray, min_margin: float) -> tuple[bool, str, np.ndarray]:
    from .engine import EnginePlant, _design, feasible

    if isinstance(plant, EnginePlant):
        here, design = plant.trim(), _design()
        N_f = (here["N_f"] + r[0] * design["N_f"]) / design["N_f"]
        N_c = (here["N_c"] + r[1] * design["N_c"]) / design["N_c"]
        res = feasible(N_f, N_c, plant.mach, plant.altitude_m, plant.health, min_margin)
        if res.trim is None:
            return False, res.reason, np.full(2, np.nan)
        u = np.array(
            [
                (res.W_f - here["W_f"]) / design["W_f"],
                res.A_8 - here["A_8"] / here["A_8_design"],
            ]
        )
        why = _limits_text(plant, u) if res.feasible else ""
        return res.feasible and not why, res.reason + (f"; it {why}" if why else ""), u
    if not isinstance(plant, Plant):
        raise invalid(
            "plant",
            f"must be a bomac.Plant or bomac.engine.EnginePlant, got {type(plant).__name__}",
        )
    BL = plant.B @ plant.Lambda
    n, m, q = plant.n, plant.m, plant.q
    K = np.block([[plant.A + BL @ plant.Omega.T, BL], [plant.C, np.zeros((q, m))]])
    rhs = np.concatenate([np.zeros(n), r])
    z = np.linalg.lstsq(K, rhs, rcond=None)[0]
    if not np.allclose(K @ z, rhs, rtol=0.0, atol=1e-9 * (1.0 + float(np.abs(r).max()))):
        return False, f"r = {_fmt(r)} is not a steady state of the plant", np.full(m, np.nan)
    u = z[n:]
    why = _limits_text(plant, u)
    if why:
        return False, f"r = {_fmt(r)} is a steady state only with u = {_fmt(u)}: it {why}", u
    return True, f"r = {_fmt(r)} holds with u = {_fmt(u)}", u


def check_mission(
    plant: Any,
    t: Any,
    r: Any,
    min_margin: float = 15.0,
    refuse: bool = True,
    name: str = "r",
) -> list[Hold]:
    """Check that the plant can hold every hold of a command in steady state.

    A hold is a run of equal consecutive samples of ``r``. On a linear
    :class:`~bomac.Plant` it is feasible when a steady state x, u of
    ẋ = A x + BΛ(u + Ωᵀx) with C x = r exists and u is inside the actuator
    limits (if any). On an :class:`~bomac.engine.EnginePlant` it is feasible
    when the engine has a trim there with fan and HPC surge margins of at
    least ``min_margin`` and inputs inside the limits
    (:func:`bomac.engine.feasible`).

    Parameters
    ----------
    plant : Plant or EnginePlant
    t : (N,) array_like
        Sample times, s.
    r : (N, q) array_like
        Command, the plant's normalised deviation units.
    min_margin : float, default 15
        Minimum surge margin of an engine hold, %.
    refuse : bool, default True
        Raise :class:`~bomac.errors.InvalidInputError` (naming ``name``) at the
        first hold that is not feasible; with False, return them all labelled.
    name : str, default "r"
        The argument named in the error.

    Returns
    -------
    list of Hold

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", t_end=3.0)
    >>> [h.feasible for h in check_mission(case.plant, case.t, case.r)]
    [True, True, True]
    >>> tight = case.plant.replace(u_min=[-0.5, -0.2])
    >>> t, r = mission(dt=0.5, idle=LEGACY_IDLE)
    >>> try:
    ...     check_mission(tight, t, r)
    ... except bomac.InvalidInputError as err:
    ...     print(str(err).replace(": ", "\\n"))
    r
    the hold at t = 10–20 s is infeasible
    r = (-0.3, -0.15) is a steady state only with u = (-0.7896, -0.3777)
    it needs W_f u1 = -0.7896, below u_min = -0.5
    >>> holds = check_mission(tight, t, r, refuse=False)
    >>> [h.feasible for h in holds], holds[1].t_start, holds[1].t_end
    ([True, False, True], 10.0, 20.0)
    """
    t_arr = np.asarray(t, dtype=float).ravel()
    r_arr = np.asarray(r, dtype=float)
    if r_arr.ndim == 1:
        r_arr = r_arr[:, None]
    if r_arr.shape[0] != t_arr.size:
        raise invalid(name, f"has {r_arr.shape[0]} samples but t has {t_arr.size}")
    if r_arr.shape[1] != plant.q:
        raise invalid(name, f"has {r_arr.shape[1]} commands but the plant has q={plant.q}")
    out = []
    seen: dict[tuple[float, ...], tuple[bool, str, np.ndarray]] = {}
    for t0, t1, value in _holds(t_arr, r_arr):
        key = tuple(float(v) for v in value)
        if key not in seen:
            seen[key] = _check_hold(plant, value, float(min_margin))
        ok, reason, u = seen[key]
        if refuse and not ok:
            raise invalid(name, f"the hold at t = {t0:g}–{t1:g} s is infeasible: {reason}")
        out.append(Hold(t0, t1, key, ok, reason, tuple(float(v) for v in u)))
    return out


def mission(
    dt: float = 1e-3,
    t_end: float = MISSION_T_END,
    idle: tuple[float, ...] | None = None,
    breakpoints: tuple[float, float, float, float] | None = None,
    plant: Any = None,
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
    idle : tuple of float, optional
        The idle command, one value per output, in the plant's normalised
        deviation units (default: ``plant``'s own idle, :func:`idle_command`).
    breakpoints : (4,) tuple of float, optional
        Start and end of the ramp down, start and end of the ramp up, s
        (default :func:`mission_breakpoints` of ``t_end``).
    plant : Plant or EnginePlant, optional
        The plant whose idle the mission flies when ``idle`` is not given
        (default the paper's (47) at sea level).

    Returns
    -------
    t : (N+1,) ndarray
    r : (N+1, 2) ndarray
        Normalised deviation from trim.

    Examples
    --------
    Idle is (47)'s own steady state at N_f = 70 % with the nozzle at trim:

    >>> t, r = mission(dt=0.5)
    >>> float(t[-1]), np.round(r[t == 15.0], 4).tolist()
    (30.0, [[-0.3, -0.2409]])
    >>> mission(dt=0.5, idle=LEGACY_IDLE)[1][t == 15.0].tolist()
    [[-0.3, -0.15]]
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
    if idle is None:
        idle = idle_command(plant)
    # The fraction of the way to idle, as a breakpoint profile; r = frac·idle.
    t, frac = commands.profile([(0.0, 0.0), (b0, 0.0), (b1, 1.0), (b2, 1.0), (b3, 0.0)], dt, t_end)
    r = frac * np.asarray(idle, dtype=float)[None, :]
    return t, r


@dataclass(kw_only=True, repr=False, eq=False)  # Case's value equality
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
    *,
    plant: Any = None,
    signals: Signals | None = None,
) -> dict[str, np.ndarray]:
    """Turbofan actuator limits in physical units → :class:`Plant` keywords.

    A position limit converts as u = (value − trim)/scale and a rate limit as
    rate/scale, with the trim and scale of the plant's input signals: the
    linear turbofan's (trim = scale = the design values 1.144 kg/s and
    0.298058 m²) by default, or an engine's own (its W_f and A₈ at trim,
    the design fuel flow and its own A₈d) with ``plant=``.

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
    plant : Plant or EnginePlant, optional
        The plant the limits are for; its ``inputs`` convert them.
    signals : Signals, optional
        The input signals to convert with, instead of ``plant``'s.

    Returns
    -------
    dict
        ``u_min``, ``u_max``, ``u_rate`` in normalised units.

    Examples
    --------
    >>> lim = actuator_limits(W_f=(0.5, 1.2), W_f_rate=0.2)
    >>> [round(float(v), 4) for v in lim["u_min"]], [round(float(v), 4) for v in lim["u_rate"]]
    ([-0.5629, -inf], [0.1748, inf])

    On the engine at Ma 1.0 / 10 km, about its own trim:

    >>> import bomac
    >>> engine = bomac.engine.EnginePlant(mach=1.0, altitude_m=10000.0)
    >>> point = engine.trim()
    >>> lim = actuator_limits(A_8=(0.9 * point["A_8"], 1.2 * point["A_8"]), plant=engine)
    >>> [round(float(v), 6) for v in lim["u_min"]], [round(float(v), 6) for v in lim["u_max"]]
    ([-inf, -0.1], [inf, 0.2])
    """
    if plant is not None and signals is not None:
        raise invalid("signals", "give plant or signals, not both")
    if signals is None:
        if plant is None:
            signals = Signals.make(
                "input",
                2,
                SIGNALS["input_names"],
                SIGNALS["input_units"],
                SIGNALS["input_scale"],
                SIGNALS["input_trim"],
            )
        else:
            signals = getattr(plant, "inputs", None)
            if not isinstance(signals, Signals):
                raise invalid(
                    "plant", f"must be a plant with input signals, got {type(plant).__name__}"
                )
    if not isinstance(signals, Signals):
        raise invalid("signals", f"must be a Signals, got {type(signals).__name__}")
    if signals.names != INPUT_NAMES:
        raise invalid(
            "plant" if plant is not None else "signals",
            f"must have the turbofan's inputs {list(INPUT_NAMES)}, got {list(signals.names)}",
        )
    u_min = np.full(2, -np.inf)
    u_max = np.full(2, np.inf)
    u_rate = np.full(2, np.inf)
    for i, (name, pos, rate) in enumerate((("W_f", W_f, W_f_rate), ("A_8", A_8, A_8_rate))):
        if pos is not None:
            try:
                lo, hi = (float(v) for v in pos)
            except (TypeError, ValueError):
                raise invalid(name, f"must be (min, max), got {pos!r}") from None
            if not lo < hi:
                raise invalid(name, f"must have min < max, got ({lo}, {hi})")
            u_min[i] = signals.to_normalised(lo, i)
            u_max[i] = signals.to_normalised(hi, i)
        if rate is not None:
            u_rate[i] = float(rate) / signals.scale[i]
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
    idle: tuple[float, ...] | None = None,
    check: bool = True,
    protection: bool | None = None,
    on_limit: str = "stop",
    breakpoints: tuple[float, float, float, float] | None = None,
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
    idle : (2,) tuple of float, optional
        The idle command in the plant's normalised deviation units (default:
        the true plant's own idle at this condition and scenario,
        :func:`idle_command`).
    check : bool, default True
        Refuse an explicit ``idle`` the true plant cannot hold in steady state
        (:func:`check_mission`: on the engine, no trim with fan and HPC surge
        margins ≥ 15 %; on (47), inputs outside any actuator limits). False
        flies it anyway, e.g. ``idle=LEGACY_IDLE`` to reproduce earlier results.
    protection : bool, optional
        Fly the engine with its default limit protection and a hedged law
        (:func:`bomac.engine.default_protection`; docs/engine.md, "Limit
        protection"). Default: on for the engine; the linear plant has no
        monitored outputs for it, so True there is refused.
    on_limit : {"stop", "flag"}
        On the engine: stop at surge or flame-out with the reason, or fly on
        and record the exceedance in the monitored outputs.
    breakpoints : (4,) tuple of float, optional
        The mission's ramps, as :func:`mission` takes them (default
        :func:`mission_breakpoints` of ``t_end``).

    Returns
    -------
    TurbofanCase

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan(condition="ma1.0-h10")
    >>> round(case.scale, 3), case.r.shape
    (0.512, (30001, 2))

    An explicit idle the engine cannot hold is refused before the run:

    >>> try:
    ...     bomac.presets.turbofan(plant="nonlinear", idle=bomac.presets.LEGACY_IDLE)
    ... except bomac.InvalidInputError as err:
    ...     print(str(err).replace(": ", "\\n"))
    idle
    the hold at t = 10–20 s is infeasible
    N_c 85.0 % at N_f 70.0 % is not a steady state at Ma 0, 0 m
    the highest N_c any A8 holds is 78.0 % (A8 = 0.88·A8d, fan SM 11 %)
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
    if idle is not None:
        idle = tuple(float(v) for v in np.asarray(idle, dtype=float).ravel())
        if len(idle) != 2 or not all(np.isfinite(idle)):
            raise invalid("idle", f"must be 2 finite values (N_f, N_c deviations), got {idle}")
    # Checks dt, t_end and the breakpoints before a trim.
    mission(dt=dt, t_end=t_end, idle=(0.0, 0.0), breakpoints=breakpoints)
    # What the linear and the engine case share.
    run: dict[str, Any] = dict(controller=ctrl, dt=dt, condition=condition, scenario=scenario)
    eps_true = DEGRADED_EPS if scenario == "degraded-actuator" else TURBOFAN["eps"]
    if plant == "nonlinear":
        from .engine import DEGRADED, EnginePlant

        mach, altitude = CONDITIONS[condition]
        protected = protection is None or bool(protection)
        true = EnginePlant(
            mach=mach,
            altitude_m=altitude,
            health=DEGRADED if scenario == "degraded-engine" else None,
            M=TURBOFAN["M"],
            eps=eps_true,
            on_limit=on_limit,
            protection="default" if protected else None,
        )
        unprotected = "" if protected else ", unprotected"
        name = f"turbofan {condition} {scenario} (engine{unprotected})"
        t, r = _flown_mission(true, dt, t_end, idle, check, breakpoints)
        return TurbofanCase(plant=true, scale=1.0, name=name, t=t, r=r, **run)
    if protection:
        raise invalid(
            "protection", "needs monitored outputs: the linear plant (47) has none (use the engine)"
        )
    s = similarity_scale(*CONDITIONS[condition])
    A, B = TURBOFAN["A"] * s, TURBOFAN["B"] * s
    Omega = uncertainty_omega(A, B) if scenario == "uncertain" else None
    linear = Plant(A=A, B=B, M=TURBOFAN["M"], eps=eps_true, Omega=Omega, **SIGNALS)
    name = f"turbofan {condition} {scenario}"
    t, r = _flown_mission(linear, dt, t_end, idle, check, breakpoints)
    return TurbofanCase(plant=linear, scale=s, name=name, t=t, r=r, **run)


def _flown_mission(
    true: Any,
    dt: float,
    t_end: float,
    idle: tuple[float, ...] | None,
    check: bool,
    breakpoints: tuple[float, float, float, float] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The mission to ``true``'s own idle, or to an explicit ``idle`` it can hold."""
    if idle is None:
        return mission(dt=dt, t_end=t_end, plant=true, breakpoints=breakpoints)
    t, r = mission(dt=dt, t_end=t_end, idle=idle, breakpoints=breakpoints)
    if check:  # the idle hold only: the FTS hold is the plant's own trim
        at_idle = np.all(r == np.asarray(idle), axis=1)
        check_mission(true, t[at_idle], r[at_idle], name="idle")
    return t, r
