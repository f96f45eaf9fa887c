//! The true plant with its slow actuator, and the reference model.

pub mod model;
pub use model::PlantModel;

use crate::error::{BomacError, Result};
use crate::linalg::{matvec, matvec_add};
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

/// The true plant ẋ = Aₜx + BₜΛₜ(sat(u) + d + Ω*ᵀx) and actuator
/// u̇ = rate-limit(εₜMₜ(u − v)), held inside its position limits.
#[derive(Clone, Debug)]
pub struct Plant {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) limits: Option<Limits>,
    pub(crate) noise: Option<SensorNoise>,
    /// Aₜ + BₜΛₜΩ*ᵀ (n×n): the uncertainty folded into the state matrix once.
    a_eff: Vec<f64>,
    /// BₜΛₜ (n×m).
    b_eff: Vec<f64>,
    /// εₜMₜ (m×m).
    act: Vec<f64>,
}

/// Parameters of [`Plant::new`]; `omega` (n×m) and `lambda` (m×m) default to
/// 0 and I; no limits and no noise by default.
#[derive(Clone, Debug)]
pub struct PlantParams {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub m: DMatrix<f64>,
    pub eps: f64,
    pub omega: Option<DMatrix<f64>>,
    pub lambda: Option<DMatrix<f64>>,
    pub limits: Option<Limits>,
    pub noise: Option<SensorNoise>,
}

impl PlantParams {
    /// The ideal plant: no uncertainty, limits or noise.
    pub fn ideal(a: DMatrix<f64>, b: DMatrix<f64>, m: DMatrix<f64>, eps: f64) -> Self {
        PlantParams {
            a,
            b,
            m,
            eps,
            omega: None,
            lambda: None,
            limits: None,
            noise: None,
        }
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
                format!("expected {m} values, got {}", v.len()),
            ));
        }
        if v.iter().any(|x| x.is_nan()) {
            return Err(BomacError::invalid(name, "contains NaN"));
        }
    }
    for i in 0..m {
        if l.u_min[i] >= l.u_max[i] {
            return Err(BomacError::invalid(
                "u_min",
                format!(
                    "channel {i}: u_min = {} must be < u_max = {}",
                    l.u_min[i], l.u_max[i]
                ),
            ));
        }
        if l.rate[i] <= 0.0 {
            return Err(BomacError::invalid(
                "u_rate",
                format!("channel {i}: must be > 0, got {}", l.rate[i]),
            ));
        }
    }
    Ok(())
}

impl Plant {
    pub fn new(p: &PlantParams) -> Result<Self> {
        let n = p.a.nrows();
        let m = p.b.ncols();
        checked("A", &p.a, n, n)?;
        checked("B", &p.b, n, m)?;
        checked("M", &p.m, m, m)?;
        check_positive("eps", p.eps)?;
        let lambda = match &p.lambda {
            Some(l) => {
                checked("Lambda", l, m, m)?;
                l.clone()
            }
            None => DMatrix::identity(m, m),
        };
        let b_eff = &p.b * &lambda;
        let a_eff = match &p.omega {
            Some(o) => {
                checked("Omega", o, n, m)?;
                &p.a + &b_eff * o.transpose()
            }
            None => p.a.clone(),
        };
        let act = &p.m * p.eps;
        if let Some(l) = &p.limits {
            check_limits(l, m)?;
        }
        if let Some(noise) = &p.noise {
            if noise.std.len() != n {
                return Err(BomacError::invalid(
                    "noise_std",
                    format!("expected {n} values, got {}", noise.std.len()),
                ));
            }
            if noise.std.iter().any(|s| !(s.is_finite() && *s >= 0.0)) {
                return Err(BomacError::invalid("noise_std", "must be finite and >= 0"));
            }
        }
        Ok(Plant {
            n,
            m,
            limits: p.limits.clone(),
            noise: p.noise.clone(),
            a_eff: crate::linalg::to_row_major(&a_eff),
            b_eff: crate::linalg::to_row_major(&b_eff),
            act: crate::linalg::to_row_major(&act),
        })
    }

    /// ẋ and u̇ for state (x, u), actuator command v and input disturbance d
    /// (empty for none). `scratch` holds m values.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn deriv(
        &self,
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
        let (u, v, du) = (&u[..m], &v[..m], &mut du[..m]);
        matvec(&self.a_eff, n, n, x, dx);
        // The plant sees the actuator inside its position limits, plus d.
        match &self.limits {
            None if d.is_empty() => matvec_add(&self.b_eff, n, m, u, dx),
            _ => {
                for i in 0..m {
                    let ui = match &self.limits {
                        Some(l) => u[i].clamp(l.u_min[i], l.u_max[i]),
                        None => u[i],
                    };
                    scratch[i] = ui + if d.is_empty() { 0.0 } else { d[i] };
                }
                matvec_add(&self.b_eff, n, m, scratch, dx);
            }
        }
        for i in 0..m {
            scratch[i] = u[i] - v[i];
        }
        matvec(&self.act, m, m, scratch, du);
        if let Some(l) = &self.limits {
            for i in 0..m {
                du[i] = du[i].clamp(-l.rate[i], l.rate[i]);
                if (u[i] >= l.u_max[i] && du[i] > 0.0) || (u[i] <= l.u_min[i] && du[i] < 0.0) {
                    du[i] = 0.0;
                }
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

/// The reference model ẋₘ = Aₘxₘ + Bₘr.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    pub(crate) n: usize,
    pub(crate) q: usize,
    am: Vec<f64>,
    bm: Vec<f64>,
}

impl ReferenceModel {
    pub fn new(am: &DMatrix<f64>, bm: &DMatrix<f64>) -> Result<Self> {
        let n = am.nrows();
        let q = bm.ncols();
        Ok(ReferenceModel {
            n,
            q,
            am: checked("Am", am, n, n)?,
            bm: checked("Bm", bm, n, q)?,
        })
    }

    #[inline(always)]
    pub(crate) fn deriv(&self, n: usize, q: usize, xm: &[f64], r: &[f64], dxm: &mut [f64]) {
        matvec(&self.am, n, n, xm, dxm);
        matvec_add(&self.bm, n, q, r, dxm);
    }
}
