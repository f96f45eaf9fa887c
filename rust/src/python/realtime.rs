//! Step-by-step objects: the whole closed loop (`ClosedLoopCore`) and the
//! controller alone fed a measured state (`RealTimeCore`). One call is one
//! RK4 step of the same code `simulate` runs, with no allocation inside Rust
//! beyond the returned numpy array.

use super::function_plant::PyFunctionPlant;
use super::{LawCore, PlantCore};
use crate::closed_loop::Stepper;
use crate::controller::{AnyLaw, ControlLaw};
use crate::error::{BomacError, InvalidKind};
use crate::realtime::HeldController;
use numpy::{
    PyArray1, PyArray2, PyArrayDescrMethods, PyArrayMethods, PyReadonlyArray1, PyUntypedArray,
    PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyString};
use pyo3::{PyTraverseError, PyVisit};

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
    let refuse = |got: String| {
        Err(super::errors::invalid(
            name,
            InvalidKind::Type {
                expected: "a 1-D sequence of real numbers".into(),
                got,
            },
        ))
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

/// Time keeping, divergence bound and initial state of a step-by-step object.
struct Clock {
    x0: Vec<f64>,
    dt: f64,
    bound: f64,
    /// Steps done since the last reset.
    k: u64,
}

impl Clock {
    fn new(x0: &PyReadonlyArray1<'_, f64>, dt: f64, bound: f64) -> PyResult<Self> {
        crate::matrix::check_positive("dt", dt)?;
        crate::matrix::check_positive("divergence_bound", bound)?;
        Ok(Clock {
            x0: super::convert::vec1(x0),
            dt,
            bound,
            k: 0,
        })
    }

    fn t(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// Counts a step, or turns the reason its state failed the bound (the
    /// step was undone) into the error naming its step and time.
    fn tick(&mut self, checked: std::result::Result<(), String>) -> PyResult<()> {
        let next = self.k + 1;
        checked.map_err(|reason| {
            PyErr::from(BomacError::Diverged {
                step: next as usize,
                t: next as f64 * self.dt,
                reason,
            })
        })?;
        self.k = next;
        Ok(())
    }

    /// Back to step 0 through `reset_to`, from a new x0 (kept for later
    /// resets) or the last one.
    fn reset(
        &mut self,
        x0: Option<&Bound<'_, PyAny>>,
        reset_to: impl FnOnce(&[f64]) -> crate::Result<()>,
    ) -> PyResult<()> {
        match x0 {
            Some(x0) => {
                // Anything the constructor takes: arrays of any real dtype, lists, tuples.
                let mut v = Vec::new();
                read_vec("x0", x0, &mut v)?;
                reset_to(&v)?;
                self.x0 = v;
            }
            None => reset_to(&self.x0)?,
        }
        self.k = 0;
        Ok(())
    }
}

fn matrix<'py>(
    py: Python<'py>,
    data: &[f64],
    rows: usize,
    cols: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    PyArray1::from_slice(py, data).reshape([rows, cols])
}

/// The `#[pymethods]` block of a step-by-step class: its own methods, then
/// `reset`, `t` and `dt`, which both classes answer from their `clock` and the
/// field (`$inner`) that holds the state to reset.
macro_rules! stepped_pymethods {
    ($class:ident, $inner:ident; $($methods:tt)*) => {
        #[pymethods]
        impl $class {
            $($methods)*

            /// Back to t = 0 and the initial state (optionally a new x0).
            #[pyo3(signature = (x0=None))]
            fn reset(&mut self, x0: Option<Bound<'_, PyAny>>) -> PyResult<()> {
                let inner = &mut self.$inner;
                self.clock.reset(x0.as_ref(), |x0| inner.reset(x0))
            }
            /// Time of the current state, s.
            #[getter]
            fn t(&self) -> f64 {
                self.clock.t()
            }
            #[getter]
            fn dt(&self) -> f64 {
                self.clock.dt
            }
        }
    };
}

/// The closed loop, stepped from Python: `step(r)` advances one RK4 step with
/// r held and returns x.
#[pyclass(module = "bomac._core", name = "ClosedLoopCore", subclass)]
pub struct ClosedLoopCore {
    stepper: Stepper<AnyLaw, crate::plant::AnyPlant>,
    clock: Clock,
    r: Vec<f64>,
    /// Where the plant's Python functions keep an exception until `step`
    /// raises it.
    scope: std::sync::Arc<super::run::RunScope>,
}

impl ClosedLoopCore {
    /// `len` entries of the closed-loop state from `at`, as a new array.
    fn part<'py>(&self, py: Python<'py>, at: usize, len: usize) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.stepper.y[at..at + len])
    }
}

