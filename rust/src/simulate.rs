//! Whole runs: a sampled command, a stepper, and an observer that sees every
//! sample (a full recorder for `simulate`, running indices for sweeps).

use crate::closed_loop::{StateLayout, Stepper};
use crate::controller::ControlLaw;
use crate::dims::Dims;
use crate::error::{BomacError, Bound, InvalidKind, Result};
use crate::matrix::{check_finite, check_positive};
use crate::plant::{LinearPlant, Plant, PlantModel};
use crate::with_dims;

/// How the command behaves inside a step (docs/theory.md, "Integration").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Hold {
    /// Linear between r_k and r_{k+1}.
    Linear,
    /// Held at r_k.
    Zero,
}

impl Hold {
    /// The modes' names, as `hold=` takes them (exported to Python).
    pub const NAMES: [&'static str; 2] = ["linear", "zero"];

    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "linear" => Ok(Hold::Linear),
            "zero" => Ok(Hold::Zero),
            other => Err(BomacError::invalid(
                "hold",
                InvalidKind::Choice {
                    allowed: &Self::NAMES,
                    got: other.to_string(),
                },
            )),
        }
    }
}

/// Default divergence bound on |state| (states are normalised deviations, so
/// anything near this is far outside any physical meaning).
pub const DEFAULT_DIVERGENCE_BOUND: f64 = 1e6;

/// Added to a divergence at step 1 when the initial state was already outside
/// the bound.
const INITIAL_OUTSIDE_NOTE: &str = " (the initial state was already outside the bound: \
     the state holds x0, u, x_m and the controller's states, such as an adaptive law's Λ̂(0))";

/// Steps between two polls of [`RunOptions::interrupt`] by default (about
/// 1 ms of a small loop: Ctrl-C is seen at once, and the poll costs nothing
/// per step).
pub const INTERRUPT_POLL_STEPS: usize = 4096;

/// A check a run makes between steps (see [`RunOptions::poll_every`]):
/// `true` stops it with [`BomacError::Interrupted`]. The bindings poll
/// Python's signals, a cancel token and the interpreter's shutdown.
pub type Interrupt = std::sync::Arc<dyn Fn() -> bool + Send + Sync>;

/// Options of one run.
#[derive(Clone)]
pub struct RunOptions {
    pub dt: f64,
    pub hold: Hold,
    pub divergence_bound: f64,
    /// Polled every [`RunOptions::poll_every`] steps; `true` stops the run
    /// with [`BomacError::Interrupted`].
    pub interrupt: Option<Interrupt>,
    /// Steps between two polls of [`RunOptions::interrupt`]:
    /// [`INTERRUPT_POLL_STEPS`] by default, 1 when each step calls back into
    /// a slow model (a Python function), so a poll waits for one step only.
    pub poll_every: usize,
}

impl std::fmt::Debug for RunOptions {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RunOptions")
            .field("dt", &self.dt)
            .field("hold", &self.hold)
            .field("divergence_bound", &self.divergence_bound)
            .field("interrupt", &self.interrupt.is_some())
            .field("poll_every", &self.poll_every)
            .finish()
    }
}

impl RunOptions {
    pub fn new(dt: f64, hold: Hold) -> Self {
        RunOptions {
            dt,
            hold,
            divergence_bound: DEFAULT_DIVERGENCE_BOUND,
            interrupt: None,
            poll_every: INTERRUPT_POLL_STEPS,
        }
    }
    pub(crate) fn validate(&self) -> Result<()> {
        check_positive("dt", self.dt)?;
        check_positive("divergence_bound", self.divergence_bound)
    }
    /// Before step `k` of a run loop: every [`RunOptions::poll_every`]
    /// steps, asks [`RunOptions::interrupt`] and stops the run if it says so.
    #[inline(always)]
    pub(crate) fn poll_interrupt(&self, k: usize) -> Result<()> {
        if let Some(stop) = &self.interrupt {
            let every = self.poll_every.max(1);
            if k % every == every - 1 && stop() {
                return Err(BomacError::Interrupted {
                    step: k,
                    t: k as f64 * self.dt,
                });
            }
        }
        Ok(())
    }
}

