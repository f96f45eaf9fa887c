//! The paper's turbofan case (section IV of the paper) built in Rust, with the design
//! quantities (16), (19), (39) computed by nalgebra: used by `cargo test` and the
//! criterion benchmark, independent of the Python design layer.

use crate::closed_loop::ClosedLoop;
use crate::controller::ReferenceModel;
use crate::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AnyLaw};
use crate::error::{BomacError, InvalidKind, Result};
use crate::plant::{ActuatorParams, Plant, PlantModel, PlantParams};
use crate::realtime::HeldController;
use nalgebra::{DMatrix, DVector};

/// Nominal A of (47).
pub fn a() -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 2, &[-6.5499, 5.5686, 0.1298, -3.7204])
}

/// Nominal B of (47).
pub fn b() -> DMatrix<f64> {
    DMatrix::from_row_slice(2, 2, &[0.4829, 1.9816, 0.6643, -0.01428])
}

pub const EPS: f64 = 0.1;

/// Solves FᵀX + XF = −Q by vectorisation (small sizes only).
pub fn lyapunov(f: &DMatrix<f64>, q: &DMatrix<f64>) -> Result<DMatrix<f64>> {
    let n = f.nrows();
    let eye = DMatrix::<f64>::identity(n, n);
    // vec(FᵀX) = (I ⊗ Fᵀ) vec X, vec(XF) = (Fᵀ ⊗ I) vec X (column-major vec).
    let k = eye.kronecker(&f.transpose()) + f.transpose().kronecker(&eye);
    let rhs = DVector::from_iterator(n * n, (-q).iter().copied());
    let x = k.lu().solve(&rhs).ok_or_else(|| {
        let what = Some("Lyapunov operator");
        BomacError::invalid("F", InvalidKind::Singular { what })
    })?;
    let x = DMatrix::from_column_slice(n, n, x.as_slice());
    Ok((&x + x.transpose()) * 0.5)
}

/// Design quantities (16), (19), (39).
pub struct Design {
    pub a_p: DMatrix<f64>,
    pub b_p: DMatrix<f64>,
    pub k_x: DMatrix<f64>,
    pub k_r: DMatrix<f64>,
    pub p: DMatrix<f64>,
    pub u: DMatrix<f64>,
}

#[allow(clippy::too_many_arguments)]
pub fn design(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    m: &DMatrix<f64>,
    eps: f64,
    am: &DMatrix<f64>,
    bm: &DMatrix<f64>,
    q: &DMatrix<f64>,
    w: &DMatrix<f64>,
) -> Result<Design> {
    let a_inv = a
        .clone()
        .try_inverse()
        .ok_or_else(|| BomacError::invalid("A", InvalidKind::Singular { what: None }))?;
    let btb_inv = (b.transpose() * b)
        .try_inverse()
        .ok_or_else(|| BomacError::invalid("B", InvalidKind::NotFullRank { side: "column" }))?;
    let b_pinv = btb_inv * b.transpose();
    let b_p = &a_inv * b * m;
    let a_p = &b_p * &b_pinv * a;
    let k_x = &b_pinv * (am - a);
    let k_r = &b_pinv * bm;
    let f = am / eps;
    Ok(Design {
        a_p,
        b_p,
        k_x,
        k_r,
        p: lyapunov(&f, q)?,
        u: lyapunov(&f, w)?,
    })
}

/// The paper's reference model Aₘ = −10I, Bₘ = 10I.
pub fn reference() -> (DMatrix<f64>, DMatrix<f64>) {
    (
        DMatrix::identity(2, 2) * -10.0,
        DMatrix::identity(2, 2) * 10.0,
    )
}

