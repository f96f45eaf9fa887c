//! A plant whose f(t, x, u) and h(x, u) are Python callables: the loop stays
//! in Rust and takes the GIL only inside each call.

use super::errors::invalid;
use super::gil;
use super::run::CaseSlot;
use crate::error::InvalidKind;
use crate::plant::{AnyPlant, Plant, PlantModel};
use numpy::{
    PyArray1, PyArrayDescrMethods, PyReadonlyArray1, PyUntypedArray, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyFloat, PyInt, PyList, PyTuple};
use pyo3::{PyTraverseError, PyVisit};
use std::sync::{Arc, Mutex};

/// f and h. One owner (a `PlantCore` or `ClosedLoopCore`) reports them to
/// the garbage collector and can clear them; the clones a run makes share
/// them without owning them.
#[derive(Default)]
struct Callables {
    f: Option<Py<PyAny>>,
    h: Option<Py<PyAny>>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Which {
    F,
    H,
}

impl Which {
    fn name(self) -> &'static str {
        match self {
            Which::F => "f",
            Which::H => "h",
        }
    }
}

/// ẋ = f(t, x, u), y = h(x, u) by Python callables.
#[derive(Clone)]
pub(crate) struct PyFunctionPlant {
    fns: Arc<Mutex<Callables>>,
    has_h: bool,
    n: usize,
    m: usize,
    q: usize,
    /// Where the run this copy belongs to keeps a callback's exception.
    run: Option<CaseSlot>,
    /// Why the last evaluation failed; while set, f and h are not called
    /// again (the rest of a failed RK4 step is NaN without calling Python).
    failure: Option<String>,
    /// The time of the last f call, to date a failure of h.
    last_t: f64,
}

/// How a callback failed.
enum Fail {
    /// It raised, or returned something that is not `want` real numbers:
    /// the run stops and raises this.
    Raised(PyErr),
    /// It returned a non-finite number (shown): the run diverges.
    NonFinite(f64),
}

impl PyFunctionPlant {
    pub(crate) fn new(
        f: Py<PyAny>,
        h: Option<Py<PyAny>>,
        n: usize,
        m: usize,
        q: usize,
    ) -> PyResult<Self> {
        if h.is_none() && q != n {
            // Custom: the one argument required by the sizes of others.
            return Err(invalid(
                "h",
                InvalidKind::custom(format!(
                    "needed when the plant has q = {q} outputs and n = {n} states (without h, y = x)"
                )),
            ));
        }
        Ok(PyFunctionPlant {
            has_h: h.is_some(),
            fns: Arc::new(Mutex::new(Callables { f: Some(f), h })),
            n,
            m,
            q,
            run: None,
            failure: None,
            last_t: 0.0,
        })
    }

    /// The plant's Python callback model, if it is one.
    pub(crate) fn of(plant: &Plant<AnyPlant>) -> Option<&PyFunctionPlant> {
        match &plant.dynamics {
            AnyPlant::Model(model) => model.as_any().downcast_ref(),
            AnyPlant::Linear(_) => None,
        }
    }

    pub(crate) fn of_mut(plant: &mut Plant<AnyPlant>) -> Option<&mut PyFunctionPlant> {
        match &mut plant.dynamics {
            AnyPlant::Model(model) => model.as_any_mut().downcast_mut(),
            AnyPlant::Linear(_) => None,
        }
    }

    /// This copy's own references to f and h, for a new owner (each Python
    /// reference must be reported to the collector by one object only).
    pub(crate) fn own_references(&mut self, py: Python<'_>) {
        let fresh = match self.fns.lock() {
            Ok(fns) => Callables {
                f: fns.f.as_ref().map(|f| f.clone_ref(py)),
                h: fns.h.as_ref().map(|h| h.clone_ref(py)),
            },
            Err(_) => Callables::default(),
        };
        self.fns = Arc::new(Mutex::new(fresh));
    }

    /// Runs of this copy keep callback exceptions in `slot`.
    pub(crate) fn set_run(&mut self, slot: CaseSlot) {
        self.run = Some(slot);
        self.failure = None;
    }

