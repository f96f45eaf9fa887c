//! Step-by-step objects: the whole closed loop (`ClosedLoopCore`) and the
//! controller alone fed a measured state (`RealTimeCore`). One call is one
//! RK4 step of the same code `simulate` runs.
//!
//! The per-call path is kept short for a real-time loop: a 1-D float64 array
//! argument is copied straight from its buffer (no conversion, no borrow
//! registration), the result goes into the caller's `out` array if given (no
//! allocation at all) or into one new array, and the GIL stays held (a step
//! takes less than releasing and taking it back would).

use super::function_plant::PyFunctionPlant;
use super::{LawCore, PlantCore};
use crate::closed_loop::{StateLayout, Stepper};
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

/// A vector argument of exactly `dst.len()` finite values, copied into `dst`.
///
/// The real-time path: a 1-D float64 array of native byte order (any stride,
/// aligned or not) is read straight from its buffer; anything else goes
/// through [`read_vec`] into `spare` (a list, another dtype, …) and is then
/// checked the same way.
fn read_exact(
    name: &str,
    obj: &Bound<'_, PyAny>,
    dst: &mut [f64],
    spare: &mut Vec<f64>,
) -> PyResult<()> {
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        let len = a.len();
        if len != dst.len() {
            return Err(wrong_len(name, dst.len(), len));
        }
        let stride = a.strides()[0];
        let base = a.data().cast::<u8>().cast_const();
        for (i, d) in dst.iter_mut().enumerate() {
            // SAFETY: `a` is a live 1-D float64 array of `len` entries `stride`
            // bytes apart, so entry i < len is in its buffer; it is read
            // unaligned (numpy allows unaligned arrays) and copied at once,
            // with the GIL held, as numpy's own C functions read an array.
            // No Rust reference to the buffer is made, so a rust-numpy
            // borrow elsewhere is not aliased.
            *d = unsafe {
                base.offset(i as isize * stride)
                    .cast::<f64>()
                    .read_unaligned()
            };
        }
    } else {
        read_vec(name, obj, spare)?;
        if spare.len() != dst.len() {
            return Err(wrong_len(name, dst.len(), spare.len()));
        }
        dst.copy_from_slice(spare);
    }
    Ok(crate::matrix::check_finite(name, dst)?)
}

fn wrong_len(name: &str, want: usize, got: usize) -> PyErr {
    super::errors::invalid(
        name,
        InvalidKind::Length {
            expected: want,
            got,
            each: None,
        },
    )
}

/// The `out` argument of a step: a writeable, C-contiguous float64 array of
/// shape (len,), else an `InvalidInputError` naming `out`.
fn out_array<'a, 'py>(
    out: &'a Bound<'py, PyAny>,
    len: usize,
) -> PyResult<&'a Bound<'py, PyArray1<f64>>> {
    let refuse = |got: String| -> PyResult<&'a Bound<'py, PyArray1<f64>>> {
        Err(super::errors::invalid(
            "out",
            InvalidKind::Type {
                expected: format!("a writeable C-contiguous float64 array of shape ({len},)"),
                got,
            },
        ))
    };
    let Ok(a) = out.cast::<PyArray1<f64>>() else {
        return match out.cast::<PyUntypedArray>() {
            Ok(u) => refuse(format!(
                "an array of dtype {} and shape {:?}",
                u.dtype(),
                u.shape()
            )),
            Err(_) => refuse(out.get_type().name()?.to_string()),
        };
    };
    if a.len() != len {
        return refuse(format!("shape ({},)", a.len()));
    }
    if !a.is_c_contiguous() {
        return refuse("a non-contiguous array".to_string());
    }
    // SAFETY: reads the flags of a live array object.
    let flags = unsafe { (*numpy::npyffi::_PyArray_GET_ITEM_DATA(a.as_array_ptr())).flags };
    if flags & numpy::npyffi::NPY_ARRAY_WRITEABLE == 0 {
        return refuse("a read-only array".to_string());
    }
    Ok(a)
}

