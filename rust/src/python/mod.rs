//! `bomac._core`: thin pyo3 wrappers. Arrays are converted once on the way
//! in (to nalgebra / flat vectors) and handed back as new numpy arrays; long
//! runs release the GIL. The numerics live in the pure-Rust modules.

mod actuator;
mod checks;
mod convert;
mod engine;
mod errors;
mod function_plant;
mod gil;
mod plant;
mod realtime;
mod run;
mod sweep;

use crate::closed_loop::{ClosedLoop, Stepper};
use crate::controller::ReferenceModel;
use crate::controller::{AdaptiveKind, AdaptiveLaw, AdaptiveParams, AnyLaw, StateSpaceLaw};
use crate::error::InvalidKind;
use crate::plant::AnyPlant;
use crate::simulate::{simulate as run_simulation, Hold, Recording, RunOptions};
use convert::{mat, vec1};
use errors::{diverged_info, SimulationDiverged};
use numpy::{PyArray1, PyArrayMethods, PyReadonlyArray1, PyReadonlyArray2};
pub(crate) use plant::PlantCore;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// Runs `f` without the GIL: the one place long work leaves Python (and
/// does not come back into an interpreter that is shutting down, see
/// [`gil::detached`]).
pub(crate) fn detached<T: Send, F: Send + FnOnce() -> T>(py: Python<'_>, f: F) -> T {
    gil::detached(py, f)
}

/// A controller with its reference model.
#[pyclass(module = "bomac._core", name = "LawCore", frozen)]
#[derive(Clone)]
pub struct LawCore {
    pub(crate) law: AnyLaw,
    pub(crate) reference: ReferenceModel,
}

impl LawCore {
    /// The closed loop of `plant` and this law for one case of a run, whose
    /// Python callbacks (if any) keep their exceptions in `slot`.
    pub(crate) fn closed_loop(
        &self,
        plant: &PlantCore,
        slot: run::CaseSlot,
    ) -> crate::Result<ClosedLoop<AnyLaw, AnyPlant>> {
        ClosedLoop::new(
            plant.for_run(slot),
            self.reference.clone(),
            self.law.clone(),
        )
    }
}

/// A run's options with its interrupt check: every step when Python is
/// called at every step, else every [`crate::simulate::INTERRUPT_POLL_STEPS`].
pub(crate) fn run_options(
    dt: f64,
    hold: Hold,
    divergence_bound: f64,
    scope: &std::sync::Arc<run::RunScope>,
    calls_python: bool,
) -> RunOptions {
    let mut opts = RunOptions::new(dt, hold);
    opts.divergence_bound = divergence_bound;
    opts.interrupt = Some(scope.interrupt());
    if calls_python {
        opts.poll_every = 1;
    }
    opts
}

fn parse_kind(kind: &str) -> PyResult<AdaptiveKind> {
    match kind {
        "bomac" => Ok(AdaptiveKind::Bomac),
        "ocm" => Ok(AdaptiveKind::Ocm),
        "mrac" => Ok(AdaptiveKind::Mrac),
        other => Err(errors::invalid(
            "kind",
            InvalidKind::Choice {
                allowed: &["bomac", "ocm", "mrac"],
                got: other.to_string(),
            },
        )),
    }
}

