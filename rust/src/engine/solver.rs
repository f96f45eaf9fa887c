//! The gas path at given speeds and inputs, solved by the warm-started
//! damped Newton, and the shaft dynamics J ω dω/dt = η_m P_turb − P_comp.

use super::cycle::{Engine, GasPath, Operating, NV};
use super::gas::Ambient;
use super::newton::{Newton, NewtonFailure, NewtonOptions};
use super::params::Health;

/// (60/2π)²: converts ΔP/(J N) from rad²/s² to rpm²/s² units.
pub const RPM_PER_RAD_S_SQ: f64 =
    (60.0 / (2.0 * std::f64::consts::PI)) * (60.0 / (2.0 * std::f64::consts::PI));

/// Lower bounds of the gas-path unknowns: a pressure ratio stays above 1.
pub fn lower_bounds(engine: &Engine) -> [f64; NV] {
    let s = &engine.design;
    [1e-3, 1e-3, (1.0 + 1e-6) / s.pr_hpt, (1.0 + 1e-6) / s.pr_lpt]
}

/// Upper bounds of the gas-path unknowns (ours: three times design).
pub const UPPER_BOUNDS: [f64; NV] = [3.0; NV];

/// A gas-path solver with its warm start and frozen Jacobian.
#[derive(Clone, Debug, PartialEq)]
pub struct GasPathSolver {
    pub newton: Newton<NV>,
    /// The last solution (warm start of the next solve).
    pub v: [f64; NV],
    /// The gas path at the last evaluation.
    pub path: GasPath,
}

impl GasPathSolver {
    /// A solver warm-started at the design point.
    pub fn new(engine: &Engine, options: NewtonOptions) -> Self {
        GasPathSolver {
            newton: Newton::new(options, lower_bounds(engine), UPPER_BOUNDS),
            v: [1.0; NV],
            path: engine.design.point,
        }
    }

    /// Solves the gas path at `op` from the previous solution. On failure the
    /// warm start is kept at the last converged point.
    pub fn solve(
        &mut self,
        engine: &Engine,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
    ) -> Result<usize, NewtonFailure> {
        let mut v = self.v;
        let mut r = [0.0; NV];
        let path = &mut self.path;
        let result = self.newton.solve(
            |v, r| {
                let ok = engine.gas_path(amb, health, op, v, path);
                *r = path.residual;
                ok
            },
            &mut v,
            &mut r,
        );
        if result.is_ok() {
            self.v = v;
            // The path holds the last trial, which may be a Jacobian column:
            // re-evaluate at the answer so every reported quantity matches it.
            engine.gas_path(amb, health, op, &self.v, &mut self.path);
        } else {
            self.newton.reset_jacobian();
        }
        result
    }
}

/// dN/dt (rpm/s) of a spool with inertia J (kg m²) at speed N (rpm) with net
/// shaft power `surplus` (W).
#[inline]
pub fn spool_acceleration(surplus: f64, inertia: f64, n_rpm: f64) -> f64 {
    RPM_PER_RAD_S_SQ * surplus / (inertia * n_rpm)
}
