//! The gas path at given speeds and inputs, solved by the warm-started
//! damped Newton, and the shaft dynamics J ω dω/dt = η_m P_turb − P_comp.
//!
//! The warm start is the previous solution moved along the frozen
//! sensitivity dv/dw = −(∂R/∂v)⁻¹ ∂R/∂w of the unknowns v to the drivers
//! w = (N_f, N_c, W_f, A₈): the four evaluations of one RK4 step are close,
//! so the predicted start is already within O(|Δw|²) of the answer.

use super::cycle::{Engine, EvaluatedAt, GasPath, Operating, Stage, NV};
use super::gas::{Ambient, T_SL};
use super::newton::{max_abs, Newton, NewtonFailure, NewtonOptions};
use super::params::Health;

/// (60/2π)²: converts ΔP/(J N) from rad²/s² to rpm²/s² units.
pub const RPM_PER_RAD_S_SQ: f64 =
    (60.0 / (2.0 * std::f64::consts::PI)) * (60.0 / (2.0 * std::f64::consts::PI));

/// Steps of the fallback continuation after a failed direct solve (ours).
pub const CONTINUATION_STEPS: usize = 8;

/// Relative step of the driver sensitivity's forward differences.
const SENSITIVITY_STEP: f64 = 1e-6;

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
    /// The gas path at the last solution (surge margins and thrust are only
    /// set by [`Engine::finish`]). Whoever writes it other than the solver calls
    /// [`GasPathSolver::forget`]: the solver reuses its stages.
    pub path: GasPath,
    /// Drivers of the last solution, as ratios to design.
    drivers: [f64; NV],
    /// dv/dw at the last Jacobian refresh (row i: unknown, column j: driver).
    sensitivity: [[f64; NV]; NV],
    /// Jacobian refresh count the sensitivity belongs to.
    sensitivity_at: u64,
    /// Unknowns and residual of the last attempt.
    candidate: ([f64; NV], [f64; NV]),
    /// Where `path` was last evaluated (None once it was overwritten from
    /// outside a solve): the next evaluation recomputes only the stages
    /// whose inputs changed, and `accept` none if it is at the solution.
    path_at: Option<EvaluatedAt>,
    /// The last accepted solution, to answer a solve at exactly its point
    /// without a gas-path evaluation (see [`GasPathSolver::reuse`]).
    solved: Option<Solved>,
}

/// A converged solution: where it was evaluated, and its gas path there.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Solved {
    at: EvaluatedAt,
    path: GasPath,
}

/// Evaluates the gas path at `at` into `path`, which holds the one at
/// `last` (if known): only the stages whose inputs changed are recomputed,
/// which gives the same bits as a full evaluation.
#[inline]
fn evaluate(
    engine: &Engine,
    at: EvaluatedAt,
    path: &mut GasPath,
    last: &mut Option<EvaluatedAt>,
) -> bool {
    let from = last.map_or(Stage::Fan, |l| l.first_change(&at));
    *last = Some(at);
    engine.gas_path_from(from, &at.amb, &at.health, &at.op, &at.v, path)
}

/// Whether the gas path evaluated at `last` is the one at `at`.
fn is_at(last: &Option<EvaluatedAt>, at: &EvaluatedAt) -> bool {
    last.is_some_and(|l| l.first_change(at) == Stage::None)
}

/// Drivers of the gas path as ratios to design.
fn drivers(engine: &Engine, op: &Operating) -> [f64; NV] {
    let d = &engine.params.design;
    [
        op.n_fan / d.n_fan_rpm,
        op.n_core / d.n_core_rpm,
        op.fuel / d.fuel_flow,
        op.a8 / engine.design.a8,
    ]
}

/// A start on both compressor spines at the new corrected speeds (the HPC
/// inlet temperature taken from `last`), turbines at design ratios.
fn spine_start(engine: &Engine, amb: &Ambient, op: &Operating, last: &GasPath) -> [f64; NV] {
    let s = &engine.design;
    let n_fan = op.n_fan / (amb.t2 / T_SL).sqrt() / s.nc_fan;
    let t13 = if last.t13.is_finite() && last.t13 > 0.0 {
        last.t13
    } else {
        amb.t2
    };
    let n_hpc = op.n_core / (t13 / T_SL).sqrt() / s.nc_hpc;
    [
        engine.fan_map.spine_pressure_rise(n_fan),
        engine.hpc_map.spine_pressure_rise(n_hpc),
        1.0,
        1.0,
    ]
}

/// The operating point of drivers w.
fn operating(engine: &Engine, w: &[f64; NV]) -> Operating {
    let d = &engine.params.design;
    Operating {
        n_fan: w[0] * d.n_fan_rpm,
        n_core: w[1] * d.n_core_rpm,
        fuel: w[2] * d.fuel_flow,
        a8: w[3] * engine.design.a8,
    }
}