/// What an observer is shown at sample k (time t_k = k·dt).
pub struct Sample<'a, P = LinearPlant> {
    pub k: usize,
    pub t: f64,
    pub layout: StateLayout,
    /// The whole closed-loop state.
    pub y: &'a [f64],
    /// The actuator command evaluated from the state and r_k (zeros when the
    /// observer does not need it, see [`Observer::NEEDS_V`]).
    pub v: &'a [f64],
    /// The command r_k.
    pub r: &'a [f64],
    /// The tracked outputs y = h(x, u) and h(xₘ, u), the reference model's
    /// prediction of them.
    pub out: &'a [f64],
    pub out_m: &'a [f64],
    /// The monitored outputs (empty when the observer does not need them,
    /// see [`Observer::NEEDS_MONITORED`]).
    pub monitored: &'a [f64],
    /// The true plant (for its limits).
    pub plant: &'a Plant<P>,
}

/// Sees every sample of a run.
pub trait Observer<C, P = LinearPlant> {
    /// Whether `Sample::v` is needed: computing it costs one more control
    /// evaluation per step, which index-only observers skip.
    const NEEDS_V: bool = true;
    /// Whether `Sample::monitored` is needed (a nonlinear model may have to
    /// solve its gas path again for them).
    const NEEDS_MONITORED: bool = true;
    /// Whether sample k will be looked at. A sample that is not skips the
    /// control evaluation for v that only an observer reads; everything
    /// else (outputs, the divergence test) runs at every sample all the
    /// same, so the run itself does not change.
    #[inline(always)]
    fn wants(&self, _k: usize) -> bool {
        true
    }
    fn observe(&mut self, law: &C, s: &Sample<'_, P>);
}

/// Buffers for the outputs a sample shows, filled from the state.
struct Outputs {
    out: Vec<f64>,
    out_m: Vec<f64>,
    monitored: Vec<f64>,
}

impl Outputs {
    /// Whether the tracked outputs y and h(xₘ) are finite.
    #[inline(always)]
    fn finite(&self) -> bool {
        let mut ok = true;
        for v in self.out.iter().chain(&self.out_m) {
            ok &= v.is_finite();
        }
        ok
    }

    fn new<P: PlantModel>(plant: &Plant<P>) -> Self {
        Outputs {
            out: vec![0.0; plant.dynamics.q()],
            out_m: vec![0.0; plant.dynamics.q()],
            monitored: vec![0.0; plant.dynamics.n_monitored()],
        }
    }

