//! numpy → core conversions, done once per call. Any memory layout is
//! accepted (C, Fortran, strided): elements are read through ndarray views.

use nalgebra::DMatrix;
use numpy::{PyReadonlyArray1, PyReadonlyArray2};

pub(crate) fn mat(a: &PyReadonlyArray2<'_, f64>) -> DMatrix<f64> {
    let v = a.as_array();
    DMatrix::from_fn(v.nrows(), v.ncols(), |i, j| v[(i, j)])
}

pub(crate) fn vec1(a: &PyReadonlyArray1<'_, f64>) -> Vec<f64> {
    a.as_array().iter().copied().collect()
}
