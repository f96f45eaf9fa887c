//! A whole run of one lane group: `simulate::run` with the sweep's
//! `Accumulator` as observer, for every lane at once. A lane whose state
//! leaves the divergence bound is marked at that step and time and its
//! indices become NaN; the other lanes go on (the marked one keeps being
//! integrated, branch-free, and its sums are discarded).

use super::kernel::{Deriv, Sizes, Stages, MAX_LEN};
use super::ops::{matvec, splat};
use super::params::{LaneLoop, Mat, MAX_ENTRIES};
use super::V;
use crate::closed_loop::ClosedLoop;
use crate::controller::ControlLaw;
use crate::error::Result;
use crate::plant::PlantModel;
use crate::simulate::{check_command, Hold, RunOptions};
use crate::sweep::indices::{CaseIndices, ErrorSignal, IndexPlan, Totals};

/// The sweep's running sums of one tracked output (`indices::Accumulator`), per lane.
#[derive(Clone, Copy)]
struct OutputSums<const W: usize> {
    sum_abs: V<W>,
    sum_sq: V<W>,
    itae: V<W>,
    max_dev: V<W>,
    overshoot: V<W>,
    /// The current hold's steady-state maximum, the worst of the holds
    /// closed so far and the last one's.
    steady: V<W>,
    steady_worst: V<W>,
    steady_last: V<W>,
    prev_tae: V<W>,
}

impl<const W: usize> OutputSums<W> {
    /// Every sum 0 (`Default` is not derived for arrays of a generic length).
    const ZERO: Self = OutputSums {
        sum_abs: [0.0; W],
        sum_sq: [0.0; W],
        itae: [0.0; W],
        max_dev: [0.0; W],
        overshoot: [0.0; W],
        steady: [0.0; W],
        steady_worst: [0.0; W],
        steady_last: [0.0; W],
        prev_tae: [0.0; W],
    };
}

/// The running sums of every tracked output, in fixed arrays (at most
/// [`MAX_ENTRIES`] outputs, as the lane key guarantees) so the sample's loops
/// compile to a few vector operations per output with no length to check,
/// and where the run is in the plan's spans (`indices::Accumulator`).
struct LaneSums<const W: usize> {
    count: usize,
    ny: usize,
    per_output: [OutputSums<W>; MAX_ENTRIES],
    /// Tracked outputs y and what they are compared with: r, or the
    /// reference model's h(xₘ).
    out: Mat<W>,
    target: Mat<W>,
    /// The current span, the sample that starts the next, its steady-state
    /// weight and its ramp direction per output.
    span: usize,
    span_end: usize,
    steady: f64,
    dir: [f64; MAX_ENTRIES],
    /// |scale| per output (the plan's, in a fixed array: no length to check).
    scale: [f64; MAX_ENTRIES],
}

impl<const W: usize> LaneSums<W> {
    fn new(plan: &IndexPlan) -> Self {
        let ny = plan.ny;
        debug_assert!(ny <= MAX_ENTRIES);
        let mut acc = LaneSums {
            count: 0,
            ny,
            per_output: [OutputSums::ZERO; MAX_ENTRIES],
            out: [[0.0; W]; MAX_ENTRIES],
            target: [[0.0; W]; MAX_ENTRIES],
            span: 0,
            span_end: 0,
            steady: 0.0,
            dir: [0.0; MAX_ENTRIES],
            scale: [0.0; MAX_ENTRIES],
        };
        for (a, s) in acc.scale.iter_mut().zip(&plan.scale[..ny]) {
            *a = s.abs();
        }
        acc.enter(plan, 0);
        acc
    }

    fn enter(&mut self, plan: &IndexPlan, span: usize) {
        let s = plan.spans[span];
        self.span = span;
        self.span_end = s.end;
        self.steady = s.steady;
        self.dir[..self.ny].copy_from_slice(plan.dirs_of(span));
    }

    /// Leaves the current span for the next (at sample `span_end`).
    #[cold]
    #[inline(never)]
    fn next_span(&mut self, plan: &IndexPlan) {
        self.close_span(plan);
        self.enter(plan, self.span + 1);
    }