    #[inline(always)]
    fn fill<C: ControlLaw, P: PlantModel>(&mut self, st: &mut Stepper<C, P>, monitored: bool) {
        let l = st.cl.layout;
        let (x, u, xm) = (
            &st.y[l.x..l.x + l.n],
            &st.y[l.u..l.u + l.m],
            &st.y[l.xm..l.xm + l.n],
        );
        let dynamics = &mut st.cl.plant.dynamics;
        dynamics.outputs(x, u, &mut self.out);
        dynamics.outputs(xm, u, &mut self.out_m);
        if !monitored {
            return;
        }
        // The protection's frame has just evaluated them at this state (a
        // gas-path solve on the engine): copy them rather than solve again.
        if let Some(z) = st.frame_monitored() {
            self.monitored.copy_from_slice(z);
        } else {
            let (x, u) = (&st.y[l.x..l.x + l.n], &st.y[l.u..l.u + l.m]);
            st.cl.plant.dynamics.monitored(x, u, &mut self.monitored);
        }
    }
}

/// Checks that `r` holds whole samples of q values, at least two, all finite.
pub fn check_command(r: &[f64], q: usize) -> Result<usize> {
    if q == 0 || !r.len().is_multiple_of(q) {
        return Err(BomacError::invalid(
            "r",
            InvalidKind::Samples {
                width: q,
                samples: None,
                got: r.len(),
            },
        ));
    }
    let samples = r.len() / q;
    if samples < 2 {
        return Err(BomacError::invalid(
            "r",
            InvalidKind::TooFew {
                min: 2,
                got: samples,
                what: "samples (one step)",
            },
        ));
    }
    check_finite("r", r)?;
    Ok(samples - 1)
}

/// Runs `stepper` over the sampled command `r` ((N+1)·q values, row-major)
/// and optional input disturbance `d` ((N+1)·m values, same sampling and hold)
/// from its current state, showing every sample to `obs`.
///
/// Returns the number of steps done. On divergence returns
/// [`BomacError::Diverged`]; the observer has then seen every sample up to the
/// last good one.
pub fn run<C: ControlLaw, P: PlantModel, O: Observer<C, P>>(
    stepper: &mut Stepper<C, P>,
    r: &[f64],
    d: Option<&[f64]>,
    opts: &RunOptions,
    obs: &mut O,
) -> Result<usize> {
    opts.validate()?;
    let _flush = crate::denormals::FlushDenormals::new();
    let l = stepper.cl.layout;
    let (q, m) = (l.q, l.m);
    let steps = check_command(r, q)?;
    let md = match d {
        Some(d) => {
            if d.len() != (steps + 1) * m {
                return Err(BomacError::invalid(
                    "d",
                    InvalidKind::Samples {
                        width: m,
                        samples: Some(steps + 1),
                        got: d.len(),
                    },
                ));
            }
            check_finite("d", d)?;
            m
        }
        None => 0,
    };
    let w = q + md;
    // Stage inputs [r; d] at the start, middle and end of a step.
    let mut in0 = vec![0.0; w];
    let mut in_mid = vec![0.0; w];
    let mut in1 = vec![0.0; w];
    let fill = |k: usize, out: &mut [f64]| {
        out[..q].copy_from_slice(&r[k * q..(k + 1) * q]);
        if let Some(d) = d {
            out[q..].copy_from_slice(&d[k * m..(k + 1) * m]);
        }
    };
    let mut v = vec![0.0; m];
    let dt = opts.dt;
    // A bound the initial state already breaks stops every run at step 1;
    // the error then says why, since the state includes more than x.
    let initial_outside = stepper.check(opts.divergence_bound).is_err();

    let mut outs = Outputs::new(&stepper.cl.plant);
    fill(0, &mut in1);
    stepper.cl.control_into(&stepper.y, &in1, &mut v);
    show(obs, stepper, &mut outs, (0, 0.0), &v, &r[..q], obs.wants(0))?;
    for k in 0..steps {
        opts.poll_interrupt(k)?;
        std::mem::swap(&mut in0, &mut in1);
        fill(k + 1, &mut in1);
        match opts.hold {
            Hold::Linear => {
                for j in 0..w {
                    in_mid[j] = 0.5 * (in0[j] + in1[j]);
                }
                stepper.step(dt, [&in0, &in_mid, &in1]);
            }
            Hold::Zero => stepper.step(dt, [&in0, &in0, &in0]),
        }
        let t = (k + 1) as f64 * dt;
        if let Err(mut reason) = stepper.check(opts.divergence_bound) {
            if let Some(why) = stepper.take_plant_failure() {
                reason = why;
            } else if k == 0 && initial_outside {
                reason.push_str(INITIAL_OUTSIDE_NOTE);
            }
            return Err(BomacError::Diverged {
                step: k + 1,
                t,
                reason,
            });
        }
        let wanted = obs.wants(k + 1);
        if O::NEEDS_V && wanted {
            stepper.cl.control_into(&stepper.y, &in1, &mut v);
        }
        show(obs, stepper, &mut outs, (k + 1, t), &v, &in1[..q], wanted)?;
    }
    Ok(steps)
}

/// Shows `obs` sample k at time t of `stepper`'s current state, with the
/// command r and actuator command v (the outputs filled in first), if the
/// observer `wanted` it. Tracked outputs that are not finite (a model's h
/// returned NaN) stop the run as a non-finite state does, wanted or not: the
/// sample is not shown, and the reason is the plant's if it gave one.
#[inline(always)]
fn show<C: ControlLaw, P: PlantModel, O: Observer<C, P>>(
    obs: &mut O,
    stepper: &mut Stepper<C, P>,
    outs: &mut Outputs,
    (k, t): (usize, f64),
    v: &[f64],
    r: &[f64],
    wanted: bool,
) -> Result<()> {
    // The frame and the monitored outputs are evaluated at every sample,
    // wanted or not: on the engine each is a gas-path solve that moves the
    // solver's warm start, so skipping one would change the next step's bits
    // and make a run depend on what is recorded.
    stepper.refresh_frame();
    outs.fill(stepper, O::NEEDS_MONITORED);
    if !outs.finite() {
        let reason = stepper
            .take_plant_failure()
            .unwrap_or_else(|| "the tracked outputs y became non-finite".to_string());
        return Err(BomacError::Diverged { step: k, t, reason });
    }
    if !wanted {
        return Ok(());
    }
    obs.observe(
        &stepper.cl.law,
        &Sample {
            k,
            t,
            layout: stepper.cl.layout,
            y: &stepper.y,
            v,
            r,
            out: &outs.out,
            out_m: &outs.out_m,
            monitored: &outs.monitored,
            plant: &stepper.cl.plant,
        },
    );
    Ok(())
}

/// Preallocated trajectories of one run, time first, row-major.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub n: usize,
    pub m: usize,
    pub q: usize,
    /// Tracked outputs and monitored outputs per sample.
    pub ny: usize,
    pub nz: usize,
    /// Samples written so far.
    pub len: usize,
    pub t: Vec<f64>,
    pub x: Vec<f64>,
    pub u: Vec<f64>,
    pub v: Vec<f64>,
    pub x_m: Vec<f64>,
    pub x_hat: Vec<f64>,
    /// e = xₘ − x and e_P = x̂ − x, filled when the run ends (see
    /// [`Recording::fill_errors`]).
    pub e: Vec<f64>,
    pub e_p: Vec<f64>,
    pub dk_x: Vec<f64>,
    pub dk_r: Vec<f64>,
    pub omega_p: Vec<f64>,
    pub lambda_hat: Vec<f64>,
    /// y = h(x, u), h(xₘ, u) and the monitored outputs.
    pub y: Vec<f64>,
    pub y_m: Vec<f64>,
    pub z: Vec<f64>,
    /// Per channel: the actuator at or beyond a position limit.
    pub u_at_limit: Vec<bool>,
    /// Per channel: the actuator rate limited.
    pub u_rate_limited: Vec<bool>,
    /// The command after limit protection (v itself without protection).
    pub v_applied: Vec<f64>,
    /// Per channel: the limiter that owns the command
    /// ([`crate::plant::protection::CONTROLLER`] for the controller).
    pub limiter: Vec<i32>,
}

