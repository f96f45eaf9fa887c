//! Many closed loops over one command, in parallel, each reduced on the fly
//! to tracking indices: no trajectories are kept, so memory does not grow
//! with the number of steps, and per case it is a few small vectors.

use crate::closed_loop::{ClosedLoop, Stepper};
use crate::controller::ControlLaw;
use crate::error::{BomacError, Result};
use crate::lanes::{self, Work};
use crate::plant::PlantModel;
use crate::simulate::{check_command, run, Observer, RunOptions, Sample};
use rayon::prelude::*;

/// Upper bound on worker threads (a typo must not start a million threads).
pub const MAX_THREADS: usize = 1024;

/// What the indices measure per output.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorSignal {
    /// y − r, the tracked outputs against the command (needs as many
    /// outputs as commands).
    Command,
    /// y − h(xₘ), the outputs against the reference model's.
    Reference,
}

/// Indices of one case, per output, in the units of `scale`.
#[derive(Clone, Debug, PartialEq)]
pub struct CaseIndices {
    pub mae: Vec<f64>,
    pub rmse: Vec<f64>,
    /// Σ|e_k|·dt over every step's sample (docs/theory.md, Indices).
    pub iae: Vec<f64>,
    pub itae: Vec<f64>,
    pub max_abs: Vec<f64>,
    /// (step, t) of a divergence; the indices are then NaN.
    pub diverged: Option<(usize, f64)>,
}

/// Running sums of |e|, e², trapezoid t|e|, max |e|.
struct Accumulator<'a> {
    scale: &'a [f64],
    signal: ErrorSignal,
    dt: f64,
    count: usize,
    sum_abs: Vec<f64>,
    sum_sq: Vec<f64>,
    itae: Vec<f64>,
    max_abs: Vec<f64>,
    /// t|e| at the previous sample, for the trapezoid.
    prev_tae: Vec<f64>,
}

impl<'a> Accumulator<'a> {
    fn new(n: usize, scale: &'a [f64], signal: ErrorSignal, dt: f64) -> Self {
        Accumulator {
            scale,
            signal,
            dt,
            count: 0,
            sum_abs: vec![0.0; n],
            sum_sq: vec![0.0; n],
            itae: vec![0.0; n],
            max_abs: vec![0.0; n],
            prev_tae: vec![0.0; n],
        }
    }

    fn finish(self) -> CaseIndices {
        let c = self.count as f64;
        CaseIndices {
            mae: self.sum_abs.iter().map(|s| s / c).collect(),
            rmse: self.sum_sq.iter().map(|s| (s / c).sqrt()).collect(),
            iae: self.sum_abs.iter().map(|s| s * self.dt).collect(),
            itae: self.itae,
            max_abs: self.max_abs,
            diverged: None,
        }
    }
}

impl<C: ControlLaw, P: PlantModel> Observer<C, P> for Accumulator<'_> {
    const NEEDS_V: bool = false;
    const NEEDS_MONITORED: bool = false;
    fn observe(&mut self, _law: &C, s: &Sample<'_, P>) {
        for i in 0..s.out.len() {
            let target = match self.signal {
                ErrorSignal::Command => s.r[i],
                ErrorSignal::Reference => s.out_m[i],
            };
            let e = ((s.out[i] - target) * self.scale[i]).abs();
            self.sum_abs[i] += e;
            self.sum_sq[i] += e * e;
            self.max_abs[i] = self.max_abs[i].max(e);
            let tae = s.t * e;
            if s.k > 0 {
                self.itae[i] += 0.5 * self.dt * (self.prev_tae[i] + tae);
            }
            self.prev_tae[i] = tae;
        }
        self.count += 1;
    }
}