    /// The current span ends: the end of a hold records its steady-state error.
    fn close_span(&mut self, plan: &IndexPlan) {
        if plan.spans[self.span].closes_hold {
            for s in &mut self.per_output[..self.ny] {
                s.steady_worst = max(s.steady, s.steady_worst);
                s.steady_last = s.steady;
                s.steady = [0.0; W];
            }
        }
    }
}

impl<const W: usize> LaneSums<W> {
    /// The running sums of the first `rows` outputs (of at most `R`, a
    /// compile-time bound, so the loop over outputs is unrolled and each
    /// output's update is a few lane-wide instructions) at sample k, time t,
    /// from `out` and `target`: `Accumulator::observe`'s operations in its order.
    #[inline(always)]
    fn update<D: Deriv, const R: usize>(&mut self, rows: usize, k: usize, t: f64, dt: f64) {
        let half_dt = 0.5 * dt;
        let w = self.steady;
        // The k > 0 test outside the lane loops: with it inside, LLVM kept
        // the lanes scalar.
        let trapezoid = k > 0;
        for o in 0..R.min(MAX_ENTRIES) {
            if o == rows {
                break;
            }
            let (s, out, target) = (&mut self.per_output[o], &self.out[o], &self.target[o]);
            let (scale, dir) = (self.scale[o], self.dir[o]);
            // One lane-wide operation at a time (each a vector instruction);
            // written as one loop over the lanes, LLVM kept the maxima scalar.
            let dev: V<W> = std::array::from_fn(|l| out[l] - target[l]);
            let a: V<W> = std::array::from_fn(|l| dev[l].abs());
            // |dev|·|scale| is |dev·scale|, bit for bit.
            let e: V<W> = std::array::from_fn(|l| a[l] * scale);
            for l in 0..W {
                s.sum_abs[l] += e[l];
            }
            for l in 0..W {
                s.sum_sq[l] += e[l] * e[l];
            }
            // The build's max: one instruction per register of lanes.
            s.max_dev = D::max(a, s.max_dev);
            s.overshoot = D::max(std::array::from_fn(|l| dir * dev[l]), s.overshoot);
            s.steady = D::max(std::array::from_fn(|l| w * a[l]), s.steady);
            let tae: V<W> = std::array::from_fn(|l| t * e[l]);
            if trapezoid {
                for l in 0..W {
                    s.itae[l] += half_dt * (s.prev_tae[l] + tae[l]);
                }
            }
            s.prev_tae = tae;
        }
    }
}

/// What every sample needs besides the state.
struct Observe<'a, const W: usize> {
    lp: &'a LaneLoop<W>,
    plan: &'a IndexPlan,
}

impl<const W: usize> Observe<'_, W> {
    /// y = C x (or x), as `LinearPlant::outputs`.
    #[inline(always)]
    fn outputs<const N: usize>(&self, x: &[V<W>], out: &mut [V<W>]) {
        match &self.lp.c {
            None => out[..N].copy_from_slice(&x[..N]),
            // C x in the scalar path's order and roundings, whatever the build.
            Some(c) => matvec::<false, W>(c, self.lp.key.ny, N, x, out),
        }
    }

    /// Sample k at time t with command r_k (`Accumulator::observe`): the
    /// same operations in the same order, lane by lane. The running maxima
    /// are the build's [`Deriv::max`], `if e > max`, which is the scalar path's `f64::max` here:
    /// e is finite in every lane still running (a lane with a non-finite
    /// state was marked diverged before this sample, and its sums are
    /// dropped). At the first sample of a span (`span_end`) the plan's next
    /// span's steady-state weight and ramp directions are taken up.
    #[inline(always)]
    fn sample<const N: usize, const M: usize, D: Deriv>(
        &self,
        acc: &mut LaneSums<W>,
        k: usize,
        t: f64,
        y: &[V<W>],
        r: &[f64],
    ) {
        let plan = self.plan;
        if k == acc.span_end {
            acc.next_span(plan);
        }
        let ny = acc.ny;
        self.outputs::<N>(&y[..N], &mut acc.out);
        match plan.signal {
            ErrorSignal::Command => {
                for (target, r) in acc.target[..ny].iter_mut().zip(&r[..ny]) {
                    *target = splat(*r);
                }
            }
            ErrorSignal::Reference => self.outputs::<N>(&y[N + M..2 * N + M], &mut acc.target),
        }
        // y = x: exactly N outputs, a loop of fixed length; with C, at most
        // MAX_ENTRIES, a fixed bound (unrolled) with the count checked.
        match self.lp.c {
            None => acc.update::<D, N>(N, k, t, plan.dt),
            Some(_) => acc.update::<D, MAX_ENTRIES>(ny, k, t, plan.dt),
        }
        acc.count += 1;
    }
}

