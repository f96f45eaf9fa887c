//! Several sweep cases integrated at once, one SIMD lane per case
//! (structure of arrays): every state entry and every parameter is a [`V`]
//! of `W` values, and the step's loops over lanes are what LLVM vectorises.
//!
//! Which cases: the adaptive laws (BOMAL (43), OCM (24), MRAC) on the linear
//! plant (1) behind its slow actuator (2), with or without position and rate
//! limits, projection, Λ̂ bounds and an output matrix, at the sizes of [`LANE_SIZES`],
//! without sensor noise. Cases group by [`LaneKey`]
//! (sizes and structure); every parameter may differ between lanes. Every
//! other case runs alone on the scalar path, unchanged.
//!
//! Each lane performs its case's scalar floating-point operations in the
//! same order. The kernel is one source generic over the lane width `W`,
//! compiled three times ([`Isa`]: the baseline x86-64 (SSE2) and AVX2 + FMA
//! at [`NARROW`] lanes, AVX-512F/VL at [`WIDE`]; [`Isa::width`]), and the CPU
//! chooses at run time. A lane's operations do not depend on `W`, so neither
//! do its bits: with the `testing` feature every build also runs at every
//! width ([`run_group_at`]), which tests the width-8 kernel on CPUs without
//! AVX-512. The baseline build rounds every product and sum as the scalar path
//! does, so its indices equal `sweep::run_case`'s bit for bit. The two FMA
//! builds fuse the products and sums of the matrix-vector products and of the
//! RK4 stages (`ops::madd`): one rounding instead of two, so their indices
//! differ from the scalar path's in the last bits (the tests allow 1e-12
//! relative) and equal each other's bit for bit.

mod kernel;
mod ops;
mod params;
mod run;

use crate::closed_loop::ClosedLoop;
use crate::controller::ControlLaw;
use crate::error::{BomacError, InvalidKind, Result};
use crate::plant::PlantModel;
use crate::simulate::RunOptions;
use crate::sweep::indices::{CaseIndices, IndexPlan};
use kernel::Deriv;
use params::LaneLoop;
pub use params::{lane_key, LaneKey};

/// Cases per lane group of the baseline and AVX2 builds: one AVX2 register
/// of f64 per state entry.
pub const NARROW: usize = 4;

/// Cases per lane group of the AVX-512 build: one AVX-512 register of f64.
pub const WIDE: usize = 8;

/// The lane widths the kernel is compiled at, narrowest first; the widest
/// is the most cases any build groups.
pub const WIDTHS: [usize; 2] = [NARROW, WIDE];

/// One value per lane, `W` lanes.
pub type V<const W: usize> = [f64; W];

/// The sizes (n, m, q) with a lane kernel, the arms of `run_group_on`: the
/// paper's 2×2 loop and the single-input ones. Each is compiled three times (three
/// instruction sets), so the list is kept short; other sizes run alone.
pub const LANE_SIZES: [(usize, usize, usize); 3] = [(1, 1, 1), (2, 1, 1), (2, 2, 2)];

/// A unit of a sweep's work: a lane group, or a case run alone.
#[derive(Clone, Debug, PartialEq)]
pub enum Work {
    Lanes(LaneKey, Vec<usize>),
    Alone(usize),
}

/// Splits the cases into lane groups of up to `width` cases of one key (the
/// chosen build's [`Isa::width`]), in case
/// order; cases without a key run alone. A key's last case left alone still
/// gets a group of its own: every case with a key then runs on the same
/// kernel build, so its indices do not depend on how the cases were grouped
/// or chunked (the FMA builds round differently from the scalar path), and
/// one lane of the kernel costs about what the scalar path does.
pub fn plan<C: ControlLaw, P: PlantModel>(cases: &[ClosedLoop<C, P>], width: usize) -> Vec<Work> {
    let mut work = Vec::new();
    // Few keys in practice (usually one): a linear search keeps the order fixed.
    let mut open: Vec<(LaneKey, Vec<usize>)> = Vec::new();
    for (i, cl) in cases.iter().enumerate() {
        let Some(key) = lane_key(cl) else {
            work.push(Work::Alone(i));
            continue;
        };
        let slot = match open.iter().position(|(k, _)| *k == key) {
            Some(s) => s,
            None => {
                open.push((key, Vec::with_capacity(width)));
                open.len() - 1
            }
        };
        open[slot].1.push(i);
        if open[slot].1.len() >= width {
            let (key, group) = open.swap_remove(slot);
            work.push(Work::Lanes(key, group));
        }
    }
    for (key, group) in open {
        work.push(Work::Lanes(key, group));
    }
    work
}

