//! The adaptive family: BOMAL (43), OCM (24) and MRAC, on one state layout.

use super::{AdaptiveView, ControlLaw, LawSignals};
use crate::dims::{Dims, FIXED_SIZES};
use crate::error::{BomacError, InvalidKind, Result};
use crate::linalg::{matvec, matvec_add, matvec_t, outer, to_row_major};
use crate::matrix::{check_nonnegative, check_positive, checked};
use nalgebra::DMatrix;

/// Which member of the adaptive family a law is (docs/theory.md, "Adaptive laws").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AdaptiveKind {
    /// BOMAL: predictor-driven Λ̂ and the bi-objective Ω_P law.
    Bomac,
    /// The optimal control modification (24): one gain Θ, the modification
    /// on its own part of v, sgnΛ (passed as Λ̂₀) in place of Λ̂, no Ω_P.
    Ocm,
    /// Conventional MRAC (the caller passes B, A and ε = 1).
    Mrac,
}

/// Everything an adaptive law needs, as matrices (nalgebra, column-major).
///
/// `a_c`, `b_c`, `eps_c` are the model the law is built on: (A_P, B_P, ε) for
/// BOMAC and OCM, (A, B, 1) for MRAC.
#[derive(Clone, Debug)]
pub struct AdaptiveParams {
    pub kind: AdaptiveKind,
    pub am: DMatrix<f64>,
    pub a_c: DMatrix<f64>,
    pub b_c: DMatrix<f64>,
    pub eps_c: f64,
    pub k_x: DMatrix<f64>,
    pub k_r: DMatrix<f64>,
    pub p: DMatrix<f64>,
    pub u: DMatrix<f64>,
    pub gamma_x: DMatrix<f64>,
    pub gamma_r: DMatrix<f64>,
    pub gamma_omega: DMatrix<f64>,
    pub gamma_lambda: DMatrix<f64>,
    pub gamma: f64,
    pub kappa: f64,
    pub lambda_hat0: DMatrix<f64>,
    /// Optional projection bound: each of ΔK_x, ΔK_r, Ω_P and Λ̂ − Λ̂₀ is kept
    /// inside a Frobenius ball of this radius at every sample (None: the
    /// paper's law as is). docs/theory.md, "Projection bound θ_max".
    pub theta_max: Option<f64>,
    /// Optional sign-preserving bound (λ_min, λ_max), 0 < λ_min < λ_max, on
    /// the diagonal of Λ̂: each sgn(Λ̂₀ᵢᵢ)·Λ̂ᵢᵢ is kept in [λ_min, λ_max] at
    /// every sample (None: no such bound). BOMAC only, the law that estimates Λ̂.
    pub lambda_bounds: Option<(f64, f64)>,
}

