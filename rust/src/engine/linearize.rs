//! (A, B) of the engine at its trim point in the paper's normalised units,
//! by central differences with the gas path re-solved at every perturbation.

use super::plant::EnginePlant;
use crate::plant::PlantModel;

/// A 2×2 matrix, row-major.
pub type Mat2 = [[f64; 2]; 2];

/// Default normalised perturbation (the T-MATS Linearize practice, ~1e-4).
pub const DEFAULT_DELTA: f64 = 1e-4;

/// (A, B) at `plant`'s trim by central differences of step `delta`, or the
/// reason a perturbed evaluation failed.
pub fn linearize(plant: &EnginePlant, delta: f64) -> Result<(Mat2, Mat2), String> {
    let mut p = plant.clone();
    // Tight solves: the difference quotient amplifies the residual by 1/delta.
    p.solver.newton.options.tol = 1e-13;
    p.solver.newton.options.max_iter = 60;
    let mut a = [[0.0; 2]; 2];
    let mut b = [[0.0; 2]; 2];
    for j in 0..4 {
        let mut col = [0.0; 2];
        for (sign, weight) in [(1.0, 0.5), (-1.0, -0.5)] {
            let mut xu = [0.0; 4];
            xu[j] = sign * delta;
            let mut dx = [0.0; 2];
            p.derivative(0.0, &xu[..2], &xu[2..], &mut dx);
            if let Some(reason) = p.take_failure() {
                return Err(reason);
            }
            for i in 0..2 {
                col[i] += weight * dx[i] / delta;
            }
        }
        for i in 0..2 {
            if j < 2 {
                a[i][j] = col[i];
            } else {
                b[i][j - 2] = col[i];
            }
        }
    }
    Ok((a, b))
}

/// Eigenvalues of a real 2×2 matrix as (re, im) pairs.
pub fn eigenvalues(a: &Mat2) -> [(f64, f64); 2] {
    let tr = a[0][0] + a[1][1];
    let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
    let disc = 0.25 * tr * tr - det;
    if disc >= 0.0 {
        let s = disc.sqrt();
        [(0.5 * tr - s, 0.0), (0.5 * tr + s, 0.0)]
    } else {
        let s = (-disc).sqrt();
        [(0.5 * tr, -s), (0.5 * tr, s)]
    }
}

/// (A, B) by the implicit-function theorem at the plant's trim: with gas-path
/// residuals R(v, w) = 0 and shaft terms f(v, w), w = (x, u),
/// d f/d w = ∂f/∂w − ∂f/∂v (∂R/∂v)⁻¹ ∂R/∂w, every partial by central
/// differences of the gas path at fixed unknowns (no Newton re-solve). An
/// independent check of [`linearize`].
pub fn linearize_implicit(plant: &EnginePlant, delta: f64) -> (Mat2, Mat2) {
    use nalgebra::{SMatrix, SVector};
    let mut p = plant.clone();
    let v0 = plant.trim.v;
    // Columns 0..4: unknowns v (step delta); 4..8: w = (x, u).
    let mut dr = SMatrix::<f64, 4, 8>::zeros();
    let mut df = SMatrix::<f64, 2, 8>::zeros();
    for j in 0..8 {
        let mut col_r = SVector::<f64, 4>::zeros();
        let mut col_f = SVector::<f64, 2>::zeros();
        for sign in [1.0, -1.0] {
            let (mut v, mut w) = (v0, [0.0; 4]);
            if j < 4 {
                v[j] += sign * delta;
            } else {
                w[j - 4] = sign * delta;
            }
            let (r, f) = p.raw_terms(&v, &w[..2], &w[2..]);
            col_r += SVector::<f64, 4>::from(r) * (0.5 * sign / delta);
            col_f += SVector::<f64, 2>::from(f) * (0.5 * sign / delta);
        }
        dr.set_column(j, &col_r);
        df.set_column(j, &col_f);
    }
    let drv = dr.fixed_view::<4, 4>(0, 0).into_owned();
    let drw = dr.fixed_view::<4, 4>(0, 4).into_owned();
    let sens = drv
        .lu()
        .solve(&drw)
        .unwrap_or_else(SMatrix::<f64, 4, 4>::zeros);
    let total = df.fixed_view::<2, 4>(0, 4) - df.fixed_view::<2, 4>(0, 0) * sens;
    let a = [
        [total[(0, 0)], total[(0, 1)]],
        [total[(1, 0)], total[(1, 1)]],
    ];
    let b = [
        [total[(0, 2)], total[(0, 3)]],
        [total[(1, 2)], total[(1, 3)]],
    ];
    (a, b)
}
