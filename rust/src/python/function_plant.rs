//! A plant whose f(t, x, u) and h(x, u) are Python callables: the loop stays
//! in Rust and takes the GIL only inside each call.

use super::errors::InvalidInputError;
use crate::plant::PlantModel;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use std::sync::{Arc, Mutex};

/// The first exception a callback raised, with the time it was raised at,
/// shared between the plant's clones (a sweep runs several) and its
/// `PlantCore`, which re-raises it after the run.
#[derive(Clone, Default)]
pub(crate) struct CallbackError(Arc<Mutex<Option<(f64, PyErr)>>>);

impl CallbackError {
    fn keep(&self, t: f64, err: PyErr) {
        if let Ok(mut slot) = self.0.lock() {
            slot.get_or_insert((t, err));
        }
    }

    /// Raises (and clears) the kept exception, noting the time on it.
    pub(crate) fn raise(&self, py: Python<'_>) -> PyResult<()> {
        let kept = self.0.lock().ok().and_then(|mut slot| slot.take());
        match kept {
            None => Ok(()),
            Some((t, err)) => {
                let note = format!("raised by the plant's function at t = {t:.6} s");
                let value = err.value(py);
                // add_note exists from Python 3.11; on 3.10 the time is lost, not the error.
                if value.hasattr("add_note").unwrap_or(false) {
                    let _ = value.call_method1("add_note", (note,));
                }
                Err(err)
            }
        }
    }
}

/// ẋ = f(t, x, u), y = h(x, u) by Python callables.
#[derive(Clone)]
pub(crate) struct PyFunctionPlant {
    f: Arc<Py<PyAny>>,
    h: Option<Arc<Py<PyAny>>>,
    n: usize,
    m: usize,
    q: usize,
    error: CallbackError,
    failure: Option<String>,
    /// The time of the last f call, to date a failure of h.
    last_t: f64,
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
            return Err(InvalidInputError::new_err(format!(
                "h: needed when the plant has q = {q} outputs and n = {n} states (without h, y = x)"
            )));
        }
        Ok(PyFunctionPlant {
            f: Arc::new(f),
            h: h.map(Arc::new),
            n,
            m,
            q,
            error: CallbackError::default(),
            failure: None,
            last_t: 0.0,
        })
    }

    pub(crate) fn error_slot(&self) -> CallbackError {
        self.error.clone()
    }

    /// Calls `func(args…)` and copies its result (`want` numbers) into `out`;
    /// on any failure fills `out` with NaN and keeps the reason.
    fn call_into(&mut self, t: f64, which: &str, args: Call<'_>, want: usize, out: &mut [f64]) {
        let result = Python::attach(|py| -> PyResult<()> {
            let func = match which {
                "f" => self.f.bind(py).clone(),
                _ => match &self.h {
                    Some(h) => h.bind(py).clone(),
                    None => return Ok(()),
                },
            };
            let x = PyArray1::from_slice(py, args.x);
            let u = PyArray1::from_slice(py, args.u);
            let ret = match args.t {
                Some(t) => func.call1((t, x, u))?,
                None => func.call1((x, u))?,
            };
            copy_result(which, &ret, want, out)
        });
        if let Err(err) = result {
            out[..want].fill(f64::NAN);
            self.failure = Some(format!(
                "the plant's function {which} failed at t = {t:.6} s"
            ));
            self.error.keep(t, err);
        }
    }
}

/// The arguments of one callback: t (f only), x and u.
struct Call<'a> {
    t: Option<f64>,
    x: &'a [f64],
    u: &'a [f64],
}

/// Copies a callback's return value (a 1-D array or sequence of `want`
/// numbers) into `out`.
fn copy_result(which: &str, ret: &Bound<'_, PyAny>, want: usize, out: &mut [f64]) -> PyResult<()> {
    let values: Vec<f64> = match ret.extract::<PyReadonlyArray1<'_, f64>>() {
        Ok(a) => a.as_array().iter().copied().collect(),
        Err(_) => ret.extract::<Vec<f64>>().map_err(|_| {
            InvalidInputError::new_err(format!(
                "{which}: must return {want} real numbers, got {}",
                ret.get_type()
                    .name()
                    .map(|n| n.to_string())
                    .unwrap_or_default()
            ))
        })?,
    };
    if values.len() != want {
        return Err(InvalidInputError::new_err(format!(
            "{which}: must return {want} values, got {}",
            values.len()
        )));
    }
    out[..want].copy_from_slice(&values);
    Ok(())
}

impl PlantModel for PyFunctionPlant {
    fn sizes(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.q)
    }
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        self.last_t = t;
        let call = Call { t: Some(t), x, u };
        self.call_into(t, "f", call, self.n, dx);
    }
    fn outputs(&mut self, x: &[f64], u: &[f64], y: &mut [f64]) {
        if self.h.is_none() {
            y[..self.n].copy_from_slice(x);
            return;
        }
        let call = Call { t: None, x, u };
        self.call_into(self.last_t, "h", call, self.q, y);
    }
    fn take_failure(&mut self) -> Option<String> {
        self.failure.take()
    }
}
