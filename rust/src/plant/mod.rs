//! The true plant with its slow actuator (the reference model is the
//! controller's: `crate::controller::ReferenceModel`).

pub mod any;
pub mod linear;
pub mod model;
pub mod protection;
pub use any::{AnyPlant, SharedModel};
pub use linear::LinearPlant;
pub use model::PlantModel;
pub use protection::{Protection, Regulator, Schedule, Side};

use crate::error::{BomacError, Bound, InvalidKind, Result};
use crate::linalg::matvec;
use crate::matrix::{check_positive, checked};
use nalgebra::DMatrix;

/// Actuator limits per channel, in the normalised units of u: position
/// u_min ≤ u ≤ u_max and rate |u̇| ≤ rate (±∞ for none).
#[derive(Clone, Debug, PartialEq)]
pub struct Limits {
    pub u_min: Vec<f64>,
    pub u_max: Vec<f64>,
    pub rate: Vec<f64>,
}

/// Zero-mean Gaussian noise on the measured x, std per state, seeded.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorNoise {
    pub std: Vec<f64>,
    pub seed: u64,
}

/// The true plant with its slow actuator: ẋ = f(t, x, sat(u) + d) from the
/// dynamics `P`, and u̇ = rate-limit(εₜMₜ(u − v)), held inside the position
/// limits (2). Sensor noise is drawn by the stepper from `noise`.
#[derive(Clone, Debug)]
pub struct Plant<P = LinearPlant> {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) limits: Option<Limits>,
    pub(crate) noise: Option<SensorNoise>,
    /// εₜMₜ (m×m).
    pub(crate) act: Vec<f64>,
    /// (εₜMₜ)⁻¹, to recover the command the actuator achieved from u̇ (the
    /// hedge of docs/theory.md, "Limit protection").
    pub(crate) act_inv: Vec<f64>,
    /// Limit protection between the controller and the actuator.
    pub(crate) protection: Option<Protection>,
    /// Whether a position or rate limit changed u̇ in the last [`Plant::deriv`]
    /// (what [`Plant::achieved`] needs to know, without computing u̇ again).
    actuator_limited: bool,
    /// ẋ = f(t, x, u) and the outputs.
    pub dynamics: P,
}

/// Parameters of [`Plant::new`], the linear plant (1) with optional output
/// matrix C (q×n; None means y = x). `omega` (n×m) and `lambda` (m×m) default
/// to 0 and I; no limits and no noise by default.
#[derive(Clone, Debug)]
pub struct PlantParams {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub m: DMatrix<f64>,
    pub eps: f64,
    pub omega: Option<DMatrix<f64>>,
    pub lambda: Option<DMatrix<f64>>,
    pub c: Option<DMatrix<f64>>,
    pub limits: Option<Limits>,
    pub noise: Option<SensorNoise>,
}

impl PlantParams {
    /// The ideal plant: no uncertainty, limits or noise, y = x.
    pub fn ideal(a: DMatrix<f64>, b: DMatrix<f64>, m: DMatrix<f64>, eps: f64) -> Self {
        PlantParams {
            a,
            b,
            m,
            eps,
            omega: None,
            lambda: None,
            c: None,
            limits: None,
            noise: None,
        }
    }
}

/// The sensor noise's standard deviation as an actuator holds it, before it
/// meets a plant: one for every state, or one per state.
#[derive(Clone, Debug, PartialEq)]
pub enum NoiseStd {
    All(f64),
    PerState(Vec<f64>),
}

/// The actuator and sensor parts shared by every plant: M (m×m), ε, limits
/// and noise. An option is a field here, with its default in
/// [`ActuatorParams::new`] (outside the crate the only way to build one:
/// `non_exhaustive`, so a new field breaks no caller), its check in
/// [`ActuatorParams::check_against`], and it acts in [`Plant::deriv`] (or,
/// for the noise, through [`Plant::with_dynamics`] in the stepper); it is
/// parsed by name in `python/actuator.rs`.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct ActuatorParams {
    pub m: DMatrix<f64>,
    pub eps: f64,
    pub limits: Option<Limits>,
    /// None: no noise (nor does an all-zero std make any).
    pub noise: Option<NoiseStd>,
    pub noise_seed: u64,
}

