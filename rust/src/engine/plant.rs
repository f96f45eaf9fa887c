//! `EnginePlant`: the nonlinear engine behind the [`PlantModel`] interface,
//! in the paper's normalised units about a trim point:
//! x = (N − N_trim)/N_design, u₁ = (W_f − W_f,trim)/W_f,design,
//! u₂ = (A₈ − A₈,trim)/A₈d; y = x; z = [T₄ K, thrust kN, fan SM %, HPC SM %,
//! P₃ kPa, corrected N_c %, fuel–air ratio, corrected N_f %, N_c %] (the
//! last five drive the limit protection's schedules and regulators).

use super::cycle::{domain_violation, Engine, Operating};
use super::gas::{Ambient, FlightCondition};
use super::newton::NewtonOptions;
use super::params::{EngineParams, Health, FLAMEOUT_FAR};
use super::solver::{spool_acceleration, GasPathSolver};
use super::trim::{trim, TrimPoint, TrimTarget};
use crate::error::Result;
use crate::plant::PlantModel;

/// Number of monitored outputs.
pub const N_MONITORED: usize = 9;

/// Gas-path tolerance inside `derivative` (ours): a 20 s fuel ramp at 1 ms
/// ends within 1.3e-10 (normalised speed) of the same run at 1e-10, while
/// the solves need a third fewer Newton iterations; trims use 1e-11.
pub const DYNAMIC_TOLERANCE: f64 = 1e-8;

/// Lowest speed (fraction of design) the maps are evaluated at (ours).
const MIN_SPEED_FRACTION: f64 = 0.3;

/// The nonlinear turbofan as a plant of the closed loop.
#[derive(Clone, Debug)]
pub struct EnginePlant {
    pub engine: Engine,
    pub ambient: Ambient,
    pub trim: TrimPoint,
    pub solver: GasPathSolver,
    failure: Option<String>,
    /// Whether surge and flame-out are recorded (negative margins, a lean
    /// fuel–air ratio) instead of stopping the run.
    pub flag_limits: bool,
    /// Derivative evaluations and Newton iterations since construction.
    pub evaluations: u64,
    pub iterations: u64,
}

impl EnginePlant {
    /// The engine at `cond` trimmed at design fan speed with A₈ = A₈d.
    pub fn new(params: EngineParams, cond: FlightCondition, health: Health) -> Result<Self> {
        let engine = Engine::new(params)?;
        let n_fan = engine.params.design.n_fan_rpm;
        let point = trim(&engine, cond, health, TrimTarget::FanSpeed(n_fan), 1.0)?;
        Ok(Self::at_trim(engine, point))
    }

    /// The engine about a given trim point.
    pub fn at_trim(engine: Engine, trim: TrimPoint) -> Self {
        let options = NewtonOptions {
            tol: DYNAMIC_TOLERANCE,
            ..NewtonOptions::default()
        };
        let mut solver = GasPathSolver::new(&engine, options);
        solver.warm_start(&engine, &trim.op, trim.v, trim.path);
        EnginePlant {
            ambient: Ambient::new(trim.condition),
            engine,
            trim,
            solver,
            failure: None,
            flag_limits: false,
            evaluations: 0,
            iterations: 0,
        }
    }

    /// Physical speeds and inputs at normalised (x, u).
    pub fn operating(&self, x: &[f64], u: &[f64]) -> Operating {
        let d = &self.engine.params.design;
        let t = &self.trim.op;
        Operating {
            n_fan: t.n_fan + x[0] * d.n_fan_rpm,
            n_core: t.n_core + x[1] * d.n_core_rpm,
            fuel: t.fuel + u[0] * d.fuel_flow,
            a8: t.a8 + u[1] * self.engine.design.a8,
        }
    }

    /// Solves the gas path at (x, u) and checks the engine can run there;
    /// the reason it cannot otherwise.
    fn evaluate(&mut self, x: &[f64], u: &[f64]) -> std::result::Result<Operating, String> {
        let op = self.operating(x, u);
        self.check_inputs(&op)?;
        self.evaluations += 1;
        let health = self.trim.health;
        let solved = self.solver.solve(&self.engine, &self.ambient, &health, &op);
        self.iterations += self.solver.newton.last_iterations as u64;
        if let Err(e) = solved {
            let why = match domain_violation(&self.solver.path) {
                Some(v) => format!("; last trial: {v}"),
                None => String::new(),
            };
            return Err(format!(
                "gas-path Newton did not converge in {} iterations (residual {:.3e}) at N_f = {:.0} rpm, N_c = {:.0} rpm, W_f = {:.4} kg/s, A8 = {:.4} m²{why}",
                e.iterations, e.residual, op.n_fan, op.n_core, op.fuel, op.a8
            ));
        }
        self.check_solution(&op)?;
        Ok(op)
    }