/// `if a > b { a } else { b }` per lane (`f64::max` for the finite values of
/// a lane still running). On x86-64 as SSE2's `maxpd`, which is that select:
/// written as the select, LLVM stored it back with a masked store of the
/// lanes that changed (`vmaskmovpd`, slow on AMD) instead of a max.
#[inline(always)]
pub fn max<const W: usize>(a: V<W>, b: V<W>) -> V<W> {
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{_mm_loadu_pd, _mm_max_pd, _mm_storeu_pd};
        let mut out = [0.0; W];
        for h in (0..W).step_by(2) {
            // SAFETY: SSE2 is in x86-64's baseline, and every pointer is to
            // two f64 inside an array of W.
            unsafe {
                let m = _mm_max_pd(_mm_loadu_pd(a[h..].as_ptr()), _mm_loadu_pd(b[h..].as_ptr()));
                _mm_storeu_pd(out[h..].as_mut_ptr(), m);
            }
        }
        out
    }
    #[cfg(not(target_arch = "x86_64"))]
    std::array::from_fn(|l| if a[l] > b[l] { a[l] } else { b[l] })
}

/// Lanes whose state is not finite or is past `bound` (`check_state`; the
/// bound is finite). Kept as two per-lane numbers, the largest |entry| (one
/// max instruction per entry; ±∞ makes it +∞, a NaN is skipped) and the sum
/// of the |entries| (NaN once an entry is NaN; a sum of non-negative numbers
/// that overflows is +∞, never NaN), so the pass is three vector operations
/// per entry: a per-lane flag of booleans made LLVM vectorise across entries
/// instead, with a shuffle per entry.
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // the NaN-catching negation is the point
fn outside<const W: usize>(y: &[V<W>], bound: f64) -> [bool; W] {
    let mut largest = [0.0; W];
    let mut total = [0.0; W];
    for v in y {
        for l in 0..W {
            let a = v[l].abs();
            largest[l] = if a > largest[l] { a } else { largest[l] };
            total[l] += a;
        }
    }
    std::array::from_fn(|l| !(largest[l] <= bound) || total[l].is_nan())
}

/// The initial state of every lane, from each case's own `initial_state`
/// (lanes past the last case repeat it).
fn initial_state<C: ControlLaw, P: PlantModel, const W: usize>(
    cases: &[&ClosedLoop<C, P>],
    x0: &[f64],
    len: usize,
) -> Result<[V<W>; MAX_LEN]> {
    let mut y = [[0.0; W]; MAX_LEN];
    let mut one = vec![0.0; len];
    for l in 0..W {
        cases[l.min(cases.len() - 1)].initial_state(x0, &mut one)?;
        for (yi, v) in y[..len].iter_mut().zip(&one) {
            yi[l] = *v;
        }
    }
    Ok(y)
}

/// Runs the lanes of `cases` (1 to W of them, all of `lp`'s key) over the
/// command r with the indices of `plan`; one [`CaseIndices`] per case, as
/// `sweep::run_case` gives it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn run_lanes<
    C: ControlLaw,
    P: PlantModel,
    const N: usize,
    const M: usize,
    const Q: usize,
    const W: usize,
    const F: bool,
    D: Deriv,
