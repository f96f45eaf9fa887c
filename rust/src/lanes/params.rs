//! The parameters of up to [`L`] closed loops, interleaved entry by entry
//! (structure of arrays): entry i of a matrix is a [`V`] holding case l's
//! value in lane l. Every parameter is per lane, so cases may differ in any
//! of them (γ, κ, the gains, the plant's A, B, ε, …); only the sizes and the
//! structure (law kind, limits, projection, output matrix) must agree.

use super::{L, V};
use crate::closed_loop::ClosedLoop;
use crate::controller::{AdaptiveKind, AdaptiveLaw, ControlLaw};
use crate::plant::{LinearPlant, PlantModel};

/// What must be equal for cases to share a lane group.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LaneKey {
    pub n: usize,
    pub m: usize,
    pub q: usize,
    /// Tracked outputs of the plant.
    pub ny: usize,
    pub kind: AdaptiveKind,
    pub limits: bool,
    pub projection: bool,
    pub output_matrix: bool,
}

/// The lane key of a case, or None where the lane kernel does not apply: a
/// law other than the adaptive family, a plant other than the linear one,
/// sensor noise, or sizes without a lane kernel.
pub fn lane_key<C: ControlLaw, P: PlantModel>(cl: &ClosedLoop<C, P>) -> Option<LaneKey> {
    let law = cl.law.as_adaptive()?;
    let plant = cl.plant.dynamics.as_linear()?;
    let l = cl.layout;
    if cl.has_noise() || !super::LANE_SIZES.contains(&(l.n, l.m, l.q)) {
        return None;
    }
    Some(LaneKey {
        n: l.n,
        m: l.m,
        q: l.q,
        ny: plant.q,
        kind: law.kind,
        limits: cl.plant.limits.is_some(),
        projection: law.theta_max.is_some(),
        output_matrix: plant.c.is_some(),
    })
}

/// Position and rate limits per channel, per lane.
pub struct LaneLimits {
    pub u_min: Vec<V>,
    pub u_max: Vec<V>,
    pub rate: Vec<V>,
}

/// Up to `L` closed loops of one [`LaneKey`], parameters per lane.
pub struct LaneLoop {
    pub key: LaneKey,
    // The plant (1) with its actuator (2).
    pub a_eff: Vec<V>,
    pub b_eff: Vec<V>,
    pub act: Vec<V>,
    pub c: Option<Vec<V>>,
    pub limits: Option<LaneLimits>,
    // The reference model.
    pub ref_am: Vec<V>,
    pub ref_bm: Vec<V>,
    // The adaptive law (43) / (24), as `AdaptiveLaw` holds it.
    pub eps: V,
    pub am: Vec<V>,
    pub a_pred: Vec<V>,
    pub b_c: Vec<V>,
    pub k_x: Vec<V>,
    pub k_r: Vec<V>,
    pub p: Vec<V>,
    pub u: Vec<V>,
    pub c1: Vec<V>,
    pub c2: Vec<V>,
    pub c3: Vec<V>,
    pub gamma_x: Vec<V>,
    pub gamma_r: Vec<V>,
    pub gamma_omega: Vec<V>,
    pub gamma_lambda: Vec<V>,
    pub lambda_hat0: Vec<V>,
    pub theta_max: Option<V>,
}

/// Interleaves one parameter of the cases; lanes past the last case repeat
/// it (their results are dropped).
fn interleave<T>(cases: &[&T], get: impl Fn(&T) -> &[f64]) -> Vec<V> {
    let len = get(cases[0]).len();
    let mut out = vec![[0.0; L]; len];
    for l in 0..L {
        let src = get(cases[l.min(cases.len() - 1)]);
        for (o, s) in out.iter_mut().zip(src) {
            o[l] = *s;
        }
    }
    out
}

/// One scalar per lane.
fn per_lane<T>(cases: &[&T], get: impl Fn(&T) -> f64) -> V {
    std::array::from_fn(|l| get(cases[l.min(cases.len() - 1)]))
}

impl LaneLoop {
    /// The lanes of 1 to `L` cases that all have lane key `key`.
    pub fn new<C: ControlLaw, P: PlantModel>(key: LaneKey, cases: &[&ClosedLoop<C, P>]) -> Self {
        debug_assert!((1..=L).contains(&cases.len()));
        debug_assert!(cases.iter().all(|c| lane_key(c) == Some(key)));
        // `lane_key` groups only adaptive laws on linear plants, with limits,
        // an output matrix or a projection bound exactly where the key says:
        // the unwraps below cannot fail for a case of this key.
        let laws: Vec<&AdaptiveLaw> = cases.iter().map(|c| c.law.as_adaptive().unwrap()).collect();
        let plants: Vec<&LinearPlant> = cases
            .iter()
            .map(|c| c.plant.dynamics.as_linear().unwrap())
            .collect();
        let law = |f: fn(&AdaptiveLaw) -> &Vec<f64>| interleave(&laws, |a| f(a));
        let limits = key.limits.then(|| {
            let lim: Vec<_> = cases
                .iter()
                .map(|c| c.plant.limits.as_ref().unwrap())
                .collect();
            LaneLimits {
                u_min: interleave(&lim, |l| &l.u_min),
                u_max: interleave(&lim, |l| &l.u_max),
                rate: interleave(&lim, |l| &l.rate),
            }
        });
        LaneLoop {
            key,
            a_eff: interleave(&plants, |p| &p.a_eff),
            b_eff: interleave(&plants, |p| &p.b_eff),
            act: interleave(cases, |c| &c.plant.act),
            c: key
                .output_matrix
                .then(|| interleave(&plants, |p| p.c.as_deref().unwrap())),
            limits,
            ref_am: interleave(cases, |c| &c.reference.am),
            ref_bm: interleave(cases, |c| &c.reference.bm),
            eps: per_lane(&laws, |a| a.eps),
            am: law(|a| &a.am),
            a_pred: law(|a| &a.a_pred),
            b_c: law(|a| &a.b_c),
            k_x: law(|a| &a.k_x),
            k_r: law(|a| &a.k_r),
            p: law(|a| &a.p),
            u: law(|a| &a.u),
            c1: law(|a| &a.c1),
            c2: law(|a| &a.c2),
            c3: law(|a| &a.c3),
            gamma_x: law(|a| &a.gamma_x),
            gamma_r: law(|a| &a.gamma_r),
            gamma_omega: law(|a| &a.gamma_omega),
            gamma_lambda: law(|a| &a.gamma_lambda),
            lambda_hat0: law(|a| &a.lambda_hat0),
            theta_max: key
                .projection
                .then(|| per_lane(&laws, |a| a.theta_max.unwrap())),
        }
    }
}