impl Recording {
    /// e = xₘ − x and e_P = x̂ − x of every recorded sample, subtracted in
    /// the caller's floating-point mode: outside a run's flush-to-zero
    /// (`crate::denormals`), so a difference too small to be a normal number
    /// is kept as the subnormal it is, and e and e_P are exactly the
    /// differences of the recorded arrays.
    pub fn fill_errors(&mut self) {
        let w = self.len * self.n;
        for (e, (xm, x)) in self.e[..w].iter_mut().zip(self.x_m.iter().zip(&self.x)) {
            *e = xm - x;
        }
        for (e, (xh, x)) in self.e_p[..w].iter_mut().zip(self.x_hat.iter().zip(&self.x)) {
            *e = xh - x;
        }
    }
}

/// What a [`Recorder`] records per sample: states, inputs, commands,
/// tracked outputs and monitored outputs.
#[derive(Clone, Copy, Debug)]
pub struct RecordSizes {
    pub n: usize,
    pub m: usize,
    pub q: usize,
    pub ny: usize,
    pub nz: usize,
}

impl RecordSizes {
    /// The sizes of a closed loop's recording.
    pub fn of<C, P: PlantModel>(st: &Stepper<C, P>) -> Self {
        let l = st.cl.layout;
        RecordSizes {
            n: l.n,
            m: l.m,
            q: l.q,
            ny: st.cl.plant.dynamics.q(),
            nz: st.cl.plant.dynamics.n_monitored(),
        }
    }
}

