//! The Python exception classes and the one mapping from [`BomacError`].

use crate::error::{BomacError, Fact, InvalidKind};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError};
use pyo3::prelude::*;
use pyo3::sync::PyOnceLock;
use pyo3::types::{PyDict, PyTuple, PyType};
use pyo3::PyErr;

// The qualified names are importable (`bomac._core.X`), so instances pickle:
// across a process pool or a Dask cluster they arrive as the same class.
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

/// `bomac._core.InvalidInputError(ValueError)`, with `name`, `kind` and
/// `facts`: a Python class body (`invalid_input.py`, which says why it is
/// not a `#[pyclass]`), run once in a namespace named `bomac._core`.
static INVALID_INPUT: PyOnceLock<Py<PyType>> = PyOnceLock::new();

/// The class `InvalidInputError` (made on first use; the module adds it at import).
pub(crate) fn invalid_input_type(py: Python<'_>) -> PyResult<&Bound<'_, PyType>> {
    let ty = INVALID_INPUT.get_or_try_init(py, || -> PyResult<Py<PyType>> {
        let code = std::ffi::CString::new(include_str!("invalid_input.py"))?;
        let globals = PyDict::new(py);
        globals.set_item("__name__", "bomac._core")?;
        globals.set_item("__builtins__", py.import("builtins")?)?;
        py.run(&code, Some(&globals), None)?;
        let class = globals.get_item("InvalidInputError")?.ok_or_else(|| {
            PyRuntimeError::new_err("invalid_input.py defines no InvalidInputError")
        })?;
        Ok(class.cast_into::<PyType>()?.unbind())
    })?;
    Ok(ty.bind(py))
}

/// A fact as a Python value: tuples for lists, a dict for named sizes.
fn fact_value<'py>(py: Python<'py>, fact: &Fact) -> PyResult<Bound<'py, PyAny>> {
    Ok(match fact {
        Fact::None => py.None().into_bound(py),
        Fact::Bool(b) => b.into_pyobject(py)?.to_owned().into_any(),
        Fact::Int(i) => i.into_pyobject(py)?.into_any(),
        Fact::Real(v) => v.into_pyobject(py)?.into_any(),
        Fact::Text(s) => s.into_pyobject(py)?.into_any(),
        Fact::Ints(v) => PyTuple::new(py, v)?.into_any(),
        Fact::Texts(v) => PyTuple::new(py, v)?.into_any(),
        Fact::Sizes(v) => {
            let d = PyDict::new(py);
            for (k, n) in v {
                d.set_item(k, n)?;
            }
            d.into_any()
        }
    })
}

/// The `InvalidInputError` of argument `name` with `kind`: `message` is the
/// core's one rendering of it (`BomacError`'s Display), `.kind` and `.facts`
/// the kind's name and fields.
fn invalid_input(py: Python<'_>, message: String, name: &str, kind: &InvalidKind) -> PyErr {
    let build = || -> PyResult<PyErr> {
        let facts = PyDict::new(py);
        for (key, fact) in kind.facts() {
            facts.set_item(key, fact_value(py, &fact)?)?;
        }
        let kwargs = PyDict::new(py);
        kwargs.set_item("name", name)?;
        kwargs.set_item("kind", kind.kind_name())?;
        kwargs.set_item("facts", facts)?;
        let value = invalid_input_type(py)?.call((message,), Some(&kwargs))?;
        Ok(PyErr::from_value(value))
    };
    build().unwrap_or_else(|failed| failed)
}

/// An `InvalidInputError` raised by the bindings themselves.
pub(crate) fn invalid(name: &str, kind: InvalidKind) -> PyErr {
    BomacError::invalid(name, kind).into()
}

impl From<BomacError> for PyErr {
    fn from(e: BomacError) -> PyErr {
        match e {
            BomacError::InvalidArgument { ref name, ref kind } => {
                let message = e.to_string();
                Python::attach(|py| invalid_input(py, message, name, kind))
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
