//! Checked conversion of user matrices (nalgebra) into the flat row-major
//! storage of the step loop.

use crate::error::{BomacError, Bound, InvalidKind, Result};
use crate::linalg::to_row_major;
use nalgebra::DMatrix;

/// Checks that `m` is `rows`×`cols` and finite, and returns it row-major.
pub fn checked(name: &str, m: &DMatrix<f64>, rows: usize, cols: usize) -> Result<Vec<f64>> {
    if m.nrows() != rows || m.ncols() != cols {
        return Err(BomacError::invalid(
            name,
            InvalidKind::Shape {
                expected: (rows, cols),
                got: (m.nrows(), m.ncols()),
                note: None,
            },
        ));
    }
    check_finite(name, m.as_slice())?;
    Ok(to_row_major(m))
}

/// Checks that every entry is finite.
pub fn check_finite(name: &str, values: &[f64]) -> Result<()> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(BomacError::invalid(
            name,
            InvalidKind::NotFinite { got: None },
        ))
    }
}

/// Checks that a scalar is finite and strictly positive.
pub fn check_positive(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(BomacError::invalid(
            name,
            InvalidKind::NotPositive { got: value },
        ))
    }
}

/// Checks that each named scalar lies in (low, high] (NaN does not).
pub fn check_each_in(named: &[(&str, f64)], low: f64, high: f64) -> Result<()> {
    for &(name, value) in named {
        if !(value > low && value <= high) {
            return Err(BomacError::invalid(
                name,
                InvalidKind::OutOfRange {
                    low: Bound::Open(low),
                    high: Bound::Closed(high),
                    got: value,
                    unit: None,
                    what: None,
                },
            ));
        }
    }
    Ok(())
}

/// Checks that a scalar is finite and ≥ 0.
pub fn check_nonnegative(name: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(BomacError::invalid(
            name,
            InvalidKind::Negative { got: value },
        ))
    }
}
