"""The engine's default limit protection (docs/engine.md, "Limit
protection"): the limits, schedules and regulator gains of
:func:`default_protection`, all ours, in the form engine controls use
(min–max selection of limit regulators, and acceleration/deceleration
schedules of fuel flow over compressor delivery pressure W_f/P₃ against
corrected core speed).
"""

from __future__ import annotations

import functools
from typing import Any

import numpy as np

from .. import _native
from ..protection import Protection, Regulator, Schedule

__all__ = [
    "LIMITS",
    "GAINS",
    "SCHEDULE_FACTORS",
    "NOZZLE_RANGE",
    "default_protection",
    "working_line_ratio",
    "nozzle_range",
]

#: Limits (ours). T₄: 1800 K, about 95 K over the new engine's full-thrust
#: T₄ (1706 K at sea level): the margin engine deterioration consumes (our
#: 3 %-degraded engine needs 1788 K for design fan speed at sea level), as a
#: turbine temperature limit is a fixed hardware limit set with margin above a
#: new engine's take-off temperature. HPC and fan surge margins kept above
#: transient allowances; core overspeed 2 %; the fuel–air ratio 50 % above the
#: model's lean flame-out limit (0.004).
LIMITS: dict[str, float] = dict(
    T_4_max=1800.0,
    hpc_sm_min=8.0,
    fan_sm_min=8.0,
    N_c_max=102.0,
    far_min=0.006,
)

#: Regulator gains (ours), normalised input per unit of margin: each closes
#: its limit loop through the slow actuator at about 2–6 rad/s, from the
#: engine's gains at sea-level full thrust (T₄ ≈ 300–1000 K, HPC SM ≈ 30 %,
#: fuel–air ratio ≈ 0.1 per unit of u₁; fan SM ≈ 170 % per unit of u₂).
GAINS: dict[str, float] = dict(
    T_4_max=2e-3,
    hpc_sm_min=0.05,
    fan_sm_min=0.03,
    N_c_max=0.05,
    far_min=20.0,
)

#: Acceleration and deceleration schedules as multiples of the sea-level
#: working line's W_f/P₃ at the same corrected core speed (ours: typical
#: transient fuel margins).
SCHEDULE_FACTORS: dict[str, float] = dict(accel=1.25, decel=0.6)

#: The nozzle's range (ours): A₈ between these multiples of its working-line
#: schedule (`bomac.engine.A8_SCHEDULE`) at the same corrected fan speed, the
#: travel of a dry engine's variable convergent nozzle.
NOZZLE_RANGE: dict[str, float] = dict(min=0.8, max=1.5)

#: Fan speeds (fraction of design) the working line is sampled at.
_WORKING_LINE_N_F = (0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95, 1.0, 1.05)


