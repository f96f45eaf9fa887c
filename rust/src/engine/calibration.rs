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
use super::trim::{trim_on_schedule, TrimPoint};
use crate::error::{BomacError, InvalidKind, Result};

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
    let (a, b) = linearize(&plant, DEFAULT_DELTA).map_err(cannot_linearise)?;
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
    linearize(&plant, DEFAULT_DELTA).map_err(cannot_linearise)
}

/// The parameters give an engine that cannot be linearised at the design
/// point, for the model's reason.
fn cannot_linearise(why: String) -> BomacError {
    BomacError::invalid(
        "params",
        InvalidKind::Infeasible {
            what: "cannot linearise at the design point".into(),
            why: Some(why),
        },
    )
}

pub use super::fitted::{fitted_values, with_fitted, FIT_PARAMETERS, NP};

/// A calibration result: parameters with projected inertias, and its fit.
#[derive(Clone, Debug)]
pub struct Calibration {
    pub params: EngineParams,
    pub a: Mat2,
    pub b: Mat2,
    /// The same with the shapes and inertias but without the trim term.
    pub physics_a: Mat2,
    pub physics_b: Mat2,
    /// Cost of the shape fit: squared scaled errors (before the trim term)
    /// plus the regularisation.
    pub cost: f64,
    pub iterations: usize,
}

/// Weight of the pull of each fitted parameter towards its starting value,
/// per full bound range (ours). Many shapes fit (47) about equally well;
/// the pull picks the one nearest the TASOPT maps and the guessed cycle, so
/// the fit has one answer and reruns reproduce it.
pub const REGULARIZATION: f64 = 0.5;

/// Index of B₂₁ among the scaled errors: no map shape moves it (the physics
/// holds B₂₁/A₂₂ near 0.13 against (47)'s 0.18), so the fit leaves it to
/// the trim term instead of bending every shape to its bounds chasing it.
const B21_INDEX: usize = 6;

/// The three flight conditions of the paper's study: SLS; Mach 0.5 at
/// 5 km; Mach 1.0 at 10 km.
pub fn study_conditions() -> [FlightCondition; 3] {
    [
        FlightCondition::SLS,
        FlightCondition {
            mach: 0.5,
            altitude: 5000.0,
        },
        FlightCondition {
            mach: 1.0,
            altitude: 10000.0,
        },
    ]
}

/// Mechanical fan speeds (fraction of design) the working line is sampled
/// at: idle (70 %, the paper's mission) to full thrust.
pub const WORKING_LINE_SPEEDS: [f64; 7] = [0.70, 0.75, 0.80, 0.85, 0.90, 0.95, 1.0];

/// Acceptance band of the fan and HPC surge margins on the working line, %
/// (ours: typical of low-bypass fans and of HPCs, see docs/engine.md).
pub const SURGE_MARGIN_BAND: (f64, f64) = (15.0, 35.0);

/// The band the fit aims at: the acceptance band less a 3-point cushion,
/// so the margins between the samples stay inside it too (ours).
const FIT_MARGIN_BAND: (f64, f64) = (18.0, 32.0);

/// Surge-margin error, %, that counts as much as one (47) tolerance (ours).
const FIT_MARGIN_SCALE: f64 = 3.0;

/// Residual of a working-line point that does not trim (ours: large, so a
/// step into it is rejected).
const FAILED_TRIM_RESIDUAL: f64 = 10.0;

/// The A₈-scheduled working line of `params` at `cond`, at
/// [`WORKING_LINE_SPEEDS`].
pub fn working_line(params: &EngineParams, cond: FlightCondition) -> Result<Vec<TrimPoint>> {
    let engine = Engine::new(params.clone())?;
    WORKING_LINE_SPEEDS
        .iter()
        .map(|&f| trim_on_schedule(&engine, cond, Health::default(), f))
        .collect()
}

/// Distance of a margin outside a band, in units of `scale`.
fn outside(value: f64, band: (f64, f64), scale: f64) -> f64 {
    if !value.is_finite() {
        return FAILED_TRIM_RESIDUAL;
    }
    ((band.0 - value).max(0.0) + (value - band.1).max(0.0)) / scale
}