/// The instruction sets the lane kernel is compiled for: the same Rust code,
/// with a·b + c fused in the two FMA builds (see the module's notes on bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// The compilation target's baseline (SSE2 on x86-64), unfused: the
    /// scalar path's bits.
    Baseline,
    /// AVX2 + FMA: one 256-bit register per lane vector of [`NARROW`] lanes.
    Avx2,
    /// AVX-512F/VL: one 512-bit register per lane vector of [`WIDE`] lanes,
    /// twice the cases per instruction, and 32 registers instead of 16.
    Avx512,
}

impl Isa {
    /// Every kernel build, narrowest first.
    pub const ALL: [Isa; 3] = [Isa::Baseline, Isa::Avx2, Isa::Avx512];

    /// Whether this CPU runs the build.
    pub fn available(self) -> bool {
        #[cfg(target_arch = "x86_64")]
        {
            use std::arch::is_x86_feature_detected as has;
            match self {
                Isa::Baseline => true,
                Isa::Avx2 => has!("avx2") && has!("fma"),
                Isa::Avx512 => has!("avx512f") && has!("avx512vl") && has!("avx2") && has!("fma"),
            }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            self == Isa::Baseline
        }
    }

    /// The widest build this CPU runs.
    pub fn best() -> Isa {
        *Isa::ALL
            .iter()
            .rev()
            .find(|i| i.available())
            .unwrap_or(&Isa::Baseline)
    }

    /// Cases per lane group of the build: a lane vector fills one register.
    pub fn width(self) -> usize {
        match self {
            Isa::Baseline | Isa::Avx2 => NARROW,
            Isa::Avx512 => WIDE,
        }
    }

    /// The build's name, as [`SIMD_VARIABLE`] takes it.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Baseline => "baseline",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// The build named `name` ("baseline", "avx2", "avx512"; "auto" or ""
    /// for [`Isa::best`]), if this CPU runs it.
    pub fn from_name(name: &str) -> Result<Isa> {
        let isa = match name {
            "" | "auto" => return Ok(Isa::best()),
            "baseline" => Isa::Baseline,
            "avx2" => Isa::Avx2,
            "avx512" => Isa::Avx512,
            other => {
                return Err(BomacError::invalid(
                    SIMD_VARIABLE,
                    InvalidKind::Choice {
                        allowed: SIMD_CHOICES,
                        got: other.to_string(),
                    },
                ))
            }
        };
        if !isa.available() {
            return Err(BomacError::invalid(
                SIMD_VARIABLE,
                InvalidKind::CpuUnsupported {
                    build: name.to_string(),
                },
            ));
        }
        Ok(isa)
    }

    /// What sweeps use: the build the environment variable [`SIMD_VARIABLE`]
    /// names, else [`Isa::best`]. `baseline` gives each case's indices the
    /// bits of the case run alone; a wider build equals them within the last bits.
    pub fn chosen() -> Result<Isa> {
        match std::env::var(SIMD_VARIABLE) {
            Ok(name) => Isa::from_name(name.trim()),
            Err(std::env::VarError::NotPresent) => Ok(Isa::best()),
            // Not UTF-8: the choice refused with the value's lossy text.
            Err(std::env::VarError::NotUnicode(os)) => Err(BomacError::invalid(
                SIMD_VARIABLE,
                InvalidKind::Choice {
                    allowed: SIMD_CHOICES,
                    got: os.to_string_lossy().into_owned(),
                },
            )),
        }
    }
}

/// The environment variable that picks the lane kernel's build ([`Isa::chosen`]).
pub const SIMD_VARIABLE: &str = "BOMAC_SIMD";

/// The values [`SIMD_VARIABLE`] may take (empty is "auto").
pub const SIMD_CHOICES: &[&str] = &["auto", "baseline", "avx2", "avx512"];

