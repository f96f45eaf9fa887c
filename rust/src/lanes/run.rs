//! A whole run of one lane group: `simulate::run` with the sweep's
//! `Accumulator` as observer, for every lane at once. A lane whose state
//! leaves the divergence bound is marked at that step and time and its
//! indices become NaN; the other lanes go on (the marked one keeps being
//! integrated, branch-free, and its sums are discarded).

use super::kernel::{Sizes, Stages};
use super::ops::matvec;
use super::params::LaneLoop;
use super::{L, V};
use crate::closed_loop::ClosedLoop;
use crate::controller::ControlLaw;
use crate::error::Result;
use crate::plant::PlantModel;
use crate::simulate::{check_command, Hold, RunOptions};
use crate::sweep::{CaseIndices, ErrorSignal};

/// The sweep's running sums (`sweep::Accumulator`), per output and lane.
struct LaneSums {
    count: usize,
    sum_abs: Vec<V>,
    sum_sq: Vec<V>,
    itae: Vec<V>,
    max_abs: Vec<V>,
    prev_tae: Vec<V>,
    /// Tracked outputs y and the reference model's h(xₘ).
    out: Vec<V>,
    out_m: Vec<V>,
}

impl LaneSums {
    fn new(ny: usize) -> Self {
        let z = || vec![[0.0; L]; ny];
        LaneSums {
            count: 0,
            sum_abs: z(),
            sum_sq: z(),
            itae: z(),
            max_abs: z(),
            prev_tae: z(),
            out: z(),
            out_m: z(),
        }
    }
}

/// What every sample needs besides the state.
struct Observe<'a> {
    lp: &'a LaneLoop,
    scale: &'a [f64],
    signal: ErrorSignal,
    dt: f64,
}

impl Observe<'_> {
    /// y = C x (or x), as `LinearPlant::outputs`.
    #[inline(always)]
    fn outputs<const N: usize>(&self, x: &[V], out: &mut [V]) {
        match &self.lp.c {
            None => out[..N].copy_from_slice(&x[..N]),
            // C x in the scalar path's order and roundings, whatever the build.
            Some(c) => matvec::<false>(c, self.lp.key.ny, N, x, out),
        }
    }

    /// Sample k at time t with command r_k (`Accumulator::observe`).
    #[inline(always)]
    fn sample<const N: usize, const M: usize>(
        &self,
        acc: &mut LaneSums,
        k: usize,
        t: f64,
        y: &[V],
        r: &[f64],
    ) {
        self.outputs::<N>(&y[..N], &mut acc.out);
        if self.signal == ErrorSignal::Reference {
            self.outputs::<N>(&y[N + M..2 * N + M], &mut acc.out_m);
        }
        for i in 0..self.lp.key.ny {
            for l in 0..L {
                let target = match self.signal {
                    ErrorSignal::Command => r[i],
                    ErrorSignal::Reference => acc.out_m[i][l],
                };
                let e = ((acc.out[i][l] - target) * self.scale[i]).abs();
                acc.sum_abs[i][l] += e;
                acc.sum_sq[i][l] += e * e;
                acc.max_abs[i][l] = acc.max_abs[i][l].max(e);
                let tae = t * e;
                if k > 0 {
                    acc.itae[i][l] += 0.5 * self.dt * (acc.prev_tae[i][l] + tae);
                }
                acc.prev_tae[i][l] = tae;
            }
        }
        acc.count += 1;
    }
}

/// Lanes whose state is not finite or is past `bound` (`check_state`).
#[inline(always)]
#[allow(clippy::neg_cmp_op_on_partial_ord)] // the NaN-catching negation is the point
fn outside(y: &[V], bound: f64) -> [bool; L] {
    let mut bad = [false; L];
    for v in y {
        for l in 0..L {
            bad[l] |= !(v[l].abs() <= bound);
        }
    }
    bad
}

