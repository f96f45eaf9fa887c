//! The nonlinear turbofan for `bomac.engine`: the plant, its trims and its
//! linearisation.

use super::errors::invalid;
use crate::engine::cycle::Engine;
use crate::engine::gas::FlightCondition;
use crate::engine::linearize::{linearize, DEFAULT_DELTA};
use crate::engine::params::{EngineParams, Health};
use crate::engine::plant::EnginePlant;
use crate::engine::trim::{trim, TrimPoint, TrimTarget};
use crate::error::InvalidKind;
use crate::plant::PlantModel;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Health from (fan_eff, fan_flow, hpc_eff, hpc_flow), checked.
pub(crate) fn health(h: (f64, f64, f64, f64)) -> crate::Result<Health> {
    let health = Health {
        fan_eff: h.0,
        fan_flow: h.1,
        hpc_eff: h.2,
        hpc_flow: h.3,
    };
    health.validate()?;
    Ok(health)
}

/// The target of a trim: exactly one of a fan speed (rpm) and a fuel flow (kg/s).
fn target(n_f: Option<f64>, w_f: Option<f64>) -> PyResult<TrimTarget> {
    match (n_f, w_f) {
        (Some(n), None) => Ok(TrimTarget::FanSpeed(n)),
        (None, Some(w)) => Ok(TrimTarget::FuelFlow(w)),
        // Custom: the one pair of arguments of which exactly one is given.
        _ => Err(invalid(
            "N_f",
            InvalidKind::custom("give exactly one of N_f (rpm) and W_f (kg/s)"),
        )),
    }
}

/// The calibrated engine trimmed at the condition for the target.
pub(crate) fn trimmed(
    mach: f64,
    altitude_m: f64,
    health_factors: (f64, f64, f64, f64),
    n_f: Option<f64>,
    w_f: Option<f64>,
    a8: f64,
) -> PyResult<(Engine, TrimPoint)> {
    let cond = FlightCondition::new(mach, altitude_m)?;
    let engine = Engine::new(EngineParams::calibrated())?;
    let point = trim(
        &engine,
        cond,
        health(health_factors)?,
        target(n_f, w_f)?,
        a8,
    )?;
    Ok((engine, point))
}

/// The engine as a plant about the trim point (x = 0, u = 0 there).
pub(crate) fn plant(engine: Engine, point: TrimPoint) -> EnginePlant {
    EnginePlant::at_trim(engine, point)
}

/// Steady state at a flight condition: speeds and inputs that hold it, and
/// the monitored outputs there.
#[pyfunction]
#[pyo3(signature = (mach, altitude_m, n_f=None, w_f=None, a8=1.0, health=(1.0, 1.0, 1.0, 1.0)))]
pub fn engine_trim<'py>(
    py: Python<'py>,
    mach: f64,
    altitude_m: f64,
    n_f: Option<f64>,
    w_f: Option<f64>,
    a8: f64,
    health: (f64, f64, f64, f64),
) -> PyResult<Bound<'py, PyDict>> {
    let (engine, point) = trimmed(mach, altitude_m, health, n_f, w_f, a8)?;
    let mut p = plant(engine.clone(), point);
    // Margins past their limits are reported (negative where surged), not
    // refused: a trim says where the engine is, a run decides what to do.
    p.flag_limits = true;
    let mut z = [0.0; crate::engine::plant::N_MONITORED];
    p.monitored(&[0.0, 0.0], &[0.0, 0.0], &mut z);
    if z.iter().any(|v| !v.is_finite()) {
        let why = p.take_failure().unwrap_or_else(|| {
            "a surge margin is undefined there (the surge line reaches zero flow)".to_string()
        });
        let target = if n_f.is_some() { "N_f" } else { "W_f" };
        return Err(invalid(
            target,
            InvalidKind::Infeasible {
                what: format!("the engine cannot run at the trim found at A8 = {a8}·A8d"),
                why: Some(why),
            },
        ));
    }
    let out = PyDict::new(py);
    out.set_item("N_f", point.op.n_fan)?;
    out.set_item("N_c", point.op.n_core)?;
    out.set_item("W_f", point.op.fuel)?;
    out.set_item("A_8", point.op.a8)?;
    out.set_item("A_8_design", engine.design.a8)?;
    out.set_item("T_4", z[0])?;
    out.set_item("thrust_kN", z[1])?;
    out.set_item("fan_surge_margin", z[2])?;
    out.set_item("hpc_surge_margin", z[3])?;
    out.set_item("P_3_kPa", z[4])?;
    out.set_item("N_c_corrected_pct", z[5])?;
    out.set_item("fuel_air_ratio", z[6])?;
    out.set_item("N_f_corrected_pct", z[7])?;
    out.set_item("residual", point.residual)?;
    out.set_item("iterations", point.iterations)?;
    Ok(out)
}

