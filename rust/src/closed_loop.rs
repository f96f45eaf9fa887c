//! The closed loop (plant, slow actuator, reference model, controller) as one
//! ODE, and a stepper that owns its state and RK4 buffers.
//!
//! State layout: y = [x (n), u (m), xₘ (n), controller state].

use crate::controller::{ControlLaw, LawSignals, ReferenceModel};
use crate::dims::Dims;
use crate::error::{BomacError, InvalidKind, Result};
use crate::plant::{LinearPlant, Plant, PlantModel};
use crate::rk4::{OdeSystem, Rk4};
use crate::rng::Rng;
use crate::with_dims;

/// Offsets of x, u, xₘ and the controller state in y.
#[derive(Clone, Copy, Debug)]
pub struct StateLayout {
    pub n: usize,
    pub m: usize,
    pub q: usize,
    pub x: usize,
    pub u: usize,
    pub xm: usize,
    pub c: usize,
    pub len: usize,
}

impl StateLayout {
    fn new(n: usize, m: usize, q: usize, nc: usize) -> Self {
        StateLayout {
            n,
            m,
            q,
            x: 0,
            u: n,
            xm: n + m,
            c: 2 * n + m,
            len: 2 * n + m + nc,
        }
    }
}

/// Plant + actuator + reference model + controller.
#[derive(Clone, Debug)]
pub struct ClosedLoop<C, P = LinearPlant> {
    pub plant: Plant<P>,
    pub reference: ReferenceModel,
    pub law: C,
    pub layout: StateLayout,
    v: Vec<f64>,
    /// The command after limit protection, the command the actuator
    /// achieved, and their difference from v (the hedge's input).
    v_prot: Vec<f64>,
    v_ach: Vec<f64>,
    dv: Vec<f64>,
    scratch: Vec<f64>,
    /// Sensor noise held over the current step (zeros without noise).
    noise_now: Vec<f64>,
    /// x + noise: what the controller measures.
    x_meas: Vec<f64>,
    has_noise: bool,
}

impl<C: ControlLaw, P: PlantModel> ClosedLoop<C, P> {
    /// Checks that the three parts agree on n, m and q (the plant's tracked
    /// outputs may differ from the commands: only indices on y − r need them
    /// equal, and they check it).
    pub fn new(plant: Plant<P>, reference: ReferenceModel, law: C) -> Result<Self> {
        let (n, m, q) = law.sizes();
        if plant.n != n || plant.m != m {
            return Err(BomacError::invalid(
                "plant",
                InvalidKind::Mismatch {
                    ours: vec![("n", plant.n), ("m", plant.m)],
                    other: "the controller",
                    theirs: vec![("n", n), ("m", m)],
                },
            ));
        }
        reference.check_sizes(n, q)?;
        let layout = StateLayout::new(n, m, q, law.n_states());
        let has_noise = plant
            .noise
            .as_ref()
            .is_some_and(|s| s.std.iter().any(|v| *v > 0.0));
        Ok(ClosedLoop {
            plant,
            reference,
            law,
            layout,
            v: vec![0.0; m],
            v_prot: vec![0.0; m],
            v_ach: vec![0.0; m],
            dv: vec![0.0; m],
            scratch: vec![0.0; m],
            noise_now: vec![0.0; n],
            x_meas: vec![0.0; n],
            has_noise,
        })
    }

    /// Whether the controller measures x with sensor noise (a noise of zero
    /// std everywhere is none).
    pub(crate) fn has_noise(&self) -> bool {
        self.has_noise
    }

    /// Initial state: x = xₘ = x0, u = 0, controller from `init_states`.
    pub fn initial_state(&self, x0: &[f64], y: &mut [f64]) -> Result<()> {
        let l = self.layout;
        if x0.len() != l.n {
            return Err(BomacError::invalid(
                "x0",
                InvalidKind::Length {
                    expected: l.n,
                    got: x0.len(),
                    each: None,
                },
            ));
        }
        crate::matrix::check_finite("x0", x0)?;
        for v in y.iter_mut() {
            *v = 0.0;
        }
        y[l.x..l.x + l.n].copy_from_slice(x0);
        y[l.xm..l.xm + l.n].copy_from_slice(x0);
        self.law.init_states(x0, &mut y[l.c..l.len]);
        Ok(())
    }

    /// The actuator command v for state y and command r (with the current
    /// sensor noise, as the controller sees it).
    pub fn control_into(&mut self, y: &[f64], r: &[f64], v: &mut [f64]) {
        let l = self.layout;
        let xs = measured(
            self.has_noise,
            &y[l.x..l.u],
            &self.noise_now,
            &mut self.x_meas,
        );
        with_dims!((l.n, l.m, l.q), d => self.law.control(d, xs, &r[..l.q], &y[l.c..l.len], v))
    }

    /// Draws the sensor noise for the next step.
    fn draw_noise(&mut self, rng: &mut Rng) {
        if let Some(noise) = &self.plant.noise {
            for (now, std) in self.noise_now.iter_mut().zip(&noise.std) {
                *now = std * rng.normal();
            }
        }
    }

