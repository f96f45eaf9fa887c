//! LTI controllers with input [r; x] and output v.

use super::{AdaptiveView, ControlLaw, LawSignals};
use crate::dims::Dims;
use crate::error::Result;
use crate::linalg::{matvec, matvec_add};
use crate::matrix::checked;
use nalgebra::DMatrix;

/// An LTI controller ẋ_c = A_c x_c + B_c [r; x], v = C_c x_c + D_c [r; x].
#[derive(Clone, Debug)]
pub struct StateSpaceLaw {
    n: usize,
    m: usize,
    q: usize,
    nc: usize,
    a: Vec<f64>,
    b: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    /// [r; x] of the current evaluation.
    input: Vec<f64>,
}

impl StateSpaceLaw {
    /// `n`, `q`: plant states and commands (the input is [r; x], q + n long).
    pub fn new(
        a_c: &DMatrix<f64>,
        b_c: &DMatrix<f64>,
        c_c: &DMatrix<f64>,
        d_c: &DMatrix<f64>,
        n: usize,
        q: usize,
    ) -> Result<Self> {
        let nc = a_c.nrows();
        let m = d_c.nrows();
        let p = q + n;
        Ok(StateSpaceLaw {
            n,
            m,
            q,
            nc,
            a: checked("A_c", a_c, nc, nc)?,
            b: checked("B_c", b_c, nc, p)?,
            c: checked("C_c", c_c, m, nc)?,
            d: checked("D_c", d_c, m, p)?,
            input: vec![0.0; p],
        })
    }
}

impl ControlLaw for StateSpaceLaw {
    fn sizes(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.q)
    }
    fn n_states(&self) -> usize {
        self.nc
    }
    fn init_states(&self, _x0: &[f64], c: &mut [f64]) {
        for v in c.iter_mut() {
            *v = 0.0;
        }
    }
    #[inline(always)]
    fn control<D: Dims>(&self, d: D, x: &[f64], r: &[f64], c: &[f64], v: &mut [f64]) {
        let (n, m, q) = (d.n(), d.m(), d.q());
        let p = q + n;
        // D_c [r; x] without building [r; x]: split D_c's columns.
        let v = &mut v[..m];
        for i in 0..m {
            let row = &self.d[i * p..(i + 1) * p];
            let mut s = 0.0;
            for j in 0..q {
                s += row[j] * r[j];
            }
            for j in 0..n {
                s += row[q + j] * x[j];
            }
            v[i] = s;
        }
        matvec_add(&self.c, m, self.nc, c, v);
    }
    #[inline(always)]
    fn derivative<D: Dims>(&mut self, d: D, s: LawSignals<'_>, c: &[f64], dc: &mut [f64]) {
        let (n, q) = (d.n(), d.q());
        self.input[..q].copy_from_slice(&s.r[..q]);
        self.input[q..q + n].copy_from_slice(&s.x[..n]);
        matvec(&self.a, self.nc, self.nc, c, dc);
        matvec_add(&self.b, self.nc, q + n, &self.input, dc);
    }
    fn adaptive_view<'a>(&self, _c: &'a [f64]) -> Option<AdaptiveView<'a>> {
        None
    }
}
