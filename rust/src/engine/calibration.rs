//! Calibration of the model's linearisation at sea-level full thrust to the
//! paper's (47): J of each spool by row projection, map shape parameters by
//! bounded Levenberg–Marquardt on the scaled entry and eigenvalue errors.
//! `examples/calibrate_engine.rs` runs it and prints the constants that
//! `params::calibrated()` holds.

use super::cycle::Engine;
use super::gas::FlightCondition;
use super::linearize::{eigenvalues, linearize, Mat2, DEFAULT_DELTA};
use super::params::{EngineParams, Health};
use super::plant::EnginePlant;
use crate::error::{BomacError, Result};

/// The paper's (47): A.
pub const TARGET_A: Mat2 = [[-6.5499, 5.5686], [0.1298, -3.7204]];
/// The paper's (47): B.
pub const TARGET_B: Mat2 = [[0.4829, 1.9816], [0.6643, -0.01428]];
/// Relative tolerance of every entry (the acceptance bound).
pub const ENTRY_REL_TOL: f64 = 0.20;
/// Absolute tolerance of the two small entries A₂₁ and B₂₂.
pub const SMALL_ABS_TOL: f64 = 0.03;
/// Relative tolerance of the eigenvalues.
pub const EIG_REL_TOL: f64 = 0.15;

/// Row i of [A B] of the target.
fn target_row(i: usize) -> [f64; 4] {
    [
        TARGET_A[i][0],
        TARGET_A[i][1],
        TARGET_B[i][0],
        TARGET_B[i][1],
    ]
}

/// Tolerance of entry (i, j) of [A B]: 20 %, or 0.03 absolute for A₂₁, B₂₂.
pub fn entry_tolerance(i: usize, j: usize) -> f64 {
    let t = target_row(i)[j];
    if (i, j) == (1, 0) || (i, j) == (1, 3) {
        SMALL_ABS_TOL.max(ENTRY_REL_TOL * t.abs())
    } else {
        ENTRY_REL_TOL * t.abs()
    }
}

/// The linearisation of an engine with unit inertias: row i is the gradient
/// of spool i's power balance over J ω_D² (1/s with J = 1 kg m²).
pub fn unit_inertia_rows(params: &EngineParams) -> Result<[[f64; 4]; 2]> {
    let mut p = params.clone();
    p.j_fan = 1.0;
    p.j_core = 1.0;
    let plant = EnginePlant::new(p, FlightCondition::SLS, Health::default())?;
    let (a, b) = linearize(&plant, DEFAULT_DELTA).map_err(|e| BomacError::invalid("params", e))?;
    Ok([
        [a[0][0], a[0][1], b[0][0], b[0][1]],
        [a[1][0], a[1][1], b[1][0], b[1][1]],
    ])
}

/// J_i = (g_i·t_i)/(t_i·t_i) per row: the inertia that best scales the
/// model's row onto the target's (least squares along the row).
pub fn project_inertias(rows: &[[f64; 4]; 2]) -> [f64; 2] {
    let mut j = [0.0; 2];
    for i in 0..2 {
        let t = target_row(i);
        let gt: f64 = (0..4).map(|k| rows[i][k] * t[k]).sum();
        let tt: f64 = t.iter().map(|v| v * v).sum();
        j[i] = gt / tt;
    }
    j
}

/// (A, B) from unit-inertia rows and inertias.
pub fn scaled(rows: &[[f64; 4]; 2], j: [f64; 2]) -> (Mat2, Mat2) {
    let r = |i: usize, k: usize| rows[i][k] / j[i];
    (
        [[r(0, 0), r(0, 1)], [r(1, 0), r(1, 1)]],
        [[r(0, 2), r(0, 3)], [r(1, 2), r(1, 3)]],
    )
}

