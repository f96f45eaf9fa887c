//! Constant-cp gas properties, the ISA atmosphere, the ram inlet and the
//! compressible flow function.

use super::params::{GAMMA_AIR, R_GAS};
use crate::error::{BomacError, Bound, InvalidKind, Result};

/// Sea-level ISA temperature, K [ISA].
pub const T_SL: f64 = 288.15;
/// Sea-level ISA pressure, Pa [ISA].
pub const P_SL: f64 = 101_325.0;
/// Tropospheric lapse rate, K/m [ISA].
const LAPSE: f64 = 0.0065;
/// Tropopause altitude, m [ISA].
const H_TROPOPAUSE: f64 = 11_000.0;
/// Upper limit of the isothermal layer this model covers, m [ISA].
const H_MAX: f64 = 20_000.0;
/// Standard gravity, m/s² [ISA].
const G0: f64 = 9.806_65;
/// Highest flight Mach number accepted (ours: a dry engine, no intake model
/// beyond the MIL-E-5008B recovery).
const MACH_MAX: f64 = 2.0;

/// cp of a stream with ratio of specific heats `gamma`.
#[inline]
pub fn cp(gamma: f64) -> f64 {
    gamma * R_GAS / (gamma - 1.0)
}

/// A flight condition: Mach number and geopotential altitude (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FlightCondition {
    pub mach: f64,
    pub altitude: f64,
}

impl FlightCondition {
    /// Sea level, static: the paper's design condition (SLC).
    pub const SLS: FlightCondition = FlightCondition {
        mach: 0.0,
        altitude: 0.0,
    };

    /// Checks the condition lies inside the range the model covers.
    pub fn new(mach: f64, altitude: f64) -> Result<Self> {
        if !(0.0..=MACH_MAX).contains(&mach) {
            return Err(BomacError::invalid(
                "mach",
                InvalidKind::OutOfRange {
                    low: Bound::Closed(0.0),
                    high: Bound::Closed(MACH_MAX),
                    got: mach,
                    unit: None,
                    what: None,
                },
            ));
        }
        if !(-500.0..=H_MAX).contains(&altitude) {
            return Err(BomacError::invalid(
                "altitude",
                InvalidKind::OutOfRange {
                    low: Bound::Closed(-500.0),
                    high: Bound::Closed(H_MAX),
                    got: altitude,
                    unit: Some("m"),
                    what: None,
                },
            ));
        }
        Ok(FlightCondition { mach, altitude })
    }
}

/// Static ISA temperature (K) and pressure (Pa) at geopotential altitude h (m).
pub fn isa(h: f64) -> (f64, f64) {
    let exponent = G0 / (R_GAS * LAPSE);
    if h <= H_TROPOPAUSE {
        let t = T_SL - LAPSE * h;
        (t, P_SL * (t / T_SL).powf(exponent))
    } else {
        let t11 = T_SL - LAPSE * H_TROPOPAUSE;
        let p11 = P_SL * (t11 / T_SL).powf(exponent);
        (t11, p11 * (-G0 * (h - H_TROPOPAUSE) / (R_GAS * t11)).exp())
    }
}

/// θₜ = Tₜ/T_SL and δₜ = pₜ/p_SL at a flight condition: the ISA's static
/// state raised isentropically by the flight Mach number (no inlet loss), as
/// the corrected-parameter scale of the linear model needs (section IV).
pub fn total_ratios(cond: FlightCondition) -> (f64, f64) {
    let (t, p) = isa(cond.altitude);
    // 1 + (γ−1)/2·M², grouped as 0.2·(M·M): the linear model's pinned runs
    // were made with this rounding (total_temperature_ratio groups the
    // engine's (0.2·M)·M, which its own pins hold).
    let k = 1.0 + 0.5 * (GAMMA_AIR - 1.0) * (cond.mach * cond.mach);
    (
        t / T_SL * k,
        p / P_SL * k.powf(GAMMA_AIR / (GAMMA_AIR - 1.0)),
    )
}