/// BOMAL and its relatives, (43), with G = B_c Λ̂:
///
/// s₁ = P e + γ ε Aₘ⁻ᵀ P G v,  s₂ = U e_P − κ ε Aₘ⁻ᵀ U G (v + 2Ω_Pᵀx),
/// ΔK̇_x = ε (Gᵀs₁)(Γ_x x)ᵀ,  ΔK̇_r = ε (Gᵀs₁)(Γ_r r)ᵀ,
/// Ω̇_P = −ε (Γ_Ω x)(Gᵀ(s₁ + s₂))ᵀ,  Λ̂̇ = −ε (B_cᵀ s₂)(Γ_Λ (v + Ω_Pᵀx))ᵀ,
/// predictor x̂̇ = Aₘx̂ + (εA_c − Aₘ)x + ε B_c Λ̂ (v + Ω_Pᵀx).
///
/// OCM (24) reuses the same state with Λ̂ ≡ Λ̂₀ = sgnΛ, s₂ = 0, Ω_P ≡ 0 and
/// the modification on the adaptive part of v only (docs/theory.md).
#[derive(Clone, Debug)]
pub struct AdaptiveLaw {
    pub(crate) kind: AdaptiveKind,
    pub(crate) n: usize,
    pub(crate) m: usize,
    pub(crate) q: usize,
    pub(crate) eps: f64,
    pub(crate) am: Vec<f64>,
    /// εA_c − Aₘ, the predictor's x coefficient.
    pub(crate) a_pred: Vec<f64>,
    pub(crate) b_c: Vec<f64>,
    pub(crate) k_x: Vec<f64>,
    pub(crate) k_r: Vec<f64>,
    pub(crate) p: Vec<f64>,
    pub(crate) u: Vec<f64>,
    /// γ ε Aₘ⁻ᵀ P B_c (n×m): s₁ = P e + c1 Λ̂ v.
    pub(crate) c1: Vec<f64>,
    /// κ ε Aₘ⁻ᵀ U B_c (n×m): s₂ = U e_P − c2 Λ̂ w.
    pub(crate) c2: Vec<f64>,
    /// γ ε B_cᵀ Aₘ⁻ᵀ P B_c (m×m), OCM's modification matrix of (24).
    pub(crate) c3: Vec<f64>,
    /// Aₘ⁻ᵀ P B_c and Aₘ⁻ᵀ U B_c before γ ε and κ ε, and B_cᵀ: what
    /// [`AdaptiveLaw::with_scalars`] needs to set c1, c2, c3 for new γ, κ.
    pb: DMatrix<f64>,
    ub: DMatrix<f64>,
    b_c_t: DMatrix<f64>,
    pub(crate) gamma_x: Vec<f64>,
    pub(crate) gamma_r: Vec<f64>,
    pub(crate) gamma_omega: Vec<f64>,
    pub(crate) gamma_lambda: Vec<f64>,
    pub(crate) lambda_hat0: Vec<f64>,
    pub(crate) theta_max: Option<f64>,
    /// The bounds of Λ̂'s diagonal entries from `lambda_bounds`, in Λ̂'s own
    /// sign: [λ_min, λ_max] where Λ̂₀ᵢᵢ > 0, [−λ_max, −λ_min] where it is < 0.
    pub(crate) lambda_box: Option<LambdaBox>,
    ws: Workspace,
}

/// Per diagonal entry i of Λ̂, the interval [lo[i], hi[i]] it is kept in.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct LambdaBox {
    pub(crate) lo: Vec<f64>,
    pub(crate) hi: Vec<f64>,
}

/// Where the continuous part of the projection bound counts θ as on the
/// sphere: ‖θ‖² ≥ bound²·(1 − 10⁻¹⁰). [`bound_ball`] puts θ back onto the
/// sphere after a step, up to the rounding of its norm; with this margin the
/// next step sees it there whatever that rounding (in every kernel build and
/// in an independent reimplementation), not on one side or the other by its
/// last bit. Only a θ within 5·10⁻¹¹ of the radius is affected.
pub(crate) const ON_BOUND: f64 = 1.0 - 1e-10;

/// The continuous part of the projection bound, in the derivative: where θ
/// is on the sphere ([`ON_BOUND`]) or past it and θ̇ points outward, drop
/// θ̇'s outward component. In continuous time ‖θ‖ then never grows past the
/// bound, but a step does: the test is made at the stage states only, so a
/// step that starts inside and ends outside overshoots by up to its own
/// travel, O(dt)·‖θ̇‖, and a large adaptation rate makes that large (and a
/// step along the sphere leaves it by O(dt²)). [`bound_ball`] after every step
/// makes the bound exact (docs/theory.md, "Projection bound θ_max").
#[inline]
fn project(theta: &[f64], offset: Option<&[f64]>, dtheta: &mut [f64], bound: f64) {
    let dev = |i: usize| theta[i] - offset.map_or(0.0, |o| o[i]);
    let mut norm2 = 0.0;
    let mut dot = 0.0;
    for (i, d) in dtheta.iter().enumerate() {
        let t = dev(i);
        norm2 += t * t;
        dot += t * d;
    }
    if norm2 >= bound * bound * ON_BOUND && dot > 0.0 {
        let k = dot / norm2;
        for (i, d) in dtheta.iter_mut().enumerate() {
            *d -= k * dev(i);
        }
    }
}

