//! `PlantCore`: the true plant (any dynamics) behind the slow actuator, as
//! built by `bomac.Plant`, `bomac.FunctionPlant` and the engine presets.

use super::actuator::ActuatorCore;
use super::convert::mat;
use super::errors::invalid;
use super::function_plant::PyFunctionPlant;
use super::run::CaseSlot;
use crate::error::InvalidKind;
use crate::plant::{AnyPlant, LinearPlant, Plant, Protection, Regulator, Schedule, Side};

/// A regulator as Python passes it: (name, input, output, limit, is_max, gain, side).
type RegulatorSpec = (String, usize, usize, f64, bool, f64, String);
/// A schedule as Python passes it: (name, input, x_output, p_output,
/// table_x, table_y, trim, scale, side).
type ScheduleSpec = (
    String,
    usize,
    usize,
    Option<usize>,
    Vec<f64>,
    Vec<f64>,
    f64,
    f64,
    String,
);

/// "upper" or "lower".
fn side_of(name: &str, side: &str) -> PyResult<Side> {
    match side {
        "upper" => Ok(Side::Upper),
        "lower" => Ok(Side::Lower),
        other => Err(invalid(
            "protection",
            InvalidKind::Choice {
                allowed: &["upper", "lower"],
                got: other.to_string(),
            }
            .at("side")
            .at(name),
        )),
    }
}
use numpy::PyReadonlyArray2;
use pyo3::prelude::*;
use pyo3::{PyTraverseError, PyVisit};

/// The true plant and its actuator (an `ActuatorCore`, checked when it was
/// built; checked against the dynamics here, so no input can reach a panic). Not `Clone`: a copy
/// that becomes another Python object must own its references to a callback
/// plant's functions (see `with_protection`).
#[pyclass(module = "bomac._core", name = "PlantCore", frozen)]
pub struct PlantCore {
    /// Never run itself: each run takes a copy ([`PlantCore::for_run`]).
    pub(crate) inner: Plant<AnyPlant>,
}

impl PlantCore {
    /// A copy of the plant for one case of one run: a Python callback plant
    /// keeps its functions' exceptions in `slot`, which the run owns.
    pub(crate) fn for_run(&self, slot: CaseSlot) -> Plant<AnyPlant> {
        let mut plant = self.inner.clone();
        if let Some(model) = PyFunctionPlant::of_mut(&mut plant) {
            model.set_run(slot);
        }
        plant
    }

    /// Whether a run of this plant calls Python at every step.
    pub(crate) fn calls_python(&self) -> bool {
        PyFunctionPlant::of(&self.inner).is_some()
    }
}

#[pymethods]
impl PlantCore {
    /// The linear plant (1) behind `actuator`; `c` (q×n) the output matrix
    /// (None: y = x).
    #[new]
    #[pyo3(signature = (a, b, actuator, omega=None, lambda_=None, c=None))]
    fn new(
        a: PyReadonlyArray2<'_, f64>,
        b: PyReadonlyArray2<'_, f64>,
        actuator: &ActuatorCore,
        omega: Option<PyReadonlyArray2<'_, f64>>,
        lambda_: Option<PyReadonlyArray2<'_, f64>>,
        c: Option<PyReadonlyArray2<'_, f64>>,
    ) -> PyResult<Self> {
        let (omega, lambda, c) = (
            omega.as_ref().map(mat),
            lambda_.as_ref().map(mat),
            c.as_ref().map(mat),
        );
        let dynamics = LinearPlant::new(
            &mat(&a),
            &mat(&b),
            omega.as_ref(),
            lambda.as_ref(),
            c.as_ref(),
        )?;
        Ok(PlantCore {
            inner: Plant::with_dynamics(AnyPlant::Linear(dynamics), &actuator.params)?,
        })
    }

    /// A plant ẋ = f(t, x, u) with outputs y = h(x, u) (None: y = x) given
    /// as Python callables of NumPy arrays, behind `actuator`.
    #[staticmethod]
    #[pyo3(signature = (f, h, n, m, q, actuator))]
    fn function(
        f: Py<PyAny>,
        h: Option<Py<PyAny>>,
        n: usize,
        m: usize,
        q: usize,
        actuator: &ActuatorCore,
    ) -> PyResult<Self> {
        let model = PyFunctionPlant::new(f, h, n, m, q)?;
        Ok(PlantCore {
            inner: Plant::with_dynamics(AnyPlant::Model(Box::new(model)), &actuator.params)?,
        })
    }