/// Total-to-static temperature ratio at Mach `mach`.
#[inline]
pub fn total_temperature_ratio(mach: f64, gamma: f64) -> f64 {
    1.0 + 0.5 * (gamma - 1.0) * mach * mach
}

/// Total-to-static pressure ratio at Mach `mach`.
#[inline]
pub fn total_pressure_ratio(mach: f64, gamma: f64) -> f64 {
    total_temperature_ratio(mach, gamma).powf(gamma / (gamma - 1.0))
}

/// Inlet total-pressure recovery [MIL-E-5008B]: 1 up to Mach 1, then
/// 1 − 0.075 (M − 1)^1.35.
pub fn inlet_recovery(mach: f64) -> f64 {
    if mach <= 1.0 {
        1.0
    } else {
        1.0 - 0.075 * (mach - 1.0).powf(1.35)
    }
}

/// Ambient and fan-face state for one flight condition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ambient {
    /// Static temperature, K.
    pub t_static: f64,
    /// Static pressure, Pa.
    pub p_static: f64,
    /// Flight speed, m/s.
    pub speed: f64,
    /// Fan-face total temperature T2, K.
    pub t2: f64,
    /// Fan-face total pressure P2, Pa (after inlet recovery).
    pub p2: f64,
}

impl Ambient {
    /// ISA day plus the ram rise of an ideal-adiabatic inlet.
    pub fn new(cond: FlightCondition) -> Self {
        let (t, p) = isa(cond.altitude);
        let g = GAMMA_AIR;
        Ambient {
            t_static: t,
            p_static: p,
            speed: cond.mach * (g * R_GAS * t).sqrt(),
            t2: t * total_temperature_ratio(cond.mach, g),
            p2: p * total_pressure_ratio(cond.mach, g) * inlet_recovery(cond.mach),
        }
    }
}

/// Critical total-to-static pressure ratio of a convergent nozzle.
#[inline]
pub fn critical_pressure_ratio(gamma: f64) -> f64 {
    (0.5 * (gamma + 1.0)).powf(gamma / (gamma - 1.0))
}

/// Flow function W √Tt / (A Pt) (SI units) of a convergent nozzle at
/// total-to-ambient pressure ratio `pr`. Below 1 the flow reverses with the
/// mirrored value, so Newton sees a smooth, monotone function.
pub fn flow_function(pr: f64, gamma: f64) -> f64 {
    if pr < 1.0 {
        return if pr > 0.0 {
            -flow_function(1.0 / pr, gamma)
        } else {
            f64::NAN
        };
    }
    // One logarithm serves the critical ratio and both branches.
    let ln_half_gp1 = (0.5 * (gamma + 1.0)).ln();
    let ln_critical = ln_half_gp1 * gamma / (gamma - 1.0);
    let ln_pr = pr.ln();
    if ln_pr >= ln_critical {
        return (gamma / R_GAS).sqrt()
            * (-ln_half_gp1 * (gamma + 1.0) / (2.0 * (gamma - 1.0))).exp();
    }
    let x2 = (-2.0 * ln_pr / gamma).exp();
    let xg = (-(gamma + 1.0) * ln_pr / gamma).exp();
    (2.0 * gamma / (R_GAS * (gamma - 1.0)) * (x2 - xg))
        .max(0.0)
        .sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sonic_flow_function_meets_the_choked_closed_form() {
        let g: f64 = 1.4;
        let choked = (g / R_GAS).sqrt() * (2.0 / (g + 1.0)).powf((g + 1.0) / (2.0 * (g - 1.0)));
        let at_critical = flow_function(critical_pressure_ratio(g), g);
        assert!((at_critical - choked).abs() < 1e-12 * choked);
        assert!((flow_function(5.0, g) - at_critical).abs() < 1e-15);
        let just_below = flow_function(critical_pressure_ratio(g) * (1.0 - 1e-9), g);
        assert!((just_below - choked).abs() < 1e-6 * choked);
        assert!(flow_function(1.0, g).abs() < 1e-12);
    }
}