/// The exact part of the projection bound, after every step: where
/// ‖θ − offset‖ > bound, θ − offset is scaled radially back onto the sphere.
/// Inside the ball nothing is written, so a run that never reaches the bound
/// is the run without it, bit for bit. `lanes::kernel::bound_ball` repeats
/// these operations per lane.
#[inline]
pub(crate) fn bound_ball(theta: &mut [f64], offset: Option<&[f64]>, bound: f64) {
    let off = |o: Option<&[f64]>, i: usize| o.map_or(0.0, |o| o[i]);
    let mut norm2 = 0.0;
    for (i, t) in theta.iter().enumerate() {
        let dev = t - off(offset, i);
        norm2 += dev * dev;
    }
    if norm2 > bound * bound {
        let k = bound / norm2.sqrt();
        for (i, t) in theta.iter_mut().enumerate() {
            let o = off(offset, i);
            *t = o + k * (*t - o);
        }
    }
}

/// The continuous part of the sign-preserving bound on Λ̂'s diagonal: the rate
/// of an entry at or past a bound that points further out is set to 0.
#[inline]
fn project_box(lam: &[f64], dlam: &mut [f64], b: &LambdaBox, m: usize) {
    for i in 0..m {
        let j = i * m + i;
        if (lam[j] <= b.lo[i] && dlam[j] < 0.0) || (lam[j] >= b.hi[i] && dlam[j] > 0.0) {
            dlam[j] = 0.0;
        }
    }
}

/// The exact part of the sign-preserving bound, after every step: each
/// diagonal entry of Λ̂ clamped into its interval.
#[inline]
fn bound_box(lam: &mut [f64], b: &LambdaBox, m: usize) {
    for i in 0..m {
        let j = i * m + i;
        lam[j] = lam[j].clamp(b.lo[i], b.hi[i]);
    }
}

/// Checks `lambda_bounds` against the law's kind and Λ̂₀ (m×m, row-major) and
/// gives the interval of each diagonal entry of Λ̂.
fn lambda_box(
    kind: AdaptiveKind,
    bounds: (f64, f64),
    lambda_hat0: &[f64],
    m: usize,
) -> Result<LambdaBox> {
    const NAME: &str = "lambda_bounds";
    // The three refusals below are Custom: rules of Λ̂'s box alone (which law
    // estimates Λ̂, the pair's order, Λ̂₀ inside the box with its sign), each
    // stated at the one place it is checked.
    if kind != AdaptiveKind::Bomac {
        return Err(BomacError::invalid(
            NAME,
            InvalidKind::custom(format!(
                "only BOMAC estimates Λ̂ ({} holds it fixed at Lambda_hat0)",
                if kind == AdaptiveKind::Ocm {
                    "OCM"
                } else {
                    "MRAC"
                }
            )),
        ));
    }
    let (lo, hi) = bounds;
    if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo < hi) {
        return Err(BomacError::invalid(
            NAME,
            InvalidKind::custom(format!(
                "must be (lam_min, lam_max), finite with 0 < lam_min < lam_max, got ({lo}, {hi})"
            )),
        ));
    }
    let mut out = LambdaBox {
        lo: Vec::with_capacity(m),
        hi: Vec::with_capacity(m),
    };
    for i in 0..m {
        let d = lambda_hat0[i * m + i];
        if !(lo <= d.abs() && d.abs() <= hi) {
            return Err(BomacError::invalid(
                NAME,
                InvalidKind::custom(format!(
                    "bounds |Λ̂ᵢᵢ| to [{lo}, {hi}] with the sign of Λ̂₀ᵢᵢ, but \
                     Lambda_hat0[{i}, {i}] = {d} is outside"
                )),
            ));
        }
        if d > 0.0 {
            out.lo.push(lo);
            out.hi.push(hi);
        } else {
            out.lo.push(-hi);
            out.hi.push(-lo);
        }
    }
    Ok(out)
}

