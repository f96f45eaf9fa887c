//! The reference model ẋₘ = Aₘxₘ + Bₘr that the controller's tracking error
//! is taken against (the paper's (5)): part of the controller, integrated
//! with the closed loop.

use crate::error::{BomacError, InvalidKind, Result};
use crate::linalg::{matvec, matvec_add};
use crate::matrix::checked;
use nalgebra::DMatrix;

/// The reference model ẋₘ = Aₘxₘ + Bₘr.
#[derive(Clone, Debug)]
pub struct ReferenceModel {
    pub(crate) n: usize,
    pub(crate) q: usize,
    pub(crate) am: Vec<f64>,
    pub(crate) bm: Vec<f64>,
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

    /// Checks that this model has the controller's n states and q commands.
    pub(crate) fn check_sizes(&self, n: usize, q: usize) -> Result<()> {
        if self.n != n || self.q != q {
            return Err(BomacError::invalid(
                "reference model",
                InvalidKind::Mismatch {
                    ours: vec![("n", self.n), ("q", self.q)],
                    other: "the controller",
                    theirs: vec![("n", n), ("q", q)],
                },
            ));
        }
        Ok(())
    }
}
