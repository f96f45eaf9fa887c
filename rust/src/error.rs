//! The one error type of the core. The Python bindings map it to exception
//! classes (`InvalidInputError(ValueError)`, `SimulationDiverged(RuntimeError)`).

use thiserror::Error;

/// Everything that can go wrong in the core, reported instead of panicking.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum BomacError {
    /// An argument has the wrong shape or a value outside its domain.
    #[error("{name}: {message}")]
    InvalidArgument { name: String, message: String },
    /// The integrated state became non-finite or left the divergence bound,
    /// or the plant reached a physical limit it stops at (surge, flame-out:
    /// then the message says "stopped", with the limit named first).
    #[error("simulation {} at t = {} s (step {step}): {reason}", verb(reason), short_time(*t))]
    Diverged { step: usize, t: f64, reason: String },
    /// The caller asked the run to stop (e.g. Ctrl-C), at this step.
    #[error("interrupted at t = {} s (step {step})", short_time(*t))]
    Interrupted { step: usize, t: f64 },
}

/// Reasons a plant gives for a physical limit it stops at, not a divergence
/// (the engine's surge and flame-out messages begin with one of these).
pub const LIMIT_STOPS: [&str; 3] = ["fan surge:", "HPC surge:", "lean flame-out:"];

/// "stopped" for a physical limit, "diverged" otherwise.
fn verb(reason: &str) -> &'static str {
    if LIMIT_STOPS.iter().any(|p| reason.starts_with(p)) {
        "stopped"
    } else {
        "diverged"
    }
}

/// A time for a message: as is when short, in exponent form when huge (a
/// divergence at dt = 1e300 would otherwise print 300 digits).
pub(crate) fn short_time(t: f64) -> String {
    if t.abs() < 1e9 {
        // Nine decimals: a time on a step grid (k·dt) prints as the grid
        // point, not with the last bit of its rounding (20.336, not
        // 20.336000000000002).
        let s = format!("{t:.9}");
        s.trim_end_matches('0').trim_end_matches('.').to_string()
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
