//! Step-by-step objects: the whole closed loop (`ClosedLoopCore`) and the
//! controller alone fed a measured state (`RealTimeCore`). One call is one
//! RK4 step of the same code `simulate` runs, with no allocation inside Rust
//! beyond the returned numpy array.

use super::{LawCore, PlantCore};
use crate::closed_loop::Stepper;
use crate::controller::{AnyLaw, ControlLaw};
use crate::error::BomacError;
use crate::realtime::HeldController;
use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray1, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};

/// A vector argument: a float64 numpy array is read in place; an integer,
/// bool or other float array, a list or a tuple goes through float
/// conversion. Complex arrays, strings and bytes are refused (float() would
/// silently drop an imaginary part or read bytes as numbers).
fn read_vec(name: &str, obj: &Bound<'_, PyAny>, out: &mut Vec<f64>) -> PyResult<()> {
    out.clear();
    if let Ok(a) = obj.extract::<PyReadonlyArray1<'_, f64>>() {
        out.extend(a.as_array().iter().copied());
        return Ok(());
    }
    let refuse = |what: String| {
        Err(super::errors::InvalidInputError::new_err(format!(
            "{name}: must be a 1-D sequence of real numbers, got {what}"
        )))
    };
    if let Ok(arr) = obj.cast::<PyUntypedArray>() {
        let kind = arr.dtype().kind();
        if !matches!(kind, b'i' | b'u' | b'f' | b'b') {
            return refuse(format!("an array of dtype {}", arr.dtype()));
        }
    } else if obj.is_instance_of::<PyString>() || obj.is_instance_of::<PyBytes>() {
        return refuse(obj.get_type().name()?.to_string());
    }
    if obj.is_instance_of::<pyo3::types::PyComplex>() {
        return refuse("a complex number".to_string());
    }
    match obj.extract::<Vec<f64>>() {
        Ok(v) => {
            out.extend(v);
            Ok(())
        }
        Err(_) => match obj.extract::<f64>() {
            Ok(f) => {
                out.push(f);
                Ok(())
            }
            Err(_) => refuse(obj.get_type().name()?.to_string()),
        },
    }
}

/// The error of a step that diverged (and was undone) at step `k` of `dt`.
fn diverged(k: u64, dt: f64, reason: String) -> PyErr {
    BomacError::Diverged {
        step: k as usize,
        t: k as f64 * dt,
        reason,
    }
    .into()
}

fn matrix<'py>(
    py: Python<'py>,
    data: &[f64],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}

/// The closed loop, stepped from Python: `step(r)` advances one RK4 step with
/// r held and returns x.
#[pyclass(module = "bomac._core", name = "ClosedLoopCore", subclass)]
pub struct ClosedLoopCore {
    stepper: Stepper<AnyLaw>,
    x0: Vec<f64>,
    dt: f64,
    bound: f64,
    k: u64,
    r: Vec<f64>,
}

#[pymethods]
impl ClosedLoopCore {
    #[new]
    #[pyo3(signature = (plant, law, dt, x0, divergence_bound=1e6))]
    fn new(
        plant: &PlantCore,
        law: &LawCore,
        dt: f64,
        x0: PyReadonlyArray1<'_, f64>,
        divergence_bound: f64,
    ) -> PyResult<Self> {
        crate::matrix::check_positive("dt", dt)?;
        crate::matrix::check_positive("divergence_bound", divergence_bound)?;
        let x0 = super::convert::vec1(&x0);
        let cl = law.closed_loop(plant)?;
        let q = cl.layout.q;
        Ok(ClosedLoopCore {
            stepper: Stepper::new(cl, &x0)?,
            x0,
            dt,
            bound: divergence_bound,
            k: 0,
            r: Vec::with_capacity(q),
        })
    }