>(
    lp: &LaneLoop<W>,
    cases: &[&ClosedLoop<C, P>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    plan: &IndexPlan,
) -> Result<Vec<CaseIndices>> {
    // Checked in `run_case`'s order, so a bad input gives the same error.
    let len = Sizes::<N, M, Q>::LEN;
    let mut y = initial_state(cases, x0, len)?;
    opts.validate()?;
    let _flush = crate::denormals::FlushDenormals::new();
    let steps = check_command(r, Q)?;
    plan.check_run(steps, opts.dt, Q, lp.key.ny)?;
    let mut stages = Stages::new();
    let obs = Observe { lp, plan };
    let mut acc = LaneSums::new(plan);
    let (mut in0, mut in_mid, mut in1) = ([0.0; Q], [0.0; Q], [0.0; Q]);
    let mut diverged: [Option<(usize, f64)>; W] = [None; W];
    let live = cases.len();
    let dt = opts.dt;
    in1.copy_from_slice(&r[..Q]);
    obs.sample::<N, M, D>(&mut acc, 0, 0.0, &y, &in1);
    for k in 0..steps {
        opts.poll_interrupt(k)?;
        std::mem::swap(&mut in0, &mut in1);
        in1.copy_from_slice(&r[(k + 1) * Q..(k + 2) * Q]);
        match opts.hold {
            Hold::Linear => {
                for j in 0..Q {
                    in_mid[j] = 0.5 * (in0[j] + in1[j]);
                }
                stages.step::<N, M, Q, F, D>(lp, &mut y, dt, [&in0, &in_mid, &in1]);
            }
            Hold::Zero => stages.step::<N, M, Q, F, D>(lp, &mut y, dt, [&in0, &in0, &in0]),
        }
        let t = (k + 1) as f64 * dt;
        let bad = outside(&y[..len], opts.divergence_bound);
        if bad[..live].iter().any(|b| *b) {
            for l in 0..live {
                if bad[l] && diverged[l].is_none() {
                    diverged[l] = Some((k + 1, t));
                }
            }
            if diverged[..live].iter().all(Option::is_some) {
                break;
            }
        }
        obs.sample::<N, M, D>(&mut acc, k + 1, t, &y, &in1);
    }
    // The last span ends with the run (a lane still running has seen every sample).
    acc.close_span(plan);
    Ok((0..live)
        .map(|l| match diverged[l] {
            Some((step, t)) => CaseIndices::diverged(acc.ny, step, t),
            None => finish(&acc, plan, l),
        })
        .collect())
}

/// Lane l's indices (`Accumulator::finish`) of a run it finished.
fn finish<const W: usize>(acc: &LaneSums<W>, plan: &IndexPlan, l: usize) -> CaseIndices {
    let totals = acc.per_output[..acc.ny].iter().map(|s| Totals {
        sum_abs: s.sum_abs[l],
        sum_sq: s.sum_sq[l],
        itae: s.itae[l],
        max_dev: s.max_dev[l],
        overshoot: s.overshoot[l],
        steady_worst: s.steady_worst[l],
        steady_last: s.steady_last[l],
    });
    CaseIndices::from_totals(plan, acc.count, totals)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn outside_marks_non_finite_lanes_and_lanes_past_the_bound_only() {
        // Lane 0 NaN, lane 1 -∞, lane 2 past the bound, lane 3 inside.
        let y = [
            [f64::NAN, 1.0, -2.5, 0.5],
            [0.0, f64::NEG_INFINITY, 1.0, -2.0],
        ];
        assert_eq!(outside(&y, 2.0), [true, true, true, false]);
        // Entries just inside a bound near f64::MAX: their sum overflows to
        // +∞, which must not read as a non-finite state.
        let big = 0.9 * f64::MAX;
        let y = [[big; 4], [-big; 4], [big; 4]];
        assert_eq!(outside(&y, f64::MAX), [false; 4]);
        assert_eq!(outside(&y, 0.5 * f64::MAX), [true; 4]);
    }
}