#[pymethods]
impl LawCore {
    /// An adaptive law (BOMAC, OCM, MRAC) on the model (a_c, b_c, eps_c).
    /// Keyword-only after `kind`: swapping two matrices must not pass silently.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (kind, *, am, bm, a_c, b_c, eps_c, k_x, k_r, p, u, gamma_x, gamma_r,
                        gamma_omega, gamma_lambda, gamma, kappa, lambda_hat0, theta_max=None,
                        lambda_bounds=None))]
    fn adaptive(
        kind: &str,
        am: PyReadonlyArray2<'_, f64>,
        bm: PyReadonlyArray2<'_, f64>,
        a_c: PyReadonlyArray2<'_, f64>,
        b_c: PyReadonlyArray2<'_, f64>,
        eps_c: f64,
        k_x: PyReadonlyArray2<'_, f64>,
        k_r: PyReadonlyArray2<'_, f64>,
        p: PyReadonlyArray2<'_, f64>,
        u: PyReadonlyArray2<'_, f64>,
        gamma_x: PyReadonlyArray2<'_, f64>,
        gamma_r: PyReadonlyArray2<'_, f64>,
        gamma_omega: PyReadonlyArray2<'_, f64>,
        gamma_lambda: PyReadonlyArray2<'_, f64>,
        gamma: f64,
        kappa: f64,
        lambda_hat0: PyReadonlyArray2<'_, f64>,
        theta_max: Option<f64>,
        lambda_bounds: Option<Vec<f64>>,
    ) -> PyResult<Self> {
        let lambda_bounds = match lambda_bounds.as_deref() {
            None => None,
            Some(&[lo, hi]) => Some((lo, hi)),
            Some(other) => {
                return Err(errors::invalid(
                    "lambda_bounds",
                    InvalidKind::Length {
                        expected: 2,
                        got: other.len(),
                        each: None,
                    },
                ))
            }
        };
        let params = AdaptiveParams {
            kind: parse_kind(kind)?,
            am: mat(&am),
            a_c: mat(&a_c),
            b_c: mat(&b_c),
            eps_c,
            k_x: mat(&k_x),
            k_r: mat(&k_r),
            p: mat(&p),
            u: mat(&u),
            gamma_x: mat(&gamma_x),
            gamma_r: mat(&gamma_r),
            gamma_omega: mat(&gamma_omega),
            gamma_lambda: mat(&gamma_lambda),
            gamma,
            kappa,
            lambda_hat0: mat(&lambda_hat0),
            theta_max,
            lambda_bounds,
        };
        let law = AdaptiveLaw::new(&params)?;
        let reference = ReferenceModel::new(&params.am, &mat(&bm))?;
        Ok(LawCore {
            law: AnyLaw::Adaptive(law),
            reference,
        })
    }

    /// An LTI controller with input [r; x] and output v.
    #[staticmethod]
    #[pyo3(signature = (a_c, b_c, c_c, d_c, am, bm))]
    fn state_space(
        a_c: PyReadonlyArray2<'_, f64>,
        b_c: PyReadonlyArray2<'_, f64>,
        c_c: PyReadonlyArray2<'_, f64>,
        d_c: PyReadonlyArray2<'_, f64>,
        am: PyReadonlyArray2<'_, f64>,
        bm: PyReadonlyArray2<'_, f64>,
    ) -> PyResult<Self> {
        let reference = ReferenceModel::new(&mat(&am), &mat(&bm))?;
        let law = StateSpaceLaw::new(
            &mat(&a_c),
            &mat(&b_c),
            &mat(&c_c),
            &mat(&d_c),
            reference.n,
            reference.q,
        )?;
        Ok(LawCore {
            law: AnyLaw::StateSpace(law),
            reference,
        })
    }

    /// (n, m, q).
    #[getter]
    fn sizes(&self) -> (usize, usize, usize) {
        use crate::controller::ControlLaw;
        self.law.sizes()
    }

    /// The same adaptive law with γ and/or κ changed (None keeps the value),
    /// as `adaptive` would build it, for the cases of a γ × κ sweep.
    #[pyo3(signature = (*, gamma=None, kappa=None))]
    fn with_scalars(&self, gamma: Option<f64>, kappa: Option<f64>) -> PyResult<LawCore> {
        let AnyLaw::Adaptive(law) = &self.law else {
            // Custom: the one setter that exists for one kind of law only.
            return Err(errors::invalid(
                "controller",
                InvalidKind::custom("only an adaptive law has gamma and kappa"),
            ));
        };
        Ok(LawCore {
            law: AnyLaw::Adaptive(law.with_scalars(gamma, kappa)?),
            reference: self.reference.clone(),
        })
    }
}

/// Numpy arrays of a recording, time first, as a dict of the names of the public API.
/// The arrays `recording_dict` hands to Python, in its order; Python's
/// `SimulationResult` adds `r` and takes its field list from this one.
pub const RECORDED_FIELDS: [&str; 19] = [
    "t",
    "x",
    "u",
    "v",
    "x_m",
    "x_hat",
    "e",
    "e_P",
    "dK_x",
    "dK_r",
    "Omega_P",
    "Lambda_hat",
    "y",
    "y_m",
    "z",
    "u_at_limit",
    "u_rate_limited",
    "v_applied",
    "limiter",
];

