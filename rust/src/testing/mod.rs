//! Fixtures for the core's integration tests and benchmarks, behind the
//! `testing` feature (off in the wheel): the paper's turbofan case with its
//! design re-derived in Rust ([`turbofan`]) and a loop of any size
//! ([`synthetic`]). They are not part of the product: the case a user runs
//! is built by the Python layer (`bomac.presets`, docs/development.md).

pub mod synthetic;
pub mod turbofan;
