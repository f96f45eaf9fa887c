//! The one error type of the core. The Python bindings map it to exception
//! classes (`InvalidInputError(ValueError)`, `SimulationDiverged(RuntimeError)`).

use thiserror::Error;

/// Everything that can go wrong in the core, reported instead of panicking.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BomacError {
    /// An argument has the wrong shape or a value outside its domain.
    #[error("{name}: {message}")]
    InvalidArgument { name: String, message: String },
    /// The integrated state became non-finite or left the divergence bound.
    #[error("simulation diverged at t = {} s (step {step}): {reason}", short(*t))]
    Diverged { step: usize, t: f64, reason: String },
    /// The caller asked the run to stop (e.g. Ctrl-C), at this step.
    #[error("interrupted at t = {} s (step {step})", short(*t))]
    Interrupted { step: usize, t: f64 },
}

/// A time for a message: as is when short, in exponent form when huge (a
/// divergence at dt = 1e300 would otherwise print 300 digits).
fn short(t: f64) -> String {
    if t.abs() < 1e9 {
        format!("{t}")
    } else {
        format!("{t:e}")
    }
}

impl BomacError {
    /// Shorthand for an [`BomacError::InvalidArgument`] naming `name`.
    pub fn invalid(name: &str, message: impl Into<String>) -> Self {
        BomacError::InvalidArgument {
            name: name.to_string(),
            message: message.into(),
        }
    }
}

pub type Result<T> = std::result::Result<T, BomacError>;