fn recording_dict<'py>(py: Python<'py>, rec: Recording) -> PyResult<Bound<'py, PyDict>> {
    let (n, m, q, len) = (rec.n, rec.m, rec.q, rec.len);
    let out = PyDict::new(py);
    let put = |name: &str, mut data: Vec<f64>, shape: &[usize]| -> PyResult<()> {
        let width: usize = shape.iter().product();
        data.truncate(len * width);
        // A diverged run's buffers were sized for the whole run: keep only what
        // was recorded (a no-op for a finished run).
        data.shrink_to_fit();
        let arr = PyArray1::from_vec(py, data);
        let mut dims = vec![len];
        dims.extend_from_slice(shape);
        out.set_item(name, arr.reshape(dims)?)
    };
    put("t", rec.t, &[])?;
    put("x", rec.x, &[n])?;
    put("u", rec.u, &[m])?;
    put("v", rec.v, &[m])?;
    put("x_m", rec.x_m, &[n])?;
    put("x_hat", rec.x_hat, &[n])?;
    put("e", rec.e, &[n])?;
    put("e_P", rec.e_p, &[n])?;
    put("dK_x", rec.dk_x, &[m, n])?;
    put("dK_r", rec.dk_r, &[m, q])?;
    put("Omega_P", rec.omega_p, &[n, m])?;
    put("Lambda_hat", rec.lambda_hat, &[m, m])?;
    put("y", rec.y, &[rec.ny])?;
    put("y_m", rec.y_m, &[rec.ny])?;
    put("z", rec.z, &[rec.nz])?;
    for (name, mut flags) in [
        ("u_at_limit", rec.u_at_limit),
        ("u_rate_limited", rec.u_rate_limited),
    ] {
        flags.truncate(len * m);
        flags.shrink_to_fit();
        out.set_item(name, PyArray1::from_vec(py, flags).reshape([len, m])?)?;
    }
    put("v_applied", rec.v_applied, &[m])?;
    let mut owners = rec.limiter;
    owners.truncate(len * m);
    owners.shrink_to_fit();
    out.set_item("limiter", PyArray1::from_vec(py, owners).reshape([len, m])?)?;
    debug_assert_eq!(out.len(), RECORDED_FIELDS.len());
    Ok(out)
}

/// The arrays of a run and its divergence (step, t, message), if any.
type Simulated<'py> = (Bound<'py, PyDict>, Option<(usize, f64, String)>);

/// Whole run. Returns (arrays, divergence) where divergence is None or
/// (step, t, message); a diverged run still returns what was computed. An
/// exception of the plant's Python functions, a signal's, or `Cancelled`
/// (one of `cancel` was cancelled) is raised instead.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (plant, law, r, x0, dt, hold="linear", record_every=1, divergence_bound=crate::simulate::DEFAULT_DIVERGENCE_BOUND,
                    d=None, cancel=None))]
