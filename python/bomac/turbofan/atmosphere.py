"""The ISA atmosphere (the core's, which the nonlinear engine flies in) and the
corrected-parameter scale of section IV of the paper."""

from __future__ import annotations

import math

from .. import _native

__all__ = ["isa", "total_ratios", "similarity_scale"]


def isa(altitude_m: float) -> tuple[float, float]:
    """Static temperature (K) and pressure (Pa) of the ISA up to 20 km.

    The core's atmosphere, the one the nonlinear engine flies in.

    Parameters
    ----------
    altitude_m : float
        Geopotential altitude, m, within [-500, 20000] (the range the engine
        model covers).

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
    return _native.isa(altitude_m)


def total_ratios(mach: float, altitude_m: float) -> tuple[float, float]:
    """θₜ = Tₜ/T₀ and δₜ = pₜ/p₀ at flight Mach number and altitude.

    The ISA's static state (:func:`isa`) raised isentropically by the flight
    Mach number, without inlet loss; computed by the core.

    Parameters
    ----------
    mach : float
        Flight Mach number, within [0, 2].
    altitude_m : float
        Geopotential altitude, m, within [-500, 20000] (ISA, :func:`isa`).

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
    return _native.total_ratios(mach, altitude_m)


def similarity_scale(mach: float, altitude_m: float) -> float:
    """s = δₜ/√θₜ: rotor dynamics at altitude are A·s, B·s (section IV of the paper).

    Parameters
    ----------
    mach : float
        Flight Mach number, within [0, 2].
    altitude_m : float
        Altitude, m, within [-500, 20000].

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