impl GasPathSolver {
    /// A solver warm-started at the design point.
    pub fn new(engine: &Engine, options: NewtonOptions) -> Self {
        GasPathSolver {
            newton: Newton::new(options, lower_bounds(engine), UPPER_BOUNDS),
            v: [1.0; NV],
            path: engine.design.point,
            drivers: [1.0; NV],
            sensitivity: [[0.0; NV]; NV],
            sensitivity_at: u64::MAX,
            candidate: ([1.0; NV], [0.0; NV]),
            path_at: None,
            solved: None,
        }
    }

    /// Moves the warm start to a known solution (e.g. a trim point).
    pub fn warm_start(&mut self, engine: &Engine, op: &Operating, v: [f64; NV], path: GasPath) {
        self.v = v;
        self.path = path;
        self.drivers = drivers(engine, op);
        self.sensitivity_at = u64::MAX;
        self.forget();
    }

    /// Forgets the last solution's gas path (after `path` was overwritten
    /// by an evaluation that was not a solve, e.g. `raw_terms`).
    pub fn forget(&mut self) {
        self.path_at = None;
        self.solved = None;
    }

    /// Solves the gas path at `op` from the predicted warm start. If that
    /// fails (a jump too far for the warm start), it retries from the map
    /// spines, then by continuation from the last solution in
    /// [`CONTINUATION_STEPS`] steps. On failure the warm start stays at the
    /// last converged point.
    pub fn solve(
        &mut self,
        engine: &Engine,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
    ) -> Result<usize, NewtonFailure> {
        if self.reuse(amb, health, op) {
            return Ok(0);
        }
        let w = drivers(engine, op);
        let start = self.predict(&w);
        let mut result = self.attempt(engine, amb, health, op, start);
        if result.is_err() {
            self.newton.reset_jacobian();
            result = self.attempt(
                engine,
                amb,
                health,
                op,
                spine_start(engine, amb, op, &self.path),
            );
        }
        if result.is_err() {
            result = self.continuation(engine, amb, health, &w);
        }
        match result {
            Ok(_) => self.accept(engine, amb, health, op, &w),
            Err(_) => {
                self.newton.reset_jacobian();
                self.sensitivity_at = u64::MAX;
                self.solved = None;
            }
        }
        result
    }

    /// Answers a solve at exactly the last solution's point from memory
    /// (the protection's frame and RK4's first stage share the step's
    /// start, docs/engine.md §2). The full solve would find the same thing:
    /// its predicted start is the last solution (the drivers have not moved),
    /// the residual there is the stored one, within tolerance, so Newton
    /// stops after that one evaluation, and `accept` changes nothing: no
    /// driver step for the secant update, and a sensitivity that is not
    /// current failed to update at this very point with this very Jacobian
    /// (nothing touched the Newton since), so it would fail again.
    fn reuse(&mut self, amb: &Ambient, health: &Health, op: &Operating) -> bool {
        let Some(s) = &self.solved else {
            return false;
        };
        let mut clamped = self.v;
        for i in 0..NV {
            clamped[i] = clamped[i].clamp(self.newton.lower[i], self.newton.upper[i]);
        }
        let at = EvaluatedAt {
            v: self.v,
            op: *op,
            amb: *amb,
            health: *health,
        };
        let hit = s.at.first_change(&at) == Stage::None
            && clamped
                .iter()
                .zip(&self.v)
                .all(|(c, v)| c.to_bits() == v.to_bits())
            && max_abs(&s.path.residual) <= self.newton.options.tol;
        if hit {
            // `thrust` is not part of the gas path (only `finish` sets it).
            let thrust = self.path.thrust;
            (self.path, self.path_at) = (s.path, Some(s.at));
            self.path.thrust = thrust;
            self.newton.last_iterations = 0;
            self.newton.last_evaluations = 0;
        }
        hit
    }

    /// One Newton solve from `start`; the answer is left in `self.candidate`.
    fn attempt(
        &mut self,
        engine: &Engine,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
        start: [f64; NV],
    ) -> Result<usize, NewtonFailure> {
        let mut v = start;
        let mut r = [0.0; NV];
        let (path, path_at) = (&mut self.path, &mut self.path_at);
        let result = self.newton.solve(
            |v, r| {
                let at = EvaluatedAt {
                    v: *v,
                    op: *op,
                    amb: *amb,
                    health: *health,
                };
                let ok = evaluate(engine, at, path, path_at);
                *r = path.residual;
                ok
            },
            &mut v,
            &mut r,
        );
        self.candidate = (v, r);
        result
    }