impl ActuatorParams {
    /// M and ε, without limits or noise.
    pub fn new(m: DMatrix<f64>, eps: f64) -> Self {
        ActuatorParams {
            m,
            eps,
            limits: None,
            noise: None,
            noise_seed: 0,
        }
    }

    /// Checks what needs no plant: M square and finite, ε > 0, one limit
    /// per input (u_min < u_max, rate > 0, no NaN) and noise std finite ≥ 0.
    pub fn check(&self) -> Result<()> {
        self.check_against(self.m.nrows(), None)
    }

    /// [`ActuatorParams::check`] against a plant of `m` inputs and (when
    /// given) `n` states: M is m×m and a per-state noise std has n values.
    pub fn check_against(&self, m: usize, n: Option<usize>) -> Result<()> {
        checked("M", &self.m, m, m)?;
        check_positive("eps", self.eps)?;
        if let Some(l) = &self.limits {
            check_limits(l, m)?;
        }
        if let Some(noise) = &self.noise {
            check_noise(noise, n)?;
        }
        Ok(())
    }

    /// The limits a plant applies: None when no limit is finite.
    fn plant_limits(&self) -> Option<Limits> {
        self.limits.clone().filter(|l| {
            l.u_min
                .iter()
                .chain(&l.u_max)
                .chain(&l.rate)
                .any(|v| v.is_finite())
        })
    }

    /// The sensor noise of a plant of `n` states (checked against a plant of
    /// `m` inputs and n states first): None without noise or when every std is 0.
    pub fn noise_for(&self, n: usize, m: usize) -> Result<Option<SensorNoise>> {
        self.check_against(m, Some(n))?;
        let std = match &self.noise {
            None => return Ok(None),
            Some(NoiseStd::All(s)) => vec![*s; n],
            Some(NoiseStd::PerState(v)) => v.clone(),
        };
        Ok(std.iter().any(|s| *s != 0.0).then_some(SensorNoise {
            std,
            seed: self.noise_seed,
        }))
    }
}

fn check_limits(l: &Limits, m: usize) -> Result<()> {
    for (name, v) in [
        ("u_min", &l.u_min),
        ("u_max", &l.u_max),
        ("u_rate", &l.rate),
    ] {
        if v.len() != m {
            return Err(BomacError::invalid(
                name,
                InvalidKind::Length {
                    expected: m,
                    got: v.len(),
                    each: None,
                },
            ));
        }
        if v.iter().any(|x| x.is_nan()) {
            return Err(BomacError::invalid(name, InvalidKind::Nan));
        }
    }
    for i in 0..m {
        if l.u_min[i] >= l.u_max[i] {
            return Err(BomacError::invalid(
                "u_min",
                InvalidKind::Order {
                    low: ("u_min", l.u_min[i]),
                    high: ("u_max", l.u_max[i]),
                }
                .at(format!("channel {i}")),
            ));
        }
        if l.rate[i] <= 0.0 {
            // > 0, and +inf for no limit.
            return Err(BomacError::invalid(
                "u_rate",
                InvalidKind::OutOfRange {
                    low: Bound::Open(0.0),
                    high: Bound::Unbounded,
                    got: l.rate[i],
                    unit: None,
                    what: None,
                }
                .at(format!("channel {i}")),
            ));
        }
    }
    Ok(())
}

