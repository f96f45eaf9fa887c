//! The engine parameters the calibration fits, as one vector θ, and the
//! calibrated engine built from the fitted θ. Above `params` (plain data),
//! below `calibration` (the fit that produced the constants).

use super::params::{
    EngineParams, CALIBRATED_HP_FUEL_TRIM, CALIBRATED_J_CORE, CALIBRATED_J_FAN, CALIBRATED_SHAPE,
};

/// Shape parameters the fit adjusts, with their bounds (ours: wide enough to
/// cover the TASOPT fan, LPC and HPC sets, narrow enough to keep the speed
/// lines and efficiency islands well formed). The fan's design β stays
/// mid-map (0.3–0.6) and its k at least 0.02, so its speed lines slope; the
/// HPC's β stays right of the spine (left of it the speed line is so flat
/// that the gas-path Newton loses the core flow); the fan and HPC pressure
/// ratios are held at the F404-class cycle (equal bounds: not fitted); the
/// A₈ schedule never closes past the design area.
pub const FIT_PARAMETERS: [(&str, f64, f64); 18] = [
    ("fan.b", 0.5, 3.0),
    ("fan.design_beta", 0.3, 0.6),
    ("fan.a", 1.0, 5.0),
    ("fan.k", 0.02, 0.1),
    ("fan.dd", 0.0, 30.0),
    ("hpc.b", 1.0, 6.0),
    ("hpc.design_beta", 0.0, 0.9),
    ("hpc.a", 1.0, 3.0),
    ("hpc.k", 0.01, 0.1),
    ("hpc.dd", 0.0, 20.0),
    ("design.t4", 1680.0, 1780.0),
    ("design.fan_pr", 4.3, 4.3),
    ("design.hpc_pr", 6.0, 6.0),
    ("hpt.ellipse_weight", 0.0, 1.0),
    ("lpt.ellipse_weight", 0.0, 1.0),
    ("a8_schedule[70 %]", 1.0, 1.8),
    ("a8_schedule[80 %]", 1.0, 1.8),
    ("a8_schedule[90 %]", 1.0, 1.8),
];
/// Number of fitted parameters.
pub const NP: usize = FIT_PARAMETERS.len();

/// The fitted parameter `k` of `p` (mutable), in [`FIT_PARAMETERS`] order.
fn slot(p: &mut EngineParams, k: usize) -> &mut f64 {
    match k {
        0 => &mut p.fan.b,
        1 => &mut p.fan.design_beta,
        2 => &mut p.fan.a,
        3 => &mut p.fan.k,
        4 => &mut p.fan.dd,
        5 => &mut p.hpc.b,
        6 => &mut p.hpc.design_beta,
        7 => &mut p.hpc.a,
        8 => &mut p.hpc.k,
        9 => &mut p.hpc.dd,
        10 => &mut p.design.t4,
        11 => &mut p.design.fan_pr,
        12 => &mut p.design.hpc_pr,
        13 => &mut p.hpt.ellipse_weight,
        14 => &mut p.lpt.ellipse_weight,
        15 => &mut p.a8_schedule[0],
        16 => &mut p.a8_schedule[1],
        _ => &mut p.a8_schedule[2],
    }
}

/// The fitted parameters of `p`, in [`FIT_PARAMETERS`] order.
pub fn fitted_values(p: &EngineParams) -> [f64; NP] {
    let mut q = p.clone();
    std::array::from_fn(|k| *slot(&mut q, k))
}

/// `p` with the fitted parameters set to θ.
pub fn with_fitted(p: &EngineParams, theta: &[f64; NP]) -> EngineParams {
    let mut q = p.clone();
    for k in 0..NP {
        *slot(&mut q, k) = theta[k];
    }
    q
}

impl EngineParams {
    /// The calibrated engine: its SLC full-thrust linearisation meets (47).
    pub fn calibrated() -> Self {
        let mut p = with_fitted(&Self::uncalibrated(), &CALIBRATED_SHAPE);
        p.j_fan = CALIBRATED_J_FAN;
        p.j_core = CALIBRATED_J_CORE;
        p.hp_fuel_trim = CALIBRATED_HP_FUEL_TRIM;
        p
    }
}

impl Default for EngineParams {
    fn default() -> Self {
        Self::calibrated()
    }
}
