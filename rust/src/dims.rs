//! Problem sizes (n states, m inputs, q commands) as a type parameter.
//!
//! The step loop is written once, over flat row-major slices, with loop bounds
//! taken from a [`Dims`] value. For the common small square sizes the bounds
//! are compile-time constants ([`Fixed`]), so LLVM unrolls the tiny matrix
//! products and removes bounds checks; every other size uses [`Dynamic`].
//! Same code, same floating-point operations in the same order: both paths
//! give bit-identical results (tested).

/// Sizes of one closed loop.
pub trait Dims: Copy + Send + Sync {
    /// Whether the sizes are compile-time constants.
    const FIXED: bool;
    fn n(self) -> usize;
    fn m(self) -> usize;
    fn q(self) -> usize;
}

/// Sizes known at compile time.
#[derive(Clone, Copy, Debug, Default)]
pub struct Fixed<const N: usize, const M: usize, const Q: usize>;

impl<const N: usize, const M: usize, const Q: usize> Dims for Fixed<N, M, Q> {
    const FIXED: bool = true;
    #[inline(always)]
    fn n(self) -> usize {
        N
    }
    #[inline(always)]
    fn m(self) -> usize {
        M
    }
    #[inline(always)]
    fn q(self) -> usize {
        Q
    }
}

/// Sizes known only at run time.
#[derive(Clone, Copy, Debug)]
pub struct Dynamic {
    pub n: usize,
    pub m: usize,
    pub q: usize,
}

impl Dims for Dynamic {
    const FIXED: bool = false;
    #[inline(always)]
    fn n(self) -> usize {
        self.n
    }
    #[inline(always)]
    fn m(self) -> usize {
        self.m
    }
    #[inline(always)]
    fn q(self) -> usize {
        self.q
    }
}

/// The sizes with a compile-time path: n ≤ 4 states with m = q ∈ {1, 2, n}
/// inputs and commands, the usual square-command MRAC shapes. Kept in step
/// with the arms of `with_dims!` (tested); each one compiles the whole step
/// loop once more.
pub const FIXED_SIZES: [(usize, usize, usize); 9] = [
    (1, 1, 1),
    (2, 1, 1),
    (2, 2, 2),
    (3, 1, 1),
    (3, 2, 2),
    (3, 3, 3),
    (4, 1, 1),
    (4, 2, 2),
    (4, 4, 4),
];

/// Runs `$body` with `$d` bound to the [`Fixed`] size type for (n, m, q) if
/// it is one of [`FIXED_SIZES`], else to [`Dynamic`].
#[macro_export]
macro_rules! with_dims {
    (($n:expr, $m:expr, $q:expr), $d:ident => $body:expr) => {{
        match ($n, $m, $q) {
            (1, 1, 1) => {
                let $d = $crate::dims::Fixed::<1, 1, 1>;
                $body
            }
            (2, 1, 1) => {
                let $d = $crate::dims::Fixed::<2, 1, 1>;
                $body
            }
            (2, 2, 2) => {
                let $d = $crate::dims::Fixed::<2, 2, 2>;
                $body
            }
            (3, 1, 1) => {
                let $d = $crate::dims::Fixed::<3, 1, 1>;
                $body
            }
            (3, 2, 2) => {
                let $d = $crate::dims::Fixed::<3, 2, 2>;
                $body
            }
            (3, 3, 3) => {
                let $d = $crate::dims::Fixed::<3, 3, 3>;
                $body
            }
            (4, 1, 1) => {
                let $d = $crate::dims::Fixed::<4, 1, 1>;
                $body
            }
            (4, 2, 2) => {
                let $d = $crate::dims::Fixed::<4, 2, 2>;
                $body
            }
            (4, 4, 4) => {
                let $d = $crate::dims::Fixed::<4, 4, 4>;
                $body
            }
            (n, m, q) => {
                let $d = $crate::dims::Dynamic { n, m, q };
                $body
            }
        }
    }};
}