/// Finite ≥ 0, and one per state of a plant of `n` states (when given).
fn check_noise(noise: &NoiseStd, n: Option<usize>) -> Result<()> {
    let bad = |s: f64| !(s.is_finite() && s >= 0.0);
    match noise {
        NoiseStd::All(s) if bad(*s) => Err(BomacError::invalid(
            "noise_std",
            InvalidKind::Negative { got: *s },
        )),
        NoiseStd::All(_) => Ok(()),
        NoiseStd::PerState(std) => {
            if let Some(n) = n.filter(|n| *n != std.len()) {
                return Err(BomacError::invalid(
                    "noise_std",
                    InvalidKind::Length {
                        expected: n,
                        got: std.len(),
                        each: None,
                    },
                ));
            }
            match std.iter().enumerate().find(|(_, s)| bad(**s)) {
                Some((i, &s)) => Err(BomacError::invalid(
                    "noise_std",
                    InvalidKind::Negative { got: s }.at(format!("state {i}")),
                )),
                None => Ok(()),
            }
        }
    }
}

impl Plant<LinearPlant> {
    /// The linear plant (1) with its actuator.
    pub fn new(p: &PlantParams) -> Result<Self> {
        let dynamics = LinearPlant::new(
            &p.a,
            &p.b,
            p.omega.as_ref(),
            p.lambda.as_ref(),
            p.c.as_ref(),
        )?;
        let noise = p.noise.as_ref();
        Plant::with_dynamics(
            dynamics,
            &ActuatorParams {
                limits: p.limits.clone(),
                noise: noise.map(|s| NoiseStd::PerState(s.std.clone())),
                noise_seed: noise.map_or(0, |s| s.seed),
                ..ActuatorParams::new(p.m.clone(), p.eps)
            },
        )
    }
}

impl<P: PlantModel> Plant<P> {
    /// Any dynamics behind the slow actuator (2).
    pub fn with_dynamics(dynamics: P, a: &ActuatorParams) -> Result<Self> {
        let (n, m) = (dynamics.n(), dynamics.m());
        let noise = a.noise_for(n, m)?;
        Ok(Plant {
            n,
            m,
            limits: a.plant_limits(),
            noise,
            act: crate::linalg::to_row_major(&(&a.m * a.eps)),
            act_inv: crate::linalg::to_row_major(
                &(&a.m * a.eps).try_inverse().ok_or_else(|| {
                    BomacError::invalid("M", InvalidKind::Singular { what: None })
                })?,
            ),
            protection: None,
            actuator_limited: false,
            dynamics,
        })
    }

    /// The same actuator in front of other dynamics (e.g. [`AnyPlant`]).
    pub fn map_dynamics<Q: PlantModel>(self, f: impl FnOnce(P) -> Q) -> Plant<Q> {
        Plant {
            n: self.n,
            m: self.m,
            limits: self.limits,
            noise: self.noise,
            act: self.act,
            act_inv: self.act_inv,
            protection: self.protection,
            actuator_limited: false,
            dynamics: f(self.dynamics),
        }
    }

    /// Puts limit protection between the controller and the actuator (its
    /// limiters checked against this plant's inputs and monitored outputs).
    pub fn set_protection(&mut self, p: Option<Protection>) -> Result<()> {
        if let Some(p) = &p {
            let (m, nz) = (self.m, self.dynamics.n_monitored());
            if p.lo.len() != m || p.z.len() != nz {
                let sizes =
                    |inputs, monitored| vec![("inputs", inputs), ("monitored outputs", monitored)];
                return Err(BomacError::invalid(
                    "protection",
                    InvalidKind::Mismatch {
                        ours: sizes(p.lo.len(), p.z.len()),
                        other: "the plant",
                        theirs: sizes(m, nz),
                    },
                ));
            }
        }
        self.protection = p;
        Ok(())
    }

    /// The limit protection, if any.
    pub fn protection(&self) -> Option<&Protection> {
        self.protection.as_ref()
    }

    /// Whether the adaptive law is hedged against what the limits take.
    #[inline(always)]
    pub(crate) fn hedged(&self) -> bool {
        self.protection.as_ref().is_some_and(|p| p.hedge)
    }

