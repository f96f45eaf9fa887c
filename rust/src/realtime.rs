//! The controller alone, for hardware-in-the-loop: each step takes the
//! measured x, returns v, and integrates the reference model, predictor and
//! adaptive parameters over one step with x and r held (RK4).

use crate::closed_loop::check_state;
use crate::controller::ReferenceModel;
use crate::controller::{ControlLaw, LawSignals};
use crate::dims::Dims;
use crate::error::{BomacError, InvalidKind, Result};
use crate::matrix::check_finite;
use crate::rk4::{OdeSystem, Rk4};
use crate::with_dims;

/// What the held-measurement ODE reads and writes while `y` is integrated.
#[derive(Clone, Debug)]
pub struct HeldParts<C> {
    pub reference: ReferenceModel,
    pub law: C,
    /// The measured x, held over the current step.
    x: Vec<f64>,
    v: Vec<f64>,
}

struct Held<'a, D, C> {
    d: D,
    h: &'a mut HeldParts<C>,
    /// The command at the start of the step, computed already for the
    /// caller: the first stage (same state, x and r) takes it instead of
    /// computing it again.
    v0: Option<&'a [f64]>,
}

impl<D: Dims, C: ControlLaw> OdeSystem for Held<'_, D, C> {
    #[inline(always)]
    fn deriv(&mut self, _t: f64, r: &[f64], y: &[f64], dy: &mut [f64]) {
        let d = self.d;
        let (n, q) = (d.n(), d.q());
        let (xm, c) = y.split_at(n);
        let (dxm, dc) = dy.split_at_mut(n);
        let h = &mut *self.h;
        match self.v0.take() {
            Some(v0) => h.v.copy_from_slice(v0),
            None => h.law.control(d, &h.x, r, c, &mut h.v),
        }
        h.reference.deriv(n, q, xm, r, dxm);
        let s = LawSignals {
            x: &h.x,
            xm,
            r,
            v: &h.v,
        };
        h.law.derivative(d, s, c, dc);
    }
}

/// Reference model + controller state [xₘ, c], driven by a held measurement.
#[derive(Clone, Debug)]
pub struct HeldController<C> {
    pub parts: HeldParts<C>,
    pub y: Vec<f64>,
    /// The state before the current step, to undo a diverged one.
    y_prev: Vec<f64>,
    n: usize,
    m: usize,
    q: usize,
    rk4: Rk4,
}

impl<C: ControlLaw> HeldController<C> {
    pub fn new(reference: ReferenceModel, law: C, x0: &[f64]) -> Result<Self> {
        let (n, m, q) = law.sizes();
        reference.check_sizes(n, q)?;
        let len = n + law.n_states();
        let mut s = HeldController {
            parts: HeldParts {
                reference,
                law,
                x: vec![0.0; n],
                v: vec![0.0; m],
            },
            y: vec![0.0; len],
            y_prev: vec![0.0; len],
            n,
            m,
            q,
            rk4: Rk4::new(len),
        };
        s.reset(x0)?;
        Ok(s)
    }

    /// xₘ = x̂ = x0, adaptive parameters at their initial values.
    pub fn reset(&mut self, x0: &[f64]) -> Result<()> {
        if x0.len() != self.n {
            return Err(BomacError::invalid(
                "x0",
                InvalidKind::Length {
                    expected: self.n,
                    got: x0.len(),
                    each: None,
                },
            ));
        }
        check_finite("x0", x0)?;
        let n = self.n;
        self.y[..n].copy_from_slice(x0);
        self.parts.law.init_states(x0, &mut self.y[n..]);
        Ok(())
    }

    pub fn sizes(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.q)
    }

    /// Writes into `v_out` the command for measurement `x` and command `r`
    /// now, then advances the controller by `dt` with both held.
    ///
    /// If the new state fails [`check_state`] the step is undone (the
    /// controller keeps its last good state) and the reason is returned;
    /// `v_out` still holds the command computed from that good state.
    pub fn step(
        &mut self,
        x: &[f64],
        r: &[f64],
        dt: f64,
        bound: f64,
        v_out: &mut [f64],
    ) -> Result<std::result::Result<(), String>> {
        let (n, m, q) = (self.n, self.m, self.q);
        with_dims!((n, m, q), d => self.step_with(d, x, r, dt, bound, v_out))
    }

    /// [`HeldController::step`] with the sizes as `d` (a [`Dims`] that does
    /// not match the controller's sizes is refused, naming `d`): the
    /// fixed-size path `step` picks, or [`crate::dims::Dynamic`] to compare.
    #[inline]
    pub fn step_with<D: Dims>(
        &mut self,
        d: D,
        x: &[f64],
        r: &[f64],
        dt: f64,
        bound: f64,
        v_out: &mut [f64],
    ) -> Result<std::result::Result<(), String>> {
        let (n, m, q) = (self.n, self.m, self.q);
        if (d.n(), d.m(), d.q()) != (n, m, q) {
            // Custom: an internal invariant (the caller picks `d` from the
            // controller's own sizes), not a user's input.
            return Err(BomacError::invalid(
                "d",
                InvalidKind::custom(format!(
                    "sizes {:?} are not the controller's {:?}",
                    (d.n(), d.m(), d.q()),
                    (n, m, q)
                )),
            ));
        }
        for (name, got, want) in [("x", x.len(), n), ("r", r.len(), q), ("v", v_out.len(), m)] {
            if got != want {
                return Err(BomacError::invalid(
                    name,
                    InvalidKind::Length {
                        expected: want,
                        got,
                        each: None,
                    },
                ));
            }
        }
        check_finite("x", x)?;
        check_finite("r", r)?;
        let _flush = crate::denormals::FlushDenormals::new();
        self.parts.x.copy_from_slice(x);
        self.y_prev.copy_from_slice(&self.y);
        self.parts.law.control(d, x, r, &self.y[n..], v_out);
        let mut sys = Held {
            d,
            h: &mut self.parts,
            v0: Some(v_out),
        };
        // The held controller is time-invariant: its clock does not enter.
        self.rk4.step(&mut sys, 0.0, &mut self.y, dt, [r, r, r]);
        // The law's bounds exactly, as after every step of a whole run.
        self.parts.law.bound_states(&mut self.y[n..]);
        let checked = check_state(&self.y, bound);
        if checked.is_err() {
            self.y.copy_from_slice(&self.y_prev);
        }
        Ok(checked)
    }
}