/// The cases of `group`, checked to be what [`LaneLoop::new`] and the kernel
/// rely on: 1 to `width` indices into `cases`, every case of lane key `key`
/// ([`plan`] makes only such groups; a caller of [`run_group_on`] may not).
fn group_members<'a, C: ControlLaw, P: PlantModel>(
    cases: &'a [ClosedLoop<C, P>],
    key: LaneKey,
    group: &[usize],
    width: usize,
) -> Result<Vec<&'a ClosedLoop<C, P>>> {
    // Custom: a lane group is the sweep's own unit of work, not a user's
    // input; these refuse a Rust caller's malformed group instead of panicking.
    if !(1..=width).contains(&group.len()) {
        return Err(BomacError::invalid(
            "group",
            InvalidKind::custom(format!("must hold 1 to {width} cases, got {}", group.len())),
        ));
    }
    group
        .iter()
        .map(|&i| match cases.get(i) {
            Some(c) if lane_key(c) == Some(key) => Ok(c),
            Some(_) => Err(BomacError::invalid(
                "group",
                InvalidKind::custom(format!("case {i} is not of the group's lane key")),
            )),
            None => Err(BomacError::invalid(
                "group",
                InvalidKind::custom(format!("case {i} is past the {} cases", cases.len())),
            )),
        })
        .collect()
}

/// Runs the lane group `group` (indices into `cases`, 1 to `isa.width()` of
/// them, all of key `key`) on the build `isa` of the kernel, with the
/// indices of `plan` (made for this command and step); one [`CaseIndices`]
/// per case, in the group's order. An error if this CPU does not run `isa`.
#[allow(clippy::too_many_arguments)]
pub fn run_group_on<C: ControlLaw, P: PlantModel>(
    isa: Isa,
    cases: &[ClosedLoop<C, P>],
    key: LaneKey,
    group: &[usize],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    plan: &IndexPlan,
) -> Result<Vec<CaseIndices>> {
    run_group_at(isa, isa.width(), cases, key, group, x0, r, opts, plan)
}

/// [`run_group_on`] at `width` lanes: the build's own width ([`Isa::width`];
/// another is refused), or with the `testing` feature either of [`WIDTHS`],
/// so the tests run every build this CPU has at both widths, the width-8
/// kernel included where AVX-512 is absent. Results do not depend on the
/// width (each lane performs its case's operations alone).
#[allow(clippy::too_many_arguments)]
pub fn run_group_at<C: ControlLaw, P: PlantModel>(
    isa: Isa,
    width: usize,
    cases: &[ClosedLoop<C, P>],
    key: LaneKey,
    group: &[usize],
    x0: &[f64],
    r: &[f64],
    opts: &RunOptions,
    plan: &IndexPlan,
) -> Result<Vec<CaseIndices>> {
    let g = Group {
        cases,
        key,
        group,
        x0,
        r,
        opts,
        plan,
    };
    g.run(isa, width)
}

/// A lane group's run, before its build and width are chosen.
struct Group<'a, C, P> {
    cases: &'a [ClosedLoop<C, P>],
    key: LaneKey,
    group: &'a [usize],
    x0: &'a [f64],
    r: &'a [f64],
    opts: &'a RunOptions,
    plan: &'a IndexPlan,
}

