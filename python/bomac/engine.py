"""The nonlinear two-spool mixed-flow turbofan of the Rust core (docs/engine.md):
a plant for :func:`bomac.simulate`, its trims across the flight envelope and
its linearisation.

Its linearisation at sea level, full thrust, is calibrated to the paper's
(47); it is our model (an F404-class cycle we chose), not the paper's engine,
which the paper does not publish.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from . import _core
from .errors import invalid
from .plant import ActuatedPlant
from .turbofan_units import SIGNALS
from .validation import as_array, as_positive

__all__ = ["EnginePlant", "trim", "HEALTHY", "DEGRADED", "MONITORED", "DESIGN_N_F"]

#: Design (full-thrust) fan speed at SLC, rpm: the paper's.
DESIGN_N_F = 10065.0

#: Health factors of a new engine.
HEALTHY: dict[str, float] = dict(fan_eff=1.0, fan_flow=1.0, hpc_eff=1.0, hpc_flow=1.0)

#: A worn engine (ours, in the range engine-health studies use): fan and HPC
#: efficiency and flow capacity 3 % down.
DEGRADED: dict[str, float] = dict(fan_eff=0.97, fan_flow=0.97, hpc_eff=0.97, hpc_flow=0.97)

#: The monitored outputs z, with units.
MONITORED = ("T_4 (K)", "thrust (kN)", "fan surge margin (%)", "HPC surge margin (%)")


def _health(health: Mapping[str, float] | None) -> tuple[float, float, float, float]:
    h = dict(HEALTHY)
    if health is not None:
        if not isinstance(health, Mapping):
            raise invalid(
                "health", f"must be a dict of {sorted(HEALTHY)}, got {type(health).__name__}"
            )
        unknown = sorted(set(health) - set(HEALTHY))
        if unknown:
            raise invalid("health", f"unknown factor(s) {unknown}; factors are {sorted(HEALTHY)}")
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
        _core.engine_trim(mach, altitude, N_f, W_f, as_positive("A_8", A_8), _health(health))
    )


class EnginePlant(ActuatedPlant):
    """The nonlinear turbofan behind the slow actuator (2), in the paper's units.

    States x = (N − N_trim)/N_design for the fan and core speeds, inputs
    u₁ = (W_f − W_f,trim)/1.144 kg/s and u₂ = (A₈ − A₈,trim)/A₈d, about the
    engine's trim at the flight condition (by default at design fan speed
    with A₈ = A₈d). Tracked outputs y = x (N_f, N_c in rpm); monitored
    outputs z: T₄, thrust, fan and HPC surge margins (``MONITORED``). A
    state the gas path cannot be solved at, a surge margin below zero or a
    flame-out stops the run with the reason and the time.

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
        The slow actuator, limits and sensor noise, as in :class:`bomac.Plant`.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", controller="fixed", plant="nonlinear")
    >>> res = case.simulate(record_every=1000)
    >>> res.monitored[0], res.z.shape, bool(res.z[:, 3].min() > 0)
    ('T_4 (K)', (31, 4), True)
    """

    def __init__(
        self,
        mach: float = 0.0,
        altitude_m: float = 0.0,
        health: Mapping[str, float] | None = None,
        N_f: float | None = None,
        W_f: float | None = None,
        A_8: float = 1.0,
        M: Any = -20.0,
        eps: Any = 0.1,
        u_min: Any = None,
        u_max: Any = None,
        u_rate: Any = None,
        noise_std: Any = None,
        noise_seed: int = 0,
    ) -> None:
        self.mach, self.altitude_m = _condition(mach, altitude_m)
        self.health = dict(zip(HEALTHY, _health(health)))
        if N_f is None and W_f is None:
            N_f = DESIGN_N_F
        self.N_f, self.W_f = N_f, W_f
        self.A_8 = as_positive("A_8", A_8)
        self._init_actuator(2, 2, M, eps, u_min, u_max, u_rate, noise_std, noise_seed)
        self._init_signals(
            2,
            2,
            SIGNALS["output_names"],
            SIGNALS["output_units"],
            SIGNALS["output_scale"],
            SIGNALS["input_names"],
            SIGNALS["input_units"],
            SIGNALS["input_scale"],
        )
        self.monitored_labels = MONITORED
        self._core()  # trims now, so a condition the engine cannot hold fails here

    n = 2
    m = 2
    q = 2

    def params(self) -> dict[str, Any]:
        """Constructor arguments, for :meth:`replace`."""
        p = self._actuator_params()
        for key in [k for k in p if k.startswith(("output_", "input_"))]:
            del p[key]  # the engine's signals are fixed
        return dict(
            mach=self.mach,
            altitude_m=self.altitude_m,
            health=dict(self.health),
            N_f=self.N_f,
            W_f=self.W_f,
            A_8=self.A_8,
            **p,
        )

    def _build_core(self) -> Any:
        return _core.PlantCore.engine(
            self.mach,
            self.altitude_m,
            _health(self.health),
            self.N_f,
            self.W_f,
            self.A_8,
            self.M,
            self.eps,
            **self._actuator_core_args(),
        )

    def trim(self) -> dict[str, float]:
        """The steady state this plant is linearised about (x = 0, u = 0)."""
        return trim(self.mach, self.altitude_m, self.N_f, self.W_f, self.A_8, self.health)

    def linearization(self, delta: float = 1e-4) -> tuple[np.ndarray, np.ndarray]:
        """(A, B) at the trim in the paper's normalised units (central
        differences of step ``delta`` with the gas path re-solved)."""
        A, B = _core.engine_linearize(
            self.mach,
            self.altitude_m,
            self.N_f,
            self.W_f,
            self.A_8,
            _health(self.health),
            as_positive("delta", delta),
        )
        return np.asarray(A), np.asarray(B)

    def __repr__(self) -> str:
        worn = "" if self.health == HEALTHY else ", degraded"
        return (
            f"EnginePlant(Ma {self.mach:g}, {self.altitude_m:g} m{worn}, eps={self.eps}, "
            f"trim N_f={self.N_f if self.N_f is not None else 'W_f=' + str(self.W_f)})"
        )
