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
    #[error("simulation diverged at t = {t} s (step {step}): {reason}")]
    Diverged { step: usize, t: f64, reason: String },
    /// The caller asked the run to stop (e.g. Ctrl-C), at this step.
    #[error("interrupted at t = {t} s (step {step})")]
    Interrupted { step: usize, t: f64 },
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
