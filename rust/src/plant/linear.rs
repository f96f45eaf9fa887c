//! The linear plant (1): ẋ = Aₜx + BₜΛₜ(u + Ω*ᵀx), y = C x.

use super::model::PlantModel;
use crate::error::Result;
use crate::linalg::{matvec, matvec_add, to_row_major};
use crate::matrix::checked;
use nalgebra::DMatrix;

/// The linear plant with its uncertainty folded in once: ẋ = A_eff x + B_eff u
/// with A_eff = Aₜ + BₜΛₜΩ*ᵀ and B_eff = BₜΛₜ.
#[derive(Clone, Debug)]
pub struct LinearPlant {
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) q: usize,
    /// Aₜ + BₜΛₜΩ*ᵀ (n×n).
    pub(crate) a_eff: Vec<f64>,
    /// BₜΛₜ (n×m).
    pub(crate) b_eff: Vec<f64>,
    /// C (q×n), or None for y = x.
    pub(crate) c: Option<Vec<f64>>,
}

impl LinearPlant {
    /// `omega` (n×m) and `lambda` (m×m) default to 0 and I, `c` to y = x.
    pub fn new(
        a: &DMatrix<f64>,
        b: &DMatrix<f64>,
        omega: Option<&DMatrix<f64>>,
        lambda: Option<&DMatrix<f64>>,
        c: Option<&DMatrix<f64>>,
    ) -> Result<Self> {
        let n = a.nrows();
        let m = b.ncols();
        checked("A", a, n, n)?;
        checked("B", b, n, m)?;
        let lambda = match lambda {
            Some(l) => {
                checked("Lambda", l, m, m)?;
                l.clone()
            }
            None => DMatrix::identity(m, m),
        };
        let b_eff = b * &lambda;
        let a_eff = match omega {
            Some(o) => {
                checked("Omega", o, n, m)?;
                a + &b_eff * o.transpose()
            }
            None => a.clone(),
        };
        let (q, c) = match c {
            Some(c) => {
                if c.nrows() == 0 {
                    return Err(crate::BomacError::invalid(
                        "C",
                        crate::InvalidKind::TooFew {
                            min: 1,
                            got: 0,
                            what: "row",
                        },
                    ));
                }
                (c.nrows(), Some(checked("C", c, c.nrows(), n)?))
            }
            None => (n, None),
        };
        Ok(LinearPlant {
            n,
            m,
            q,
            a_eff: to_row_major(&a_eff),
            b_eff: to_row_major(&b_eff),
            c,
        })
    }
}

impl PlantModel for LinearPlant {
    fn sizes(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.q)
    }
    /// The sizes come from the slices, which the loop cuts at compile-time
    /// lengths on the fixed-size paths: the products then unroll.
    #[inline(always)]
    fn derivative(&mut self, _t: f64, x: &[f64], u: &[f64], dx: &mut [f64]) {
        let (n, m) = (x.len(), u.len());
        matvec(&self.a_eff, n, n, x, dx);
        matvec_add(&self.b_eff, n, m, u, dx);
    }
    #[inline(always)]
    fn outputs(&mut self, x: &[f64], _u: &[f64], y: &mut [f64]) {
        match &self.c {
            None => y[..x.len()].copy_from_slice(x),
            Some(c) => matvec(c, self.q, x.len(), x, y),
        }
    }
    fn as_linear(&self) -> Option<&LinearPlant> {
        Some(self)
    }
}