    /// A new control frame: the limiters' bounds from the monitored outputs
    /// at (x, u).
    pub(crate) fn refresh_protection(&mut self, x: &[f64], u: &[f64]) {
        if let Some(p) = &mut self.protection {
            self.dynamics.monitored(x, u, &mut p.z);
            p.update(u);
        }
    }

    /// The command after protection (a copy of v without it).
    #[inline(always)]
    pub(crate) fn protect(&self, v: &[f64], out: &mut [f64]) {
        match &self.protection {
            Some(p) => p.apply(v, out),
            None => out.copy_from_slice(v),
        }
    }

    /// The command the actuator achieved: v_a = u − (εₜMₜ)⁻¹u̇, which is the
    /// protected command itself unless a position or rate limit acted.
    #[inline(always)]
    pub(crate) fn achieved(&self, u: &[f64], du: &[f64], v_prot: &[f64], out: &mut [f64]) {
        let m = self.m;
        if !self.actuator_limited {
            // Exactly the protected command where no actuator limit acted,
            // so a hedge that has nothing to hedge is exactly zero.
            out[..m].copy_from_slice(&v_prot[..m]);
            return;
        }
        crate::linalg::matvec(&self.act_inv, m, m, &du[..m], &mut out[..m]);
        for i in 0..m {
            out[i] = u[i] - out[i];
        }
    }

    /// Number of tracked outputs.
    pub fn q(&self) -> usize {
        self.dynamics.q()
    }

    /// ẋ and u̇ at time t for state (x, u), actuator command v and input
    /// disturbance d (empty for none). `scratch` holds m values.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn deriv(
        &mut self,
        t: f64,
        n: usize,
        m: usize,
        x: &[f64],
        u: &[f64],
        v: &[f64],
        d: &[f64],
        scratch: &mut [f64],
        dx: &mut [f64],
        du: &mut [f64],
    ) {
        let scratch = &mut scratch[..m];
        let (x, dx) = (&x[..n], &mut dx[..n]);
        let (u, v, du) = (&u[..m], &v[..m], &mut du[..m]);
        // The plant sees the actuator inside its position limits, plus d.
        match &self.limits {
            None if d.is_empty() => self.dynamics.derivative(t, x, u, dx),
            _ => {
                for i in 0..m {
                    let ui = match &self.limits {
                        Some(l) => u[i].clamp(l.u_min[i], l.u_max[i]),
                        None => u[i],
                    };
                    scratch[i] = ui + if d.is_empty() { 0.0 } else { d[i] };
                }
                self.dynamics.derivative(t, x, scratch, dx);
            }
        }
        for i in 0..m {
            scratch[i] = u[i] - v[i];
        }
        matvec(&self.act, m, m, scratch, du);
        self.actuator_limited = false;
        if let Some(l) = &self.limits {
            for i in 0..m {
                let raw = du[i];
                du[i] = du[i].clamp(-l.rate[i], l.rate[i]);
                if (u[i] >= l.u_max[i] && du[i] > 0.0) || (u[i] <= l.u_min[i] && du[i] < 0.0) {
                    du[i] = 0.0;
                }
                self.actuator_limited |= du[i] != raw;
            }
        }
    }

    /// Which limits are active at (u, v): position (at or beyond a bound) and
    /// rate (the unlimited rate exceeds the limit), per channel.
    pub(crate) fn limit_flags(
        &self,
        u: &[f64],
        v: &[f64],
        position: &mut [bool],
        rate: &mut [bool],
    ) {
        let m = self.m;
        let Some(l) = &self.limits else {
            position[..m].fill(false);
            rate[..m].fill(false);
            return;
        };
        for i in 0..m {
            position[i] = u[i] >= l.u_max[i] || u[i] <= l.u_min[i];
            let mut raw = 0.0;
            for j in 0..m {
                raw += self.act[i * m + j] * (u[j] - v[j]);
            }
            rate[i] = raw.abs() > l.rate[i];
        }
    }
}
