//! What one run (a `simulate`, a sweep chunk, a `ClosedLoop`) keeps of its
//! Python side: the exception each case's callbacks raised, the exception of
//! a signal, and the flags that stop it (its own, the caller's cancel tokens,
//! the interpreter's shutdown). Owned by the run, never by a plant, so
//! nothing one run raises reaches another run or thread.

use super::errors::Cancelled;
use super::gil;
use crate::simulate::Interrupt;
use pyo3::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

/// A flag any thread can raise to stop the runs it was given to: they stop
/// at their next check (every step when a Python function is in the loop)
/// with `bomac.Cancelled`. A cancelled token stays cancelled.
#[pyclass(module = "bomac._core", name = "CancelToken", frozen)]
#[derive(Default)]
pub struct CancelToken {
    flag: Arc<AtomicBool>,
}

#[pymethods]
impl CancelToken {
    #[new]
    fn new() -> Self {
        CancelToken::default()
    }

    /// Asks every run given this token to stop.
    fn cancel(&self) {
        self.flag.store(true, Ordering::SeqCst);
    }

    /// Whether `cancel` has been called.
    #[getter]
    fn cancelled(&self) -> bool {
        self.flag.load(Ordering::SeqCst)
    }

    /// Pickles as a new token: a flag reaches the runs of this process only
    /// (a chunk sent to another process runs to its end).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, pyo3::types::PyType>, ())> {
        Ok((slf.get_type(), ()))
    }

    fn __repr__(&self) -> String {
        format!("CancelToken(cancelled={})", self.cancelled())
    }
}

/// A Python exception a callback raised, and when.
struct Kept {
    t: f64,
    which: &'static str,
    err: PyErr,
}

/// One run's errors and stop flags (see the module documentation).
pub(crate) struct RunScope {
    /// Per case, the first exception its callbacks raised.
    failures: Vec<Mutex<Option<Kept>>>,
    /// The exception of a signal (Ctrl-C) seen while the run went on.
    signal: Mutex<Option<PyErr>>,
    /// Raised by a kept exception or a signal: every case stops.
    stop: AtomicBool,
    cancel: Vec<Arc<AtomicBool>>,
    /// Whether the run's interrupt check polls Python's signals (a run in
    /// Python's main thread, in that thread; a sweep polls them from the
    /// calling thread instead).
    poll_signals: bool,
}

impl RunScope {
    pub(crate) fn new(
        cases: usize,
        cancel: &[PyRef<'_, CancelToken>],
        poll_signals: bool,
    ) -> Arc<Self> {
        Arc::new(RunScope {
            failures: (0..cases).map(|_| Mutex::new(None)).collect(),
            signal: Mutex::new(None),
            stop: AtomicBool::new(false),
            cancel: cancel.iter().map(|c| c.flag.clone()).collect(),
            poll_signals,
        })
    }

    /// `Cancelled` (at step 0) if a cancel token is set already: a run too
    /// short to reach its first check must not finish as if not cancelled.
    pub(crate) fn check_start(&self, py: Python<'_>) -> PyResult<()> {
        match self.cancelled() {
            true => Err(self
                .take_error(py, None, Some((0, 0.0)))
                .unwrap_or_else(|| Cancelled::new_err("cancelled before the run started"))),
            false => Ok(()),
        }
    }

    /// The slot of case `case`, for its plant's callbacks.
    pub(crate) fn slot(self: &Arc<Self>, case: usize) -> CaseSlot {
        CaseSlot {
            scope: self.clone(),
            case,
        }
    }

    /// The check for [`crate::simulate::RunOptions::interrupt`].
    pub(crate) fn interrupt(self: &Arc<Self>) -> Interrupt {
        let scope = self.clone();
        Arc::new(move || scope.should_stop())
    }

    fn cancelled(&self) -> bool {
        self.cancel.iter().any(|c| c.load(Ordering::Relaxed))
    }

    fn should_stop(&self) -> bool {
        if self.stop.load(Ordering::Relaxed) || self.cancelled() {
            return true;
        }
        if gil::refused() {
            self.stop.store(true, Ordering::Relaxed);
            return true;
        }
        if self.poll_signals {
            if let Some(Err(signal)) = gil::attach(|py| py.check_signals()) {
                self.note_signal(signal);
                return true;
            }
        }
        false
    }

    /// Keeps a signal's exception (the first) and stops every case.
    pub(crate) fn note_signal(&self, signal: PyErr) {
        if let Ok(mut slot) = self.signal.lock() {
            slot.get_or_insert(signal);
        }
        self.stop.store(true, Ordering::SeqCst);
    }

    /// The exception a run ends with, if anything stopped it: a signal's,
    /// else the first case's callback exception (noted with its time and,
    /// `in_sweep`, its case number from `offset`), else `Cancelled` for a
    /// cancel token or a shutdown that stopped it at `stopped` (step, t).
    pub(crate) fn take_error(
        &self,
        py: Python<'_>,
        in_sweep: Option<usize>,
        stopped: Option<(usize, f64)>,
    ) -> Option<PyErr> {
        if let Some(signal) = self.signal.lock().ok().and_then(|mut s| s.take()) {
            if let Some((step, t)) = stopped {
                let when = crate::error::short_time(t);
                add_note(
                    py,
                    &signal,
                    format!("the run stopped at t = {when} s (step {step})"),
                );
            }
            return Some(signal);
        }
        for (i, slot) in self.failures.iter().enumerate() {
            let Some(kept) = slot.lock().ok().and_then(|mut s| s.take()) else {
                continue;
            };
            let mut note = format!(
                "raised by the plant's function {} at t = {:.6} s",
                kept.which, kept.t
            );
            if let Some(offset) = in_sweep {
                note.push_str(&format!(", in case {} of the sweep", offset + i));
            }
            add_note(py, &kept.err, note);
            return Some(kept.err);
        }
        let (step, t) = stopped?;
        let why = if self.cancelled() {
            "cancelled"
        } else if gil::refused() {
            "stopped by the interpreter's shutdown"
        } else {
            "stopped"
        };
        let err = Cancelled::new_err(format!(
            "{why} at t = {} s (step {step})",
            crate::error::short_time(t)
        ));
        let value = err.value(py);
        let _ = value
            .setattr("t", t)
            .and_then(|()| value.setattr("step", step));
        Some(err)
    }
}

/// Adds `note` to the exception (`add_note` exists from Python 3.11; on 3.10
/// the note is lost, not the error).
fn add_note(py: Python<'_>, err: &PyErr, note: String) {
    let value = err.value(py);
    if value.hasattr("add_note").unwrap_or(false) {
        let _ = value.call_method1("add_note", (note,));
    }
}

/// Where one case's plant keeps the exception its callbacks raise.
#[derive(Clone)]
pub(crate) struct CaseSlot {
    scope: Arc<RunScope>,
    case: usize,
}

impl CaseSlot {
    /// Keeps `err` (raised by `which` at time t) unless the case kept one
    /// already, and stops every case of the run.
    pub(crate) fn keep(&self, t: f64, which: &'static str, err: PyErr) {
        if let Some(slot) = self.scope.failures.get(self.case) {
            if let Ok(mut slot) = slot.lock() {
                slot.get_or_insert(Kept { t, which, err });
            }
        }
        self.scope.stop.store(true, Ordering::SeqCst);
    }
}
