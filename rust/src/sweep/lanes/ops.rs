//! The kernels of `crate::linalg` on lanes: every entry is a [`V`], one value
//! per case, and each lane sees exactly the scalar kernel's floating-point
//! operations in the scalar kernel's order, so a lane reproduces its case's
//! scalar run bit for bit.

use super::V;

/// a·b + c: one fused rounding in the kernel builds with FMA (`F`), the
/// scalar path's two roundings otherwise.
#[inline(always)]
pub fn madd<const F: bool>(a: f64, b: f64, c: f64) -> f64 {
    if F {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// A lane vector with every lane equal to `s` (a quantity shared by the cases).
#[inline(always)]
pub fn splat<const W: usize>(s: f64) -> V<W> {
    [s; W]
}

/// Row i of A times a vector whose entry j in lane l is `x(j, l)`: the
/// scalar kernel's sum, in its order, in every lane.
#[inline(always)]
fn row_sum<const F: bool, const W: usize>(
    a: &[V<W>],
    i: usize,
    cols: usize,
    x: impl Fn(usize, usize) -> f64,
) -> V<W> {
    let mut s = [0.0; W];
    for j in 0..cols {
        for l in 0..W {
            s[l] = madd::<F>(a[i * cols + j][l], x(j, l), s[l]);
        }
    }
    s
}

/// y[i] += s, lane by lane.
#[inline(always)]
fn add_to<const W: usize>(y: &mut V<W>, s: V<W>) {
    for l in 0..W {
        y[l] += s[l];
    }
}

/// y = A x, A rows×cols.
#[inline(always)]
pub fn matvec<const F: bool, const W: usize>(
    a: &[V<W>],
    rows: usize,
    cols: usize,
    x: &[V<W>],
    y: &mut [V<W>],
) {
    let (a, x, y) = (&a[..rows * cols], &x[..cols], &mut y[..rows]);
    for (i, yi) in y.iter_mut().enumerate() {
        *yi = row_sum::<F, W>(a, i, cols, |j, l| x[j][l]);
    }
}

/// y += A x, A rows×cols (the row's sum first, then added, as the scalar kernel).
#[inline(always)]
pub fn matvec_add<const F: bool, const W: usize>(
    a: &[V<W>],
    rows: usize,
    cols: usize,
    x: &[V<W>],
    y: &mut [V<W>],
) {
    let (a, x, y) = (&a[..rows * cols], &x[..cols], &mut y[..rows]);
    for (i, yi) in y.iter_mut().enumerate() {
        add_to(yi, row_sum::<F, W>(a, i, cols, |j, l| x[j][l]));
    }
}

/// y += A r for a vector r shared by the lanes (the command).
#[inline(always)]
pub fn matvec_add_shared<const F: bool, const W: usize>(
    a: &[V<W>],
    rows: usize,
    cols: usize,
    r: &[f64],
    y: &mut [V<W>],
) {
    let (a, r, y) = (&a[..rows * cols], &r[..cols], &mut y[..rows]);
    for (i, yi) in y.iter_mut().enumerate() {
        add_to(yi, row_sum::<F, W>(a, i, cols, |j, _| r[j]));
    }
}

/// y = A r for a shared vector r.
#[inline(always)]
pub fn matvec_shared<const F: bool, const W: usize>(
    a: &[V<W>],
    rows: usize,
    cols: usize,
    r: &[f64],
    y: &mut [V<W>],
) {
    let (a, r, y) = (&a[..rows * cols], &r[..cols], &mut y[..rows]);
    for (i, yi) in y.iter_mut().enumerate() {
        *yi = row_sum::<F, W>(a, i, cols, |j, _| r[j]);
    }
}

/// y = Aᵀ x, A rows×cols.
#[inline(always)]
pub fn matvec_t<const F: bool, const W: usize>(
    a: &[V<W>],
    rows: usize,
    cols: usize,
    x: &[V<W>],
    y: &mut [V<W>],
) {
    let (a, x, y) = (&a[..rows * cols], &x[..rows], &mut y[..cols]);
    for yj in y.iter_mut() {
        *yj = [0.0; W];
    }
    for i in 0..rows {
        for j in 0..cols {
            for l in 0..W {
                y[j][l] = madd::<F>(a[i * cols + j][l], x[i][l], y[j][l]);
            }
        }
    }
}

/// out = alpha · a bᵀ, alpha per lane.
#[inline(always)]
pub fn outer<const W: usize>(
    alpha: V<W>,
    a: &[V<W>],
    rows: usize,
    b: &[V<W>],
    cols: usize,
    out: &mut [V<W>],
) {
    let (a, b, out) = (&a[..rows], &b[..cols], &mut out[..rows * cols]);
    for i in 0..rows {
        let mut ai = [0.0; W];
        for l in 0..W {
            ai[l] = alpha[l] * a[i][l];
        }
        for j in 0..cols {
            for l in 0..W {
                out[i * cols + j][l] = ai[l] * b[j][l];
            }
        }
    }
}

/// `f64::clamp` per lane, written as its two comparisons so it needs no
/// assertion in the loop (the bounds were checked when the plant was built).
#[inline(always)]
pub fn clamp<const W: usize>(x: V<W>, lo: V<W>, hi: V<W>) -> V<W> {
    let mut out = x;
    for l in 0..W {
        if out[l] < lo[l] {
            out[l] = lo[l];
        }
        if out[l] > hi[l] {
            out[l] = hi[l];
        }
    }
    out
}