/// Working-line residuals of the fit: fan and HPC surge margin outside the
/// fit band, at every sampled speed at the three conditions.
fn working_line_residuals(params: &EngineParams) -> Result<Vec<f64>> {
    let engine = Engine::new(params.clone())?;
    let mut e = Vec::with_capacity(2 * 3 * WORKING_LINE_SPEEDS.len());
    for cond in study_conditions() {
        for &f in &WORKING_LINE_SPEEDS {
            match trim_on_schedule(&engine, cond, Health::default(), f) {
                Ok(t) => {
                    e.push(outside(
                        t.path.fan.surge_margin,
                        FIT_MARGIN_BAND,
                        FIT_MARGIN_SCALE,
                    ));
                    e.push(outside(
                        t.path.hpc.surge_margin,
                        FIT_MARGIN_BAND,
                        FIT_MARGIN_SCALE,
                    ));
                }
                Err(_) => e.extend([FAILED_TRIM_RESIDUAL; 2]),
            }
        }
    }
    Ok(e)
}

/// Residuals of the fit: the scaled (47) errors of the physics alone (no
/// trim term, B₂₁ weighted 0) with the best inertias, the working-line
/// surge margins outside their band, then the regularisation pull of each
/// parameter towards `anchor`.
pub fn fit_residuals(anchor: &EngineParams, theta: &[f64; NP]) -> Result<Vec<f64>> {
    let p = with_fitted(anchor, theta);
    let rows = unit_inertia_rows(&p)?;
    let j = project_inertias(&rows);
    if !(j[0] > 0.0 && j[1] > 0.0) {
        return Err(BomacError::invalid(
            "params",
            InvalidKind::Infeasible {
                what: "a projected inertia is not positive".into(),
                why: None,
            },
        ));
    }
    let (a, b) = scaled(&rows, j);
    let mut e = scaled_errors(&a, &b).to_vec();
    e[B21_INDEX] = 0.0;
    // The working line with the trim term the calibration will close with
    // (it shifts idle), not without it.
    let mut closed = p.clone();
    close_with_trim(&mut closed, &rows)?;
    e.extend(working_line_residuals(&closed)?);
    let theta0 = fitted_values(anchor);
    for (k, (_, lo, hi)) in FIT_PARAMETERS.iter().enumerate() {
        e.push(REGULARIZATION * (theta[k] - theta0[k]) / (hi - lo).max(1e-12));
    }
    Ok(e)
}

fn cost(e: &[f64]) -> f64 {
    e.iter().map(|v| v * v).sum()
}

fn clamp(t: &mut [f64; NP]) {
    for k in 0..NP {
        t[k] = t[k].clamp(FIT_PARAMETERS[k].1, FIT_PARAMETERS[k].2);
    }
}

/// One accepted LM step from θ (or None when no damping improves the cost).
/// One accepted LM step: parameters, residuals, cost.
type LmStep = ([f64; NP], Vec<f64>, f64);

