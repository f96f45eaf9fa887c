//! bomac: bi-objective optimal modification adaptive control (BOMAL) of plants
//! with slow actuators.
//!
//! The numerical core knows nothing of Python: [`plant`], [`controller`],
//! [`closed_loop`], [`rk4`] and [`simulate`] are tested with `cargo test
//! --features testing` alone. The `python` feature adds the `bomac._core`
//! extension module; the `testing` feature adds the module `testing`, the
//! fixtures of the integration tests and benchmarks (not in the wheel).

// The numerical kernels index several slices in lockstep (A[i][j], x[j], y[i]);
// iterator zips would hide the linear algebra they implement.
#![allow(clippy::needless_range_loop)]

pub mod closed_loop;
pub mod controller;
pub mod denormals;
pub mod dims;
pub mod engine;
pub mod error;
pub mod linalg;
pub mod matrix;
pub mod plant;
pub mod realtime;
pub mod rk4;
pub mod rng;
pub mod simulate;
pub mod sweep;
#[cfg(feature = "testing")]
pub mod testing;

#[cfg(feature = "python")]
mod python;

/// The actuator options' parse (`python/actuator.rs`, its plain-Rust half)
/// on its own, so its unit tests run under `cargo test` without Python.
#[cfg(all(test, not(feature = "python")))]
#[path = "python/actuator.rs"]
mod actuator_parse;

pub use error::{BomacError, InvalidKind, Result};
