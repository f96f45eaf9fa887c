//! bomac: bi-objective optimal modification adaptive control (BOMAL) of plants
//! with slow actuators.
//!
//! The numerical core knows nothing of Python: [`plant`], [`controller`],
//! [`closed_loop`], [`rk4`] and [`simulate`] are tested with `cargo test`
//! alone. The `python` feature adds the `bomac._core` extension module.

// The numerical kernels index several slices in lockstep (A[i][j], x[j], y[i]);
// iterator zips would hide the linear algebra they implement.
#![allow(clippy::needless_range_loop)]

pub mod closed_loop;
pub mod controller;
pub mod denormals;
pub mod dims;
pub mod engine;
pub mod error;
pub mod lanes;
pub mod linalg;
pub mod matrix;
pub mod plant;
pub mod realtime;
pub mod rk4;
pub mod rng;
pub mod simulate;
pub mod sweep;
pub mod synthetic;
pub mod turbofan;

#[cfg(feature = "python")]
mod python;

pub use error::{BomacError, Result};
