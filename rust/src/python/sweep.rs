//! Parallel sweeps: a list of (plant, law) cases run on rayon threads with
//! the GIL released, each reduced to tracking indices.

use super::errors::invalid;
use super::run::{CancelToken, RunScope};
use super::{detached, run_options, LawCore, PlantCore};
use crate::error::InvalidKind;
use crate::simulate::Hold;
use crate::sweep::{run_cases, ErrorSignal, IndexOptions, DEFAULT_HOLD_TOL, DEFAULT_STEADY_WINDOW};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::sync::mpsc::{channel, RecvTimeoutError};
use std::time::Duration;

/// Runs the cases; returns a dict of (cases, outputs) arrays, one per name
/// of `INDEX_NAMES`, and `diverged` (bool), `diverged_t` (NaN where not).
/// Percentages are of `reference` (in the units of `scale`; None: of the
/// scale), steady-state errors over the last `steady_window` s of each hold
/// of r found to `tol`. An exception of a case's Python functions stops every
/// case and is raised, noted with its time and case number (`case_offset` +
/// its index here); a signal's exception is raised, and `Cancelled` when one
/// of `cancel` was.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (
    cases, r, x0, dt, hold, scale, error, workers,
    divergence_bound=crate::simulate::DEFAULT_DIVERGENCE_BOUND,
    reference=None, steady_window=DEFAULT_STEADY_WINDOW, tol=DEFAULT_HOLD_TOL,
    case_offset=0, cancel=None,
))]
// long: the binding converts each of its fourteen arguments once, in the
// signature's order, then releases the GIL for the run.
pub fn sweep<'py>(
    py: Python<'py>,
    cases: Vec<(PyRef<'py, PlantCore>, PyRef<'py, LawCore>)>,
    r: PyReadonlyArray2<'py, f64>,
    x0: PyReadonlyArray1<'py, f64>,
    dt: f64,
    hold: &str,
    scale: PyReadonlyArray1<'py, f64>,
    error: &str,
    workers: usize,
    divergence_bound: f64,
    reference: Option<PyReadonlyArray1<'py, f64>>,
    steady_window: f64,
    tol: f64,
    case_offset: usize,
    cancel: Option<Vec<PyRef<'py, CancelToken>>>,
) -> PyResult<Bound<'py, PyDict>> {
    let signal = ErrorSignal::parse(error)?;
    // Signals are polled by this thread while the workers run (below).
    let scope = RunScope::new(cases.len(), cancel.as_deref().unwrap_or(&[]), false);
    let mut loops = Vec::with_capacity(cases.len());
    for (i, (p, l)) in cases.iter().enumerate() {
        loops.push(
            l.closed_loop(p, scope.slot(i))
                .map_err(|e| e.within("cases", format!("case {i}")))?,
        );
    }
    let calls_python = cases.iter().any(|(p, _)| p.calls_python());
    if let Some(first) = loops.first() {
        let q = first.layout.q;
        if r.as_array().ncols() != q {
            return Err(invalid(
                "r",
                InvalidKind::Columns {
                    expected: q,
                    got: r.as_array().ncols(),
                    each: "command",
                },
            ));
        }
    }
    let r_flat: Vec<f64> = r.as_array().iter().copied().collect();
    let x0 = super::convert::vec1(&x0);
    let index = IndexOptions {
        scale: super::convert::vec1(&scale),
        reference: reference.as_ref().map(super::convert::vec1),
        signal,
        steady_window,
        tol,
    };
    let opts = run_options(
        dt,
        Hold::parse(hold)?,
        divergence_bound,
        &scope,
        calls_python,
    );
    scope.check_start(py)?;
    // Indices are per tracked output.
    let n = loops
        .first()
        .map(|c| {
            use crate::plant::PlantModel;
            c.plant.dynamics.q()
        })
        .unwrap_or(0);
    let results = run_watching_signals(py, &scope, move || {
        run_cases(&loops, &x0, &r_flat, &opts, &index, workers)
    })?;
    let stopped = match &results {
        Err(crate::BomacError::Interrupted { step, t }) => Some((*step, *t)),
        _ => None,
    };
    if let Some(err) = scope.take_error(py, Some(case_offset), stopped) {
        return Err(err);
    }
    let results = results?;
    let count = results.len();
    let out = PyDict::new(py);
    for (j, name) in crate::sweep::INDEX_NAMES.iter().enumerate() {
        let data: Vec<f64> = results
            .iter()
            .flat_map(|c| c.by_name()[j].1.iter().copied())
            .collect();
        out.set_item(*name, PyArray1::from_vec(py, data).reshape([count, n])?)?;
    }
    let diverged: Vec<bool> = results.iter().map(|c| c.diverged.is_some()).collect();
    let t: Vec<f64> = results
        .iter()
        .map(|c| c.diverged.map(|d| d.1).unwrap_or(f64::NAN))
        .collect();
    out.set_item("diverged", PyArray1::from_vec(py, diverged))?;
    out.set_item("diverged_t", PyArray1::from_vec(py, t))?;
    Ok(out)
}

/// Runs `work` on a scoped thread while this (the calling) thread polls
/// Python's signals every 20 ms: on Ctrl-C the run's scope keeps the
/// signal's exception and stops the workers (they poll it), and this returns
/// once they have.
fn run_watching_signals<T: Send, F: Send + FnOnce() -> crate::Result<T>>(
    py: Python<'_>,
    scope: &RunScope,
    work: F,
) -> PyResult<crate::Result<T>> {
    std::thread::scope(|s| {
        let (tx, rx) = channel();
        s.spawn(move || {
            let _ = tx.send(work());
        });
        // The receiver moves into each wait and back (a detached closure must be Send).
        let mut rx = rx;
        loop {
            let (got, back) = detached(py, move || {
                let got = rx.recv_timeout(Duration::from_millis(20));
                (got, rx)
            });
            rx = back;
            match got {
                Ok(result) => return Ok(result),
                Err(RecvTimeoutError::Timeout) => {
                    if let Err(signal) = py.check_signals() {
                        scope.note_signal(signal);
                    }
                }
                Err(RecvTimeoutError::Disconnected) => {
                    return Err(pyo3::exceptions::PyRuntimeError::new_err(
                        "sweep: the worker thread stopped without a result",
                    ))
                }
            }
        }
    })
}

/// The lane kernel's build a sweep uses here: "baseline", "avx2" or
/// "avx512" (the CPU's best, or `BOMAC_SIMD`'s choice; refused as a sweep
/// would refuse it).
#[pyfunction]
pub fn simd_kernel() -> PyResult<&'static str> {
    Ok(crate::sweep::lanes::Isa::chosen()?.name())
}

/// Cases per lane group of that build, the width its sweeps run at: 8 on
/// AVX-512, 4 on the others (refused as [`simd_kernel`] refuses).
#[pyfunction]
pub fn lane_width() -> PyResult<usize> {
    Ok(crate::sweep::lanes::Isa::chosen()?.width())
}