stepped_pymethods! { ClosedLoopCore, stepper;
    #[new]
    #[pyo3(signature = (plant, law, dt, x0, divergence_bound=crate::simulate::DEFAULT_DIVERGENCE_BOUND))]
    fn new(
        py: Python<'_>,
        plant: &PlantCore,
        law: &LawCore,
        dt: f64,
        x0: PyReadonlyArray1<'_, f64>,
        divergence_bound: f64,
    ) -> PyResult<Self> {
        let clock = Clock::new(&x0, dt, divergence_bound)?;
        let scope = super::run::RunScope::new(1, &[], false);
        let mut cl = law.closed_loop(plant, scope.slot(0))?;
        if let Some(model) = PyFunctionPlant::of_mut(&mut cl.plant) {
            // This object reports the functions to the collector, as its plant does.
            model.own_references(py);
        }
        let q = cl.layout.q;
        Ok(ClosedLoopCore {
            stepper: Stepper::new(cl, &clock.x0)?,
            clock,
            r: Vec::with_capacity(q),
            scope,
        })
    }

    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        match PyFunctionPlant::of(&self.stepper.cl.plant) {
            Some(model) => model.traverse(&visit),
            None => Ok(()),
        }
    }

    fn __clear__(&mut self) {
        if let Some(model) = PyFunctionPlant::of(&self.stepper.cl.plant) {
            model.clear();
        }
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
            return Err(super::errors::invalid(
                "r",
                InvalidKind::Length {
                    expected: l.q,
                    got: self.r.len(),
                    each: None,
                },
            ));
        }
        crate::matrix::check_finite("r", &self.r)?;
        let r = &self.r;
        let (dt, bound) = (self.clock.dt, self.clock.bound);
        let checked = self.stepper.step_checked(dt, [r, r, r], bound);
        // An exception of the plant's functions (the step was undone) is
        // raised as itself, KeyboardInterrupt and SystemExit included.
        if let Some(err) = self.scope.take_error(py, None, None) {
            return Err(err);
        }
        self.clock.tick(checked)?;
        Ok(self.part(py, l.x, l.n))
    }

    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let l = self.stepper.cl.layout;
        self.part(py, l.x, l.n)
    }
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let l = self.stepper.cl.layout;
        self.part(py, l.u, l.m)
    }
    #[getter]
    fn x_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        let l = self.stepper.cl.layout;
        self.part(py, l.xm, l.n)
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
    clock: Clock,
    x: Vec<f64>,
    r: Vec<f64>,
    v: Vec<f64>,
}

stepped_pymethods! { RealTimeCore, held;
    #[new]
    #[pyo3(signature = (law, dt, x0, divergence_bound=crate::simulate::DEFAULT_DIVERGENCE_BOUND))]
    fn new(
        law: &LawCore,
        dt: f64,
        x0: PyReadonlyArray1<'_, f64>,
        divergence_bound: f64,
    ) -> PyResult<Self> {
        let clock = Clock::new(&x0, dt, divergence_bound)?;
        let held = HeldController::new(law.reference.clone(), law.law.clone(), &clock.x0)?;
        let (n, m, q) = held.sizes();
        Ok(RealTimeCore {
            held,
            clock,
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
        let (dt, bound) = (self.clock.dt, self.clock.bound);
        let checked = self.held.step(&self.x, &self.r, dt, bound, &mut self.v)?;
        self.clock.tick(checked)?;
        Ok(PyArray1::from_slice(py, &self.v))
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
