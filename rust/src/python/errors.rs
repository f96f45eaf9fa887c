//! The Python exception classes and the one mapping from [`BomacError`].

use crate::error::BomacError;
use pyo3::create_exception;
use pyo3::exceptions::{PyRuntimeError, PyValueError};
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
        BomacError::InvalidArgument { .. } => None,
    }
}
