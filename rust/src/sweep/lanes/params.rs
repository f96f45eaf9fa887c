//! The parameters of up to `W` closed loops, interleaved entry by entry
//! (structure of arrays): entry i of a matrix is a [`V`] holding case l's
//! value in lane l. Every parameter is per lane, so cases may differ in any
//! of them (γ, κ, the gains, the plant's A, B, ε, …); only the sizes and the
//! structure (law kind, limits, projection, Λ̂ bounds, output matrix) must agree.
//!
//! Each matrix is a fixed [`Mat`] of [`MAX_ENTRIES`] entries (the first
//! rows×cols used), not a `Vec`: the kernel then finds every parameter at a
//! constant offset from one pointer, with no length to check, which saves a
//! load and a compare per matrix-vector product.

use super::{LANE_SIZES, V};
use crate::closed_loop::ClosedLoop;
use crate::controller::{AdaptiveKind, AdaptiveLaw, ControlLaw};
use crate::plant::{LinearPlant, PlantModel};

/// Entries of the largest matrix a lane kernel holds: 2×2 at the sizes of
/// [`LANE_SIZES`] (checked below), and the output matrix C, ny×n, within it
/// (checked by [`lane_key`]).
pub const MAX_ENTRIES: usize = 4;

/// One matrix (or vector) of the lanes, row-major, padded with zeros.
pub type Mat<const W: usize> = [V<W>; MAX_ENTRIES];

const _: () = {
    let mut i = 0;
    while i < LANE_SIZES.len() {
        let (n, m, q) = LANE_SIZES[i];
        let big = if n > m { n } else { m };
        let big = if big > q { big } else { q };
        assert!(
            big * big <= MAX_ENTRIES,
            "a lane size's matrices must fit a Mat"
        );
        i += 1;
    }
};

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
    /// The sign-preserving bound on Λ̂'s diagonal (`lambda_bounds`).
    pub lambda_bounds: bool,
    pub output_matrix: bool,
}

/// The lane key of a case, or None where the lane kernel does not apply: a
/// law other than the adaptive family, a plant other than the linear one,
/// sensor noise, limit protection, or sizes without a lane kernel.
pub fn lane_key<C: ControlLaw, P: PlantModel>(cl: &ClosedLoop<C, P>) -> Option<LaneKey> {
    let law = cl.law.as_adaptive()?;
    let plant = cl.plant.dynamics.as_linear()?;
    let l = cl.layout;
    if cl.has_noise()
        || cl.plant.protection().is_some()
        || !LANE_SIZES.contains(&(l.n, l.m, l.q))
        || plant.q * l.n > MAX_ENTRIES
    {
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
        lambda_bounds: law.lambda_box.is_some(),
        output_matrix: plant.c.is_some(),
    })
}

/// Position and rate limits per channel, per lane.
pub struct LaneLimits<const W: usize> {
    pub u_min: Mat<W>,
    pub u_max: Mat<W>,
    pub rate: Mat<W>,
}

/// Up to `W` closed loops of one [`LaneKey`], parameters per lane.
pub struct LaneLoop<const W: usize> {
    pub key: LaneKey,
    // The plant (1) with its actuator (2).
    pub a_eff: Mat<W>,
    pub b_eff: Mat<W>,
    pub act: Mat<W>,
    pub c: Option<Mat<W>>,
    pub limits: Option<LaneLimits<W>>,
    // The reference model.
    pub ref_am: Mat<W>,
    pub ref_bm: Mat<W>,
    // The adaptive law (43) / (24), as `AdaptiveLaw` holds it.
    pub eps: V<W>,
    pub am: Mat<W>,
    pub a_pred: Mat<W>,
    pub b_c: Mat<W>,
    pub k_x: Mat<W>,
    pub k_r: Mat<W>,
    pub p: Mat<W>,
    pub u: Mat<W>,
    pub c1: Mat<W>,
    pub c2: Mat<W>,
    pub c3: Mat<W>,
    pub gamma_x: Mat<W>,
    pub gamma_r: Mat<W>,
    pub gamma_omega: Mat<W>,
    pub gamma_lambda: Mat<W>,
    pub lambda_hat0: Mat<W>,
    pub theta_max: Option<V<W>>,
    /// The interval of each diagonal entry of Λ̂ (`AdaptiveLaw::lambda_box`),
    /// per lane: entry i of `lo` and `hi` is that of Λ̂ᵢᵢ.
    pub lambda_box: Option<LaneBox<W>>,
}

/// The intervals of Λ̂'s diagonal entries, per lane.
pub struct LaneBox<const W: usize> {
    pub lo: Mat<W>,
    pub hi: Mat<W>,
}

/// Interleaves one parameter of the cases (at most [`MAX_ENTRIES`] values,
/// as the lane key guarantees); lanes past the last case repeat it (their
/// results are dropped).
fn interleave<T, const W: usize>(cases: &[&T], get: impl Fn(&T) -> &[f64]) -> Mat<W> {
    let mut out = [[0.0; W]; MAX_ENTRIES];
    for l in 0..W {
        let src = get(cases[l.min(cases.len() - 1)]);
        debug_assert!(src.len() <= MAX_ENTRIES);
        for (o, s) in out.iter_mut().zip(src) {
            o[l] = *s;
        }
    }
    out
}

/// One scalar per lane.
fn per_lane<T, const W: usize>(cases: &[&T], get: impl Fn(&T) -> f64) -> V<W> {
    std::array::from_fn(|l| get(cases[l.min(cases.len() - 1)]))
}

impl<const W: usize> LaneLoop<W> {
    /// The lanes of 1 to `W` cases that all have lane key `key`.
    pub fn new<C: ControlLaw, P: PlantModel>(key: LaneKey, cases: &[&ClosedLoop<C, P>]) -> Self {
        debug_assert!((1..=W).contains(&cases.len()));
        debug_assert!(cases.iter().all(|c| lane_key(c) == Some(key)));
        // `lane_key` groups only adaptive laws on linear plants, with limits,
        // an output matrix, a projection bound or Λ̂ bounds exactly where the
        // key says, and `run_group_on` (the one caller) refuses a group that
        // is not all of this key: the unwraps below cannot fail.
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
            lambda_box: key.lambda_bounds.then(|| {
                let boxes: Vec<_> = laws
                    .iter()
                    .map(|a| a.lambda_box.as_ref().unwrap())
                    .collect();
                LaneBox {
                    lo: interleave(&boxes, |b| &b.lo),
                    hi: interleave(&boxes, |b| &b.hi),
                }
            }),
        }
    }
}
