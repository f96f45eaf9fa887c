"""The nonlinear two-spool mixed-flow turbofan of the Rust core (docs/engine.md):
a plant for :func:`bomac.simulate`, its trims across the flight envelope and
its linearisation.

Its linearisation at sea level, full thrust, is calibrated to the paper's
(47); it is our model (an F404-class cycle we chose), not the paper's engine,
which the paper does not publish.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import _native
from .._checks import as_array, as_positive, as_vector
from ..errors import invalid
from ..plant import ACTUATOR_FIELDS, ActuatedPlant, arguments_in
from ..signals import Signals
from .protection import default_protection
from .units import SIGNALS

__all__ = [
    "EnginePlant",
    "default_protection",
    "ON_LIMIT",
    "trim",
    "engine_signals",
    "HEALTHY",
    "DEGRADED",
    "MONITORED",
    "DESIGN_N_F",
    "A8_SCHEDULE",
    "IDLE_N_F",
    "MIN_MARGIN",
    "a8_on_schedule",
    "corrected_fan_speed",
    "working_line_trim",
    "idle_deviation",
    "Feasibility",
    "feasible",
    "ReachableRegion",
    "reachable_region",
]

#: Design (full-thrust) fan speed at SLC, rpm: the paper's.
DESIGN_N_F = 10065.0

#: What a run does when the engine crosses a limit (surge, flame-out): stop
#: with the reason, or integrate on and record it in the monitored outputs.
ON_LIMIT = ("stop", "flag")

#: Health factors of a new engine.
HEALTHY: dict[str, float] = dict(fan_eff=1.0, fan_flow=1.0, hpc_eff=1.0, hpc_flow=1.0)

#: A worn engine (ours, in the range engine-health studies use): fan and HPC
#: efficiency and flow capacity 3 % down.
DEGRADED: dict[str, float] = dict(fan_eff=0.97, fan_flow=0.97, hpc_eff=0.97, hpc_flow=0.97)

#: The monitored outputs z, with units.
MONITORED = (
    "T_4 (K)",
    "thrust (kN)",
    "fan surge margin (%)",
    "HPC surge margin (%)",
    "P_3 (kPa)",
    "corrected N_c (% of design)",
    "fuel-air ratio (-)",
    "corrected N_f (% of design)",
    "N_c (% of design)",
)


def check_factors(name: str, factors: Mapping[str, Any]) -> None:
    """Refuses, as argument ``name``, a key of ``factors`` that is not a
    health factor of the engine (``HEALTHY``'s keys)."""
    unknown = sorted(set(factors) - set(HEALTHY))
    if unknown:
        raise invalid(name, f"unknown factor(s) {unknown}; factors are {sorted(HEALTHY)}")


def _health(health: Mapping[str, float] | None) -> tuple[float, float, float, float]:
    h = dict(HEALTHY)
    if health is not None:
        if not isinstance(health, Mapping):
            raise invalid(
                "health", f"must be a dict of {sorted(HEALTHY)}, got {type(health).__name__}"
            )
        check_factors("health", health)
        h.update({k: float(v) for k, v in health.items()})
    return h["fan_eff"], h["fan_flow"], h["hpc_eff"], h["hpc_flow"]


def _condition(mach: Any, altitude_m: Any) -> tuple[float, float]:
    mach = float(as_array("mach", mach))
    altitude = float(as_array("altitude_m", altitude_m))
    return mach, altitude


def trim(
    mach: float = 0.0,
    altitude_m: float = 0.0,
    N_f: float | None = None,
    W_f: float | None = None,
    A_8: float = 1.0,
    health: Mapping[str, float] | None = None,
) -> dict[str, float]:
    """The engine's steady state at a flight condition.

    Give the fan speed ``N_f`` (rpm; fuel flow is solved for) or the fuel
    flow ``W_f`` (kg/s; both speeds are solved for), with A₈ = ``A_8``·A₈d.

    Returns
    -------
    dict
        ``N_f``, ``N_c`` (rpm), ``W_f`` (kg/s), ``A_8``, ``A_8_design`` (m²),
        ``T_4`` (K), ``thrust_kN``, ``fan_surge_margin``,
        ``hpc_surge_margin`` (%), ``residual`` (max of the trim equations)
        and Newton ``iterations``.

    Examples
    --------
    >>> import bomac
    >>> fts = bomac.engine.trim(N_f=10065.0)
    >>> round(fts["N_c"]), round(fts["W_f"], 3), fts["residual"] < 1e-10
    (12832, 1.144, True)
    """
    if N_f is None and W_f is None:
        N_f = DESIGN_N_F
    mach, altitude = _condition(mach, altitude_m)
    return dict(
        _native.engine_trim(mach, altitude, N_f, W_f, as_positive("A_8", A_8), _health(health))
    )


@functools.lru_cache(maxsize=1)
def _design_point() -> dict[str, float]:
    """The engine's design point: its trim at SLC, design fan speed, A₈ = A₈d."""
    return trim()


def engine_signals(point: Mapping[str, float]) -> tuple[Signals, Signals]:
    """The engine's output and input signals about a trim ``point`` (a
    :func:`trim` result): trim = the point's N_f, N_c (rpm), W_f (kg/s) and
    A₈ (m²); scale = the design speeds and fuel flow and the engine's own
    design nozzle area A₈d, as the engine's normalised units are defined.

    Examples
    --------
    >>> import bomac
    >>> point = bomac.engine.trim(1.0, 10000.0)
    >>> out, inp = bomac.engine.engine_signals(point)
    >>> out.trim == (point["N_f"], point["N_c"]), inp.scale[1] == point["A_8_design"]
    (True, True)
    """
    design = _design_point()
    outputs = Signals.make(
        "output",
        2,
        SIGNALS["output_names"],
        SIGNALS["output_units"],
        scale=[design["N_f"], design["N_c"]],
        trim=[point["N_f"], point["N_c"]],
    )
    inputs = Signals.make(
        "input",
        2,
        SIGNALS["input_names"],
        SIGNALS["input_units"],
        scale=[design["W_f"], point["A_8_design"]],
        trim=[point["W_f"], point["A_8"]],
    )
    return outputs, inputs


class EnginePlant(ActuatedPlant):
    """The nonlinear turbofan behind the slow actuator (2), in normalised units
    about its own trim.

    States x = (N − N_trim)/N_design for the fan and core speeds, inputs
    u₁ = (W_f − W_f,trim)/W_f,design and u₂ = (A₈ − A₈,trim)/A₈d, about the
    engine's trim at the flight condition (by default at design fan speed
    with A₈ = A₈d); N_design, W_f,design are the design point's (10065 rpm,
    12832 rpm, 1.144 kg/s, the paper's) and A₈d the engine's own design
    nozzle area. Its signals say so: ``outputs`` and ``inputs`` have trim =
    :meth:`trim`'s N_f, N_c (rpm), W_f (kg/s), A₈ (m²) and those scales, so
    a physical value is trim + scale·x (:func:`engine_signals`). Tracked
    outputs y = x; monitored outputs z: T₄, thrust, fan and HPC surge margins
    (``MONITORED``). A state the gas path cannot be solved at, a surge
    margin below zero or a flame-out stops the run with the reason and the
    time.

    Parameters
    ----------
    mach, altitude_m : float
        Flight condition (ISA, ram inlet).
    health : dict, optional
        Engine health factors (``HEALTHY`` by default; ``DEGRADED`` for a worn
        engine).
    N_f, W_f : float, optional
        The trim: fan speed (rpm, default the design 10065) or fuel flow (kg/s).
    A_8 : float
        Nozzle area at trim as a fraction of its design value.
    M, eps, u_min, u_max, u_rate, noise_std, noise_seed
        The slow actuator, limits and sensor noise, as in :class:`bomac.Plant`
        (M default −20·I, eps 0.1).
    actuator : Actuator, optional
        The actuator as one :class:`bomac.Actuator` instead of M, eps, …, as
        in :class:`bomac.Plant`.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", plant="nonlinear")
    >>> res = case.simulate(record_every=1000)
    >>> res.monitored[0], res.z.shape, bool(res.z[:, 3].min() > 0)
    ('T_4 (K)', (31, 9), True)
    >>> case.plant.inputs.trim == (case.plant.trim()["W_f"], case.plant.trim()["A_8"])
    True
    """

    def __init__(
        self,
        mach: float = 0.0,
        altitude_m: float = 0.0,
        health: Mapping[str, float] | None = None,
        N_f: float | None = None,
        W_f: float | None = None,
        A_8: float = 1.0,
        M: Any = None,
        eps: Any = None,
        u_min: Any = None,
        u_max: Any = None,
        u_rate: Any = None,
        noise_std: Any = None,
        noise_seed: Any = None,
        on_limit: str = "stop",
        protection: Any = None,
        actuator: Any = None,
    ) -> None:
        if on_limit not in ON_LIMIT:
            raise invalid("on_limit", f"must be one of {list(ON_LIMIT)}, got {on_limit!r}")
        self.on_limit = on_limit
        self.mach, self.altitude_m = _condition(mach, altitude_m)
        self.health = dict(zip(HEALTHY, _health(health)))
        if N_f is None and W_f is None:
            N_f = DESIGN_N_F
        self.N_f, self.W_f = N_f, W_f
        self.A_8 = as_positive("A_8", A_8)
        self._init_actuator(
            2,
            2,
            actuator,
            arguments_in(locals(), ACTUATOR_FIELDS),
            defaults=dict(M=-20.0, eps=0.1),
        )
        self._core()  # trims now, so a condition the engine cannot hold fails here
        self.outputs, self.inputs = engine_signals(self.trim())
        self.monitored_labels = MONITORED
        if protection is not None:
            if isinstance(protection, str):
                if protection != "default":
                    raise invalid(
                        "protection",
                        f"must be 'default', a Protection or None, got {protection!r}",
                    )
                protection = default_protection(self)
            self.protection = self.with_protection(protection).protection
            self._core_cache = None

    n = 2
    m = 2
    q = 2

    def params(self) -> dict[str, Any]:
        """Constructor arguments, for :meth:`replace`."""
        p = self._actuator_params()
        for key in [k for k in p if k.startswith(("output_", "input_"))]:
            del p[key]  # the engine's signals are its trim's
        return dict(
            mach=self.mach,
            altitude_m=self.altitude_m,
            health=dict(self.health),
            N_f=self.N_f,
            W_f=self.W_f,
            A_8=self.A_8,
            on_limit=self.on_limit,
            protection=self.protection,
            **p,
        )

    def _build_core(self) -> Any:
        return _native.PlantCore.engine(
            self.mach,
            self.altitude_m,
            _health(self.health),
            self.N_f,
            self.W_f,
            self.A_8,
            self.actuator._core,
            flag_limits=self.on_limit == "flag",
        )

    def trim(self) -> dict[str, float]:
        """The steady state this plant is linearised about (x = 0, u = 0)."""
        return trim(self.mach, self.altitude_m, self.N_f, self.W_f, self.A_8, self.health)

    def linearization(self, delta: float = 1e-4, u0: Any = None) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) in the paper's normalised units (central differences of step
        ``delta`` with the gas path re-solved) at the trim, or with ``u0`` at
        the steady state the engine holds at input ``u0``
        (:meth:`steady_state`).

        The normalised units about another trim differ from this plant's by
        an offset only (the scales are the design point's), so the matrices
        there are this plant's at (x, u) = (steady_state(u0), u0).
        """
        delta = as_positive("delta", delta)
        n_f, w_f, a8 = self.N_f, self.W_f, self.A_8
        if u0 is not None:
            n_f, w_f, a8 = None, *self._physical_input(u0)
        A, B = _native.engine_linearize(
            self.mach, self.altitude_m, n_f, w_f, a8, _health(self.health), delta
        )
        return np.asarray(A), np.asarray(B)

    def _physical_input(self, u: Any) -> tuple[float, float]:
        """(W_f kg/s, A₈/A₈d) of a normalised input u (physical = trim + scale·u)."""
        ua = as_vector("u0", u, 2)
        w_f, a8 = (float(v) for v in self.inputs.to_physical(ua[None, :])[0])
        return w_f, a8 / float(self.inputs.scale[1])  # the A₈ scale is A₈d

    def steady_state(self, u0: Any) -> np.ndarray:
        """The state x (normalised, about this plant's trim) the engine holds
        in steady state at the actuator output ``u0``: its trim at that fuel
        flow and nozzle area.

        Raises
        ------
        InvalidInputError
            The engine has no steady state at ``u0``.

        Examples
        --------
        >>> import bomac
        >>> p = bomac.engine.EnginePlant()
        >>> [round(float(v), 12) for v in p.steady_state([0.0, 0.0])]
        [0.0, 0.0]
        """
        w_f, a8 = self._physical_input(u0)
        point = trim(self.mach, self.altitude_m, None, w_f, a8, self.health)
        speeds = np.array([point["N_f"], point["N_c"]])
        return np.asarray(self.outputs.to_normalised(speeds[None, :])[0], dtype=float)

    def derivative(self, t: float, x: Any, u: Any) -> np.ndarray:
        """ẋ of the engine at state ``x`` and actuator output ``u`` (normalised
        deviations from its trim), the gas path solved there; ``t`` is unused
        (the engine is autonomous). :func:`bomac.linearize` differentiates it
        away from the trim.

        Raises
        ------
        InvalidInputError
            The gas path cannot be solved at (x, u).

        Examples
        --------
        >>> import bomac
        >>> p = bomac.engine.EnginePlant()
        >>> [abs(round(float(v), 9)) for v in p.derivative(0.0, [0.0, 0.0], [0.0, 0.0])]
        [0.0, 0.0]
        """
        xa, ua = as_vector("x", x, 2), as_vector("u", u, 2)
        dx = _native.engine_derivative(
            self.mach,
            self.altitude_m,
            np.ascontiguousarray(xa),
            np.ascontiguousarray(ua),
            self.N_f,
            self.W_f,
            self.A_8,
            _health(self.health),
        )
        return np.asarray(dx, dtype=float)

    def output(self, x: Any, u: Any) -> np.ndarray:
        """The tracked outputs, y = x."""
        return np.array(as_vector("x", x, 2), dtype=float)

    def __repr__(self) -> str:
        worn = "" if self.health == HEALTHY else ", degraded"
        return (
            f"EnginePlant(Ma {self.mach:g}, {self.altitude_m:g} m{worn}, eps={self.eps}, "
            f"trim N_f={self.N_f if self.N_f is not None else 'W_f=' + str(self.W_f)})"
        )


# --- The engine's working line, idle, and the steady states it can hold -------------

#: The nozzle schedule of the working line (ours): pairs (corrected fan speed
#: N_f/√θ₂ as a fraction of design, A₈/A₈d), linear between them and constant
#: beyond the ends, calibrated with the fan (docs/engine.md) and read from the
#: core, its one owner. Read it through
#: :func:`a8_on_schedule`, not by index.
A8_SCHEDULE: tuple[tuple[float, float], ...] = tuple(zip(*_native.engine_a8_schedule()))

#: Idle power setting (ours): the fan at 70 % of its design speed.
IDLE_N_F = 0.70

#: The nozzle range :func:`feasible` searches, A₈/A₈d (ours).
A8_SEARCH = (0.40, 1.60)

#: Default minimum fan and HPC surge margin of a steady hold, % (ours).
MIN_MARGIN = 15.0


def corrected_fan_speed(N_f: float, mach: float = 0.0, altitude_m: float = 0.0) -> float:
    """Corrected fan speed N_f/√θ₂ (fraction of design) of a physical one.

    θ₂ = T_t2/288.15 K with a ram inlet (T_t2 = T_t0, ISA).

    Examples
    --------
    >>> corrected_fan_speed(0.7), round(corrected_fan_speed(0.7, 0.5, 5000.0), 4)
    (0.7, 0.7253)
    """
    from .atmosphere import total_ratios

    theta, _ = total_ratios(*_condition(mach, altitude_m))
    return float(N_f) / float(np.sqrt(theta))


def a8_on_schedule(corrected_N_f: float) -> float:
    """A₈/A₈d of the working line at a corrected fan speed (:data:`A8_SCHEDULE`).

    Parameters
    ----------
    corrected_N_f : float
        N_f/√θ₂ as a fraction of design (see :func:`corrected_fan_speed`).

    Examples
    --------
    >>> round(a8_on_schedule(0.7), 4), a8_on_schedule(1.0)
    (1.0194, 1.0)
    """
    speeds, ratios = zip(*A8_SCHEDULE)
    return float(np.interp(float(corrected_N_f), speeds, ratios))


@functools.lru_cache(maxsize=8192)
def _trim_cached(
    mach: float,
    altitude_m: float,
    N_f: float | None,
    W_f: float | None,
    A_8: float,
    health: tuple[float, float, float, float],
) -> tuple[tuple[str, float], ...]:
    return tuple(trim(mach, altitude_m, N_f, W_f, A_8, dict(zip(HEALTHY, health))).items())


def working_line_trim(
    N_f: float,
    mach: float = 0.0,
    altitude_m: float = 0.0,
    health: Mapping[str, float] | None = None,
) -> dict[str, float]:
    """The engine's steady state at fan speed ``N_f`` on its working line.

    The trim at N_f (a fraction of the design fan speed, physical, not
    corrected) with A₈ on :data:`A8_SCHEDULE`; cached, so calling it again is
    free.

    Returns
    -------
    dict
        As :func:`trim`, plus ``A_8_ratio`` (A₈/A₈d).

    Examples
    --------
    >>> idle = working_line_trim(IDLE_N_F)
    >>> round(idle["N_f"], 1), round(idle["A_8_ratio"], 3), idle["residual"] < 1e-10
    (7045.5, 1.019, True)
    """
    mach, altitude = _condition(mach, altitude_m)
    a8 = a8_on_schedule(corrected_fan_speed(N_f, mach, altitude))
    out = dict(_trim_cached(mach, altitude, float(N_f) * DESIGN_N_F, None, a8, _health(health)))
    out["A_8_ratio"] = a8
    return out


def _design() -> dict[str, float]:
    """The design point: the trim at SLC, design fan speed, A₈ = A₈d (cached)."""
    return dict(_trim_cached(0.0, 0.0, DESIGN_N_F, None, 1.0, _health(None)))


def _design_speeds() -> tuple[float, float]:
    """N_f and N_c of the design point, rpm: the scales of the state x."""
    design = _design()
    return float(design["N_f"]), float(design["N_c"])


def idle_deviation(plant: EnginePlant, N_f: float = IDLE_N_F) -> tuple[float, float]:
    """The engine's idle in ``plant``'s state units x = (N − N_trim)/N_design.

    Idle is the working-line trim (:func:`working_line_trim`) at fan speed
    ``N_f`` (fraction of design) with the plant's health and flight condition.

    Examples
    --------
    >>> x = idle_deviation(EnginePlant())
    >>> round(x[0], 12), round(x[1], 3)
    (-0.3, -0.225)
    """
    idle = working_line_trim(N_f, plant.mach, plant.altitude_m, plant.health)
    here = dict(
        _trim_cached(
            plant.mach,
            plant.altitude_m,
            None if plant.N_f is None else float(plant.N_f),
            None if plant.W_f is None else float(plant.W_f),
            float(plant.A_8),
            _health(plant.health),
        )
    )
    nf_d, nc_d = _design_speeds()
    return (idle["N_f"] - here["N_f"]) / nf_d, (idle["N_c"] - here["N_c"]) / nc_d


@dataclass(frozen=True)
class Feasibility:
    """Whether the engine can hold a pair of speeds in steady state, and why not.

    Attributes
    ----------
    feasible : bool
        A trim exists (some A₈ in :data:`A8_SEARCH`) with both surge margins
        at least ``min_margin``. Also the truth value of the object.
    reason : str
        One sentence: what holds it, or why it cannot be held.
    N_f, N_c : float
        The commanded speeds, fractions of design.
    A_8 : float
        A₈/A₈d of the trim found (or of the closest one: the highest or
        lowest N_c the engine reaches); NaN if none.
    W_f, T_4, fan_surge_margin, hpc_surge_margin : float
        Fuel flow (kg/s), T₄ (K) and margins (%) of that trim; NaN if none.
    trim : dict or None
        The :func:`trim` result of that point.
    """

    feasible: bool
    reason: str
    N_f: float
    N_c: float
    A_8: float = float("nan")
    W_f: float = float("nan")
    T_4: float = float("nan")
    fan_surge_margin: float = float("nan")
    hpc_surge_margin: float = float("nan")
    trim: dict[str, float] | None = None

    def __bool__(self) -> bool:
        return self.feasible


def _valid(tr: dict[str, float] | None) -> bool:
    """A trim the engine can run at: finite, and not past a surge line (a
    trim reports a surged point with its negative margin)."""
    return (
        tr is not None
        and all(np.isfinite(tr[k]) for k in ("N_c", "fan_surge_margin", "hpc_surge_margin", "T_4"))
        and min(tr["fan_surge_margin"], tr["hpc_surge_margin"]) >= 0.0
    )


def feasible(
    N_f: float,
    N_c: float,
    mach: float = 0.0,
    altitude_m: float = 0.0,
    health: Mapping[str, float] | None = None,
    min_margin: float = MIN_MARGIN,
    a8_range: tuple[float, float] = A8_SEARCH,
) -> Feasibility:
    """Can the engine hold fan speed ``N_f`` and core speed ``N_c`` in steady state?

    The pair is a steady state when some nozzle area gives it: a 1-D search
    over A₈ (a scan of ``a8_range`` in steps of 0.02·A₈d, then Brent's method
    in each bracket), each point a trim at N_f (:func:`trim`). It is
    feasible when one such trim has fan and HPC surge margins ≥
    ``min_margin``. A trim whose margins the map cannot give (NaN: past surge)
    counts as no trim.

    Parameters
    ----------
    N_f, N_c : float
        Fan and core speed as fractions of design (10065 rpm and 12832 rpm):
        0.70 is 70 %.
    mach, altitude_m : float
        Flight condition.
    health : dict, optional
        Engine health factors (``HEALTHY`` by default).
    min_margin : float, default 15
        Minimum fan and HPC surge margin, %.
    a8_range : (float, float), default (0.4, 1.6)
        A₈/A₈d range searched.

    Returns
    -------
    Feasibility

    Examples
    --------
    The mission's former idle (70 %, 85 %) is past the fold of the N_c(A₈)
    curve at N_f = 70 %:

    >>> res = feasible(0.70, 0.85)
    >>> res.feasible
    False
    >>> print(res.reason.replace(": ", ":\\n"))
    N_c 85.0 % at N_f 70.0 % is not a steady state at Ma 0, 0 m:
    the highest N_c any A8 holds is 78.0 % (A8 = 0.88·A8d, fan SM 11 %)
    >>> on_line = working_line_trim(0.70)["N_c"] / 12832.0
    >>> ok = feasible(0.70, on_line)
    >>> ok.feasible, round(ok.A_8, 3), bool(ok.fan_surge_margin > 15)
    (True, 1.019, True)
    """
    mach, altitude = _condition(mach, altitude_m)
    N_f, N_c = float(N_f), float(N_c)
    for name, v in (("N_f", N_f), ("N_c", N_c)):
        if not (np.isfinite(v) and 0.0 < v < 2.0):
            raise invalid(name, f"must be a fraction of design speed in (0, 2), got {v}")
    lo, hi = (float(a) for a in a8_range)
    if not (0.0 < lo < hi):
        raise invalid("a8_range", f"must be (low, high) with 0 < low < high, got {a8_range}")
    min_margin = float(min_margin)
    h = _health(health)
    nf_d, nc_d = _design_speeds()
    where = f"at Ma {mach:g}, {altitude:g} m"
    what = f"N_c {100 * N_c:.1f} % at N_f {100 * N_f:.1f} %"

    def at(a8: float) -> dict[str, float] | None:
        try:
            tr = dict(_trim_cached(mach, altitude, N_f * nf_d, None, float(a8), h))
        except ValueError:
            return None
        return tr if _valid(tr) else None

    grid = np.linspace(lo, hi, int(round((hi - lo) / 0.02)) + 1)
    trims = [at(a) for a in grid]
    nc = np.array([tr["N_c"] / nc_d if tr is not None else np.nan for tr in trims])
    ok = np.isfinite(nc)
    if not ok.any():
        return Feasibility(
            False,
            f"{what} is not a steady state {where}: the engine has no trim at N_f "
            f"{100 * N_f:.1f} % with A8 in [{lo:g}, {hi:g}]·A8d",
            N_f,
            N_c,
        )

    def f(a8: float) -> float:
        tr = at(a8)
        return np.nan if tr is None else tr["N_c"] / nc_d - N_c

    found: list[tuple[float, dict[str, float]]] = []
    for a in _roots(f, grid, nc - N_c, ok):
        root_trim = at(a)
        if root_trim is not None:
            found.append((a, root_trim))
    if found:
        a8, tr = max(found, key=lambda p: min(p[1]["fan_surge_margin"], p[1]["hpc_surge_margin"]))
        fan, hpc = tr["fan_surge_margin"], tr["hpc_surge_margin"]
        good = fan >= min_margin and hpc >= min_margin
        held = (
            f"{what} holds {where} with A8 = {a8:.3f}·A8d (fan SM {fan:.1f} %, HPC SM {hpc:.1f} %)"
        )
        if not good:
            low = "fan" if fan < min_margin else "HPC"
            held += f", but its {low} surge margin is below {min_margin:g} %"
        return _result(good, held, N_f, N_c, a8, tr)
    # No A8 gives N_c: say how far the engine gets.
    top = nc[ok].max() < N_c
    a8, tr, inner = _closest(at, f, grid, nc, ok, trims, top)
    extreme = "highest" if top else "lowest"
    scope = "any A8" if inner else f"any A8 in [{lo:g}, {hi:g}]·A8d"
    reason = (
        f"{what} is not a steady state {where}: the {extreme} N_c {scope} holds is "
        f"{100 * tr['N_c'] / nc_d:.1f} % (A8 = {a8:.2f}·A8d, fan SM "
        f"{tr['fan_surge_margin']:.0f} %)"
    )
    return _result(False, reason, N_f, N_c, a8, tr)


def _roots(f: Any, grid: np.ndarray, gap: np.ndarray, ok: np.ndarray) -> list[float]:
    """The A₈ where ``f`` (N_c(A₈) − N_c) is zero: grid points where it is, and
    Brent's method in each bracket of ``gap`` (f on the grid) that changes sign."""
    roots = []
    for k in range(len(grid) - 1):
        if not (ok[k] and ok[k + 1]):
            continue
        if gap[k] == 0.0:
            roots.append(float(grid[k]))
        elif gap[k] * gap[k + 1] < 0.0:
            try:
                from scipy import optimize  # on first use: it is slow to import

                roots.append(float(optimize.brentq(f, grid[k], grid[k + 1], xtol=1e-10)))
            except ValueError:  # a trim failed inside the bracket
                continue
    if ok[-1] and gap[-1] == 0.0:
        roots.append(float(grid[-1]))
    return roots


def _closest(
    at: Any, f: Any, grid: np.ndarray, nc: np.ndarray, ok: np.ndarray, trims: list, top: bool
) -> tuple[float, dict[str, float], bool]:
    """(A₈, trim, inner) of the highest N_c (``top``) or the lowest the engine
    holds, refined between the grid's neighbours when it lies inside the scan."""
    k = int(np.nanargmax(nc) if top else np.nanargmin(nc))
    a8, tr = float(grid[k]), trims[k]
    assert tr is not None  # k indexes a valid trim
    sign = -1.0 if top else 1.0
    inner = bool(0 < k < len(grid) - 1 and ok[k - 1] and ok[k + 1])
    if inner:
        from scipy import optimize  # on first use: it is slow to import

        best = optimize.minimize_scalar(
            lambda a: sign * (f(a) if np.isfinite(f(a)) else -sign * np.inf),
            bounds=(grid[k - 1], grid[k + 1]),
            method="bounded",
            options={"xatol": 1e-5},
        )
        cand = at(float(best.x))
        if cand is not None and sign * cand["N_c"] <= sign * tr["N_c"]:
            a8, tr = float(best.x), cand
    return a8, tr, inner


def _result(
    good: bool, reason: str, N_f: float, N_c: float, a8: float, tr: dict[str, float]
) -> Feasibility:
    return Feasibility(
        good,
        reason,
        N_f,
        N_c,
        A_8=a8,
        W_f=tr["W_f"],
        T_4=tr["T_4"],
        fan_surge_margin=tr["fan_surge_margin"],
        hpc_surge_margin=tr["hpc_surge_margin"],
        trim=tr,
    )


@dataclass(frozen=True)
class ReachableRegion:
    """The engine's steady states over a grid of fan speed × nozzle area.

    Arrays have shape (len(N_f grid), len(A₈ grid)); NaN where the engine has
    no trim (or the maps give no margin: past surge).

    Attributes
    ----------
    mach, altitude_m : float
    N_f_grid, A8_grid : ndarray
        Fan speed (fraction of design) and A₈/A₈d of the grid.
    N_f, N_c : ndarray
        Speeds, fractions of design.
    W_f, T_4 : ndarray
        Fuel flow (kg/s) and T₄ (K).
    fan_surge_margin, hpc_surge_margin : ndarray
        Surge margins, %.
    """

    mach: float
    altitude_m: float
    N_f_grid: np.ndarray
    A8_grid: np.ndarray
    N_f: np.ndarray
    N_c: np.ndarray
    W_f: np.ndarray
    T_4: np.ndarray
    fan_surge_margin: np.ndarray
    hpc_surge_margin: np.ndarray


def reachable_region(
    mach: float = 0.0,
    altitude_m: float = 0.0,
    N_f_grid: Any = None,
    A8_grid: Any = None,
    health: Mapping[str, float] | None = None,
) -> ReachableRegion:
    """The steady states (N_f, N_c) the engine can hold, with their margins.

    One trim per grid point (N_f, A₈); the (N_f, N_c) region is what the
    nozzle range spans at each fan speed.

    Parameters
    ----------
    mach, altitude_m : float
        Flight condition.
    N_f_grid : array_like, optional
        Fan speeds, fractions of design (default 0.60–1.00 in steps of 0.025).
    A8_grid : array_like, optional
        A₈/A₈d (default 0.50–1.50 in steps of 0.05).
    health : dict, optional
        Engine health factors.

    Returns
    -------
    ReachableRegion

    Examples
    --------
    >>> reg = reachable_region(N_f_grid=[0.7, 1.0], A8_grid=[0.8, 1.0])
    >>> reg.N_c.shape, round(float(reg.N_c[1, 1]), 4)
    ((2, 2), 1.0)
    """
    mach, altitude = _condition(mach, altitude_m)
    nf = as_array("N_f_grid", np.arange(0.60, 1.0001, 0.025) if N_f_grid is None else N_f_grid)
    a8 = as_array("A8_grid", np.arange(0.50, 1.5001, 0.05) if A8_grid is None else A8_grid)
    if nf.ndim != 1 or a8.ndim != 1 or nf.size == 0 or a8.size == 0:
        raise invalid("N_f_grid", "N_f_grid and A8_grid must be non-empty 1-D arrays")
    if np.any(a8 <= 0):
        raise invalid("A8_grid", "must be > 0")
    h = _health(health)
    nf_d, nc_d = _design_speeds()
    keys = ("N_f", "N_c", "W_f", "T_4", "fan_surge_margin", "hpc_surge_margin")
    out = {k: np.full((nf.size, a8.size), np.nan) for k in keys}
    for i, n in enumerate(nf):
        for j, a in enumerate(a8):
            try:
                tr = trim(mach, altitude, float(n) * nf_d, None, float(a), dict(zip(HEALTHY, h)))
            except ValueError:
                continue
            if not _valid(tr):
                continue
            for k in keys:
                out[k][i, j] = tr[k]
    out["N_f"] /= nf_d
    out["N_c"] /= nc_d
    return ReachableRegion(mach, altitude, nf, a8, **out)