/// Records every `every`-th sample into a [`Recording`].
pub struct Recorder {
    pub rec: Recording,
    every: usize,
    /// The next sample to record (a count, not a k % every per sample).
    next: usize,
}

impl Recorder {
    /// Room for the samples 0, every, 2·every, … ≤ steps.
    ///
    /// The buffers are reserved fallibly: a run too long to record is an
    /// error that says so, never an allocation abort of the interpreter.
    pub fn new(sizes: RecordSizes, steps: usize, every: usize) -> Result<Self> {
        let RecordSizes { n, m, q, ny, nz } = sizes;
        if every == 0 {
            return Err(BomacError::invalid(
                "record_every",
                InvalidKind::OutOfRange {
                    low: Bound::Closed(1.0),
                    high: Bound::Unbounded,
                    got: 0.0,
                    unit: None,
                    what: None,
                },
            ));
        }
        let cap = steps / every + 1;
        let widths = 1 + 6 * n + 4 * m + m * n + m * q + n * m + m * m + 2 * ny + nz;
        let too_big = || {
            let gib = (cap as f64) * (widths as f64) * 8.0 / (1u64 << 30) as f64;
            BomacError::invalid("record_every", InvalidKind::TooLarge { samples: cap, gib })
        };
        let zeros = |k: usize| -> Result<Vec<f64>> {
            let len = cap.checked_mul(k).ok_or_else(too_big)?;
            let mut v = Vec::new();
            v.try_reserve_exact(len).map_err(|_| too_big())?;
            v.resize(len, 0.0);
            Ok(v)
        };
        let owners = || -> Result<Vec<i32>> {
            let len = cap.checked_mul(m).ok_or_else(too_big)?;
            let mut v = Vec::new();
            v.try_reserve_exact(len).map_err(|_| too_big())?;
            v.resize(len, crate::plant::protection::CONTROLLER);
            Ok(v)
        };
        let flags = || -> Result<Vec<bool>> {
            let len = cap.checked_mul(m).ok_or_else(too_big)?;
            let mut v = Vec::new();
            v.try_reserve_exact(len).map_err(|_| too_big())?;
            v.resize(len, false);
            Ok(v)
        };
        Ok(Recorder {
            rec: Recording {
                n,
                m,
                q,
                ny,
                nz,
                len: 0,
                t: zeros(1)?,
                x: zeros(n)?,
                u: zeros(m)?,
                v: zeros(m)?,
                x_m: zeros(n)?,
                x_hat: zeros(n)?,
                e: zeros(n)?,
                e_p: zeros(n)?,
                dk_x: zeros(m * n)?,
                dk_r: zeros(m * q)?,
                omega_p: zeros(n * m)?,
                lambda_hat: zeros(m * m)?,
                y: zeros(ny)?,
                y_m: zeros(ny)?,
                z: zeros(nz)?,
                u_at_limit: flags()?,
                u_rate_limited: flags()?,
                v_applied: zeros(m)?,
                limiter: owners()?,
            },
            every,
            next: 0,
        })
    }
}

/// Writes row `i` of width `w` (a compile-time constant on the fixed-size
/// paths, so the copy is a few moves rather than a `memcpy` call).
#[inline(always)]
fn put(dst: &mut [f64], i: usize, w: usize, src: &[f64]) {
    dst[i * w..(i + 1) * w].copy_from_slice(&src[..w]);
}

