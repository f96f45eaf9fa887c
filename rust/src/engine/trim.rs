//! Steady states: both shaft power balances closed together with the gas
//! path, for a target fan speed or fuel flow at a given A₈.

use super::cycle::{Engine, GasPath, Operating, NV};
use super::gas::T_SL;
use super::gas::{Ambient, FlightCondition};
use super::newton::{Newton, NewtonOptions};
use super::params::{a8_schedule, Health};
use super::solver::{lower_bounds, UPPER_BOUNDS};
use crate::error::{BomacError, Bound, InvalidKind, Result};

/// What a trim holds fixed besides A₈.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrimTarget {
    /// Fan speed, rpm (fuel flow is solved for).
    FanSpeed(f64),
    /// Fuel flow, kg/s (fan speed is solved for).
    FuelFlow(f64),
    /// Both speeds, rpm: fuel flow and A₈ are solved for (the given A₈ ratio
    /// only starts the solve). The two inputs set the two speeds, so a
    /// commanded pair such as the paper's idle (70 %, 85 %) has a trim.
    Speeds { n_fan: f64, n_core: f64 },
}

/// A steady state and the inputs that hold it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrimPoint {
    pub condition: FlightCondition,
    pub health: Health,
    pub op: Operating,
    /// Gas-path unknowns at the trim (a warm start for the dynamics).
    pub v: [f64; NV],
    pub path: GasPath,
    /// max |residual| of the 6 trim equations.
    pub residual: f64,
    pub iterations: usize,
}

const NT: usize = NV + 2;

/// Trim options: tighter than the dynamic solves (ours).
fn trim_options() -> NewtonOptions {
    NewtonOptions {
        tol: 1e-11,
        max_iter: 60,
        max_step: 0.05,
        fd_step: 1e-7,
        refresh_ratio: 0.1,
    }
}

/// One trim problem: where, how healthy, what is held.
struct TrimProblem<'a> {
    engine: &'a Engine,
    amb: Ambient,
    health: Health,
    target: TrimTarget,
    a8: f64,
}

impl TrimProblem<'_> {
    /// Six residuals: the gas path and both power balances, relative to the
    /// local compressor powers.
    fn residual(&self, w: &[f64; NT], path: &mut GasPath, r: &mut [f64; NT]) -> bool {
        let op = operating(self.engine, self.target, self.a8, w);
        let v = [w[0], w[1], w[2], w[3]];
        let ok = self.engine.gas_path(&self.amb, &self.health, &op, &v, path);
        r[..NV].copy_from_slice(&path.residual);
        r[NV] = path.surplus_lp / path.power_fan;
        r[NV + 1] = path.surplus_hp / path.power_hpc;
        ok && op.fuel > 0.0 && path.power_fan > 0.0 && path.power_hpc > 0.0
    }
}

/// The operating point the trim unknowns w describe: w[4] = N_c/N_cD and
/// w[5] the free one of N_f/N_fD and W_f/W_fD, or for `Speeds` w[4] =
/// W_f/W_fD and w[5] = A₈/A₈d.
fn operating(engine: &Engine, target: TrimTarget, a8: f64, w: &[f64; NT]) -> Operating {
    let d = &engine.params.design;
    let n_core = w[4] * d.n_core_rpm;
    match target {
        TrimTarget::FanSpeed(n_fan) => Operating {
            n_fan,
            n_core,
            fuel: w[5] * d.fuel_flow,
            a8,
        },
        TrimTarget::FuelFlow(fuel) => Operating {
            n_fan: w[5] * d.n_fan_rpm,
            n_core,
            fuel,
            a8,
        },
        TrimTarget::Speeds { n_fan, n_core } => Operating {
            n_fan,
            n_core,
            fuel: w[4] * d.fuel_flow,
            a8: w[5] * engine.design.a8,
        },
    }
}

/// Trims the engine at `cond` for `target`, with A₈ = `a8_ratio` · A₈d.
/// The solve is continued from the design point in small steps of
/// condition and target, so idle at altitude starts from a converged point.
pub fn trim(
    engine: &Engine,
    cond: FlightCondition,
    health: Health,
    target: TrimTarget,
    a8_ratio: f64,
) -> Result<TrimPoint> {
    check_target(engine, target, a8_ratio)?;
    health.validate()?;
    let mut lower = [0.05; NT];
    lower[..NV].copy_from_slice(&lower_bounds(engine));
    let mut upper = [3.0; NT];
    upper[..NV].copy_from_slice(&UPPER_BOUNDS);
    let mut newton = Newton::<NT>::new(trim_options(), lower, upper);
    let mut w = [1.0; NT];
    let mut r = [0.0; NT];
    let mut path = engine.design.point;
    let mut iterations = 0;
    // Continuation in s from 0 (design) to 1 (target), 20 steps; a step
    // whose start is outside the gas path's domain, or whose solve stalls,
    // is halved (down to 1/640 of the way) before the trim gives up: where
    // the speed lines flatten towards surge a small change of the drivers
    // moves the flow a lot.
    let (mut s_done, mut ds) = (0.0f64, 1.0 / 20.0);
    while s_done < 1.0 {
        let s = (s_done + ds).min(1.0);
        let c = FlightCondition {
            mach: s * cond.mach,
            altitude: s * cond.altitude,
        };
        let amb = Ambient::new(c);
        let t = partway(engine, target, s);
        let a8 = engine.design.a8 * (1.0 + s * (a8_ratio - 1.0));
        let problem = TrimProblem {
            engine,
            amb,
            health,
            target: t,
            a8,
        };
        let w_start = w;
        match newton.solve(|w, r| problem.residual(w, &mut path, r), &mut w, &mut r) {
            Ok(n) => {
                iterations += n;
                s_done = s;
                ds = (2.0 * ds).min(1.0 / 20.0);
            }
            Err(e) if ds > 1.0 / 640.0 => {
                iterations += e.iterations;
                w = w_start;
                ds *= 0.5;
            }
            Err(e) => return Err(not_converged(target, s, e)),
        }
    }
    let amb = Ambient::new(cond);
    let op = operating(engine, target, engine.design.a8 * a8_ratio, &w);
    let v = [w[0], w[1], w[2], w[3]];
    engine.gas_path(&amb, &health, &op, &v, &mut path);
    engine.finish(&amb, &op, &mut path);
    let residual = r.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    Ok(TrimPoint {
        condition: cond,
        health,
        op,
        v,
        path,
        residual,
        iterations,
    })
}