/// Scratch vectors of one derivative evaluation, in one buffer.
///
/// Split into exact-length slices at the start of every evaluation: with
/// compile-time sizes that lets LLVM drop every bounds check below.
#[derive(Clone, Debug)]
struct Workspace {
    buf: Vec<f64>,
}

/// Named views into a [`Workspace`].
struct Scratch<'a> {
    e: &'a mut [f64],
    e_p: &'a mut [f64],
    s1: &'a mut [f64],
    s2: &'a mut [f64],
    gx: &'a mut [f64],
    go: &'a mut [f64],
    om_x: &'a mut [f64],
    lam_v: &'a mut [f64],
    lam_o: &'a mut [f64],
    tmp_m: &'a mut [f64],
    z: &'a mut [f64],
    bt_s: &'a mut [f64],
    a1: &'a mut [f64],
    a12: &'a mut [f64],
    b2: &'a mut [f64],
    gl: &'a mut [f64],
    gr: &'a mut [f64],
}

const WS_N: usize = 6;
const WS_M: usize = 10;
/// Scratch kept on the stack: enough for every compile-time size.
const STACK_SCRATCH: usize = largest_fixed_scratch();

const fn largest_fixed_scratch() -> usize {
    let mut most = 0;
    let mut i = 0;
    while i < FIXED_SIZES.len() {
        let (n, m, q) = FIXED_SIZES[i];
        let len = Workspace::len(n, m, q);
        if len > most {
            most = len;
        }
        i += 1;
    }
    most
}

impl Workspace {
    fn new(n: usize, m: usize, q: usize) -> Self {
        Workspace {
            buf: vec![0.0; Self::len(n, m, q)],
        }
    }

    /// Scratch length for sizes (n, m, q).
    #[inline(always)]
    const fn len(n: usize, m: usize, q: usize) -> usize {
        WS_N * n + WS_M * m + q
    }

    #[inline(always)]
    fn split(buf: &mut [f64], n: usize, m: usize, q: usize) -> Scratch<'_> {
        let b = &mut buf[..Self::len(n, m, q)];
        let (e, b) = b.split_at_mut(n);
        let (e_p, b) = b.split_at_mut(n);
        let (s1, b) = b.split_at_mut(n);
        let (s2, b) = b.split_at_mut(n);
        let (gx, b) = b.split_at_mut(n);
        let (go, b) = b.split_at_mut(n);
        let (om_x, b) = b.split_at_mut(m);
        let (lam_v, b) = b.split_at_mut(m);
        let (lam_o, b) = b.split_at_mut(m);
        let (tmp_m, b) = b.split_at_mut(m);
        let (z, b) = b.split_at_mut(m);
        let (bt_s, b) = b.split_at_mut(m);
        let (a1, b) = b.split_at_mut(m);
        let (a12, b) = b.split_at_mut(m);
        let (b2, b) = b.split_at_mut(m);
        let (gl, gr) = b.split_at_mut(m);
        Scratch {
            e,
            e_p,
            s1,
            s2,
            gx,
            go,
            om_x,
            lam_v,
            lam_o,
            tmp_m,
            z,
            bt_s,
            a1,
            a12,
            b2,
            gl,
            gr,
        }
    }
}

/// Offsets of the pieces of an adaptive controller state.
#[derive(Clone, Copy)]
pub(crate) struct Layout {
    pub(crate) x_hat: usize,
    pub(crate) dk_x: usize,
    pub(crate) dk_r: usize,
    pub(crate) omega: usize,
    pub(crate) lambda: usize,
    pub(crate) end: usize,
}

pub(crate) const fn layout(n: usize, m: usize, q: usize) -> Layout {
    let x_hat = 0;
    let dk_x = x_hat + n;
    let dk_r = dk_x + m * n;
    let omega = dk_r + m * q;
    let lambda = omega + n * m;
    let end = lambda + m * m;
    Layout {
        x_hat,
        dk_x,
        dk_r,
        omega,
        lambda,
        end,
    }
}

