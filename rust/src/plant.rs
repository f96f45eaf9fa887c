//! The true plant with its slow actuator, and the reference model.

use crate::error::Result;
use crate::linalg::{matvec, matvec_add};
use crate::matrix::{check_positive, checked};
use nalgebra::DMatrix;

/// The true plant ẋ = Aₜx + BₜΛₜ(u + Ω*ᵀx) and actuator u̇ = εₜMₜ(u − v).
#[derive(Clone, Debug)]
pub struct Plant {
    pub(crate) n: usize,
    pub(crate) m: usize,
    /// Aₜ + BₜΛₜΩ*ᵀ (n×n): the uncertainty folded into the state matrix once.
    a_eff: Vec<f64>,
    /// BₜΛₜ (n×m).
    b_eff: Vec<f64>,
    /// εₜMₜ (m×m).
    act: Vec<f64>,
}

/// Parameters of [`Plant::new`]; `omega` (n×m) and `lambda` (m×m) default to 0 and I.
#[derive(Clone, Debug)]
pub struct PlantParams {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub m: DMatrix<f64>,
    pub eps: f64,
    pub omega: Option<DMatrix<f64>>,
    pub lambda: Option<DMatrix<f64>>,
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
        Ok(Plant {
            n,
            m,
            a_eff: crate::linalg::to_row_major(&a_eff),
            b_eff: crate::linalg::to_row_major(&b_eff),
            act: crate::linalg::to_row_major(&act),
        })
    }

    /// ẋ and u̇ for state (x, u) and actuator command v. `scratch` holds m values.
    #[inline(always)]
    pub(crate) fn deriv(
        &self,
        n: usize,
        m: usize,
        x: &[f64],
        u: &[f64],
        v: &[f64],
        scratch: &mut [f64],
        dx: &mut [f64],
        du: &mut [f64],
    ) {
        matvec(&self.a_eff, n, n, x, dx);
        matvec_add(&self.b_eff, n, m, u, dx);
        let diff = &mut scratch[..m];
        for i in 0..m {
            diff[i] = u[i] - v[i];
        }
        matvec(&self.act, m, m, diff, du);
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