    /// `__traverse__` of the owner.
    pub(crate) fn traverse(&self, visit: &PyVisit<'_>) -> Result<(), PyTraverseError> {
        // Never blocks: the lock is only held, GIL held, to copy a reference.
        if let Ok(fns) = self.fns.try_lock() {
            visit.call(&fns.f)?;
            visit.call(&fns.h)?;
        }
        Ok(())
    }

    /// `__clear__` of the owner: drops f and h (a later run fails, naming them).
    pub(crate) fn clear(&self) {
        let dropped = self.fns.lock().map(|mut fns| std::mem::take(&mut *fns));
        // Dropped after the lock is released: a finaliser may run Python code.
        drop(dropped);
    }

    /// Calls f (t, x, u) or h (x, u) and copies its `out.len()` numbers into
    /// `out`; on any failure fills `out` with NaN and keeps the reason (and
    /// the exception in the run's slot).
    fn call_into(&mut self, t: f64, which: Which, x: &[f64], u: &[f64], out: &mut [f64]) {
        if self.failure.is_some() || !x.iter().chain(u).all(|v| v.is_finite()) {
            // The step already failed, or its state is not finite: the run
            // stops at this step anyway, and f would only see NaN.
            out.fill(f64::NAN);
            return;
        }
        let fns = &self.fns;
        let attached = gil::attach(|py| -> Result<(), Fail> {
            let func = {
                let held = fns.lock().ok();
                let func = held.as_ref().and_then(|c| match which {
                    Which::F => c.f.as_ref(),
                    Which::H => c.h.as_ref(),
                });
                func.map(|f| f.clone_ref(py))
            };
            let Some(func) = func else {
                // Custom: a state of the plant's life, not of any input.
                return Err(Fail::Raised(invalid(
                    which.name(),
                    InvalidKind::custom(
                        "the plant's function was cleared (its plant is being garbage-collected)",
                    ),
                )));
            };
            let xa = PyArray1::from_slice(py, x);
            let ua = PyArray1::from_slice(py, u);
            let ret = match which {
                Which::F => func.call1(py, (t, xa, ua)),
                Which::H => func.call1(py, (xa, ua)),
            }
            .map_err(Fail::Raised)?;
            copy_result(which.name(), ret.bind(py), out)
        });
        let fail = match attached {
            Some(Ok(())) => return,
            Some(Err(fail)) => fail,
            None => Fail::Raised(pyo3::exceptions::PyRuntimeError::new_err(
                "the Python interpreter is shutting down",
            )),
        };
        out.fill(f64::NAN);
        let name = which.name();
        self.failure = Some(match fail {
            Fail::NonFinite(v) => {
                format!("{name} returned a non-finite value ({v}) at t = {t:.6} s")
            }
            Fail::Raised(err) => {
                if let Some(run) = &self.run {
                    run.keep(t, name, err);
                }
                format!("the plant's function {name} raised at t = {t:.6} s")
            }
        });
    }
}