fn lm_step(
    anchor: &EngineParams,
    theta: &[f64; NP],
    e: &[f64],
    c: f64,
    lambda: &mut f64,
) -> Result<Option<LmStep>> {
    use nalgebra::{DMatrix, DVector};
    let mut jac = DMatrix::<f64>::zeros(e.len(), NP);
    for k in 0..NP {
        if FIT_PARAMETERS[k].2 <= FIT_PARAMETERS[k].1 {
            // A parameter held fixed (equal bounds): its column stays zero.
            continue;
        }
        let h = 1e-5 * (FIT_PARAMETERS[k].2 - FIT_PARAMETERS[k].1);
        let mut t = *theta;
        // Difference away from a bound, so the column stays inside the box.
        let h = if t[k] + h > FIT_PARAMETERS[k].2 {
            -h
        } else {
            h
        };
        t[k] += h;
        let ek = fit_residuals(anchor, &t)?;
        for i in 0..e.len() {
            jac[(i, k)] = (ek[i] - e[i]) / h;
        }
    }
    let mut jtj = jac.transpose() * &jac;
    let mut jte = jac.transpose() * DVector::from_column_slice(e);
    // Active set: a parameter on a bound whose descent direction points out
    // of the box is held there (projected LM; clamping alone stalls).
    for k in 0..NP {
        let (lo, hi) = (FIT_PARAMETERS[k].1, FIT_PARAMETERS[k].2);
        if (theta[k] <= lo && jte[k] > 0.0) || (theta[k] >= hi && jte[k] < 0.0) {
            jtj.row_mut(k).fill(0.0);
            jtj.column_mut(k).fill(0.0);
            jtj[(k, k)] = 1.0;
            jte[k] = 0.0;
        }
    }
    for _ in 0..16 {
        let mut m = jtj.clone();
        for k in 0..NP {
            m[(k, k)] += *lambda * jtj[(k, k)].max(1e-12);
        }
        if let Some(step) = m.lu().solve(&(-&jte)) {
            let mut t = *theta;
            for k in 0..NP {
                t[k] += step[k];
            }
            clamp(&mut t);
            if let Ok(et) = fit_residuals(anchor, &t) {
                let ct = cost(&et);
                if ct < c {
                    *lambda = (*lambda / 3.0).max(1e-9);
                    return Ok(Some((t, et, ct)));
                }
            }
        }
        *lambda *= 4.0;
    }
    Ok(None)
}

/// Bounded, regularised Levenberg–Marquardt on the shape parameters,
/// starting at `from` and pulled towards `anchor`'s values; J by row
/// projection at every evaluation; stops when a step gains less than 1e-6
/// of the cost. Then the inertias and, if needed, the HP trim term.
pub fn calibrate(anchor: &EngineParams, from: &[f64; NP], max_iter: usize) -> Result<Calibration> {
    let mut theta = *from;
    clamp(&mut theta);
    let mut e = fit_residuals(anchor, &theta)?;
    let mut c = cost(&e);
    let mut lambda = 1e-2;
    let mut iterations = 0;
    while iterations < max_iter {
        iterations += 1;
        match lm_step(anchor, &theta, &e, c, &mut lambda)? {
            Some((t, et, ct)) => {
                let gain = (c - ct) / c;
                (theta, e, c) = (t, et, ct);
                if gain < 1e-6 {
                    break;
                }
            }
            None => break,
        }
    }
    let mut params = with_fitted(anchor, &theta);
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

/// The last resort: if the shapes leave B₂₁ outside its bound, the HP trim
/// term supplies exactly the missing unit-inertia ∂(HP power)/∂W_f. Sets
/// `params.hp_fuel_trim` and returns the increment of row 2's B₂₁ entry.
fn trim_row_increment(params: &mut EngineParams, physics_rows: &[[f64; 4]; 2]) -> Result<f64> {
    let j = project_inertias(physics_rows);
    params.hp_fuel_trim = 0.0;
    let b21 = physics_rows[1][2] / j[1];
    if (b21 - TARGET_B[1][0]).abs() <= entry_tolerance(1, 2) {
        return Ok(0.0);
    }
    // Unit-inertia B₂₁ per unit hp_fuel_trim: P_HPT,D/ω_D² (at SLC the
    // corrected fuel flow is the fuel flow).
    let engine = Engine::new(params.clone())?;
    let omega = params.design.n_core_rpm * std::f64::consts::PI / 30.0;
    let per_unit = engine.design.point.power_hpt / (omega * omega);
    let needed = TARGET_B[1][0] * j[1] - physics_rows[1][2];
    params.hp_fuel_trim = needed / per_unit;
    Ok(needed)
}

/// Sets the trim term (if needed) and the inertias projected on the rows
/// with the term included.
pub fn close_with_trim(params: &mut EngineParams, physics_rows: &[[f64; 4]; 2]) -> Result<()> {
    let mut rows = *physics_rows;
    rows[1][2] += trim_row_increment(params, physics_rows)?;
    let j = project_inertias(&rows);
    (params.j_fan, params.j_core) = (j[0], j[1]);
    Ok(())
}
