//! One concrete plant type for the bindings: the linear plant inline (its
//! step is a few multiply-adds, so it must not pay for a virtual call) and
//! any other model boxed.

use super::linear::LinearPlant;
use super::model::PlantModel;

/// A [`PlantModel`] that can be cloned behind a box and shared by sweep
/// threads.
pub trait SharedModel: PlantModel + Sync {
    fn clone_box(&self) -> Box<dyn SharedModel>;
    /// The model as its own type, for code that knows it (the bindings reach
    /// a Python callback plant's functions and per-run error slot this way).
    fn as_any(&self) -> &dyn std::any::Any;
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any;
}

impl<T: PlantModel + Sync + Clone + 'static> SharedModel for T {
    fn clone_box(&self) -> Box<dyn SharedModel> {
        Box::new(self.clone())
    }
    fn as_any(&self) -> &dyn std::any::Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn std::any::Any {
        self
    }
}

/// The linear plant, or any other model.
pub enum AnyPlant {
    Linear(LinearPlant),
    Model(Box<dyn SharedModel>),
}

impl Clone for AnyPlant {
    fn clone(&self) -> Self {
        match self {
            AnyPlant::Linear(p) => AnyPlant::Linear(p.clone()),
            AnyPlant::Model(p) => AnyPlant::Model(p.clone_box()),
        }
    }
}

impl std::fmt::Debug for AnyPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            AnyPlant::Linear(p) => p.fmt(f),
            AnyPlant::Model(p) => write!(f, "Model(n = {}, m = {}, q = {})", p.n(), p.m(), p.q()),
        }
    }
}

/// Forwards each call to the variant (written once for every method).
macro_rules! dispatch {
    ($self:ident, $p:ident => $call:expr) => {
        match $self {
            AnyPlant::Linear($p) => $call,
            AnyPlant::Model($p) => $call,
        }
    };
}

impl PlantModel for AnyPlant {
    fn sizes(&self) -> (usize, usize, usize) {
        dispatch!(self, p => p.sizes())
    }
    #[inline(always)]
    fn derivative(&mut self, t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        dispatch!(self, p => p.derivative(t, x, u, dx))
    }
    #[inline(always)]
    fn outputs(&mut self, x: &[f64], u: &[f64], y: &mut [f64]) {
        dispatch!(self, p => p.outputs(x, u, y))
    }
    fn n_monitored(&self) -> usize {
        dispatch!(self, p => p.n_monitored())
    }
    fn monitored(&mut self, x: &[f64], u: &[f64], z: &mut [f64]) {
        dispatch!(self, p => p.monitored(x, u, z))
    }
    fn take_failure(&mut self) -> Option<String> {
        dispatch!(self, p => p.take_failure())
    }
    fn as_linear(&self) -> Option<&LinearPlant> {
        dispatch!(self, p => p.as_linear())
    }
}