/// The five parts of an adaptive law's state (or of its derivative), in
/// [`Layout`] order: (x̂, ΔK̂x, ΔK̂r, Ω̂_P, Λ̂).
pub(crate) struct Parts<S>(
    pub(crate) S,
    pub(crate) S,
    pub(crate) S,
    pub(crate) S,
    pub(crate) S,
);

impl Layout {
    /// The parts of state `c` (any element type: f64, or a lane vector).
    #[inline(always)]
    pub(crate) fn parts<'a, T>(&self, c: &'a [T]) -> Parts<&'a [T]> {
        let c = &c[..self.end];
        Parts(
            &c[self.x_hat..self.dk_x],
            &c[self.dk_x..self.dk_r],
            &c[self.dk_r..self.omega],
            &c[self.omega..self.lambda],
            &c[self.lambda..],
        )
    }
    /// The parts of derivative `dc`, each writable.
    #[inline(always)]
    pub(crate) fn parts_mut<'a, T>(&self, dc: &'a mut [T]) -> Parts<&'a mut [T]> {
        let dc = &mut dc[..self.end];
        let (x_hat, dc) = dc.split_at_mut(self.dk_x);
        let (dk_x, dc) = dc.split_at_mut(self.dk_r - self.dk_x);
        let (dk_r, dc) = dc.split_at_mut(self.omega - self.dk_r);
        let (omega, lambda) = dc.split_at_mut(self.lambda - self.omega);
        Parts(x_hat, dk_x, dk_r, omega, lambda)
    }
}

impl AdaptiveLaw {
    pub fn new(p: &AdaptiveParams) -> Result<Self> {
        let n = p.am.nrows();
        let m = p.b_c.ncols();
        let q = p.k_r.ncols();
        let am = checked("Am", &p.am, n, n)?;
        checked("A_c", &p.a_c, n, n)?;
        let b_c = checked("B_c", &p.b_c, n, m)?;
        let k_x = checked("K_x", &p.k_x, m, n)?;
        let k_r = checked("K_r", &p.k_r, m, q)?;
        checked("P", &p.p, n, n)?;
        checked("U", &p.u, n, n)?;
        let gamma_x = checked("Gamma_x", &p.gamma_x, n, n)?;
        let gamma_r = checked("Gamma_r", &p.gamma_r, q, q)?;
        let gamma_omega = checked("Gamma_Omega", &p.gamma_omega, n, n)?;
        let gamma_lambda = checked("Gamma_Lambda", &p.gamma_lambda, m, m)?;
        let lambda_hat0 = checked("Lambda_hat0", &p.lambda_hat0, m, m)?;
        check_positive("eps", p.eps_c)?;
        check_nonnegative("gamma", p.gamma)?;
        check_nonnegative("kappa", p.kappa)?;
        if let Some(b) = p.theta_max {
            check_positive("theta_max", b)?;
        }
        let lambda_box = p
            .lambda_bounds
            .map(|b| lambda_box(p.kind, b, &lambda_hat0, m))
            .transpose()?;
        let am_inv_t =
            p.am.clone()
                .try_inverse()
                .ok_or_else(|| BomacError::invalid("Am", InvalidKind::Singular { what: None }))?
                .transpose();
        let a_pred = &p.a_c * p.eps_c - &p.am;
        let mut law = AdaptiveLaw {
            kind: p.kind,
            n,
            m,
            q,
            eps: p.eps_c,
            am,
            a_pred: to_row_major(&a_pred),
            b_c,
            k_x,
            k_r,
            p: to_row_major(&p.p),
            u: to_row_major(&p.u),
            c1: Vec::new(),
            c2: Vec::new(),
            c3: Vec::new(),
            pb: &am_inv_t * &p.p * &p.b_c,
            ub: &am_inv_t * &p.u * &p.b_c,
            b_c_t: p.b_c.transpose(),
            gamma_x,
            gamma_r,
            gamma_omega,
            gamma_lambda,
            lambda_hat0,
            theta_max: p.theta_max,
            lambda_box,
            ws: Workspace::new(n, m, q),
        };
        law.set_gamma(p.gamma);
        law.set_kappa(p.kappa);
        Ok(law)
    }

