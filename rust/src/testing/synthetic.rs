//! A synthetic BOMAC closed loop of any size (n, m, q): deterministic,
//! non-symmetric matrices with a matched uncertainty Ω* and Λ ≠ I, so every
//! term of the step is exercised. For benchmarks and tests at sizes other
//! than the paper's; it models no particular plant.

use crate::closed_loop::ClosedLoop;
use crate::controller::ReferenceModel;
use crate::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AnyLaw};
use crate::error::Result;
use crate::plant::{Plant, PlantParams};
use nalgebra::DMatrix;

/// The synthetic loop with n states, m actuators and q commands (each ≥ 1).
pub fn closed_loop(n: usize, m: usize, q: usize) -> Result<ClosedLoop<AnyLaw>> {
    let mat = |r: usize, c: usize, f: &dyn Fn(usize, usize) -> f64| DMatrix::from_fn(r, c, f);
    let diag = |k: usize, v: f64| DMatrix::<f64>::identity(k, k) * v;
    let am = mat(n, n, &|i, j| {
        if i == j {
            -3.0 - i as f64
        } else {
            0.2 * (i as f64 - j as f64)
        }
    });
    let bm = mat(n, q, &|i, j| 1.0 + 0.1 * (i + 2 * j) as f64);
    let b = mat(n, m, &|i, j| {
        if i == j {
            1.5
        } else {
            0.3 - 0.05 * (i * m + j) as f64
        }
    });
    let a = mat(n, n, &|i, j| {
        if i == j {
            -2.0
        } else {
            0.1 * ((i + j) % 3) as f64
        }
    });
    let law = AdaptiveLaw::new(&AdaptiveParams {
        kind: AdaptiveKind::Bomac,
        am: am.clone(),
        a_c: &a * 0.9,
        b_c: &b * 1.1,
        eps_c: 0.1,
        k_x: mat(m, n, &|i, j| 0.2 - 0.1 * (i + j) as f64),
        k_r: mat(m, q, &|i, j| 0.5 + 0.1 * (i * q + j) as f64),
        p: diag(n, 0.05),
        u: diag(n, 2.0),
        gamma_x: diag(n, 10.0),
        gamma_r: diag(q, 10.0),
        gamma_omega: diag(n, 20.0),
        gamma_lambda: diag(m, 5.0),
        gamma: 0.01,
        kappa: 0.02,
        lambda_hat0: DMatrix::identity(m, m),
        theta_max: None,
        lambda_bounds: None,
    })?;
    let plant = Plant::new(&PlantParams {
        omega: Some(mat(n, m, &|i, j| 0.05 * (1 + i + j) as f64)),
        lambda: Some(mat(m, m, &|i, j| if i == j { 0.8 } else { 0.05 })),
        ..PlantParams::ideal(a, b, diag(m, -20.0), 0.1)
    })?;
    ClosedLoop::new(plant, ReferenceModel::new(&am, &bm)?, AnyLaw::Adaptive(law))
}