/// The initial state of every lane, from each case's own `initial_state`
/// (lanes past the last case repeat it).
fn initial_state<C: ControlLaw, P: PlantModel>(
    cases: &[&ClosedLoop<C, P>],
    x0: &[f64],
    len: usize,
) -> Result<Vec<V>> {
    let mut y = vec![[0.0; L]; len];
    let mut one = vec![0.0; len];
    for l in 0..L {
        cases[l.min(cases.len() - 1)].initial_state(x0, &mut one)?;
        for (yi, v) in y.iter_mut().zip(&one) {
            yi[l] = *v;
        }
    }
    Ok(y)
}

/// Runs the lanes of `cases` (1 to L of them, all of `lp`'s key) over the
/// command r; one [`CaseIndices`] per case, as `sweep::run_case` gives it.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn run_lanes<
    C: ControlLaw,
    P: PlantModel,
    const N: usize,
    const M: usize,
    const Q: usize,
    const F: bool,
>(
    lp: &LaneLoop,
    cases: &[&ClosedLoop<C, P>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    scale: &[f64],
    signal: ErrorSignal,
) -> Result<Vec<CaseIndices>> {
    // Checked in `run_case`'s order, so a bad input gives the same error.
    let len = Sizes::<N, M, Q>::LEN;
    let mut y = initial_state(cases, x0, len)?;
    opts.validate()?;
    let _flush = crate::denormals::FlushDenormals::new();
    let steps = check_command(r, Q)?;
    let mut stages = Stages::new(len);
    let obs = Observe {
        lp,
        scale,
        signal,
        dt: opts.dt,
    };
    let mut acc = LaneSums::new(lp.key.ny);
    let (mut in0, mut in_mid, mut in1) = ([0.0; Q], [0.0; Q], [0.0; Q]);
    let mut diverged: [Option<(usize, f64)>; L] = [None; L];
    let live = cases.len();
    let dt = opts.dt;
    in1.copy_from_slice(&r[..Q]);
    obs.sample::<N, M>(&mut acc, 0, 0.0, &y, &in1);
    for k in 0..steps {
        opts.poll_interrupt(k)?;
        std::mem::swap(&mut in0, &mut in1);
        in1.copy_from_slice(&r[(k + 1) * Q..(k + 2) * Q]);
        match opts.hold {
            Hold::Linear => {
                for j in 0..Q {
                    in_mid[j] = 0.5 * (in0[j] + in1[j]);
                }
                stages.step::<N, M, Q, F>(lp, &mut y, dt, [&in0, &in_mid, &in1]);
            }
            Hold::Zero => stages.step::<N, M, Q, F>(lp, &mut y, dt, [&in0, &in0, &in0]),
        }
        let t = (k + 1) as f64 * dt;
        let bad = outside(&y, opts.divergence_bound);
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
        obs.sample::<N, M>(&mut acc, k + 1, t, &y, &in1);
    }
    Ok((0..live)
        .map(|l| finish(&acc, l, opts.dt, diverged[l]))
        .collect())
}

/// Lane l's indices (`Accumulator::finish`), or NaN and the divergence.
fn finish(acc: &LaneSums, l: usize, dt: f64, diverged: Option<(usize, f64)>) -> CaseIndices {
    let ny = acc.sum_abs.len();
    if diverged.is_some() {
        let nan = vec![f64::NAN; ny];
        return CaseIndices {
            mae: nan.clone(),
            rmse: nan.clone(),
            iae: nan.clone(),
            itae: nan.clone(),
            max_abs: nan,
            diverged,
        };
    }
    let c = acc.count as f64;
    let col = |v: &[V]| -> Vec<f64> { v.iter().map(|x| x[l]).collect() };
    CaseIndices {
        mae: col(&acc.sum_abs).iter().map(|s| s / c).collect(),
        rmse: col(&acc.sum_sq).iter().map(|s| (s / c).sqrt()).collect(),
        iae: col(&acc.sum_abs).iter().map(|s| s * dt).collect(),
        itae: col(&acc.itae),
        max_abs: col(&acc.max_abs),
        diverged: None,
    }
}