/// The paper's BOMAC law, kind selectable (OCM uses the same numbers).
pub fn law(kind: AdaptiveKind) -> Result<AdaptiveLaw> {
    let (am, bm) = reference();
    let m = DMatrix::identity(2, 2) * -20.0;
    let d = design(
        &a(),
        &b(),
        &m,
        EPS,
        &am,
        &bm,
        &(DMatrix::identity(2, 2) * 10.0),
        &(DMatrix::identity(2, 2) * 1850.0),
    )?;
    AdaptiveLaw::new(&AdaptiveParams {
        kind,
        am,
        a_c: d.a_p,
        b_c: d.b_p,
        eps_c: EPS,
        k_x: d.k_x,
        k_r: d.k_r,
        p: d.p,
        u: d.u,
        gamma_x: DMatrix::identity(2, 2) * 100.0,
        gamma_r: DMatrix::identity(2, 2) * 100.0,
        gamma_omega: DMatrix::from_diagonal(&DVector::from_vec(vec![1000.0, 50.0])),
        gamma_lambda: DMatrix::from_diagonal(&DVector::from_vec(vec![45.0, 673.0])),
        gamma: 0.005,
        kappa: 0.005,
        lambda_hat0: DMatrix::identity(2, 2),
        theta_max: None,
        lambda_bounds: None,
    })
}

/// The nominal plant (true = design model), with optional Ω*.
pub fn plant(omega: Option<DMatrix<f64>>) -> Result<Plant> {
    Plant::new(&PlantParams {
        omega,
        ..PlantParams::ideal(a(), b(), DMatrix::identity(2, 2) * -20.0, EPS)
    })
}

/// The whole paper closed loop with BOMAC.
pub fn closed_loop() -> Result<ClosedLoop<AnyLaw>> {
    let (am, bm) = reference();
    ClosedLoop::new(
        plant(None)?,
        ReferenceModel::new(&am, &bm)?,
        AnyLaw::Adaptive(law(AdaptiveKind::Bomac)?),
    )
}

/// The paper's BOMAC alone, its reference model and law held from x₀ = 0
/// (the real-time controller).
pub fn held_controller() -> Result<HeldController<AnyLaw>> {
    let (am, bm) = reference();
    let law = AnyLaw::Adaptive(law(AdaptiveKind::Bomac)?);
    HeldController::new(ReferenceModel::new(&am, &bm)?, law, &[0.0, 0.0])
}

/// The paper's BOMAC (designed on (47)) flying other dynamics, e.g. the
/// nonlinear engine, behind the paper's actuator (M = −20·I, ε = 0.1, no
/// limits, no noise).
pub fn bomac_flying<P: PlantModel>(dynamics: P) -> Result<ClosedLoop<AnyLaw, P>> {
    let act = ActuatorParams::new(DMatrix::identity(2, 2) * -20.0, EPS);
    let (am, bm) = reference();
    ClosedLoop::new(
        Plant::with_dynamics(dynamics, &act)?,
        ReferenceModel::new(&am, &bm)?,
        AnyLaw::Adaptive(law(AdaptiveKind::Bomac)?),
    )
}

/// The FTS → idle → FTS mission of section IV of the paper sampled at dt, row-major (N+1)×2:
/// ramps at 5–10 s and 20–25 s of a 30 s (or longer) mission, scaled by t_end/30 for a
/// shorter one (as `bomac.presets.mission`).
pub fn mission(dt: f64, t_end: f64) -> Vec<f64> {
    let steps = (t_end / dt).round() as usize;
    let scale = (t_end / 30.0).min(1.0);
    let (b0, b1, b2, b3) = (5.0 * scale, 10.0 * scale, 20.0 * scale, 25.0 * scale);
    let mut r = Vec::with_capacity(2 * (steps + 1));
    for k in 0..=steps {
        let t = k as f64 * dt;
        let frac = if t <= b0 {
            0.0
        } else if t < b1 {
            (t - b0) / (b1 - b0)
        } else if t <= b2 {
            1.0
        } else if t < b3 {
            1.0 - (t - b2) / (b3 - b2)
        } else {
            0.0
        };
        r.push(-0.30 * frac);
        r.push(-0.15 * frac);
    }
    r
}