@functools.lru_cache(maxsize=4)
def working_line_ratio(
    health: tuple[float, float, float, float] = (1.0, 1.0, 1.0, 1.0),
) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The sea-level working line (A₈ = A₈d) as (corrected N_c %, W_f/P₃ in
    kg/s per kPa), sorted by speed: the base of the fuel schedules.

    Examples
    --------
    >>> ncc, ratio = working_line_ratio()
    >>> len(ncc) == len(ratio) and all(b > a for a, b in zip(ncc, ncc[1:]))
    True
    """
    points = []
    for frac in _WORKING_LINE_N_F:
        try:
            t = _native.engine_trim(0.0, 0.0, 10065.0 * frac, None, 1.0, health)
        except ValueError:
            continue  # a point the engine cannot hold is left out
        ncc, ratio = t["N_c_corrected_pct"], t["W_f"] / t["P_3_kPa"]
        if np.isfinite(ncc) and np.isfinite(ratio):
            points.append((ncc, ratio))
    points.sort()
    ncc_t = tuple(p[0] for p in points)
    keep = [0] + [i for i in range(1, len(points)) if ncc_t[i] > ncc_t[i - 1]]
    return tuple(ncc_t[i] for i in keep), tuple(points[i][1] for i in keep)


@functools.lru_cache(maxsize=1)
def nozzle_range() -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    """The nozzle's range as (corrected N_f %, A₈ min m², A₈ max m²): the
    working-line schedule times ``NOZZLE_RANGE``, in m² of the engine's A₈d.

    Examples
    --------
    >>> speeds, lo, hi = nozzle_range()
    >>> all(a < b for a, b in zip(lo, hi))
    True
    """
    speeds, ratios = _native.engine_a8_schedule()
    a8d = _native.engine_trim(0.0, 0.0, 10065.0, None, 1.0, (1.0, 1.0, 1.0, 1.0))["A_8_design"]
    pct = tuple(100.0 * s for s in speeds)
    lo = tuple(NOZZLE_RANGE["min"] * r * a8d for r in ratios)
    hi = tuple(NOZZLE_RANGE["max"] * r * a8d for r in ratios)
    return pct, lo, hi


def default_protection(plant: Any = None, hedge: bool = True) -> Protection:
    """The engine's documented default protection (all values ours).

    On fuel flow W_f: acceleration (upper) and deceleration (lower)
    schedules of W_f/P₃ against corrected core speed; regulators for T₄,
    HPC surge margin and core overspeed (upper bounds) and for the lean
    fuel–air ratio (a lower bound). On the nozzle area A₈: its range
    schedule against corrected fan speed (both bounds) and a fan surge
    margin regulator that opens the nozzle (a lower bound). See ``LIMITS``,
    ``GAINS``, ``SCHEDULE_FACTORS`` and ``NOZZLE_RANGE``.

    Parameters
    ----------
    plant : EnginePlant, optional
        Unused today (the schedules are in ratio units, valid at every
        flight condition); kept so a plant-specific default can follow.
    hedge : bool, default True
        Pseudo-control hedging of the adaptive law.

    Examples
    --------
    >>> p = default_protection()
    >>> p.names[:2], p.hedge
    (('T_4 max', 'HPC surge margin min'), True)
    """
    del plant
    ncc, ratio = working_line_ratio()
    accel = tuple(SCHEDULE_FACTORS["accel"] * r for r in ratio)
    decel = tuple(SCHEDULE_FACTORS["decel"] * r for r in ratio)
    L, G = LIMITS, GAINS
    regulators = (
        Regulator("T_4 max", "W_f", "T_4", L["T_4_max"], "max", G["T_4_max"], "upper"),
        Regulator(
            "HPC surge margin min",
            "W_f",
            "HPC surge margin",
            L["hpc_sm_min"],
            "min",
            G["hpc_sm_min"],
            "upper",
        ),
        Regulator("N_c max", "W_f", "N_c", L["N_c_max"], "max", G["N_c_max"], "upper"),
        Regulator(
            "fuel-air ratio min",
            "W_f",
            "fuel-air ratio",
            L["far_min"],
            "min",
            G["far_min"],
            "lower",
        ),
        Regulator(
            "fan surge margin min",
            "A_8",
            "fan surge margin",
            L["fan_sm_min"],
            "min",
            G["fan_sm_min"],
            "lower",
        ),
    )
    nf_pct, a8_lo, a8_hi = nozzle_range()
    schedules = (
        Schedule(
            "acceleration schedule", "W_f", "corrected N_c", ncc, accel, "upper", p_output="P_3"
        ),
        Schedule(
            "deceleration schedule", "W_f", "corrected N_c", ncc, decel, "lower", p_output="P_3"
        ),
        Schedule("nozzle range min", "A_8", "corrected N_f", nf_pct, a8_lo, "lower"),
        Schedule("nozzle range max", "A_8", "corrected N_f", nf_pct, a8_hi, "upper"),
    )
    return Protection(regulators, schedules, hedge=hedge)