    fn check_inputs(&self, op: &Operating) -> std::result::Result<(), String> {
        let d = &self.engine.params.design;
        if !(op.n_fan.is_finite()
            && op.n_core.is_finite()
            && op.fuel.is_finite()
            && op.a8.is_finite())
        {
            return Err(format!(
                "non-finite state or input (N_f = {}, N_c = {}, W_f = {}, A8 = {})",
                op.n_fan, op.n_core, op.fuel, op.a8
            ));
        }
        if op.n_fan < MIN_SPEED_FRACTION * d.n_fan_rpm
            || op.n_core < MIN_SPEED_FRACTION * d.n_core_rpm
        {
            return Err(format!(
                "speed outside the maps: N_f = {:.0} rpm, N_c = {:.0} rpm (below {:.0} % of design)",
                op.n_fan, op.n_core, 100.0 * MIN_SPEED_FRACTION
            ));
        }
        let flameout = FLAMEOUT_FAR * self.solver.path.w25;
        if op.fuel < flameout && !self.flag_limits {
            return Err(format!("lean flame-out: fuel flow {:.4} kg/s is below flame-out ({flameout:.4} kg/s, fuel-air ratio {FLAMEOUT_FAR})", op.fuel));
        }
        if op.a8 <= 0.0 {
            return Err(format!("nozzle area A8 = {:.4} m² is not positive", op.a8));
        }
        Ok(())
    }

    fn check_solution(&self, op: &Operating) -> std::result::Result<(), String> {
        let p = &self.solver.path;
        if self.flag_limits {
            return Ok(());
        }
        if p.far < FLAMEOUT_FAR {
            return Err(format!(
                "lean flame-out: fuel flow {:.4} kg/s is below flame-out ({:.4} kg/s, fuel-air ratio {FLAMEOUT_FAR})",
                op.fuel,
                FLAMEOUT_FAR * p.w25
            ));
        }
        if self.engine.clear_of_surge(p) {
            return Ok(());
        }
        // Near (or past) a surge line: the margins themselves decide.
        let mut p = *p;
        self.engine.surge_margins(&mut p);
        // NaN (no surge line at that speed) fails too.
        if p.fan.surge_margin.is_nan() || p.fan.surge_margin < 0.0 {
            return Err(format!(
                "fan surge: surge margin fell below 0 ({:.2} %) at N_f = {:.0} rpm",
                p.fan.surge_margin, op.n_fan
            ));
        }
        if p.hpc.surge_margin.is_nan() || p.hpc.surge_margin < 0.0 {
            return Err(format!(
                "HPC surge: surge margin fell below 0 ({:.2} %) at N_c = {:.0} rpm",
                p.hpc.surge_margin, op.n_core
            ));
        }
        Ok(())
    }

    /// Gas-path residuals and normalised shaft accelerations at fixed
    /// gas-path unknowns `v` (no Newton solve): the terms of the
    /// implicit-function linearisation. Overwrites the stored gas path (not
    /// the warm start); meant for a clone.
    pub fn raw_terms(&mut self, v: &[f64; 4], x: &[f64], u: &[f64]) -> ([f64; 4], [f64; 2]) {
        let op = self.operating(x, u);
        let health = self.trim.health;
        let path = &mut self.solver.path;
        self.engine.gas_path(&self.ambient, &health, &op, v, path);
        let terms = (path.residual, self.accelerations(&op));
        self.solver.forget();
        terms
    }

    /// dx/dt from the current gas path at `op`.
    fn accelerations(&self, op: &Operating) -> [f64; 2] {
        let d = &self.engine.params.design;
        let (p, prm) = (&self.solver.path, &self.engine.params);
        [
            spool_acceleration(p.surplus_lp, prm.j_fan, op.n_fan) / d.n_fan_rpm,
            spool_acceleration(p.surplus_hp, prm.j_core, op.n_core) / d.n_core_rpm,
        ]
    }

    /// Keeps the first reason until it is taken: later evaluations at the
    /// NaN states it caused would only report "non-finite state".
    fn record_failure(&mut self, reason: String) {
        if self.failure.is_none() {
            self.failure = Some(reason);
        }
    }

    /// The reason of the last failure, without clearing it.
    pub fn failure(&self) -> Option<&str> {
        self.failure.as_deref()
    }
}

impl PlantModel for EnginePlant {
    fn sizes(&self) -> (usize, usize, usize) {
        (2, 2, 2)
    }

    fn derivative(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        match self.evaluate(x, u) {
            Ok(op) => {
                let acc = self.accelerations(&op);
                dx[0] = acc[0];
                dx[1] = acc[1];
            }
            Err(reason) => {
                dx[0] = f64::NAN;
                dx[1] = f64::NAN;
                self.record_failure(reason);
            }
        }
    }

    fn outputs(&mut self, x: &[f64], _u: &[f64], y: &mut [f64]) {
        y[0] = x[0];
        y[1] = x[1];
    }

    fn n_monitored(&self) -> usize {
        N_MONITORED
    }

    fn monitored(&mut self, x: &[f64], u: &[f64], z: &mut [f64]) {
        match self.evaluate(x, u) {
            Ok(op) => {
                self.engine
                    .finish(&self.ambient, &op, &mut self.solver.path);
                let p = &self.solver.path;
                z[0] = p.t4;
                z[1] = p.thrust / 1000.0;
                z[2] = p.fan.surge_margin;
                z[3] = p.hpc.surge_margin;
                z[4] = p.p3 / 1000.0;
                z[5] = 100.0 * p.n_hpc_map;
                z[6] = p.far;
                z[7] = 100.0 * p.n_fan_map;
                z[8] = 100.0 * op.n_core / self.engine.params.design.n_core_rpm;
            }
            Err(reason) => {
                z[..N_MONITORED].fill(f64::NAN);
                self.record_failure(reason);
            }
        }
    }

    fn take_failure(&mut self) -> Option<String> {
        self.failure.take()
    }
}