/// Two 2×2 matrices handed back to Python.
type MatrixPair<'py> = (Bound<'py, PyArray2<f64>>, Bound<'py, PyArray2<f64>>);

/// (A, B) in the paper's normalised units about a trim, by central
/// differences with the gas path re-solved at each perturbation.
#[pyfunction]
#[pyo3(signature = (mach, altitude_m, n_f=None, w_f=None, a8=1.0, health=(1.0, 1.0, 1.0, 1.0),
                    delta=DEFAULT_DELTA))]
#[allow(clippy::too_many_arguments)]
pub fn engine_linearize<'py>(
    py: Python<'py>,
    mach: f64,
    altitude_m: f64,
    n_f: Option<f64>,
    w_f: Option<f64>,
    a8: f64,
    health: (f64, f64, f64, f64),
    delta: f64,
) -> PyResult<MatrixPair<'py>> {
    crate::matrix::check_positive("delta", delta)?;
    let (engine, point) = trimmed(mach, altitude_m, health, n_f, w_f, a8)?;
    let (a, b) = linearize(&plant(engine, point), delta).map_err(|why| {
        let what = "cannot linearise here".to_string();
        invalid(
            "x0",
            InvalidKind::Infeasible {
                what,
                why: Some(why),
            },
        )
    })?;
    let flat = |m: [[f64; 2]; 2]| vec![m[0][0], m[0][1], m[1][0], m[1][1]];
    Ok((
        PyArray1::from_vec(py, flat(a)).reshape([2, 2])?,
        PyArray1::from_vec(py, flat(b)).reshape([2, 2])?,
    ))
}

/// ẋ of the engine about its trim at (x, u), in the normalised units of
/// `engine_linearize`, with the gas path solved there as the linearisation's
/// perturbed evaluations are (tight Newton, limits flagged, not stopped).
#[pyfunction]
#[pyo3(signature = (mach, altitude_m, x, u, n_f=None, w_f=None, a8=1.0,
                    health=(1.0, 1.0, 1.0, 1.0)))]
#[allow(clippy::too_many_arguments)]
pub fn engine_derivative<'py>(
    py: Python<'py>,
    mach: f64,
    altitude_m: f64,
    x: numpy::PyReadonlyArray1<'py, f64>,
    u: numpy::PyReadonlyArray1<'py, f64>,
    n_f: Option<f64>,
    w_f: Option<f64>,
    a8: f64,
    health: (f64, f64, f64, f64),
) -> PyResult<Bound<'py, PyArray1<f64>>> {
    let (x, u) = (x.as_slice()?.to_vec(), u.as_slice()?.to_vec());
    for (name, v) in [("x", &x), ("u", &u)] {
        if v.len() != 2 {
            return Err(invalid(
                name,
                InvalidKind::Length {
                    expected: 2,
                    got: v.len(),
                    each: None,
                },
            ));
        }
        crate::matrix::check_finite(name, v)?;
    }
    let (engine, point) = trimmed(mach, altitude_m, health, n_f, w_f, a8)?;
    let mut p = plant(engine, point);
    p.flag_limits = true;
    p.solver.newton.options.tol = 1e-13;
    p.solver.newton.options.max_iter = 60;
    let mut dx = [0.0; 2];
    p.derivative(0.0, &x, &u, &mut dx);
    if let Some(why) = p.take_failure() {
        return Err(invalid(
            "x",
            InvalidKind::Infeasible {
                what: format!("the engine's gas path cannot be solved at x = {x:?}, u = {u:?}"),
                why: Some(why),
            },
        ));
    }
    Ok(PyArray1::from_slice(py, &dx))
}

/// The calibrated engine's A₈ schedule: the knots (corrected fan speed as a
/// fraction of design, A₈/A₈d), linear between them and held beyond.
#[pyfunction]
pub fn engine_a8_schedule() -> (Vec<f64>, Vec<f64>) {
    use crate::engine::params::A8_SCHEDULE_SPEEDS;
    let p = EngineParams::calibrated();
    (A8_SCHEDULE_SPEEDS.to_vec(), p.a8_schedule.to_vec())
}