/// Errors scaled by their tolerances (8 entries, then 2 eigenvalues): every
/// |e| ≤ 1 means the bounds hold.
pub fn scaled_errors(a: &Mat2, b: &Mat2) -> [f64; 10] {
    let mut e = [0.0; 10];
    for i in 0..2 {
        let row = [a[i][0], a[i][1], b[i][0], b[i][1]];
        let t = target_row(i);
        for k in 0..4 {
            e[4 * i + k] = (row[k] - t[k]) / entry_tolerance(i, k);
        }
    }
    let ours = eigenvalues(a);
    let target = eigenvalues(&TARGET_A);
    for k in 0..2 {
        let (dr, di) = (ours[k].0 - target[k].0, ours[k].1 - target[k].1);
        e[8 + k] = (dr * dr + di * di).sqrt().copysign(dr) / (EIG_REL_TOL * target[k].0.abs());
    }
    e
}

/// True when every entry has the target's sign and every scaled error is ≤ 1.
pub fn meets_bounds(a: &Mat2, b: &Mat2) -> bool {
    let signs_ok = (0..2).all(|i| {
        (0..2).all(|j| {
            a[i][j].signum() == TARGET_A[i][j].signum()
                && b[i][j].signum() == TARGET_B[i][j].signum()
        })
    });
    signs_ok && scaled_errors(a, b).iter().all(|e| e.abs() <= 1.0)
}

/// The calibrated linearisation of `params` (its own inertias) at SLC full thrust.
pub fn linearization_at_design(params: &EngineParams) -> Result<(Mat2, Mat2)> {
    let plant = EnginePlant::new(params.clone(), FlightCondition::SLS, Health::default())?;
    linearize(&plant, DEFAULT_DELTA).map_err(|e| BomacError::invalid("params", e))
}

/// Sizes the engine only (a cheap validity check of the design).
pub fn check_design(params: &EngineParams) -> Result<()> {
    Engine::new(params.clone()).map(|_| ())
}

/// Shape parameters the fit adjusts, with their bounds (ours: wide enough to
/// cover the TASOPT fan, LPC and HPC sets, narrow enough to keep the speed
/// lines and efficiency islands well formed).
pub const FIT_PARAMETERS: [(&str, f64, f64); 15] = [
    ("fan.b", 0.5, 3.0),
    ("fan.design_beta", -1.0, 0.9),
    ("fan.a", 1.0, 5.0),
    ("fan.k", 0.01, 0.1),
    ("fan.dd", 0.0, 30.0),
    ("hpc.b", 1.0, 6.0),
    ("hpc.design_beta", -1.0, 0.9),
    ("hpc.a", 1.0, 3.0),
    ("hpc.k", 0.01, 0.1),
    ("hpc.dd", 0.0, 20.0),
    ("design.t4", 1500.0, 1800.0),
    ("design.fan_pr", 3.0, 4.5),
    ("design.hpc_pr", 5.0, 8.0),
    ("hpt.ellipse_weight", 0.0, 1.0),
    ("lpt.ellipse_weight", 0.0, 1.0),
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
        _ => &mut p.lpt.ellipse_weight,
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

/// A calibration result: parameters with projected inertias, and its fit.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub params: EngineParams,
    pub a: Mat2,
    pub b: Mat2,
    /// The same with the shapes and inertias but without the trim term.
    pub physics_a: Mat2,
    pub physics_b: Mat2,
    /// Sum of squared scaled errors of the shape fit (before the trim term).
    pub cost: f64,
    pub iterations: usize,
}

/// Scaled errors of shape θ with its best inertias.
fn fit_errors(base: &EngineParams, theta: &[f64; NP]) -> Result<([f64; 10], [f64; 2])> {
    let p = with_fitted(base, theta);
    let rows = unit_inertia_rows(&p)?;
    let j = project_inertias(&rows);
    if !(j[0] > 0.0 && j[1] > 0.0) {
        return Err(BomacError::invalid(
            "params",
            "a projected inertia is not positive",
        ));
    }
    let (a, b) = scaled(&rows, j);
    Ok((scaled_errors(&a, &b), j))
}

fn cost(e: &[f64; 10]) -> f64 {
    e.iter().map(|v| v * v).sum()
}