    /// The same law with γ and/or κ changed (None keeps the value): what
    /// [`AdaptiveLaw::new`] gives for those parameters, bit for bit, without
    /// checking and inverting the matrices again (a γ × κ sweep builds one law
    /// per case).
    pub fn with_scalars(&self, gamma: Option<f64>, kappa: Option<f64>) -> Result<Self> {
        if let Some(g) = gamma {
            check_nonnegative("gamma", g)?;
        }
        if let Some(k) = kappa {
            check_nonnegative("kappa", k)?;
        }
        let mut law = self.clone();
        if let Some(g) = gamma {
            law.set_gamma(g);
        }
        if let Some(k) = kappa {
            law.set_kappa(k);
        }
        Ok(law)
    }

    /// c1 = γ ε Aₘ⁻ᵀ P B_c and c3 = B_cᵀ c1, rounded as (Aₘ⁻ᵀ P B_c)(γ ε).
    fn set_gamma(&mut self, gamma: f64) {
        let c1 = &self.pb * (gamma * self.eps);
        self.c3 = to_row_major(&(&self.b_c_t * &c1));
        self.c1 = to_row_major(&c1);
    }

    /// c2 = κ ε Aₘ⁻ᵀ U B_c.
    fn set_kappa(&mut self, kappa: f64) {
        self.c2 = to_row_major(&(&self.ub * (kappa * self.eps)));
    }
}

impl ControlLaw for AdaptiveLaw {
    fn sizes(&self) -> (usize, usize, usize) {
        (self.n, self.m, self.q)
    }

    fn n_states(&self) -> usize {
        layout(self.n, self.m, self.q).end
    }

    fn init_states(&self, x0: &[f64], c: &mut [f64]) {
        let l = layout(self.n, self.m, self.q);
        for v in c.iter_mut() {
            *v = 0.0;
        }
        c[l.x_hat..l.x_hat + self.n].copy_from_slice(&x0[..self.n]);
        c[l.lambda..l.end].copy_from_slice(&self.lambda_hat0);
    }

    #[inline(always)]
    fn control<D: Dims>(&self, d: D, x: &[f64], r: &[f64], c: &[f64], v: &mut [f64]) {
        let (n, m, q) = (d.n(), d.m(), d.q());
        let l = layout(n, m, q);
        let (x, r, v) = (&x[..n], &r[..q], &mut v[..m]);
        let Parts(_, dk_x, dk_r, omega, _) = l.parts(c);
        // v = (K_x + ΔK_x) x + (K_r + ΔK_r) r − Ω_Pᵀ x
        matvec(&self.k_x, m, n, x, v);
        matvec_add(dk_x, m, n, x, v);
        matvec_add(&self.k_r, m, q, r, v);
        matvec_add(dk_r, m, q, r, v);
        for j in 0..m {
            let mut s = 0.0;
            for i in 0..n {
                s += omega[i * m + j] * x[i];
            }
            v[j] -= s;
        }
    }

    #[inline(always)]
    fn derivative<D: Dims>(&mut self, d: D, s: LawSignals<'_>, c: &[f64], dc: &mut [f64]) {
        let (n, m, q) = (d.n(), d.m(), d.q());
        if D::FIXED && Workspace::len(n, m, q) <= STACK_SCRATCH {
            // Compile-time sizes: scratch on the stack, which LLVM keeps in
            // registers instead of storing and reloading every intermediate.
            let mut local = [0.0; STACK_SCRATCH];
            self.derivative_in(d, &mut local, s, c, dc);
        } else {
            let mut buf = std::mem::take(&mut self.ws.buf);
            self.derivative_in(d, &mut buf, s, c, dc);
            self.ws.buf = buf;
        }
    }