/// Copies a callback's return value into `out`: a 1-D array of a real
/// numeric dtype, or a list or tuple of real numbers, of `out.len()` values.
/// Bytes, strings, complex, object and masked arrays, other shapes and other
/// types are refused, naming `which`; a non-finite value is a divergence.
// long: one branch per kind of return value Python may hand back (array,
// list, tuple, scalar and each refused type), each with its own message.
fn copy_result(which: &str, ret: &Bound<'_, PyAny>, out: &mut [f64]) -> Result<(), Fail> {
    let want = out.len();
    let refuse = |got: String| {
        Fail::Raised(invalid(
            which,
            InvalidKind::ReturnType {
                expected: format!("a 1-D float array (or a list) of {want} real numbers"),
                got,
            },
        ))
    };
    let py = ret.py();
    if let Ok(list) = ret.cast::<PyList>() {
        if list.len() == want && copy_numbers(list.iter(), out) {
            return check_finite(out);
        }
    } else if let Ok(tuple) = ret.cast::<PyTuple>() {
        if tuple.len() == want && copy_numbers(tuple.iter(), out) {
            return check_finite(out);
        }
    } else if ret.cast::<PyUntypedArray>().is_err() {
        let name = ret
            .get_type()
            .name()
            .map(|n| n.to_string())
            .unwrap_or_default();
        return Err(refuse(name));
    }
    // An array, or a sequence of other items (numpy scalars, bools, nested
    // lists…): judged as the array numpy makes of it.
    let array = if ret.cast::<PyUntypedArray>().is_ok() {
        // SAFETY: a plain pointer comparison with numpy's array type.
        let exact = unsafe { numpy::npyffi::PyArray_CheckExact(py, ret.as_ptr()) } != 0;
        if !exact && ret.hasattr("mask").unwrap_or(false) {
            return Err(refuse(
                "a masked array (its mask would be ignored)".to_string(),
            ));
        }
        ret.clone()
    } else {
        match py
            .import("numpy")
            .and_then(|np| np.call_method1("asarray", (ret,)))
        {
            Ok(a) => a,
            Err(_) => {
                let name = ret
                    .get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default();
                return Err(refuse(format!("a {name} numpy cannot read as an array")));
            }
        }
    };
    let Ok(untyped) = array.cast::<PyUntypedArray>() else {
        return Err(refuse(
            "something numpy cannot read as an array".to_string(),
        ));
    };
    let dtype = untyped.dtype();
    let kind = dtype.kind();
    let what = if ret.cast::<PyUntypedArray>().is_ok() {
        "an array"
    } else {
        "a sequence"
    };
    if !matches!(kind, b'f' | b'i' | b'u') {
        return Err(refuse(format!("{what} of dtype {dtype}")));
    }
    if untyped.ndim() != 1 || untyped.len() != want {
        return Err(refuse(format!(
            "{what} of shape {}",
            shape_text(untyped.shape())
        )));
    }
    let floats = match array.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(a) => a,
        Err(_) => {
            // Another real dtype (float32, int, big-endian): converted exactly
            // or rounded as numpy's astype does.
            let converted = array
                .call_method1("astype", ("float64",))
                .map_err(Fail::Raised)?;
            converted
                .extract::<PyReadonlyArray1<'_, f64>>()
                .map_err(Fail::Raised)?
        }
    };
    for (o, v) in out.iter_mut().zip(floats.as_array().iter()) {
        *o = *v;
    }
    check_finite(out)
}

/// A shape as Python prints it: (3,), (2, 1), ().
fn shape_text(shape: &[usize]) -> String {
    match shape {
        [one] => format!("({one},)"),
        _ => {
            let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
            format!("({})", dims.join(", "))
        }
    }
}

/// Copies items that are all exact Python floats or ints; `false` (and
/// `out` unspecified) if any other item is met.
fn copy_numbers<'py>(items: impl Iterator<Item = Bound<'py, PyAny>>, out: &mut [f64]) -> bool {
    for (o, item) in out.iter_mut().zip(items) {
        if let Ok(f) = item.cast_exact::<PyFloat>() {
            *o = f.value();
        } else if item.is_exact_instance_of::<PyInt>() {
            match item.extract::<f64>() {
                Ok(v) => *o = v,
                Err(_) => return false,
            }
        } else {
            return false;
        }
    }
    true
}

fn check_finite(out: &[f64]) -> Result<(), Fail> {
    match out.iter().find(|v| !v.is_finite()) {
        Some(v) => Err(Fail::NonFinite(*v)),
        None => Ok(()),
    }
}

impl PlantModel for PyFunctionPlant {
    fn sizes(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.q)
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.last_t = t;
        self.call_into(t, Which::F, x, u, &mut dx[..self.n]);
    }
    fn outputs(&mut self, x: &[f64], u: &[f64], y: &mut [f64]) {
        if !self.has_h {
            y[..self.n].copy_from_slice(x);
            return;
        }
        self.call_into(self.last_t, Which::H, x, u, &mut y[..self.q]);
    }
    fn take_failure(&mut self) -> Option<String> {
        self.failure.take()
    }
}
