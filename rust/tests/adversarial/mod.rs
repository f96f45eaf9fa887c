//! An adversarial loop for the parameter bounds (`mod adversarial;` in the
//! test crates that use it): an open-loop unstable 2×2 plant whose inputs are
//! 0.4 as effective as the law assumes, high adaptation rates and a ±1 square
//! command. Without bounds ΔK_r, Ω_P and Λ̂ − I grow to several units and
//! Λ̂ changes sign; with θ_max = 0.9, a step that starts just inside the ball
//! ends far outside it unless the post-step bound acts (the continuous
//! projection alone overshoots at every dt from 0.1 to 5 ms).

#![allow(dead_code)] // each test crate uses its own part

use bomac::closed_loop::ClosedLoop;
use bomac::controller::ReferenceModel;
use bomac::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AdaptiveView, AnyLaw};
use bomac::controller::{ControlLaw, LawSignals};
use bomac::dims::Dims;
use bomac::plant::{Plant, PlantParams};
use bomac::simulate::Recording;
use nalgebra::DMatrix;

fn diag(k: usize, v: f64) -> DMatrix<f64> {
    DMatrix::identity(k, k) * v
}

/// The law's parameters for the adversarial loop; `s` ∈ [0, 1] moves the
/// rates and γ, κ a little (so lanes hold different cases).
pub fn params(s: f64, theta_max: Option<f64>, lambda_bounds: Option<(f64, f64)>) -> AdaptiveParams {
    params_at(s, 1.0, theta_max, lambda_bounds)
}

/// [`params`] with every adaptation rate times `rate`.
pub fn params_at(
    s: f64,
    rate: f64,
    theta_max: Option<f64>,
    lambda_bounds: Option<(f64, f64)>,
) -> AdaptiveParams {
    let a = DMatrix::from_row_slice(2, 2, &[0.3, 1.0, 0.2, -1.0]);
    let b = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, -0.2, 0.8]);
    let (am, bm) = (diag(2, -4.0), diag(2, 4.0));
    let d = bomac::testing::turbofan::design(
        &a,
        &b,
        &diag(2, -20.0),
        0.1,
        &am,
        &bm,
        &diag(2, 10.0),
        &diag(2, 100.0),
    )
    .unwrap();
    let g = rate * (1.0 + 0.3 * s);
    AdaptiveParams {
        kind: AdaptiveKind::Bomac,
        am,
        a_c: d.a_p,
        b_c: d.b_p,
        eps_c: 0.1,
        k_x: d.k_x,
        k_r: d.k_r,
        p: d.p,
        u: d.u,
        gamma_x: diag(2, 60.0 * g),
        gamma_r: diag(2, 60.0 * g),
        gamma_omega: diag(2, 150.0 * g),
        gamma_lambda: diag(2, 150.0 * g),
        gamma: 0.005 * (1.0 + s),
        kappa: 0.005 * (1.0 - 0.5 * s),
        lambda_hat0: diag(2, 1.0),
        theta_max,
        lambda_bounds,
    }
}

/// The true plant: A unstable (an eigenvalue at +0.44), Λ = 0.4 I, Ω* ≠ 0.
pub fn plant() -> Plant {
    let a = DMatrix::from_row_slice(2, 2, &[0.3, 1.0, 0.2, -1.0]);
    let b = DMatrix::from_row_slice(2, 2, &[1.0, 0.3, -0.2, 0.8]);
    Plant::new(&PlantParams {
        omega: Some(DMatrix::from_row_slice(2, 2, &[0.5, -0.25, 0.15, 0.5])),
        lambda: Some(diag(2, 0.4)),
        ..PlantParams::ideal(a, b, diag(2, -20.0), 0.1)
    })
    .unwrap()
}

/// The adversarial closed loop with the law built from [`params`].
pub fn closed_loop(
    s: f64,
    theta_max: Option<f64>,
    lambda_bounds: Option<(f64, f64)>,
) -> ClosedLoop<AnyLaw> {
    closed_loop_of(&params(s, theta_max, lambda_bounds), AnyLaw::Adaptive)
}