impl<C: ControlLaw, P: PlantModel> Group<'_, C, P> {
    /// Runs on build `isa` at `width` lanes: the build's own width, or with
    /// the `testing` feature any of [`WIDTHS`]. Only these (build, width)
    /// pairs are compiled, so the wheel holds three kernels per size.
    fn run(&self, isa: Isa, width: usize) -> Result<Vec<CaseIndices>> {
        if !isa.available() {
            return Err(BomacError::invalid(
                "isa",
                InvalidKind::CpuUnsupported {
                    build: isa.name().to_string(),
                },
            ));
        }
        match (isa, width) {
            (Isa::Baseline, NARROW) => self.at::<Baseline, NARROW>(),
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx2, NARROW) => self.at::<Avx2, NARROW>(),
            #[cfg(target_arch = "x86_64")]
            (Isa::Avx512, WIDE) => self.at::<Avx512, WIDE>(),
            #[cfg(feature = "testing")]
            (Isa::Baseline, WIDE) => self.at::<Baseline, WIDE>(),
            #[cfg(all(feature = "testing", target_arch = "x86_64"))]
            (Isa::Avx2, WIDE) => self.at::<Avx2, WIDE>(),
            #[cfg(all(feature = "testing", target_arch = "x86_64"))]
            (Isa::Avx512, NARROW) => self.at::<Avx512, NARROW>(),
            // Custom: a Rust caller's width the build is not compiled at.
            _ => Err(BomacError::invalid(
                "width",
                InvalidKind::custom(format!(
                    "the {} build runs {} lanes, got {width}",
                    isa.name(),
                    isa.width()
                )),
            )),
        }
    }

    /// The kernel build `K` (which this CPU runs, checked by [`Group::run`])
    /// at `W` lanes, at the group's sizes.
    fn at<K: Kernel, const W: usize>(&self) -> Result<Vec<CaseIndices>> {
        let members = group_members(self.cases, self.key, self.group, W)?;
        let lp = LaneLoop::<W>::new(self.key, &members);
        let a = Args {
            lp: &lp,
            cases: &members,
            x0: self.x0,
            r: self.r,
            opts: self.opts,
            plan: self.plan,
        };
        macro_rules! sized {
            ($(($n:literal, $m:literal, $q:literal)),*) => {
                match (self.key.n, self.key.m, self.key.q) {
                    // SAFETY: `Group::run` checked that the CPU runs `K`'s build.
                    $(($n, $m, $q) => unsafe { K::run::<C, P, $n, $m, $q, W>(&a) },)*
                    _ => unreachable!("lane keys have one of LANE_SIZES"),
                }
            };
        }
        sized!((1, 1, 1), (2, 1, 1), (2, 2, 2))
    }
}

/// The arguments of one lane run.
struct Args<'a, C, P, const W: usize> {
    lp: &'a LaneLoop<W>,
    cases: &'a [&'a ClosedLoop<C, P>],
    x0: &'a [f64],
    r: &'a [f64],
    opts: &'a RunOptions,
    plan: &'a IndexPlan,
}

/// One build of the kernel: the run, compiled for its instruction set.
trait Kernel {
    /// # Safety
    /// The CPU must run the build ([`Isa::available`]).
    unsafe fn run<
        C: ControlLaw,
        P: PlantModel,
        const N: usize,
        const M: usize,
        const Q: usize,
        const W: usize,
    >(
        a: &Args<'_, C, P, W>,
    ) -> Result<Vec<CaseIndices>>;
}

/// The kernel for the compilation target's baseline (SSE2 on x86-64).
struct Baseline;

impl Kernel for Baseline {
    unsafe fn run<
        C: ControlLaw,
        P: PlantModel,
        const N: usize,
        const M: usize,
        const Q: usize,
        const W: usize,
    >(
        a: &Args<'_, C, P, W>,
    ) -> Result<Vec<CaseIndices>> {
        run::run_lanes::<C, P, N, M, Q, W, false, BaselineDeriv>(
            a.lp, a.cases, a.x0, a.r, a.opts, a.plan,
        )
    }
}

/// The derivative of the baseline build.
struct BaselineDeriv;

impl Deriv for BaselineDeriv {
    #[inline(always)]
    fn deriv<const N: usize, const M: usize, const Q: usize, const W: usize>(
        lp: &LaneLoop<W>,
        r: &[f64],
        y: &[V<W>],
        dy: &mut [V<W>],
    ) {
        deriv_baseline::<N, M, Q, W>(lp, r, y, dy)
    }

    #[inline(always)]
    fn max<const W: usize>(a: V<W>, b: V<W>) -> V<W> {
        run::max(a, b)
    }
}

#[inline(never)]
fn deriv_baseline<const N: usize, const M: usize, const Q: usize, const W: usize>(
    lp: &LaneLoop<W>,
    r: &[f64],
    y: &[V<W>],
    dy: &mut [V<W>],
) {
    lp.deriv::<N, M, Q, false>(r, y, dy)
}

