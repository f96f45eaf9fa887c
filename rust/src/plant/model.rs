//! The plant interface the closed loop is generic over.
//!
//! A plant is ẋ = f(t, x, u) with tracked outputs y = h(x, u) and optional
//! monitored outputs z (limits a user watches but the controller does not
//! track, e.g. an engine's turbine temperature). It sees the actuator output
//! u after the slow actuator (2) and its limits; the actuator, sensor noise and
//! input disturbance are the same for every plant and live in
//! [`crate::plant::Plant`].
//!
//! All signals are in the controller's normalised units (deviations from
//! trim, divided by the design values); a physical model converts at its
//! boundary.

/// ẋ = f(t, x, u), y = h(x, u), z = monitored(x, u).
///
/// Implementations keep their scratch space (and any warm start of an inner
/// solver) inside `self`, so no call allocates. A model that cannot be
/// evaluated at (x, u) (an inner solver failed, a physical limit was crossed)
/// writes NaN into `dx` and keeps the reason for [`PlantModel::take_failure`]:
/// the run loop then stops at that step with the reason and the time, and
/// keeps the samples before it.
pub trait PlantModel: Send {
    /// (n, m, q): states, inputs, tracked outputs.
    fn sizes(&self) -> (usize, usize, usize);
    /// Number of states n.
    fn n(&self) -> usize {
        self.sizes().0
    }
    /// Number of inputs m.
    fn m(&self) -> usize {
        self.sizes().1
    }
    /// Number of tracked outputs q.
    fn q(&self) -> usize {
        self.sizes().2
    }
    /// Writes f(t, x, u) into `dx` (n values).
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]);
    /// Writes the tracked outputs h(x, u) into `y` (q values).
    fn outputs(&mut self, x: &[f64], u: &[f64], y: &mut [f64]);
    /// Number of monitored outputs (0 by default).
    fn n_monitored(&self) -> usize {
        0
    }
    /// Writes the monitored outputs at (x, u) into `z` (`n_monitored` values).
    fn monitored(&mut self, _x: &[f64], _u: &[f64], _z: &mut [f64]) {}
    /// The reason the last evaluation failed, if one did; cleared by the call.
    fn take_failure(&mut self) -> Option<String> {
        None
    }
    /// The model as a [`LinearPlant`], if it is one: sweeps integrate those
    /// several cases at a time (`crate::sweep::lanes`).
    fn as_linear(&self) -> Option<&super::LinearPlant> {
        None
    }
}