impl Recorder {
    #[inline(always)]
    fn record<C: ControlLaw, P: PlantModel, D: Dims>(&mut self, d: D, law: &C, s: &Sample<'_, P>) {
        let rec = &mut self.rec;
        let i = rec.len;
        let l = s.layout;
        let (n, m, q) = (d.n(), d.m(), d.q());
        let x = &s.y[l.x..l.x + n];
        let xm = &s.y[l.xm..l.xm + n];
        rec.t[i] = s.t;
        put(&mut rec.x, i, n, x);
        let u = &s.y[l.u..l.u + m];
        put(&mut rec.u, i, m, u);
        s.plant.limit_flags(
            u,
            s.v,
            &mut rec.u_at_limit[i * m..(i + 1) * m],
            &mut rec.u_rate_limited[i * m..(i + 1) * m],
        );
        put(&mut rec.v, i, m, s.v);
        let applied = &mut rec.v_applied[i * m..(i + 1) * m];
        s.plant.protect(s.v, applied);
        if let Some(p) = s.plant.protection() {
            for j in 0..m {
                rec.limiter[i * m + j] = p.owner(j, s.v[j]);
            }
        }
        put(&mut rec.x_m, i, n, xm);
        put(&mut rec.y, i, rec.ny, s.out);
        put(&mut rec.y_m, i, rec.ny, s.out_m);
        put(&mut rec.z, i, rec.nz, s.monitored);
        match law.adaptive_view(&s.y[l.c..l.len]) {
            Some(a) => {
                put(&mut rec.x_hat, i, n, a.x_hat);
                put(&mut rec.dk_x, i, m * n, a.dk_x);
                put(&mut rec.dk_r, i, m * q, a.dk_r);
                put(&mut rec.omega_p, i, n * m, a.omega_p);
                put(&mut rec.lambda_hat, i, m * m, a.lambda_hat);
            }
            None => {
                // No predictor or adaptive parameters: x̂ = x, ΔK = Ω_P = 0, Λ̂ = I
                // (already zero from allocation except x̂ and Λ̂).
                put(&mut rec.x_hat, i, n, x);
                for j in 0..m {
                    rec.lambda_hat[i * m * m + j * m + j] = 1.0;
                }
            }
        }
        rec.len += 1;
    }
}

impl<C: ControlLaw, P: PlantModel> Observer<C, P> for Recorder {
    #[inline(always)]
    fn wants(&self, k: usize) -> bool {
        k == self.next
    }

    fn observe(&mut self, law: &C, s: &Sample<'_, P>) {
        if s.k != self.next {
            return;
        }
        self.next += self.every;
        let l = s.layout;
        with_dims!((l.n, l.m, l.q), d => self.record(d, law, s))
    }
}

/// A finished or diverged run: the recording up to the last good sample and
/// the divergence error, if any.
pub struct RunOutcome {
    pub recording: Recording,
    pub diverged: Option<BomacError>,
}

/// Runs a whole simulation from x0 and records it (the public `bomac.simulate`).
///
/// Bad input is an `Err`; divergence is an `Ok` outcome carrying the partial
/// recording and the error, so callers keep what was computed.
pub fn simulate<C: ControlLaw, P: PlantModel>(
    stepper: &mut Stepper<C, P>,
    x0: &[f64],
    r: &[f64],
    d: Option<&[f64]>,
    opts: &RunOptions,
    record_every: usize,
) -> Result<RunOutcome> {
    let l = stepper.cl.layout;
    let steps = check_command(r, l.q)?;
    stepper.reset(x0)?;
    let mut rec = Recorder::new(RecordSizes::of(stepper), steps, record_every)?;
    let diverged = match run(stepper, r, d, opts, &mut rec) {
        Ok(_) => None,
        Err(e @ BomacError::Diverged { .. }) => Some(e),
        Err(e) => return Err(e),
    };
    // After `run`, whose flush-to-zero guard is dropped.
    rec.rec.fill_errors();
    Ok(RunOutcome {
        recording: rec.rec,
        diverged,
    })
}