fn simulate<'py>(
    py: Python<'py>,
    plant: &PlantCore,
    law: &LawCore,
    r: PyReadonlyArray2<'py, f64>,
    x0: PyReadonlyArray1<'py, f64>,
    dt: f64,
    hold: &str,
    record_every: usize,
    divergence_bound: f64,
    d: Option<PyReadonlyArray2<'py, f64>>,
    cancel: Option<Vec<PyRef<'py, run::CancelToken>>>,
) -> PyResult<Simulated<'py>> {
    let hold = Hold::parse(hold)?;
    let scope = run::RunScope::new(
        1,
        cancel.as_deref().unwrap_or(&[]),
        errors::is_main_thread(),
    );
    let cl = law.closed_loop(plant, scope.slot(0))?;
    let q = cl.layout.q;
    let r_arr = r.as_array();
    if r_arr.ncols() != q {
        return Err(errors::invalid(
            "r",
            InvalidKind::Columns {
                expected: q,
                got: r_arr.ncols(),
                each: "command",
            },
        ));
    }
    let r_flat: Vec<f64> = r_arr.iter().copied().collect();
    if let Some(d) = &d {
        let m = cl.layout.m;
        let (rows, cols) = d.as_array().dim();
        if cols != m || rows != r_arr.nrows() {
            return Err(errors::invalid(
                "d",
                InvalidKind::Shape {
                    expected: (r_arr.nrows(), m),
                    got: (rows, cols),
                    note: Some("as many samples as r, one column per actuator"),
                },
            ));
        }
    }
    let d_flat: Option<Vec<f64>> = d.map(|d| d.as_array().iter().copied().collect());
    let x0 = vec1(&x0);
    let opts = run_options(dt, hold, divergence_bound, &scope, plant.calls_python());
    scope.check_start(py)?;
    let outcome = detached(py, move || -> crate::Result<_> {
        let mut stepper = Stepper::new(cl, &x0)?;
        run_simulation(
            &mut stepper,
            &x0,
            &r_flat,
            d_flat.as_deref(),
            &opts,
            record_every,
        )
    });
    let stopped = match &outcome {
        Err(crate::BomacError::Interrupted { step, t }) => Some((*step, *t)),
        _ => None,
    };
    // A callback's exception takes precedence over the divergence it caused.
    if let Some(err) = scope.take_error(py, None, stopped) {
        return Err(err);
    }
    let outcome = outcome?;
    let info = outcome.diverged.as_ref().and_then(diverged_info);
    Ok((recording_dict(py, outcome.recording)?, info))
}

#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    errors::note_main_thread(py)?;
    m.add("InvalidInputError", errors::invalid_input_type(py)?)?;
    m.add("SimulationDiverged", py.get_type::<SimulationDiverged>())?;
    m.add("Cancelled", py.get_type::<errors::Cancelled>())?;
    m.add_class::<run::CancelToken>()?;
    gil::register(m)?;
    m.add_class::<actuator::ActuatorCore>()?;
    m.add_class::<PlantCore>()?;
    m.add_class::<LawCore>()?;
    m.add_class::<realtime::ClosedLoopCore>()?;
    m.add_class::<realtime::RealTimeCore>()?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::simd_kernel, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::lane_width, m)?)?;
    m.add_function(wrap_pyfunction!(engine::engine_trim, m)?)?;
    m.add_function(wrap_pyfunction!(engine::engine_linearize, m)?)?;
    m.add_function(wrap_pyfunction!(engine::engine_derivative, m)?)?;
    m.add_function(wrap_pyfunction!(engine::engine_a8_schedule, m)?)?;
    m.add_function(wrap_pyfunction!(checks::check_hold, m)?)?;
    m.add_function(wrap_pyfunction!(checks::check_error_signal, m)?)?;
    m.add_function(wrap_pyfunction!(checks::isa, m)?)?;
    m.add_function(wrap_pyfunction!(checks::total_ratios, m)?)?;
    m.add(
        "HOLDS",
        pyo3::types::PyTuple::new(py, crate::simulate::Hold::NAMES)?,
    )?;
    m.add(
        "ERROR_SIGNALS",
        pyo3::types::PyTuple::new(py, crate::sweep::indices::ErrorSignal::NAMES)?,
    )?;
    m.add("MAX_LANE_WIDTH", crate::sweep::lanes::WIDE)?;
    m.add("HOLD_TOL", crate::sweep::indices::DEFAULT_HOLD_TOL)?;
    m.add(
        "STEADY_WINDOW_S",
        crate::sweep::indices::DEFAULT_STEADY_WINDOW,
    )?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add(
        "DEFAULT_DIVERGENCE_BOUND",
        crate::simulate::DEFAULT_DIVERGENCE_BOUND,
    )?;
    m.add("MAX_THREADS", crate::sweep::MAX_THREADS)?;
    m.add(
        "INDEX_NAMES",
        pyo3::types::PyTuple::new(py, crate::sweep::INDEX_NAMES)?,
    )?;
    m.add(
        "RECORDED_FIELDS",
        pyo3::types::PyTuple::new(py, RECORDED_FIELDS)?,
    )?;
    Ok(())
}