/// `values` as the step's result: written into `out` (checked by
/// [`out_array`] first) and returned, or as a new array.
fn give<'py>(
    py: Python<'py>,
    values: &[f64],
    out: Option<&Bound<'py, PyArray1<f64>>>,
) -> Bound<'py, PyArray1<f64>> {
    match out {
        Some(a) => {
            // SAFETY: `a` passed `out_array`: a writeable C-contiguous buffer of
            // `values.len()` float64s, written as bytes (it may be unaligned);
            // `values` is this object's own memory, so the two cannot overlap.
            // As in `read_exact`, no Rust reference to the buffer is made.
            unsafe {
                std::ptr::copy_nonoverlapping(
                    values.as_ptr().cast::<u8>(),
                    a.data().cast::<u8>(),
                    std::mem::size_of_val(values),
                )
            };
            a.clone()
        }
        None => PyArray1::from_slice(py, values),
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
    /// The held command (q values) and the scratch of a non-array argument.
    r: Vec<f64>,
    spare: Vec<f64>,
    /// Where the plant's Python functions keep an exception until `step`
    /// raises it.
    scope: std::sync::Arc<super::run::RunScope>,
    /// Whether the plant calls Python (only then can `scope` hold one: a
    /// step of any other plant skips looking).
    calls_python: bool,
}

impl ClosedLoopCore {
    /// The part of the closed-loop state that `pick` names in its layout
    /// (where it starts, how long it is), as a new array.
    fn part<'py>(
        &self,
        py: Python<'py>,
        pick: fn(&StateLayout) -> (usize, usize),
    ) -> Bound<'py, PyArray1<f64>> {
        let (at, len) = pick(&self.stepper.cl.layout);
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
        let calls_python = match PyFunctionPlant::of_mut(&mut cl.plant) {
            Some(model) => {
                // This object reports the functions to the collector, as its plant does.
                model.own_references(py);
                true
            }
            None => false,
        };
        let q = cl.layout.q;
        Ok(ClosedLoopCore {
            stepper: Stepper::new(cl, &clock.x0)?,
            clock,
            r: vec![0.0; q],
            spare: Vec::new(),
            scope,
            calls_python,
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

    /// One RK4 step with the command held at `r`; returns the new x (in
    /// `out` if given: a writeable C-contiguous float64 array of shape (n,)).
    #[pyo3(signature = (r, out=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        r: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let l = self.stepper.cl.layout;
        read_exact("r", r, &mut self.r, &mut self.spare)?;
        let out = out.map(|o| out_array(o, l.n)).transpose()?;
        let r = &self.r;
        let (dt, bound) = (self.clock.dt, self.clock.bound);
        let checked = self.stepper.step_checked(dt, [r, r, r], bound);
        // An exception of the plant's functions (the step was undone) is
        // raised as itself, KeyboardInterrupt and SystemExit included.
        if self.calls_python {
            if let Some(err) = self.scope.take_error(py, None, None) {
                return Err(err);
            }
        }
        self.clock.tick(checked)?;
        Ok(give(py, &self.stepper.y[l.x..l.x + l.n], out))
    }

    #[getter]
    fn x<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.part(py, |l| (l.x, l.n))
    }
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.part(py, |l| (l.u, l.m))
    }
    #[getter]
    fn x_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        self.part(py, |l| (l.xm, l.n))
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
    /// The held measurement (n) and command (q), the command v (m), and the
    /// scratch of a non-array argument.
    x: Vec<f64>,
    r: Vec<f64>,
    v: Vec<f64>,
    spare: Vec<f64>,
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
            x: vec![0.0; n],
            r: vec![0.0; q],
            v: vec![0.0; m],
            spare: Vec::new(),
        })
    }

    /// v for the measured x and command r; then one controller step. v is
    /// written into `out` if given (a writeable C-contiguous float64 array of
    /// shape (m,)) and returned.
    #[pyo3(signature = (x, r, out=None))]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        x: &Bound<'py, PyAny>,
        r: &Bound<'py, PyAny>,
        out: Option<&Bound<'py, PyAny>>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        read_exact("x", x, &mut self.x, &mut self.spare)?;
        read_exact("r", r, &mut self.r, &mut self.spare)?;
        let out = out.map(|o| out_array(o, self.v.len())).transpose()?;
        let (dt, bound) = (self.clock.dt, self.clock.bound);
        let checked = self.held.step(&self.x, &self.r, dt, bound, &mut self.v)?;
        // A divergence (the step undone) raises with `out` untouched.
        self.clock.tick(checked)?;
        Ok(give(py, &self.v, out))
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