    /// One RK4 step with the command held at `r`; returns the new x.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let l = self.stepper.cl.layout;
        read_vec("r", r, &mut self.r)?;
        if self.r.len() != l.q {
            return Err(super::errors::InvalidInputError::new_err(format!(
                "r: expected {} values, got {}",
                l.q,
                self.r.len()
            )));
        }
        crate::matrix::check_finite("r", &self.r)?;
        let r = &self.r;
        self.stepper
            .step_checked(self.dt, [r, r, r], self.bound)
            .map_err(|reason| diverged(self.k + 1, self.dt, reason))?;
        self.k += 1;
        Ok(PyArray1::from_slice(py, &self.stepper.y[l.x..l.x + l.n]))
    }

    /// Back to t = 0 and the initial state (optionally a new x0).
    #[pyo3(signature = (x0=None))]
    fn reset(&mut self, x0: Option<PyReadonlyArray1<'_, f64>>) -> PyResult<()> {
        if let Some(x0) = x0 {
            let v = super::convert::vec1(&x0);
            self.stepper.reset(&v)?;
            self.x0 = v;
        } else {
            self.stepper.reset(&self.x0)?;
        }
        self.k = 0;
        Ok(())
    }

    /// Time of the current state, s.
    #[getter]
    fn t(&self) -> f64 {
        self.k as f64 * self.dt
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }
    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let l = self.stepper.cl.layout;
        PyArray1::from_slice(py, &self.stepper.y[l.x..l.x + l.n])
    }
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let l = self.stepper.cl.layout;
        PyArray1::from_slice(py, &self.stepper.y[l.u..l.u + l.m])
    }
    #[getter]
    fn x_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let l = self.stepper.cl.layout;
        PyArray1::from_slice(py, &self.stepper.y[l.xm..l.xm + l.n])
    }
    /// The whole closed-loop state [x, u, x_m, controller state].
    #[getter]
    fn state<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.stepper.y)
    }
    /// The adaptive parameters as a dict (x_hat, dK_x, dK_r, Omega_P,
    /// Lambda_hat), or None for a non-adaptive controller.
    #[getter]
    fn adaptive<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        let l = self.stepper.cl.layout;
        adaptive_dict(
            py,
            &self.stepper.cl.law,
            &self.stepper.y[l.c..l.len],
            l.n,
            l.m,
            l.q,
        )
    }
}

fn adaptive_dict<'py>(
    py: Python<'py>,
    law: &AnyLaw,
    c: &[f64],
    n: usize,
    m: usize,
    q: usize,
) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
    let Some(a) = law.adaptive_view(c) else {
        return Ok(None);
    };
    let d = pyo3::types::PyDict::new(py);
    d.set_item("x_hat", PyArray1::from_slice(py, a.x_hat))?;
    d.set_item("dK_x", matrix(py, a.dk_x, m, n)?)?;
    d.set_item("dK_r", matrix(py, a.dk_r, m, q)?)?;
    d.set_item("Omega_P", matrix(py, a.omega_p, n, m)?)?;
    d.set_item("Lambda_hat", matrix(py, a.lambda_hat, m, m)?)?;
    Ok(Some(d))
}

/// The controller alone: `step(x, r)` returns v for the measured x and
/// advances the reference model, predictor and adaptive parameters by dt.
#[pyclass(module = "bomac._core", name = "RealTimeCore", subclass)]
pub struct RealTimeCore {
    held: HeldController<AnyLaw>,
    x0: Vec<f64>,
    dt: f64,
    bound: f64,
    k: u64,
    x: Vec<f64>,
    r: Vec<f64>,
    v: Vec<f64>,
}

#[pymethods]
impl RealTimeCore {
    #[new]
    #[pyo3(signature = (law, dt, x0, divergence_bound=1e6))]
    fn new(
        law: &LawCore,
        dt: f64,
        x0: PyReadonlyArray1<'_, f64>,
        divergence_bound: f64,
    ) -> PyResult<Self> {
        crate::matrix::check_positive("dt", dt)?;
        crate::matrix::check_positive("divergence_bound", divergence_bound)?;
        let x0 = super::convert::vec1(&x0);
        let held = HeldController::new(law.reference.clone(), law.law.clone(), &x0)?;
        let (n, m, q) = held.sizes();
        Ok(RealTimeCore {
            held,
            x0,
            dt,
            bound: divergence_bound,
            k: 0,
            x: Vec::with_capacity(n),
            r: Vec::with_capacity(q),
            v: vec![0.0; m],
        })
    }

    /// v for the measured x and command r; then one controller step.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        r: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_vec("x", x, &mut self.x)?;
        read_vec("r", r, &mut self.r)?;
        self.held
            .step(&self.x, &self.r, self.dt, self.bound, &mut self.v)?
            .map_err(|reason| diverged(self.k + 1, self.dt, reason))?;
        self.k += 1;
        Ok(PyArray1::from_slice(py, &self.v))
    }

    #[pyo3(signature = (x0=None))]
    fn reset(&mut self, x0: Option<PyReadonlyArray1<'_, f64>>) -> PyResult<()> {
        if let Some(x0) = x0 {
            let v = super::convert::vec1(&x0);
            self.held.reset(&v)?;
            self.x0 = v;
        } else {
            self.held.reset(&self.x0)?;
        }
        self.k = 0;
        Ok(())
    }

    #[getter]
    fn t(&self) -> f64 {
        self.k as f64 * self.dt
    }
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }
    #[getter]
    fn x_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let (n, _, _) = self.held.sizes();
        PyArray1::from_slice(py, &self.held.y[..n])
    }
    #[getter]
    fn adaptive<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        let (n, m, q) = self.held.sizes();
        adaptive_dict(py, &self.held.parts.law, &self.held.y[n..], n, m, q)
    }
}