    /// Walks the drivers from the last solution to `w` in equal steps.
    fn continuation(
        &mut self,
        engine: &Engine,
        amb: &Ambient,
        health: &Health,
        w: &[f64; NV],
    ) -> Result<usize, NewtonFailure> {
        let (v0, w0) = (self.v, self.drivers);
        let mut start = v0;
        let mut total = 0;
        for k in 1..=CONTINUATION_STEPS {
            let s = k as f64 / CONTINUATION_STEPS as f64;
            let wk: [f64; NV] = std::array::from_fn(|j| w0[j] + s * (w[j] - w0[j]));
            total += self.attempt(engine, amb, health, &operating(engine, &wk), start)?;
            start = self.candidate.0;
        }
        Ok(total)
    }

    /// Takes the candidate as the new solution and warm start.
    fn accept(
        &mut self,
        engine: &Engine,
        amb: &Ambient,
        health: &Health,
        op: &Operating,
        w: &[f64; NV],
    ) {
        let (v, r) = self.candidate;
        self.secant_update(w, &v);
        self.v = v;
        self.drivers = *w;
        let at = EvaluatedAt {
            v,
            op: *op,
            amb: *amb,
            health: *health,
        };
        if self.sensitivity_at != self.newton.refreshes {
            self.update_sensitivity(engine, amb, health, &r);
            // Only after a continuation is the path at another point.
            evaluate(engine, at, &mut self.path, &mut self.path_at);
        }
        self.solved = is_at(&self.path_at, &at).then_some(Solved {
            at,
            path: self.path,
        });
    }

    /// The previous solution moved along dv/dw, inside the bounds.
    fn predict(&self, w: &[f64; NV]) -> [f64; NV] {
        let mut v = self.v;
        if self.sensitivity_at == self.newton.refreshes {
            for i in 0..NV {
                for j in 0..NV {
                    v[i] += self.sensitivity[i][j] * (w[j] - self.drivers[j]);
                }
            }
        }
        v
    }

    /// Broyden's rank-one correction of dv/dw from the step just solved, so
    /// the predictor follows the trajectory between Jacobian refreshes.
    fn secant_update(&mut self, w: &[f64; NV], v: &[f64; NV]) {
        if self.sensitivity_at != self.newton.refreshes {
            return;
        }
        let mut dw = [0.0; NV];
        let mut norm2 = 0.0;
        for j in 0..NV {
            dw[j] = w[j] - self.drivers[j];
            norm2 += dw[j] * dw[j];
        }
        if norm2 < 1e-24 {
            return;
        }
        for i in 0..NV {
            let mut predicted = 0.0;
            for j in 0..NV {
                predicted += self.sensitivity[i][j] * dw[j];
            }
            let miss = (v[i] - self.v[i] - predicted) / norm2;
            for j in 0..NV {
                self.sensitivity[i][j] += miss * dw[j];
            }
        }
    }

    /// dv/dw = −(∂R/∂v)⁻¹ ∂R/∂w at the solution just found, with the
    /// Jacobian Newton froze; r holds the residual there.
    fn update_sensitivity(
        &mut self,
        engine: &Engine,
        amb: &Ambient,
        health: &Health,
        r: &[f64; NV],
    ) {
        // Without a frozen Jacobian no column can be solved for: spare the
        // evaluations (the update fails either way).
        if !self.newton.has_jacobian() {
            self.sensitivity_at = u64::MAX;
            return;
        }
        let (mut scratch, mut scratch_at) = (self.path, self.path_at);
        // Last driver first: A₈ then W_f, N_c, N_f, each column then
        // recomputes only the stages from its driver's on.
        for j in (0..NV).rev() {
            let mut w = self.drivers;
            let h = SENSITIVITY_STEP * w[j].abs().max(1.0);
            w[j] += h;
            let at = EvaluatedAt {
                v: self.v,
                op: operating(engine, &w),
                amb: *amb,
                health: *health,
            };
            let ok = evaluate(engine, at, &mut scratch, &mut scratch_at);
            let mut col = [0.0; NV];
            for i in 0..NV {
                col[i] = -(scratch.residual[i] - r[i]) / h;
            }
            if !ok || !self.newton.solve_linear(&mut col) {
                self.sensitivity_at = u64::MAX;
                return;
            }
            for i in 0..NV {
                self.sensitivity[i][j] = col[i];
            }
        }
        self.sensitivity_at = self.newton.refreshes;
    }
}

/// dN/dt (rpm/s) of a spool with inertia J (kg m²) at speed N (rpm) with net
/// shaft power `surplus` (W).
#[inline]
pub fn spool_acceleration(surplus: f64, inertia: f64, n_rpm: f64) -> f64 {
    RPM_PER_RAD_S_SQ * surplus / (inertia * n_rpm)
}