/// The error of a trim whose solve stalled a fraction s of the way.
fn not_converged(target: TrimTarget, s: f64, e: super::newton::NewtonFailure) -> BomacError {
    BomacError::invalid(
        "target",
        InvalidKind::NotConverged {
            percent: 100.0 * s,
            iterations: e.iterations,
            residual: e.residual,
            target: format!("{target:?}"),
        },
    )
}

/// The target a fraction s of the way from the design point.
fn partway(engine: &Engine, target: TrimTarget, s: f64) -> TrimTarget {
    let d = &engine.params.design;
    let lerp = |from: f64, to: f64| from + s * (to - from);
    match target {
        TrimTarget::FanSpeed(n) => TrimTarget::FanSpeed(lerp(d.n_fan_rpm, n)),
        TrimTarget::FuelFlow(f) => TrimTarget::FuelFlow(lerp(d.fuel_flow, f)),
        TrimTarget::Speeds { n_fan, n_core } => TrimTarget::Speeds {
            n_fan: lerp(d.n_fan_rpm, n_fan),
            n_core: lerp(d.n_core_rpm, n_core),
        },
    }
}

/// `value` (named `what`, in `unit`) in the open interval (low, high).
fn check_open(
    what: &'static str,
    value: f64,
    low: f64,
    high: f64,
    unit: &'static str,
) -> Result<()> {
    if value.is_finite() && value > low && value < high {
        return Ok(());
    }
    Err(BomacError::invalid(
        "target",
        InvalidKind::OutOfRange {
            low: Bound::Open(low),
            high: Bound::Open(high),
            got: value,
            unit: Some(unit),
            what: Some(what),
        },
    ))
}

fn check_target(engine: &Engine, target: TrimTarget, a8_ratio: f64) -> Result<()> {
    let d = &engine.params.design;
    if !(a8_ratio.is_finite() && a8_ratio > 0.2 && a8_ratio < 3.0) {
        return Err(BomacError::invalid(
            "a8_ratio",
            InvalidKind::OutOfRange {
                low: Bound::Open(0.2),
                high: Bound::Open(3.0),
                got: a8_ratio,
                unit: None,
                what: Some("A8/A8d"),
            },
        ));
    }
    // Speeds within 30–130 % of design, fuel flow below 3× design.
    let speed = |what, n: f64, design: f64| check_open(what, n, 0.3 * design, 1.3 * design, "rpm");
    match target {
        TrimTarget::FanSpeed(n) => speed("fan speed", n, d.n_fan_rpm),
        TrimTarget::Speeds { n_fan, n_core } => {
            speed("N_f", n_fan, d.n_fan_rpm)?;
            speed("N_c", n_core, d.n_core_rpm)
        }
        TrimTarget::FuelFlow(f) => check_open("fuel flow", f, 0.0, 3.0 * d.fuel_flow, "kg/s"),
    }
}

/// The working-line trim at fan speed `n_fan_fraction` of design (mechanical)
/// at `cond`: A₈ on its schedule [`a8_schedule`] at the corrected fan speed
/// N_f/√θ₂, fuel flow solved for.
pub fn trim_on_schedule(
    engine: &Engine,
    cond: FlightCondition,
    health: Health,
    n_fan_fraction: f64,
) -> Result<TrimPoint> {
    let a8_ratio = scheduled_a8_ratio(engine, cond, n_fan_fraction);
    let n_fan = n_fan_fraction * engine.params.design.n_fan_rpm;
    trim(engine, cond, health, TrimTarget::FanSpeed(n_fan), a8_ratio)
}

/// A₈/A₈d of the schedule at mechanical fan speed `n_fan_fraction` of design
/// at `cond`.
pub fn scheduled_a8_ratio(engine: &Engine, cond: FlightCondition, n_fan_fraction: f64) -> f64 {
    let theta2 = Ambient::new(cond).t2 / T_SL;
    a8_schedule(&engine.params, n_fan_fraction / theta2.sqrt())
}