    /// `input` is r (q values) followed by the input disturbance d (m values) if any.
    #[inline(always)]
    fn deriv_d<D: Dims>(&mut self, d: D, t: f64, input: &[f64], y: &[f64], dy: &mut [f64]) {
        let l = self.layout;
        let (n, m, q) = (d.n(), d.m(), d.q());
        let (r, dist) = input.split_at(q);
        let (x, rest) = y.split_at(l.u);
        let (u, rest) = rest.split_at(m);
        let (xm, c) = rest.split_at(n);
        let (dx, drest) = dy.split_at_mut(l.u);
        let (du, drest) = drest.split_at_mut(m);
        let (dxm, dc) = drest.split_at_mut(n);
        let xs = measured(self.has_noise, &x[..n], &self.noise_now, &mut self.x_meas);
        self.law.control(d, xs, r, c, &mut self.v);
        let v_plant: &[f64] = if self.plant.protection.is_some() {
            self.plant.protect(&self.v[..m], &mut self.v_prot[..m]);
            &self.v_prot
        } else {
            &self.v
        };
        self.plant
            .deriv(t, n, m, x, u, v_plant, dist, &mut self.scratch, dx, du);
        self.reference.deriv(n, q, xm, r, dxm);
        if self.plant.hedged() {
            // Pseudo-control hedging: the reference model moves by the law's
            // own estimate of what the limits took, and the law adapts on
            // the command the actuator achieved (docs/theory.md).
            self.plant.achieved(u, du, v_plant, &mut self.v_ach);
            for j in 0..m {
                self.dv[j] = self.v[j] - self.v_ach[j];
            }
            self.law.hedge(d, c, &self.dv, dxm);
            let s = LawSignals {
                x: xs,
                xm,
                r,
                v: &self.v_ach,
            };
            self.law.derivative(d, s, c, dc);
        } else {
            let s = LawSignals {
                x: xs,
                xm,
                r,
                v: &self.v,
            };
            self.law.derivative(d, s, c, dc);
        }
    }
}

/// What the controller measures: x itself, or x + noise written into `buf`.
#[inline(always)]
fn measured<'a>(noisy: bool, x: &'a [f64], noise: &[f64], buf: &'a mut [f64]) -> &'a [f64] {
    if !noisy {
        return x;
    }
    for ((b, xi), ni) in buf.iter_mut().zip(x).zip(noise) {
        *b = xi + ni;
    }
    buf
}

/// The closed loop seen by RK4 at a given size type `D`.
struct SizedLoop<'a, D, C, P> {
    d: D,
    cl: &'a mut ClosedLoop<C, P>,
}

impl<D: Dims, C: ControlLaw, P: PlantModel> OdeSystem for SizedLoop<'_, D, C, P> {
    #[inline(always)]
    fn deriv(&mut self, t: f64, input: &[f64], y: &[f64], dy: &mut [f64]) {
        self.cl.deriv_d(self.d, t, input, y, dy)
    }
}

/// A closed loop with its own state: the unit that `simulate`, sweeps and the
/// real-time `ClosedLoop` all step.
#[derive(Clone, Debug)]
pub struct Stepper<C, P = LinearPlant> {
    pub cl: ClosedLoop<C, P>,
    pub y: Vec<f64>,
    /// Steps taken since the last reset; the time is `steps`·h (the steps of
    /// one run share one h), so it stays on the grid without rounding drift.
    steps: u64,
    /// State, noise generator and held noise before the last
    /// [`Stepper::step_checked`], to undo it.
    y_prev: Vec<f64>,
    rng_prev: Rng,
    noise_prev: Vec<f64>,
    rk4: Rk4,
    rng: Rng,
    /// Whether the limit protection's frame is that of the current state.
    frame_fresh: bool,
}

impl<C: ControlLaw, P: PlantModel> Stepper<C, P> {
    pub fn new(cl: ClosedLoop<C, P>, x0: &[f64]) -> Result<Self> {
        let (len, n) = (cl.layout.len, cl.layout.n);
        let seed = cl.plant.noise.as_ref().map_or(0, |s| s.seed);
        let mut s = Stepper {
            cl,
            y: vec![0.0; len],
            steps: 0,
            y_prev: vec![0.0; len],
            rng_prev: Rng::new(seed),
            noise_prev: vec![0.0; n],
            rk4: Rk4::new(len),
            rng: Rng::new(seed),
            frame_fresh: false,
        };
        s.reset(x0)?;
        Ok(s)
    }

    /// Resets the state to the initial state for x0, and the noise to its seed.
    pub fn reset(&mut self, x0: &[f64]) -> Result<()> {
        self.cl.initial_state(x0, &mut self.y)?;
        self.steps = 0;
        self.frame_fresh = false;
        self.rng = Rng::new(self.cl.plant.noise.as_ref().map_or(0, |s| s.seed));
        self.cl.draw_noise(&mut self.rng);
        Ok(())
    }

