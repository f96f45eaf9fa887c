//! The core's rules that Python asks about before a run (`bomac._checks`):
//! each is checked here, once, in the core's words, so a value refused by
//! Python is refused as the core would refuse it.

use super::errors::invalid;
use crate::engine::gas::{self, FlightCondition};
use crate::error::InvalidKind;
use crate::simulate::Hold;
use crate::sweep::indices::ErrorSignal;
use pyo3::prelude::*;
use pyo3::types::PyString;

/// `value` as a name of `names`, else the core's refusal of `name`.
fn choice(
    name: &str,
    value: &Bound<'_, PyAny>,
    names: &'static [&'static str],
    parse: impl Fn(&str) -> crate::Result<()>,
) -> PyResult<String> {
    let Ok(text) = value.cast::<PyString>() else {
        let got = value.get_type().name()?.to_string();
        let expected = crate::error::choices(names);
        return Err(invalid(name, InvalidKind::Type { expected, got }));
    };
    let text = text.to_str()?;
    parse(text)?;
    Ok(text.to_string())
}

/// A hold mode ("linear" or "zero"), checked as `simulate` checks it.
#[pyfunction]
pub(crate) fn check_hold(value: &Bound<'_, PyAny>) -> PyResult<String> {
    choice("hold", value, &Hold::NAMES, |s| Hold::parse(s).map(|_| ()))
}

/// A sweep's error signal ("command" or "reference"), checked as the sweep
/// checks it.
#[pyfunction]
pub(crate) fn check_error_signal(value: &Bound<'_, PyAny>) -> PyResult<String> {
    choice("error", value, &ErrorSignal::NAMES, |s| {
        ErrorSignal::parse(s).map(|_| ())
    })
}

/// Static ISA temperature (K) and pressure (Pa) at `altitude_m`, in the
/// range the engine model covers.
#[pyfunction]
pub(crate) fn isa(altitude_m: f64) -> PyResult<(f64, f64)> {
    let cond = FlightCondition::new(0.0, altitude_m)?;
    Ok(gas::isa(cond.altitude))
}

/// θₜ and δₜ (total over sea-level static temperature and pressure) at a
/// flight condition.
#[pyfunction]
pub(crate) fn total_ratios(mach: f64, altitude_m: f64) -> PyResult<(f64, f64)> {
    Ok(gas::total_ratios(FlightCondition::new(mach, altitude_m)?))
}
