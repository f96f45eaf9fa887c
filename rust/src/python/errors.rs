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
    Cancelled,
    pyo3::exceptions::PyException,
    "A run stopped early because a CancelToken it was given was cancelled (or the \
     interpreter began to shut down); `t` and `step` say when."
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

/// Whether this is Python's main thread (the one that runs signal handlers).
pub(crate) fn is_main_thread() -> bool {
    // Imported outside the main thread: every thread counts as main, and
    // checking signals elsewhere is a no-op in CPython.
    MAIN_THREAD
        .get()
        .is_none_or(|id| *id == std::thread::current().id())
}
