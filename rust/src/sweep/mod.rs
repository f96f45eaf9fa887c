//! Many closed loops over one command, in parallel, each reduced on the fly
//! to tracking indices: no trajectories are kept, so memory does not grow
//! with the number of steps, and per case it is a few small vectors.
//!
//! The indices are those of a whole run (`bomac.metrics.tracking_indices`,
//! docs/theory.md "Indices"), of the error signal the sweep measures
//! ([`ErrorSignal`]), defined and accumulated in [`crate::sweep::indices`]; the
//! command's holds are found once per sweep ([`IndexPlan`]). This module
//! dispatches the cases: to SIMD lanes ([`crate::sweep::lanes`]) or alone
//! ([`run_case`]). Imports run one way: `sweep` → `lanes` → `indices`, and
//! `sweep` → `indices`.

pub use crate::sweep::indices::{
    CaseIndices, ErrorSignal, IndexOptions, IndexPlan, DEFAULT_HOLD_TOL, DEFAULT_STEADY_WINDOW,
    INDEX_COUNT, INDEX_NAMES,
};

pub mod indices;
pub mod lanes;

use crate::closed_loop::{ClosedLoop, Stepper};
use crate::controller::ControlLaw;
use crate::error::{BomacError, Bound, InvalidKind, Result};
use crate::plant::PlantModel;
use crate::simulate::{check_command, run, RunOptions};
use indices::Accumulator;
use lanes::Work;
use rayon::prelude::*;

/// Upper bound on worker threads (a typo must not start a million threads).
pub const MAX_THREADS: usize = 1024;

/// Runs one case to its indices (`plan` made for this command, step and
/// the case's outputs); a divergence gives NaN indices and its time.
pub fn run_case<C: ControlLaw + Clone, P: PlantModel + Clone>(
    cl: &ClosedLoop<C, P>,
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    plan: &IndexPlan,
) -> Result<CaseIndices> {
    let ny = cl.plant.dynamics.q();
    let mut stepper = Stepper::new(cl.clone(), x0)?;
    opts.validate()?;
    let steps = check_command(r, cl.layout.q)?;
    plan.check_run(steps, opts.dt, cl.layout.q, ny)?;
    let mut acc = Accumulator::new(plan);
    match run(&mut stepper, r, None, opts, &mut acc) {
        Ok(_) => Ok(acc.finish()),
        Err(BomacError::Diverged { step, t, .. }) => Ok(CaseIndices::diverged(ny, step, t)),
        Err(e) => Err(e),
    }
}

/// Runs every case on `threads` worker threads (rayon). Results are in case
/// order and do not depend on the thread count or on the other cases: a case
/// runs in a SIMD lane beside cases of the same structure where the lane
/// kernel applies ([`crate::sweep::lanes`]; the same operations as [`run_case`],
/// fused a·b + c on CPUs with FMA, so equal to it within the last bits; the
/// build is [`lanes::Isa::chosen`], its groups of [`lanes::Isa::width`]
/// cases), else alone, as [`run_case`].
pub fn run_cases<C: ControlLaw + Clone + Sync, P: PlantModel + Clone + Sync>(
    cases: &[ClosedLoop<C, P>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    index: &IndexOptions,
    threads: usize,
) -> Result<Vec<CaseIndices>> {
    let isa = lanes::Isa::chosen()?;
    run_on(cases, x0, r, opts, index, threads, isa, isa.width())
}

/// [`run_cases`] on the lane kernel's build `isa` at `width` lanes (one of
/// [`lanes::WIDTHS`]) instead of the chosen build at its width: the tests
/// run whole sweeps at both widths on every build this CPU has.
#[cfg(feature = "testing")]
#[allow(clippy::too_many_arguments)]
pub fn run_cases_at<C: ControlLaw + Clone + Sync, P: PlantModel + Clone + Sync>(
    cases: &[ClosedLoop<C, P>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    index: &IndexOptions,
    threads: usize,
    isa: lanes::Isa,
    width: usize,
) -> Result<Vec<CaseIndices>> {
    run_on(cases, x0, r, opts, index, threads, isa, width)
}

/// [`run_cases`] with the lane groups of `width` cases run on build `isa`.
#[allow(clippy::too_many_arguments)]
fn run_on<C: ControlLaw + Clone + Sync, P: PlantModel + Clone + Sync>(
    cases: &[ClosedLoop<C, P>],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    index: &IndexOptions,
    threads: usize,
    isa: lanes::Isa,
    width: usize,
) -> Result<Vec<CaseIndices>> {
    let Some(first) = cases.first() else {
        return Ok(Vec::new());
    };
    let l = first.layout;
    check_command(r, l.q)?;
    check_sizes(cases, index)?;
    // The command's holds, once for every case.
    let plan = IndexPlan::new(index, r, l.q, opts.dt)?;
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(BomacError::invalid(
            "workers",
            InvalidKind::OutOfRange {
                low: Bound::Closed(1.0),
                high: Bound::Closed(MAX_THREADS as f64),
                got: threads as f64,
                unit: None,
                what: None,
            },
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| {
            // Custom: the operating system's refusal, relayed (one site).
            BomacError::invalid(
                "workers",
                InvalidKind::custom(format!("cannot start threads: {e}")),
            )
        })?;
    // Lane groups and lone cases; a lane's result does not depend on the
    // other lanes (see `lanes`), so the grouping changes no result.
    let work = lanes::plan(cases, width);
    let done: Vec<Vec<CaseIndices>> = pool.install(|| {
        work.par_iter()
            .map(|w| match w {
                Work::Lanes(key, group) => {
                    lanes::run_group_at(isa, width, cases, *key, group, x0, r, opts, &plan)
                }
                Work::Alone(i) => run_case(&cases[*i], x0, r, opts, &plan).map(|c| vec![c]),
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
        // `lanes::plan` puts every case in exactly one unit of work, and each
        // unit returns one result per case (or the error above): never None.
        .map(|c| c.expect("every case is in one unit of work"))
        .collect())
}

/// Every case has case 0's sizes (n, m, q and tracked outputs), and the
/// scale one entry per tracked output.
fn check_sizes<C: ControlLaw, P: PlantModel>(
    cases: &[ClosedLoop<C, P>],
    index: &IndexOptions,
) -> Result<()> {
    let first = &cases[0];
    let l = first.layout;
    let ny = first.plant.dynamics.q();
    if index.scale.len() != ny {
        return Err(BomacError::invalid(
            "scale",
            InvalidKind::Length {
                expected: ny,
                got: index.scale.len(),
                each: Some("tracked output"),
            },
        ));
    }
    for (i, c) in cases.iter().enumerate() {
        let cl = c.layout;
        if (cl.n, cl.m, cl.q, c.plant.dynamics.q()) != (l.n, l.m, l.q, ny) {
            let sizes = |n, m, q, outputs| vec![("n", n), ("m", m), ("q", q), ("outputs", outputs)];
            return Err(BomacError::invalid(
                "cases",
                InvalidKind::Mismatch {
                    ours: sizes(cl.n, cl.m, cl.q, c.plant.dynamics.q()),
                    other: "case 0",
                    theirs: sizes(l.n, l.m, l.q, ny),
                }
                .at(format!("case {i}")),
            ));
        }
    }
    Ok(())
}