    /// ẋₘ −= ε B_c Λ̂ Δv: the law's model of the input effect, (16) and (25)
    /// for BOMAL and OCM (Λ̂ ≡ sgnΛ there), B for MRAC (ε = 1, Λ̂ = I).
    #[inline(always)]
    fn hedge<D: Dims>(&self, d: D, c: &[f64], dv: &[f64], dxm: &mut [f64]) {
        let (n, m, q) = (d.n(), d.m(), d.q());
        let Parts(_, _, _, _, lam) = layout(n, m, q).parts(c);
        for j in 0..m {
            let mut lam_dv = 0.0;
            for k in 0..m {
                lam_dv += lam[j * m + k] * dv[k];
            }
            let effect = self.eps * lam_dv;
            for i in 0..n {
                dxm[i] -= self.b_c[i * m + j] * effect;
            }
        }
    }

    /// The exact part of the bounds after a step: ΔK_x, ΔK_r, Ω_P and
    /// Λ̂ − Λ̂₀ radially back into the θ_max ball, then Λ̂'s diagonal into
    /// its intervals (the clamp moves an entry toward Λ̂₀ᵢᵢ, which is inside
    /// them, so it cannot take Λ̂ − Λ̂₀ back out of the ball).
    fn bound_states(&self, c: &mut [f64]) {
        if self.theta_max.is_none() && self.lambda_box.is_none() {
            return;
        }
        let m = self.m;
        let Parts(_, dk_x, dk_r, omega, lam) = layout(self.n, m, self.q).parts_mut(c);
        if let Some(bound) = self.theta_max {
            bound_ball(dk_x, None, bound);
            bound_ball(dk_r, None, bound);
            bound_ball(omega, None, bound);
            bound_ball(lam, Some(&self.lambda_hat0[..m * m]), bound);
        }
        if let Some(b) = &self.lambda_box {
            bound_box(lam, b, m);
        }
    }

    fn adaptive_view<'a>(&self, c: &'a [f64]) -> Option<AdaptiveView<'a>> {
        let Parts(x_hat, dk_x, dk_r, omega_p, lambda_hat) = layout(self.n, self.m, self.q).parts(c);
        Some(AdaptiveView {
            x_hat,
            dk_x,
            dk_r,
            omega_p,
            lambda_hat,
        })
    }

    fn as_adaptive(&self) -> Option<&AdaptiveLaw> {
        Some(self)
    }
}

