//! A component-level, nonlinear two-spool mixed-flow turbofan: analytic
//! TASOPT-style maps, a quasi-steady gas path solved by a warm-started damped
//! Newton inside every derivative, shaft dynamics J ω dω/dt = η_m P_turb − P_comp.
//! Its linearisation at sea-level full thrust is calibrated to the paper's (47).
//! See `docs/engine.md`.

pub mod calibration;
pub mod cycle;
pub mod fitted;
pub mod gas;
pub mod linearize;
pub mod maps;
pub mod newton;
pub mod params;
pub mod plant;
pub mod solver;
pub mod trim;

pub use gas::FlightCondition;
pub use params::{EngineParams, Health};
pub use plant::EnginePlant;
pub use trim::{scheduled_a8_ratio, trim, trim_on_schedule, TrimPoint, TrimTarget};