    /// The nonlinear turbofan at (mach, altitude_m) with engine health
    /// factors, about its trim at fan speed `n_f` rpm (or fuel flow `w_f`)
    /// with A₈ = `a8`·A₈d: x, u are the paper's normalised deviations from
    /// that trim, behind `actuator`.
    #[staticmethod]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (mach, altitude_m, health, n_f, w_f, a8, actuator, flag_limits=false))]
    fn engine(
        mach: f64,
        altitude_m: f64,
        health: (f64, f64, f64, f64),
        n_f: Option<f64>,
        w_f: Option<f64>,
        a8: f64,
        actuator: &ActuatorCore,
        flag_limits: bool,
    ) -> PyResult<Self> {
        let (engine, point) = super::engine::trimmed(mach, altitude_m, health, n_f, w_f, a8)?;
        let mut model = super::engine::plant(engine, point);
        model.flag_limits = flag_limits;
        if !flag_limits {
            // A trim past surge or flame-out is not a point a run can start
            // from: refuse it here, with the engine's own reason.
            use crate::plant::PlantModel;
            let mut z = [0.0; crate::engine::plant::N_MONITORED];
            model.monitored(&[0.0, 0.0], &[0.0, 0.0], &mut z);
            if let Some(why) = model.take_failure() {
                return Err(invalid(
                    "A_8",
                    InvalidKind::Infeasible {
                        what: format!("the engine cannot hold its trim at A8 = {a8}·A8d here"),
                        why: Some(why),
                    },
                ));
            }
        }
        Ok(PlantCore {
            inner: Plant::with_dynamics(AnyPlant::Model(Box::new(model)), &actuator.params)?,
        })
    }

    /// The same plant with limit protection between controller and actuator
    /// (None: without). `regulators`: (name, input, output, limit, is_max,
    /// gain, side); `schedules`: (name, input, x_output, p_output, table_x,
    /// table_y, trim, scale, side); side "upper" or "lower".
    #[pyo3(signature = (regulators, schedules, hedge))]
    fn with_protection(
        &self,
        py: Python<'_>,
        regulators: Vec<RegulatorSpec>,
        schedules: Vec<ScheduleSpec>,
        hedge: bool,
    ) -> PyResult<Self> {
        let regs = regulators
            .into_iter()
            .map(|(name, input, output, limit, is_max, gain, side)| {
                Ok(Regulator {
                    side: side_of(&name, &side)?,
                    name,
                    input,
                    output,
                    limit,
                    is_max,
                    gain,
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        let scheds = schedules
            .into_iter()
            .map(
                |(name, input, x_output, p_output, table_x, table_y, trim, scale, side)| {
                    Ok(Schedule {
                        side: side_of(&name, &side)?,
                        name,
                        input,
                        x_output,
                        p_output,
                        table_x,
                        table_y,
                        trim,
                        scale,
                    })
                },
            )
            .collect::<PyResult<Vec<_>>>()?;
        use crate::plant::PlantModel;
        let (m, nz) = (self.inner.m, self.inner.dynamics.n_monitored());
        let protection = Protection::new(regs, scheds, hedge, m, nz)?;
        let mut out = PlantCore {
            inner: self.inner.clone(),
        };
        if let Some(model) = PyFunctionPlant::of_mut(&mut out.inner) {
            model.own_references(py);
        }
        out.inner.set_protection(Some(protection))?;
        Ok(out)
    }

    fn __traverse__(&self, visit: PyVisit<'_>) -> Result<(), PyTraverseError> {
        match PyFunctionPlant::of(&self.inner) {
            Some(model) => model.traverse(&visit),
            None => Ok(()),
        }
    }

    fn __clear__(&self) {
        if let Some(model) = PyFunctionPlant::of(&self.inner) {
            model.clear();
        }
    }

    /// Names of the limiters, in the order of the recorded `limiter` index.
    #[getter]
    fn limiter_names(&self) -> Vec<String> {
        self.inner.protection().map_or_else(Vec::new, |p| p.names())
    }

    /// (n, m, q, monitored): states, inputs, tracked outputs, monitored outputs.
    #[getter]
    fn sizes(&self) -> (usize, usize, usize, usize) {
        use crate::plant::PlantModel;
        let d = &self.inner.dynamics;
        (d.n(), d.m(), d.q(), d.n_monitored())
    }
}