impl AdaptiveLaw {
    /// The controller-state derivative with `buf` as scratch.
    #[inline(always)]
    // long: (43)'s terms in the paper's order over one shared scratch; split,
    // each part would take the same dozen slices, and the lanes' twin
    // (`lanes::kernel`) must keep this order to equal it bit for bit.
    fn derivative_in<D: Dims>(
        &self,
        d: D,
        buf: &mut [f64],
        s: LawSignals<'_>,
        c: &[f64],
        dc: &mut [f64],
    ) {
        let (n, m, q) = (d.n(), d.m(), d.q());
        let l = layout(n, m, q);
        let eps = self.eps;
        let ws = Workspace::split(buf, n, m, q);
        let (x, xm, r, v) = (&s.x[..n], &s.xm[..n], &s.r[..q], &s.v[..m]);
        let Parts(x_hat, dk_x, dk_r, omega, lam) = l.parts(c);
        let Parts(dxh, dkx, dkr, dom, dlam) = l.parts_mut(dc);

        for i in 0..n {
            ws.e[i] = xm[i] - x[i];
            ws.e_p[i] = x_hat[i] - x[i];
        }
        // Ω_Pᵀx; z = v + Ω_Pᵀx and w = v + 2Ω_Pᵀx enter only through Λ̂z, Λ̂w,
        // built from Λ̂v and Λ̂Ω_Pᵀx.
        matvec_t(omega, n, m, x, ws.om_x);
        for j in 0..m {
            ws.z[j] = v[j] + ws.om_x[j];
        }
        matvec(lam, m, m, v, ws.lam_v);
        matvec(lam, m, m, ws.om_x, ws.lam_o);
        let ocm = self.kind == AdaptiveKind::Ocm;
        // s₁ = P e + c1 Λ̂ v (OCM: s₁ = P e, its modification follows)
        matvec(&self.p, n, n, ws.e, ws.s1);
        if !ocm {
            matvec_add(&self.c1, n, m, ws.lam_v, ws.s1);
        }
        // a1 = Gᵀ s₁ = Λ̂ᵀ B_cᵀ s₁ (OCM: sgnΛ B_Pᵀ P e)
        matvec_t(&self.b_c, n, m, ws.s1, ws.bt_s);
        matvec_t(lam, m, m, ws.bt_s, ws.a1);
        if ocm {
            // (24): a1 += γ ε B_Pᵀ Aₘ⁻ᵀ P B_P (−ΘᵀΦ), where −ΘᵀΦ is the
            // adaptive part of v, ΔK_x x + ΔK_r r − Ω_Pᵀ x.
            for j in 0..m {
                ws.tmp_m[j] = -ws.om_x[j];
            }
            matvec_add(dk_x, m, n, x, ws.tmp_m);
            matvec_add(dk_r, m, q, r, ws.tmp_m);
            matvec_add(&self.c3, m, m, ws.tmp_m, ws.a1);
        }

        let predictor = self.kind == AdaptiveKind::Bomac;
        if predictor {
            // s₂ = U e_P − c2 Λ̂ w, Λ̂ w = Λ̂ v + 2 Λ̂ Ω_Pᵀx
            for j in 0..m {
                ws.tmp_m[j] = -(ws.lam_v[j] + 2.0 * ws.lam_o[j]);
            }
            matvec(&self.u, n, n, ws.e_p, ws.s2);
            matvec_add(&self.c2, n, m, ws.tmp_m, ws.s2);
            // b2 = B_cᵀ s₂ ; a12 = Λ̂ᵀ B_cᵀ (s₁ + s₂) = a1 + Λ̂ᵀ b2
            matvec_t(&self.b_c, n, m, ws.s2, ws.b2);
            matvec_t(lam, m, m, ws.b2, ws.a12);
            for j in 0..m {
                ws.a12[j] += ws.a1[j];
            }
        } else {
            ws.a12.copy_from_slice(ws.a1);
        }

        // Predictor: x̂̇ = Aₘx̂ + (εA_c − Aₘ)x + ε B_c Λ̂ z, Λ̂ z = Λ̂ v + Λ̂ Ω_Pᵀx
        for j in 0..m {
            ws.tmp_m[j] = eps * (ws.lam_v[j] + ws.lam_o[j]);
        }
        matvec(&self.am, n, n, x_hat, dxh);
        matvec_add(&self.a_pred, n, n, x, dxh);
        matvec_add(&self.b_c, n, m, ws.tmp_m, dxh);
        // ΔK̇_x, ΔK̇_r
        matvec(&self.gamma_x, n, n, x, ws.gx);
        outer(eps, ws.a1, m, ws.gx, n, dkx);
        matvec(&self.gamma_r, q, q, r, ws.gr);
        outer(eps, ws.a1, m, ws.gr, q, dkr);
        // Ω̇_P = −ε (Γ_Ω x) a12ᵀ. OCM adapts Ω_Pᵀ − ΔK_x as one gain (24),
        // kept in ΔK_x, so Ω_P stays 0.
        if ocm {
            dom.fill(0.0);
        } else {
            matvec(&self.gamma_omega, n, n, x, ws.go);
            outer(-eps, ws.go, n, ws.a12, m, dom);
        }
        // Λ̂̇ = −ε (B_cᵀ s₂)(Γ_Λ z)ᵀ, or 0 where Λ̂ is not estimated.
        if predictor {
            matvec(&self.gamma_lambda, m, m, ws.z, ws.gl);
            outer(-eps, ws.b2, m, ws.gl, m, dlam);
        } else {
            dlam.fill(0.0);
        }
        if let Some(bound) = self.theta_max {
            project(dk_x, None, dkx, bound);
            project(dk_r, None, dkr, bound);
            project(omega, None, dom, bound);
            project(lam, Some(&self.lambda_hat0[..m * m]), dlam, bound);
        }
        if let Some(b) = &self.lambda_box {
            project_box(lam, dlam, b, m);
        }
    }
}