/// A wider build of the kernel: `$build`'s run compiled with `$features` (all
/// but the derivative is inlined into it, `$run`), and its derivative
/// `$deriv`, compiled with the same features and reached through `$marker`
/// only from `$run`.
macro_rules! x86_build {
    (
        $(#[$doc:meta])* $build:ident, $run:ident, $marker:ident, $deriv:ident, $max:ident,
        $features:literal
    ) => {
        $(#[$doc])*
        #[cfg(target_arch = "x86_64")]
        struct $build;

        #[cfg(target_arch = "x86_64")]
        impl Kernel for $build {
            unsafe fn run<
                C: ControlLaw,
                P: PlantModel,
                const N: usize,
                const M: usize,
                const Q: usize,
                const W: usize,
            >(
                a: &Args<'_, C, P, W>,
            ) -> Result<Vec<CaseIndices>> {
                // SAFETY: the caller checked that the CPU has these features.
                unsafe { $run::<C, P, N, M, Q, W>(a) }
            }
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        fn $run<
            C: ControlLaw,
            P: PlantModel,
            const N: usize,
            const M: usize,
            const Q: usize,
            const W: usize,
        >(
            a: &Args<'_, C, P, W>,
        ) -> Result<Vec<CaseIndices>> {
            run::run_lanes::<C, P, N, M, Q, W, true, $marker>(
                a.lp, a.cases, a.x0, a.r, a.opts, a.plan,
            )
        }

        #[cfg(target_arch = "x86_64")]
        struct $marker;

        #[cfg(target_arch = "x86_64")]
        impl Deriv for $marker {
            #[inline(always)]
            fn deriv<const N: usize, const M: usize, const Q: usize, const W: usize>(
                lp: &LaneLoop<W>,
                r: &[f64],
                y: &[V<W>],
                dy: &mut [V<W>],
            ) {
                // SAFETY: called only from the run function of this build,
                // which `Group::run` reaches after checking that the CPU
                // has these features.
                unsafe { $deriv::<N, M, Q, W>(lp, r, y, dy) }
            }

            #[inline(always)]
            fn max<const W: usize>(a: V<W>, b: V<W>) -> V<W> {
                // SAFETY: as `deriv`.
                unsafe { $max(a, b) }
            }
        }

        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = $features)]
        #[inline(never)]
        fn $deriv<const N: usize, const M: usize, const Q: usize, const W: usize>(
            lp: &LaneLoop<W>,
            r: &[f64],
            y: &[V<W>],
            dy: &mut [V<W>],
        ) {
            lp.deriv::<N, M, Q, true>(r, y, dy)
        }
    };
}

x86_build!(
    /// The same kernel compiled for AVX2 + FMA.
    Avx2,
    run_avx2,
    Avx2Deriv,
    deriv_avx2,
    max_avx2,
    "avx2,fma"
);
x86_build!(
    /// The same kernel compiled for AVX-512F/VL (32 vector registers).
    Avx512,
    run_avx512,
    Avx512Deriv,
    deriv_avx512,
    max_avx512,
    "avx512f,avx512vl,avx2,fma"
);

/// [`Deriv::max`] of the AVX2 build: `vmaxpd` on 4 lanes at a time (`maxpd`
/// returns b where a > b fails, the select's result). Every width is a
/// multiple of 4 ([`WIDTHS`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
#[inline]
fn max_avx2<const W: usize>(a: V<W>, b: V<W>) -> V<W> {
    use std::arch::x86_64::{_mm256_loadu_pd, _mm256_max_pd, _mm256_storeu_pd};
    const { assert!(W.is_multiple_of(4)) };
    let mut out = [0.0; W];
    for h in (0..W).step_by(4) {
        // SAFETY: every pointer is to four f64 inside an array of W.
        unsafe {
            let m = _mm256_max_pd(
                _mm256_loadu_pd(a[h..].as_ptr()),
                _mm256_loadu_pd(b[h..].as_ptr()),
            );
            _mm256_storeu_pd(out[h..].as_mut_ptr(), m);
        }
    }
    out
}

/// [`Deriv::max`] of the AVX-512 build: one 512-bit `vmaxpd` per 8 lanes,
/// the 256-bit one at 4.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512vl,avx2,fma")]
#[inline]
fn max_avx512<const W: usize>(a: V<W>, b: V<W>) -> V<W> {
    use std::arch::x86_64::{_mm512_loadu_pd, _mm512_max_pd, _mm512_storeu_pd};
    if !W.is_multiple_of(8) {
        return max_avx2(a, b);
    }
    let mut out = [0.0; W];
    for h in (0..W).step_by(8) {
        // SAFETY: every pointer is to eight f64 inside an array of W.
        unsafe {
            let m = _mm512_max_pd(
                _mm512_loadu_pd(a[h..].as_ptr()),
                _mm512_loadu_pd(b[h..].as_ptr()),
            );
            _mm512_storeu_pd(out[h..].as_mut_ptr(), m);
        }
    }
    out
}