/// Runs one case to its indices; a divergence gives NaN indices and its time.
pub fn run_case<C: ControlLaw + Clone, P: PlantModel + Clone>(
    cl: &ClosedLoop<C, P>,
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    scale: &[f64],
    signal: ErrorSignal,
) -> Result<CaseIndices> {
    let n = cl.plant.dynamics.q();
    let mut stepper = Stepper::new(cl.clone(), x0)?;
    let mut acc = Accumulator::new(n, scale, signal, opts.dt);
    match run(&mut stepper, r, None, opts, &mut acc) {
        Ok(_) => Ok(acc.finish()),
        Err(BomacError::Diverged { step, t, .. }) => Ok(CaseIndices {
            mae: vec![f64::NAN; n],
            rmse: vec![f64::NAN; n],
            iae: vec![f64::NAN; n],
            itae: vec![f64::NAN; n],
            max_abs: vec![f64::NAN; n],
            diverged: Some((step, t)),
        }),
        Err(e) => Err(e),
    }
}

/// Runs every case on `threads` worker threads (rayon). Results are in case
/// order and do not depend on the thread count or on the other cases: a case
/// runs in a SIMD lane beside cases of the same structure where the lane
/// kernel applies ([`crate::lanes`]; the same operations as [`run_case`],
/// fused a·b + c on CPUs with FMA, so equal to it within the last bits; the
/// build is [`lanes::Isa::chosen`]), else alone, as [`run_case`].
pub fn run_cases<C: ControlLaw + Clone + Sync, P: PlantModel + Clone + Sync>(
    cases: &[ClosedLoop<C, P>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    scale: &[f64],
    signal: ErrorSignal,
    threads: usize,
) -> Result<Vec<CaseIndices>> {
    let Some(first) = cases.first() else {
        return Ok(Vec::new());
    };
    let l = first.layout;
    let ny = first.plant.dynamics.q();
    check_command(r, l.q)?;
    if scale.len() != ny {
        return Err(BomacError::invalid(
            "scale",
            format!(
                "expected {ny} values (one per tracked output), got {}",
                scale.len()
            ),
        ));
    }
    crate::matrix::check_finite("scale", scale)?;
    if signal == ErrorSignal::Command && l.q != ny {
        return Err(BomacError::invalid(
            "error",
            format!(
                "'command' compares the tracked outputs y with r and needs one output per \
                 command, got {ny} outputs and q = {} commands",
                l.q
            ),
        ));
    }
    for (i, c) in cases.iter().enumerate() {
        let cl = c.layout;
        if (cl.n, cl.m, cl.q, c.plant.dynamics.q()) != (l.n, l.m, l.q, ny) {
            return Err(BomacError::invalid(
                "cases",
                format!(
                    "case {i} has sizes (n, m, q, outputs) {:?}, case 0 has {:?}",
                    (cl.n, cl.m, cl.q, c.plant.dynamics.q()),
                    (l.n, l.m, l.q, ny)
                ),
            ));
        }
    }
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(BomacError::invalid(
            "workers",
            format!("must be in [1, {MAX_THREADS}], got {threads}"),
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| BomacError::invalid("workers", format!("cannot start threads: {e}")))?;
    // Lane groups and lone cases; a lane's result does not depend on the
    // other lanes (see `lanes`), so the grouping changes no result.
    let work = lanes::plan(cases);
    let isa = lanes::Isa::chosen()?;
    let done: Vec<Vec<CaseIndices>> = pool.install(|| {
        work.par_iter()
            .map(|w| match w {
                Work::Lanes(key, group) => {
                    lanes::run_group_on(isa, cases, *key, group, x0, r, opts, scale, signal)
                }
                Work::Alone(i) => run_case(&cases[*i], x0, r, opts, scale, signal).map(|c| vec![c]),
            })
            .collect::<Result<_>>()
    })?;
    let mut out: Vec<Option<CaseIndices>> = vec![None; cases.len()];
    for (w, res) in work.iter().zip(done) {
        let idx = match w {
            Work::Lanes(_, group) => group.as_slice(),
            Work::Alone(i) => std::slice::from_ref(i),
        };
        for (&i, c) in idx.iter().zip(res) {
            out[i] = Some(c);
        }
    }
    Ok(out
        .into_iter()
        .map(|c| c.expect("every case is in one unit of work"))
        .collect())
}
