//! Small dense kernels on flat row-major slices, used inside the step loop.
//!
//! Each kernel re-slices its operands to the exact length first: with
//! compile-time sizes (see `dims`) that lets LLVM drop the bounds checks and
//! unroll. None of them allocates.

/// Hands `store` each yᵢ and (A x)ᵢ, A is rows×cols: the one loop of
/// `matvec` and `matvec_add`, which differ only in how they store.
#[inline(always)]
fn matvec_into(
    a: &[f64],
    rows: usize,
    cols: usize,
    x: &[f64],
    y: &mut [f64],
    store: impl Fn(&mut f64, f64),
) {
    let a = &a[..rows * cols];
    let x = &x[..cols];
    let y = &mut y[..rows];
    for i in 0..rows {
        let row = &a[i * cols..(i + 1) * cols];
        let mut s = 0.0;
        for j in 0..cols {
            s += row[j] * x[j];
        }
        store(&mut y[i], s);
    }
}

/// y = A x, A is rows×cols.
#[inline(always)]
pub fn matvec(a: &[f64], rows: usize, cols: usize, x: &[f64], y: &mut [f64]) {
    matvec_into(a, rows, cols, x, y, |yi, s| *yi = s);
}

/// y += A x, A is rows×cols.
#[inline(always)]
pub fn matvec_add(a: &[f64], rows: usize, cols: usize, x: &[f64], y: &mut [f64]) {
    matvec_into(a, rows, cols, x, y, |yi, s| *yi += s);
}

/// y = Aᵀ x, A is rows×cols (x has `rows` entries, y has `cols`).
#[inline(always)]
pub fn matvec_t(a: &[f64], rows: usize, cols: usize, x: &[f64], y: &mut [f64]) {
    let a = &a[..rows * cols];
    let x = &x[..rows];
    let y = &mut y[..cols];
    for yj in y.iter_mut() {
        *yj = 0.0;
    }
    for i in 0..rows {
        let row = &a[i * cols..(i + 1) * cols];
        let xi = x[i];
        for j in 0..cols {
            y[j] += row[j] * xi;
        }
    }
}

/// out = alpha · a bᵀ (len(a)×len(b), row-major).
#[inline(always)]
pub fn outer(alpha: f64, a: &[f64], rows: usize, b: &[f64], cols: usize, out: &mut [f64]) {
    let a = &a[..rows];
    let b = &b[..cols];
    let out = &mut out[..rows * cols];
    for i in 0..rows {
        let ai = alpha * a[i];
        let row = &mut out[i * cols..(i + 1) * cols];
        for j in 0..cols {
            row[j] = ai * b[j];
        }
    }
}

/// Row-major copy of a nalgebra matrix.
pub fn to_row_major(m: &nalgebra::DMatrix<f64>) -> Vec<f64> {
    let mut out = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            out.push(m[(i, j)]);
        }
    }
    out
}
