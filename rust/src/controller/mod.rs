//! The controller interface the integrator is generic over, and its
//! implementations: the adaptive family (BOMAL, OCM, MRAC) in [`adaptive`]
//! and LTI state-space controllers (which include the fixed gain K_x, K_r) in
//! [`state_space`]; [`AnyLaw`] holds either. The reference model the laws
//! track ([`ReferenceModel`]) is here too.

mod adaptive;
mod reference;
mod state_space;

pub(crate) use adaptive::{layout, Parts, ON_BOUND};
pub use adaptive::{AdaptiveKind, AdaptiveLaw, AdaptiveParams};
pub use reference::ReferenceModel;
pub use state_space::StateSpaceLaw;

use crate::dims::Dims;

/// Read-only view of the adaptive parameters inside a controller state.
pub struct AdaptiveView<'a> {
    pub x_hat: &'a [f64],
    pub dk_x: &'a [f64],
    pub dk_r: &'a [f64],
    pub omega_p: &'a [f64],
    pub lambda_hat: &'a [f64],
}

/// What a law's derivative reads besides its own state: the measured plant
/// state x, the reference model's xₘ, the command r and the command v the
/// law adapts on.
#[derive(Clone, Copy, Debug)]
pub struct LawSignals<'a> {
    pub x: &'a [f64],
    pub xm: &'a [f64],
    pub r: &'a [f64],
    pub v: &'a [f64],
}

/// A controller: v = control(x, r, c), ċ = derivative(x, xₘ, r, v, c).
///
/// `c` is the controller's own state, integrated by RK4 with the rest of the
/// closed loop. Implementations keep their scratch buffers inside `self`, so
/// neither call allocates.
pub trait ControlLaw: Send {
    /// (n, m, q): states, actuator inputs, commands.
    fn sizes(&self) -> (usize, usize, usize);
    /// Length of the controller state.
    fn n_states(&self) -> usize;
    /// Initial controller state for plant initial state x0.
    fn init_states(&self, x0: &[f64], c: &mut [f64]);
    /// The actuator command v.
    fn control<D: Dims>(&self, d: D, x: &[f64], r: &[f64], c: &[f64], v: &mut [f64]);
    /// The controller-state derivative.
    fn derivative<D: Dims>(&mut self, d: D, s: LawSignals<'_>, c: &[f64], dc: &mut [f64]);
    /// Pseudo-control hedging: subtracts from the reference model's ẋₘ the
    /// law's own estimate of the effect of `dv`, the part of the command the
    /// limits took (docs/theory.md, "Limit protection"). Laws without a
    /// model of the input effect leave ẋₘ alone.
    fn hedge<D: Dims>(&self, _d: D, _c: &[f64], _dv: &[f64], _dxm: &mut [f64]) {}
    /// After every integration step: puts the controller state `c` back
    /// inside the bounds the law guarantees at every sample (an adaptive
    /// law's θ_max ball and Λ̂ bounds, docs/theory.md, "Projection bound
    /// θ_max"). A state inside them is left untouched; laws without bounds
    /// do nothing.
    fn bound_states(&self, _c: &mut [f64]) {}
    /// The adaptive parameters, for controllers that have them.
    fn adaptive_view<'a>(&self, c: &'a [f64]) -> Option<AdaptiveView<'a>>;
    /// The law as an [`AdaptiveLaw`], if it is one: sweeps integrate those
    /// several cases at a time (`crate::sweep::lanes`).
    fn as_adaptive(&self) -> Option<&AdaptiveLaw> {
        None
    }
}

/// Any controller, so one closed-loop type serves them all.
// One per closed loop: boxing the large variant would only add an indirection
// to every derivative evaluation.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug)]
pub enum AnyLaw {
    Adaptive(AdaptiveLaw),
    StateSpace(StateSpaceLaw),
}

/// `AnyLaw`'s trait methods, each forwarded to the variant's.
macro_rules! forward {
    ($self:ident, $l:ident => $call:expr) => {
        match $self {
            AnyLaw::Adaptive($l) => $call,
            AnyLaw::StateSpace($l) => $call,
        }
    };
}

impl ControlLaw for AnyLaw {
    fn sizes(&self) -> (usize, usize, usize) {
        forward!(self, l => l.sizes())
    }
    fn n_states(&self) -> usize {
        forward!(self, l => l.n_states())
    }
    fn init_states(&self, x0: &[f64], c: &mut [f64]) {
        forward!(self, l => l.init_states(x0, c))
    }
    #[inline(always)]
    fn control<D: Dims>(&self, d: D, x: &[f64], r: &[f64], c: &[f64], v: &mut [f64]) {
        forward!(self, l => l.control(d, x, r, c, v))
    }
    #[inline(always)]
    fn derivative<D: Dims>(&mut self, d: D, s: LawSignals<'_>, c: &[f64], dc: &mut [f64]) {
        forward!(self, l => l.derivative(d, s, c, dc))
    }
    #[inline(always)]
    fn hedge<D: Dims>(&self, d: D, c: &[f64], dv: &[f64], dxm: &mut [f64]) {
        forward!(self, l => l.hedge(d, c, dv, dxm))
    }
    #[inline(always)]
    fn bound_states(&self, c: &mut [f64]) {
        forward!(self, l => l.bound_states(c))
    }
    fn adaptive_view<'a>(&self, c: &'a [f64]) -> Option<AdaptiveView<'a>> {
        forward!(self, l => l.adaptive_view(c))
    }
    fn as_adaptive(&self) -> Option<&AdaptiveLaw> {
        forward!(self, l => l.as_adaptive())
    }
}
