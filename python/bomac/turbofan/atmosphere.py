"""ISA atmosphere and the corrected-parameter scale of section IV of the paper."""

from __future__ import annotations

import math

__all__ = ["isa", "total_ratios", "similarity_scale"]

T0 = 288.15  # K, sea-level temperature
P0 = 101325.0  # Pa, sea-level pressure
LAPSE = 0.0065  # K/m, troposphere
G0 = 9.80665  # m/s²
R_AIR = 287.05287  # J/(kg·K)
H_TROPOPAUSE = 11000.0  # m
GAMMA_AIR = 1.4


def isa(altitude_m: float) -> tuple[float, float]:
    """Static temperature (K) and pressure (Pa) of the ISA up to 20 km.

    Parameters
    ----------
    altitude_m : float
        Geometric altitude, m, within [-1000, 20000].

    Returns
    -------
    T, p : float
        Static temperature, K, and static pressure, Pa.

    Examples
    --------
    >>> T, p = isa(5000.0)
    >>> round(T, 2), round(p)
    (255.65, 54020)
    """
    h = float(altitude_m)
    if not (-1000.0 <= h <= 20000.0):
        from ..errors import invalid

        raise invalid("altitude", f"must be within [-1000, 20000] m, got {h}")
    if h <= H_TROPOPAUSE:
        T = T0 - LAPSE * h
        p = P0 * (T / T0) ** (G0 / (R_AIR * LAPSE))
    else:
        T11 = T0 - LAPSE * H_TROPOPAUSE
        p11 = P0 * (T11 / T0) ** (G0 / (R_AIR * LAPSE))
        T = T11
        p = p11 * math.exp(-G0 * (h - H_TROPOPAUSE) / (R_AIR * T11))
    return T, p


def total_ratios(mach: float, altitude_m: float) -> tuple[float, float]:
    """θₜ = Tₜ/T₀ and δₜ = pₜ/p₀ at flight Mach number and altitude.

    Parameters
    ----------
    mach : float
        Flight Mach number, within [0, 5].
    altitude_m : float
        Geometric altitude, m, within [-1000, 20000] (ISA, :func:`isa`).

    Returns
    -------
    theta_t, delta_t : float
        Total temperature and total pressure over their sea-level static values.

    Examples
    --------
    >>> total_ratios(0.0, 0.0)
    (1.0, 1.0)
    >>> theta_t, delta_t = total_ratios(0.5, 5000.0)
    >>> round(theta_t, 4), round(delta_t, 4)
    (0.9316, 0.6324)
    """
    if not (0.0 <= mach <= 5.0):
        from ..errors import invalid

        raise invalid("mach", f"must be within [0, 5], got {mach}")
    T, p = isa(altitude_m)
    k = 1.0 + 0.5 * (GAMMA_AIR - 1.0) * mach**2
    theta_t = T / T0 * k
    delta_t = p / P0 * k ** (GAMMA_AIR / (GAMMA_AIR - 1.0))
    return theta_t, delta_t


def similarity_scale(mach: float, altitude_m: float) -> float:
    """s = δₜ/√θₜ: rotor dynamics at altitude are A·s, B·s (section IV of the paper).

    Parameters
    ----------
    mach : float
        Flight Mach number, within [0, 5].
    altitude_m : float
        Altitude, m, within [-1000, 20000].

    Returns
    -------
    float
        The similarity scale s (1 at sea-level static).

    Examples
    --------
    >>> round(similarity_scale(0.5, 5000.0), 3), round(similarity_scale(1.0, 10000.0), 3)
    (0.655, 0.512)
    """
    theta_t, delta_t = total_ratios(mach, altitude_m)
    return delta_t / math.sqrt(theta_t)