/// Bounded Levenberg–Marquardt on the shape parameters from `start`, J by
/// row projection at every evaluation. Deterministic.
pub fn calibrate(start: &EngineParams, max_iter: usize) -> Result<Calibration> {
    use nalgebra::{DMatrix, DVector};
    let clamp = |t: &mut [f64; NP]| {
        for k in 0..NP {
            t[k] = t[k].clamp(FIT_PARAMETERS[k].1, FIT_PARAMETERS[k].2);
        }
    };
    let mut theta = fitted_values(start);
    clamp(&mut theta);
    let (mut e, _) = fit_errors(start, &theta)?;
    let mut c = cost(&e);
    let mut lambda = 1e-2;
    let mut iterations = 0;
    for _ in 0..max_iter {
        iterations += 1;
        let mut jac = DMatrix::<f64>::zeros(10, NP);
        for k in 0..NP {
            let h = 1e-5 * theta[k].abs().max(0.1);
            let mut t = theta;
            t[k] += h;
            let (ek, _) = fit_errors(start, &t)?;
            for i in 0..10 {
                jac[(i, k)] = (ek[i] - e[i]) / h;
            }
        }
        let jtj = jac.transpose() * &jac;
        let jte = jac.transpose() * DVector::from_column_slice(&e);
        let mut improved = false;
        for _ in 0..12 {
            let mut m = jtj.clone();
            for k in 0..NP {
                m[(k, k)] += lambda * jtj[(k, k)].max(1e-12);
            }
            let Some(step) = m.lu().solve(&(-&jte)) else {
                break;
            };
            let mut t = theta;
            for k in 0..NP {
                t[k] += step[k];
            }
            clamp(&mut t);
            if let Ok((et, _)) = fit_errors(start, &t) {
                if cost(&et) < c {
                    (theta, e, c) = (t, et, cost(&et));
                    lambda = (lambda / 3.0).max(1e-9);
                    improved = true;
                    break;
                }
            }
            lambda *= 4.0;
        }
        if !improved || c < 1e-10 {
            break;
        }
    }
    let mut params = with_fitted(start, &theta);
    params.hp_fuel_trim = 0.0;
    let physics_rows = unit_inertia_rows(&params)?;
    close_with_trim(&mut params, &physics_rows)?;
    let (a, b) = linearization_at_design(&params)?;
    let (physics_a, physics_b) = scaled(&physics_rows, [params.j_fan, params.j_core]);
    Ok(Calibration {
        params,
        a,
        b,
        physics_a,
        physics_b,
        cost: c,
        iterations,
    })
}

/// The last resort: if the shape fit leaves B₂₁ outside its bound, the HP
/// trim term supplies exactly the missing ∂(HP power)/∂W_f; the inertias
/// are then re-projected on the rows with the term included.
pub fn close_with_trim(params: &mut EngineParams, physics_rows: &[[f64; 4]; 2]) -> Result<()> {
    let j = project_inertias(physics_rows);
    (params.j_fan, params.j_core) = (j[0], j[1]);
    let b21 = physics_rows[1][2] / j[1];
    params.hp_fuel_trim = 0.0;
    if (b21 - TARGET_B[1][0]).abs() > entry_tolerance(1, 2) {
        // Unit-inertia B₂₁ per unit hp_fuel_trim: P_HPT,D over ω_D² (times
        // (60/2π)² / N_D², which is 1/ω_D² in rad/s).
        let engine = Engine::new(params.clone())?;
        let omega = params.design.n_core_rpm * std::f64::consts::PI / 30.0;
        let per_unit = engine.design.point.power_hpt / (omega * omega);
        let mut rows = *physics_rows;
        let needed = TARGET_B[1][0] * j[1] - physics_rows[1][2];
        params.hp_fuel_trim = needed / per_unit;
        rows[1][2] += needed;
        let j = project_inertias(&rows);
        (params.j_fan, params.j_core) = (j[0], j[1]);
    }
    Ok(())
}
