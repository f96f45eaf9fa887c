//! The Python exception classes and the one mapping from [`BomacError`].

use crate::error::BomacError;
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::PyErr;

// The qualified name is importable (`bomac._core.X`), so instances pickle:
// across a process pool or a Dask cluster they arrive as the same class.
create_exception!(
    bomac._core,
    InvalidInputError,
    PyValueError,
    "An argument has the wrong shape, type or value; the message names it."
);
create_exception!(
    bomac._core,
    SimulationDiverged,
    PyRuntimeError,
    "A run became non-finite or left the divergence bound."
);

impl From<BomacError> for PyErr {
    fn from(e: BomacError) -> PyErr {
        match e {
            BomacError::InvalidArgument { ref name, .. } => {
                let err = InvalidInputError::new_err(e.to_string());
                // `.name`: the argument, for callers that locate the error.
                Python::attach(|py| {
                    let _ = err.value(py).setattr("name", name.as_str());
                });
                err
            }
            BomacError::Interrupted { .. } => PyKeyboardInterrupt::new_err(e.to_string()),
            BomacError::Diverged { step, t, .. } => {
                let err = SimulationDiverged::new_err(e.to_string());
                // `t`, `step` and `result` as documented; a diverged
                // `simulate` raises its own instance, with the partial result,
                // from the Python layer (see `diverged_info`).
                Python::attach(|py| {
                    let value = err.value(py);
                    let set = value
                        .setattr("t", t)
                        .and_then(|()| value.setattr("step", step))
                        .and_then(|()| value.setattr("result", py.None()));
                    if let Err(failed) = set {
                        // Still a SimulationDiverged; the failure is its cause.
                        err.set_cause(py, Some(failed));
                    }
                    err
                })
            }
        }
    }
}

/// (step, t, message) of a divergence, for the Python layer to raise with the
/// partial result attached.
pub(crate) fn diverged_info(e: &BomacError) -> Option<(usize, f64, String)> {
    match e {
        BomacError::Diverged { step, t, .. } => Some((*step, *t, e.to_string())),
        BomacError::InvalidArgument { .. } | BomacError::Interrupted { .. } => None,
    }
}

/// Set when Python reported a pending signal (Ctrl-C) to a running loop, so
/// every worker of a sweep stops, not only the one that saw it.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// [`crate::simulate::RunOptions::interrupt`] for a run in the calling
/// thread: asks the interpreter whether a signal is pending (briefly taking
/// the GIL; a no-op outside the main thread), and reads the shared flag.
pub(crate) fn python_interrupt() -> bool {
    use std::sync::atomic::Ordering;
    if INTERRUPTED.load(Ordering::Relaxed) {
        return true;
    }
    let raised = Python::attach(|py| py.check_signals().is_err());
    if raised {
        INTERRUPTED.store(true, Ordering::Relaxed);
    }
    raised
}

/// [`crate::simulate::RunOptions::interrupt`] for sweep workers: the shared
/// flag only (the main thread polls the signals, see `sweep`).
pub(crate) fn flag_interrupt() -> bool {
    INTERRUPTED.load(std::sync::atomic::Ordering::Relaxed)
}

/// Marks an interruption seen outside a run loop (the sweep's main thread).
pub(crate) fn set_interrupted() {
    INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Clears the flag at the start of a run from Python's main thread, the one
/// that receives Ctrl-C. A run in another thread (a thread-pool executor's
/// chunk) leaves it: a chunk that starts after the caller was interrupted
/// must stop too, not wipe out the interruption.
pub(crate) fn clear_interrupted(py: Python<'_>) {
    if is_main_thread(py) {
        INTERRUPTED.store(false, std::sync::atomic::Ordering::Relaxed);
    }
}

/// Python's main thread, as Rust knows it: recorded when `_core` is imported
/// there, so a run can tell without executing Python code (which could run,
/// and here swallow, a pending KeyboardInterrupt).
static MAIN_THREAD: std::sync::OnceLock<std::thread::ThreadId> = std::sync::OnceLock::new();

/// Records the calling thread as the main one if Python says it is (at import).
pub(crate) fn note_main_thread(py: Python<'_>) -> PyResult<()> {
    let threading = py.import("threading")?;
    let current = threading.call_method0("current_thread")?;
    if current.is(&threading.call_method0("main_thread")?) {
        let _ = MAIN_THREAD.set(std::thread::current().id());
    }
    Ok(())
}

fn is_main_thread(_py: Python<'_>) -> bool {
    // Imported outside the main thread: every thread clears, as before.
    MAIN_THREAD
        .get()
        .is_none_or(|id| *id == std::thread::current().id())
}

/// Raises (`stop=True`) or lowers the interruption flag that every run in
/// this process polls: Python's sweep raises it on Ctrl-C so that chunks
/// running in executor threads stop, and lowers it once they have.
#[pyfunction]
pub fn interrupt_runs(stop: bool) {
    INTERRUPTED.store(stop, std::sync::atomic::Ordering::Relaxed);
}