/// The adversarial plant and reference model under the law of `p`, wrapped
/// by `law` (`AnyLaw::Adaptive`, [`ContinuousOnly`]).
pub fn closed_loop_of<C: ControlLaw>(
    p: &AdaptiveParams,
    law: impl FnOnce(AdaptiveLaw) -> C,
) -> ClosedLoop<C> {
    ClosedLoop::new(
        plant(),
        ReferenceModel::new(&p.am, &diag(2, 4.0)).unwrap(),
        law(AdaptiveLaw::new(p).unwrap()),
    )
    .unwrap()
}

/// Two square waves of amplitude 1 (periods 1 s and 1.5 s), t_end s at dt.
pub fn command(dt: f64, t_end: f64) -> Vec<f64> {
    let steps = (t_end / dt).round() as usize;
    let tau = 2.0 * std::f64::consts::PI;
    (0..=steps)
        .flat_map(|k| {
            let t = k as f64 * dt;
            [
                (tau * t).sin().signum(),
                -(tau * t / 1.5 + 0.3).sin().signum(),
            ]
        })
        .collect()
}

/// Frobenius norm of each sample's block of `w` values.
fn norms<'a>(
    values: &'a [f64],
    w: usize,
    offset: Option<&'a [f64]>,
) -> impl Iterator<Item = f64> + 'a {
    values.chunks(w).map(move |c| {
        c.iter()
            .enumerate()
            .map(|(i, v)| {
                let d = v - offset.map_or(0.0, |o| o[i]);
                d * d
            })
            .sum::<f64>()
            .sqrt()
    })
}

/// Over all recorded samples: the largest ‖ΔK_x‖, ‖ΔK_r‖, ‖Ω_P‖, ‖Λ̂ − I‖.
pub fn max_norms(rec: &Recording) -> [f64; 4] {
    const EYE: [f64; 4] = [1.0, 0.0, 0.0, 1.0];
    let max = |it: &mut dyn Iterator<Item = f64>| it.fold(0.0f64, f64::max);
    [
        max(&mut norms(&rec.dk_x[..rec.len * 4], 4, None)),
        max(&mut norms(&rec.dk_r[..rec.len * 4], 4, None)),
        max(&mut norms(&rec.omega_p[..rec.len * 4], 4, None)),
        max(&mut norms(&rec.lambda_hat[..rec.len * 4], 4, Some(&EYE))),
    ]
}

/// Over all recorded samples: the smallest and largest diagonal entry of Λ̂.
pub fn lambda_diag_range(rec: &Recording) -> (f64, f64) {
    rec.lambda_hat[..rec.len * 4]
        .chunks(4)
        .flat_map(|l| [l[0], l[3]])
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// A law with the continuous projection only: every method of the inner
/// law but `bound_states`, which keeps the trait's no-op (the rule before
/// the post-step bound).
#[derive(Clone, Debug)]
pub struct ContinuousOnly(pub AdaptiveLaw);

impl ControlLaw for ContinuousOnly {
    fn sizes(&self) -> (usize, usize, usize) {
        self.0.sizes()
    }
    fn n_states(&self) -> usize {
        self.0.n_states()
    }
    fn init_states(&self, x0: &[f64], c: &mut [f64]) {
        self.0.init_states(x0, c)
    }
    fn control<D: Dims>(&self, d: D, x: &[f64], r: &[f64], c: &[f64], v: &mut [f64]) {
        self.0.control(d, x, r, c, v)
    }
    fn derivative<D: Dims>(&mut self, d: D, s: LawSignals<'_>, c: &[f64], dc: &mut [f64]) {
        self.0.derivative(d, s, c, dc)
    }
    fn adaptive_view<'a>(&self, c: &'a [f64]) -> Option<AdaptiveView<'a>> {
        self.0.adaptive_view(c)
    }
}

/// The adversarial loop with [`ContinuousOnly`] in place of the law.
pub fn continuous_only(s: f64, theta_max: Option<f64>) -> ClosedLoop<ContinuousOnly> {
    closed_loop_of(&params(s, theta_max, None), ContinuousOnly)
}