    /// The limit protection's frame at the current state (once per state:
    /// a step and the sample before it share it).
    pub fn refresh_frame(&mut self) {
        if self.frame_fresh || self.cl.plant.protection.is_none() {
            return;
        }
        let l = self.cl.layout;
        let (x, u) = (&self.y[l.x..l.u], &self.y[l.u..l.xm]);
        self.cl.plant.refresh_protection(x, u);
        self.frame_fresh = true;
    }

    /// The monitored outputs at the current state, if the protection's frame
    /// holds them already.
    pub(crate) fn frame_monitored(&self) -> Option<&[f64]> {
        match &self.cl.plant.protection {
            Some(p) if self.frame_fresh => Some(&p.z),
            _ => None,
        }
    }

    /// One RK4 step of length h with the command at the start, middle and end.
    #[inline]
    pub fn step(&mut self, h: f64, inputs: [&[f64]; 3]) {
        self.refresh_frame();
        let l = self.cl.layout;
        let t = self.time(h);
        with_dims!((l.n, l.m, l.q), d => {
            let mut sys = SizedLoop { d, cl: &mut self.cl };
            self.rk4.step(&mut sys, t, &mut self.y, h, inputs)
        });
        self.after_step();
    }

    /// The time at the start of the next step of length h.
    #[inline(always)]
    fn time(&self, h: f64) -> f64 {
        self.steps as f64 * h
    }

    /// The reason the plant could not be evaluated in the last step, if so.
    pub fn take_plant_failure(&mut self) -> Option<String> {
        self.cl.plant.dynamics.take_failure()
    }

    /// Position limits and the controller's bounds exactly (RK4's last stage
    /// can step past a bound by up to one step's travel), then the noise of
    /// the next step.
    fn after_step(&mut self) {
        self.steps += 1;
        self.frame_fresh = false;
        let l = self.cl.layout;
        if let Some(lim) = &self.cl.plant.limits {
            for i in 0..l.m {
                let u = &mut self.y[l.u + i];
                *u = u.clamp(lim.u_min[i], lim.u_max[i]);
            }
        }
        self.cl.law.bound_states(&mut self.y[l.c..l.len]);
        if self.cl.has_noise {
            self.cl.draw_noise(&mut self.rng);
        }
    }

    /// One RK4 step at an explicit size type (tests compare the fixed-size and
    /// dynamic paths through this).
    pub fn step_with<D: Dims>(&mut self, d: D, h: f64, inputs: [&[f64]; 3]) {
        self.refresh_frame();
        let t = self.time(h);
        let mut sys = SizedLoop {
            d,
            cl: &mut self.cl,
        };
        self.rk4.step(&mut sys, t, &mut self.y, h, inputs);
        self.after_step();
    }

    /// One step, undone if the new state fails [`check_state`]: the stepper
    /// then is exactly as before the call (state, held sensor noise and noise
    /// generator), so a retry repeats the same step. Used by the step-by-step
    /// objects, which live on after a divergence.
    pub fn step_checked(
        &mut self,
        h: f64,
        inputs: [&[f64]; 3],
        bound: f64,
    ) -> std::result::Result<(), String> {
        let _flush = crate::denormals::FlushDenormals::new();
        self.y_prev.copy_from_slice(&self.y);
        self.noise_prev.copy_from_slice(&self.cl.noise_now);
        self.rng_prev.clone_from(&self.rng);
        self.step(h, inputs);
        let checked = self
            .check(bound)
            .map_err(|reason| self.take_plant_failure().unwrap_or(reason));
        if checked.is_err() {
            self.steps -= 1;
            self.frame_fresh = false;
            self.y.copy_from_slice(&self.y_prev);
            self.cl.noise_now.copy_from_slice(&self.noise_prev);
            self.rng.clone_from(&self.rng_prev);
        }
        checked
    }

    /// Checks the state: finite and within `bound` in absolute value.
    pub fn check(&self, bound: f64) -> std::result::Result<(), String> {
        check_state(&self.y, bound)
    }
}

/// Finite and within `bound`; otherwise says which.
///
/// The fast path is one branch-free pass: `!(|v| <= bound)` is true for NaN,
/// ±inf and values past the bound alike, so it vectorises; the reason is
/// worked out only when something is wrong.
#[allow(clippy::neg_cmp_op_on_partial_ord)] // the NaN-catching negation is the point
pub fn check_state(y: &[f64], bound: f64) -> std::result::Result<(), String> {
    let mut bad = false;
    for v in y {
        bad |= !(v.abs() <= bound);
    }
    if !bad {
        return Ok(());
    }
    if y.iter().any(|v| !v.is_finite()) {
        return Err("the state became non-finite".to_string());
    }
    let max = y.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    Err(format!(
        "|state| = {max:.3e} exceeded the divergence bound {bound:.3e}"
    ))
}
