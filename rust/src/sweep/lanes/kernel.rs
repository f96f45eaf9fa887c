//! The closed-loop derivative and the RK4 step on lanes, at compile-time
//! sizes N, M, Q: `ClosedLoop::deriv_d` (plant, actuator, reference model,
//! adaptive law) and `Rk4::step`, statement for statement, with every
//! quantity a [`V`] of one value per case. The law kind, limits and
//! bounds (θ_max, Λ̂'s) are the same in every lane, so their branches stay
//! scalar; a branch whose outcome differs between cases (a limit, the
//! projection's test, a bound's) becomes a per-lane select.

use super::ops::{
    clamp, madd, matvec, matvec_add, matvec_add_shared, matvec_shared, matvec_t, outer, splat,
};
use super::params::LaneLoop;
use super::{LANE_SIZES, V};
use crate::controller::{layout, AdaptiveKind, Parts, ON_BOUND};

/// The sizes of a lane kernel and the state lengths they give.
pub struct Sizes<const N: usize, const M: usize, const Q: usize>;

impl<const N: usize, const M: usize, const Q: usize> Sizes<N, M, Q> {
    /// Controller state length (x̂, ΔK_x, ΔK_r, Ω_P, Λ̂).
    pub const NC: usize = layout(N, M, Q).end;
    /// Closed-loop state length: x, u, xₘ, controller.
    pub const LEN: usize = 2 * N + M + Self::NC;
}

/// The longest closed-loop state of the sizes in [`LANE_SIZES`]: the length
/// of the fixed state and stage arrays (no length to check in the step).
pub const MAX_LEN: usize = {
    let mut longest = 0;
    let mut i = 0;
    while i < LANE_SIZES.len() {
        let (n, m, q) = LANE_SIZES[i];
        let len = 2 * n + m + layout(n, m, q).end;
        if len > longest {
            longest = len;
        }
        i += 1;
    }
    longest
};

/// Projection onto a Frobenius ball per lane (`adaptive::project`): the
/// scalar law's test decides per lane whether the corrected derivative is kept.
#[inline(always)]
fn project<const W: usize>(
    theta: &[V<W>],
    offset: Option<&[V<W>]>,
    dtheta: &mut [V<W>],
    bound: V<W>,
) {
    let dev = |i: usize, l: usize| theta[i][l] - offset.map_or(0.0, |o| o[i][l]);
    let mut norm2 = [0.0; W];
    let mut dot = [0.0; W];
    for (i, d) in dtheta.iter().enumerate() {
        for l in 0..W {
            let t = dev(i, l);
            norm2[l] += t * t;
            dot[l] += t * d[l];
        }
    }
    let mut on = [false; W];
    let mut k = [0.0; W];
    for l in 0..W {
        on[l] = norm2[l] >= bound[l] * bound[l] * ON_BOUND && dot[l] > 0.0;
        k[l] = dot[l] / norm2[l];
    }
    for (i, d) in dtheta.iter_mut().enumerate() {
        for l in 0..W {
            let moved = d[l] - k[l] * dev(i, l);
            d[l] = if on[l] { moved } else { d[l] };
        }
    }
}

/// The post-step radial bound per lane (`adaptive::bound_ball`): where a
/// lane's ‖θ − offset‖ exceeds its bound, its θ − offset is scaled back onto
/// the sphere, in the scalar operations; the other lanes keep their values.
#[inline(always)]
fn bound_ball<const W: usize>(theta: &mut [V<W>], offset: Option<&[V<W>]>, bound: V<W>) {
    let off = |o: Option<&[V<W>]>, i: usize, l: usize| o.map_or(0.0, |o| o[i][l]);
    let mut norm2 = [0.0; W];
    for (i, t) in theta.iter().enumerate() {
        for l in 0..W {
            let dev = t[l] - off(offset, i, l);
            norm2[l] += dev * dev;
        }
    }
    let mut on = [false; W];
    for l in 0..W {
        on[l] = norm2[l] > bound[l] * bound[l];
    }
    // Inside the ball in every lane, the common case: nothing to do.
    if !on.iter().any(|o| *o) {
        return;
    }
    let mut k = [0.0; W];
    for l in 0..W {
        k[l] = bound[l] / norm2[l].sqrt();
    }
    for (i, t) in theta.iter_mut().enumerate() {
        for l in 0..W {
            let o = off(offset, i, l);
            let moved = o + k[l] * (t[l] - o);
            t[l] = if on[l] { moved } else { t[l] };
        }
    }
}

impl<const W: usize> LaneLoop<W> {
    /// v = (K_x + ΔK_x) x + (K_r + ΔK_r) r − Ω_Pᵀ x (`AdaptiveLaw::control`),
    /// with Ω_Pᵀ x given (the law needs it too).
    #[inline(always)]
    fn control<const N: usize, const M: usize, const Q: usize, const F: bool>(
        &self,
        x: &[V<W>],
        r: &[f64],
        c: &[V<W>],
        om_x: &[V<W>; M],
        v: &mut [V<W>; M],
    ) {
        let Parts(_, dk_x, dk_r, _, _) = layout(N, M, Q).parts(c);
        matvec::<F, W>(&self.k_x, M, N, x, v);
        matvec_add::<F, W>(dk_x, M, N, x, v);
        matvec_add_shared::<F, W>(&self.k_r, M, Q, r, v);
        matvec_add_shared::<F, W>(dk_r, M, Q, r, v);
        for (vj, oj) in v.iter_mut().zip(om_x) {
            for l in 0..W {
                vj[l] -= oj[l];
            }
        }
    }

    /// ẋ and u̇ of the plant behind its slow actuator (`Plant::deriv` with no
    /// disturbance).
    #[inline(always)]
    fn plant<const N: usize, const M: usize, const F: bool>(
        &self,
        x: &[V<W>],
        u: &[V<W>],
        v: &[V<W>; M],
        dx: &mut [V<W>],
        du: &mut [V<W>],
    ) {
        let mut scratch = [[0.0; W]; M];
        match &self.limits {
            None => {
                matvec::<F, W>(&self.a_eff, N, N, x, dx);
                matvec_add::<F, W>(&self.b_eff, N, M, u, dx);
            }
            Some(lim) => {
                for i in 0..M {
                    let ui = clamp(u[i], lim.u_min[i], lim.u_max[i]);
                    for l in 0..W {
                        // + 0.0 as the scalar path's "+ d" without a disturbance.
                        scratch[i][l] = ui[l] + 0.0;
                    }
                }
                matvec::<F, W>(&self.a_eff, N, N, x, dx);
                matvec_add::<F, W>(&self.b_eff, N, M, &scratch, dx);
            }
        }
        for i in 0..M {
            for l in 0..W {
                scratch[i][l] = u[i][l] - v[i][l];
            }
        }
        matvec::<F, W>(&self.act, M, M, &scratch, du);
        if let Some(lim) = &self.limits {
            for i in 0..M {
                let mut rate = [0.0; W];
                for l in 0..W {
                    rate[l] = -lim.rate[i][l];
                }
                let d = clamp(du[i], rate, lim.rate[i]);
                for l in 0..W {
                    let stop = (u[i][l] >= lim.u_max[i][l] && d[l] > 0.0)
                        || (u[i][l] <= lim.u_min[i][l] && d[l] < 0.0);
                    du[i][l] = if stop { 0.0 } else { d[l] };
                }
            }
        }
    }

    /// The whole closed-loop derivative (`ClosedLoop::deriv_d`), r shared.
    #[inline(always)]
    pub fn deriv<const N: usize, const M: usize, const Q: usize, const F: bool>(
        &self,
        r: &[f64],
        y: &[V<W>],
        dy: &mut [V<W>],
    ) {
        let len = Sizes::<N, M, Q>::LEN;
        let (y, dy) = (&y[..len], &mut dy[..len]);
        let (x, rest) = y.split_at(N);
        let (u, rest) = rest.split_at(M);
        let (xm, c) = rest.split_at(N);
        let (dx, drest) = dy.split_at_mut(N);
        let (du, drest) = drest.split_at_mut(M);
        let (dxm, dc) = drest.split_at_mut(N);
        // Ω_Pᵀ x, summed over i as `AdaptiveLaw::control` and the law both do.
        let mut om_x = [[0.0; W]; M];
        matvec_t::<F, W>(layout(N, M, Q).parts(c).3, N, M, x, &mut om_x);
        let mut v = [[0.0; W]; M];
        self.control::<N, M, Q, F>(x, r, c, &om_x, &mut v);
        self.plant::<N, M, F>(x, u, &v, dx, du);
        matvec::<F, W>(&self.ref_am, N, N, xm, dxm);
        matvec_add_shared::<F, W>(&self.ref_bm, N, Q, r, dxm);
        self.law::<N, M, Q, F>(x, xm, r, &v, &om_x, c, dc);
    }

    /// The controller-state derivative (`AdaptiveLaw::derivative_in`).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)] // the deriv's signals, one slice each
                                         // long: the lane twin of `AdaptiveLaw::derivative_in`, in its order term
                                         // by term (the bit-equality tests hold it to that).
    fn law<const N: usize, const M: usize, const Q: usize, const F: bool>(
        &self,
        x: &[V<W>],
        xm: &[V<W>],
        r: &[f64],
        v: &[V<W>; M],
        om_x: &[V<W>; M],
        c: &[V<W>],
        dc: &mut [V<W>],
    ) {
        let lo = layout(N, M, Q);
        let eps = self.eps;
        let Parts(x_hat, dk_x, dk_r, omega, lam) = lo.parts(c);
        let Parts(dxh, dkx, dkr, dom, dlam) = lo.parts_mut(dc);
        let zn = || [[0.0; W]; N];
        let zm = || [[0.0; W]; M];
        let (mut e, mut e_p, mut s1, mut s2, mut gx, mut go) = (zn(), zn(), zn(), zn(), zn(), zn());
        let (mut z, mut lam_v, mut lam_o, mut tmp_m) = (zm(), zm(), zm(), zm());
        let (mut bt_s, mut a1, mut a12, mut b2, mut gl) = (zm(), zm(), zm(), zm(), zm());
        let mut gr = [[0.0; W]; Q];

        for i in 0..N {
            for l in 0..W {
                e[i][l] = xm[i][l] - x[i][l];
                e_p[i][l] = x_hat[i][l] - x[i][l];
            }
        }
        for j in 0..M {
            for l in 0..W {
                z[j][l] = v[j][l] + om_x[j][l];
            }
        }
        matvec::<F, W>(lam, M, M, v, &mut lam_v);
        matvec::<F, W>(lam, M, M, om_x, &mut lam_o);
        let ocm = self.key.kind == AdaptiveKind::Ocm;
        matvec::<F, W>(&self.p, N, N, &e, &mut s1);
        if !ocm {
            matvec_add::<F, W>(&self.c1, N, M, &lam_v, &mut s1);
        }
        matvec_t::<F, W>(&self.b_c, N, M, &s1, &mut bt_s);
        matvec_t::<F, W>(lam, M, M, &bt_s, &mut a1);
        if ocm {
            for j in 0..M {
                for l in 0..W {
                    tmp_m[j][l] = -om_x[j][l];
                }
            }
            matvec_add::<F, W>(dk_x, M, N, x, &mut tmp_m);
            matvec_add_shared::<F, W>(dk_r, M, Q, r, &mut tmp_m);
            matvec_add::<F, W>(&self.c3, M, M, &tmp_m, &mut a1);
        }
        let predictor = self.key.kind == AdaptiveKind::Bomac;
        if predictor {
            for j in 0..M {
                for l in 0..W {
                    // 2·Λ̂Ω_Pᵀx is exact, so fusing it keeps every build's bits.
                    tmp_m[j][l] = -madd::<F>(2.0, lam_o[j][l], lam_v[j][l]);
                }
            }
            matvec::<F, W>(&self.u, N, N, &e_p, &mut s2);
            matvec_add::<F, W>(&self.c2, N, M, &tmp_m, &mut s2);
            matvec_t::<F, W>(&self.b_c, N, M, &s2, &mut b2);
            matvec_t::<F, W>(lam, M, M, &b2, &mut a12);
            for j in 0..M {
                for l in 0..W {
                    a12[j][l] += a1[j][l];
                }
            }
        } else {
            a12 = a1;
        }
        for j in 0..M {
            for l in 0..W {
                tmp_m[j][l] = eps[l] * (lam_v[j][l] + lam_o[j][l]);
            }
        }
        matvec::<F, W>(&self.am, N, N, x_hat, dxh);
        matvec_add::<F, W>(&self.a_pred, N, N, x, dxh);
        matvec_add::<F, W>(&self.b_c, N, M, &tmp_m, dxh);
        matvec::<F, W>(&self.gamma_x, N, N, x, &mut gx);
        outer(eps, &a1, M, &gx, N, dkx);
        matvec_shared::<F, W>(&self.gamma_r, Q, Q, r, &mut gr);
        outer(eps, &a1, M, &gr, Q, dkr);
        let neg_eps = eps.map(|e| -e);
        if ocm {
            dom.fill(splat(0.0));
        } else {
            matvec::<F, W>(&self.gamma_omega, N, N, x, &mut go);
            outer(neg_eps, &go, N, &a12, M, dom);
        }
        if predictor {
            matvec::<F, W>(&self.gamma_lambda, M, M, &z, &mut gl);
            outer(neg_eps, &b2, M, &gl, M, dlam);
        } else {
            dlam.fill(splat(0.0));
        }
        if let Some(bound) = self.theta_max {
            project(dk_x, None, dkx, bound);
            project(dk_r, None, dkr, bound);
            project(omega, None, dom, bound);
            project(lam, Some(&self.lambda_hat0[..M * M]), dlam, bound);
        }
        if let Some(b) = &self.lambda_box {
            // `adaptive::project_box`: an outward rate at a bound is 0.
            for i in 0..M {
                let j = i * M + i;
                for l in 0..W {
                    let stop = (lam[j][l] <= b.lo[i][l] && dlam[j][l] < 0.0)
                        || (lam[j][l] >= b.hi[i][l] && dlam[j][l] > 0.0);
                    dlam[j][l] = if stop { 0.0 } else { dlam[j][l] };
                }
            }
        }
    }

    /// The controller's bounds after a step (`AdaptiveLaw::bound_states`):
    /// the θ_max balls, then Λ̂'s diagonal clamped into its intervals. A
    /// twin on lanes, in the scalar law's order, to equal it bit for bit.
    #[inline(always)]
    fn bound_states<const N: usize, const M: usize, const Q: usize>(&self, c: &mut [V<W>]) {
        let Parts(_, dk_x, dk_r, omega, lam) = layout(N, M, Q).parts_mut(c);
        if let Some(bound) = self.theta_max {
            bound_ball(dk_x, None, bound);
            bound_ball(dk_r, None, bound);
            bound_ball(omega, None, bound);
            bound_ball(lam, Some(&self.lambda_hat0[..M * M]), bound);
        }
        if let Some(b) = &self.lambda_box {
            for i in 0..M {
                let j = i * M + i;
                lam[j] = clamp(lam[j], b.lo[i], b.hi[i]);
            }
        }
    }
}

/// The closed-loop derivative of one kernel build ([`LaneLoop::deriv`]
/// compiled for its instruction set), called by the RK4 step. The builds'
/// implementations are not inlined into the step: its four stages then run
/// one copy of the derivative's code, a quarter of the instructions the CPU
/// must fetch and decode per step.
pub trait Deriv {
    fn deriv<const N: usize, const M: usize, const Q: usize, const W: usize>(
        lp: &LaneLoop<W>,
        r: &[f64],
        y: &[V<W>],
        dy: &mut [V<W>],
    );

    /// `if a > b { a } else { b }` per lane (the sample's running maxima) in
    /// the build's widest max instruction: built from SSE2's two-lane max,
    /// an AVX2 build assembled each vector from halves (`vinsertf128`,
    /// `vextractf128`).
    fn max<const W: usize>(a: V<W>, b: V<W>) -> V<W>;
}

/// RK4 stage buffers of one lane group, on the stack for the run.
pub struct Stages<const W: usize> {
    k1: [V<W>; MAX_LEN],
    k2: [V<W>; MAX_LEN],
    k3: [V<W>; MAX_LEN],
    k4: [V<W>; MAX_LEN],
    tmp: [V<W>; MAX_LEN],
}

impl<const W: usize> Stages<W> {
    #[allow(clippy::new_without_default)] // a run's buffers, never defaulted
    pub fn new() -> Self {
        let z = [[0.0; W]; MAX_LEN];
        Stages {
            k1: z,
            k2: z,
            k3: z,
            k4: z,
            tmp: z,
        }
    }

    /// One RK4 step of every lane (`Rk4::step`), then the position limits
    /// and the law's bounds (`Stepper::after_step`). A twin of `Rk4::step`,
    /// not a caller: it keeps the scalar step's operation order statement for
    /// statement so each lane equals the scalar run bit for bit.
    #[inline(always)]
    pub fn step<const N: usize, const M: usize, const Q: usize, const F: bool, D: Deriv>(
        &mut self,
        lp: &LaneLoop<W>,
        y: &mut [V<W>],
        h: f64,
        inputs: [&[f64]; 3],
    ) {
        let n = Sizes::<N, M, Q>::LEN;
        let (y, k1, k2, k3, k4, tmp) = (
            &mut y[..n],
            &mut self.k1[..n],
            &mut self.k2[..n],
            &mut self.k3[..n],
            &mut self.k4[..n],
            &mut self.tmp[..n],
        );
        let half = 0.5 * h;
        D::deriv::<N, M, Q, W>(lp, inputs[0], y, k1);
        for i in 0..n {
            for l in 0..W {
                tmp[i][l] = madd::<F>(half, k1[i][l], y[i][l]);
            }
        }
        D::deriv::<N, M, Q, W>(lp, inputs[1], tmp, k2);
        for i in 0..n {
            for l in 0..W {
                tmp[i][l] = madd::<F>(half, k2[i][l], y[i][l]);
            }
        }
        D::deriv::<N, M, Q, W>(lp, inputs[1], tmp, k3);
        for i in 0..n {
            for l in 0..W {
                tmp[i][l] = madd::<F>(h, k3[i][l], y[i][l]);
            }
        }
        D::deriv::<N, M, Q, W>(lp, inputs[2], tmp, k4);
        let sixth = h / 6.0;
        for i in 0..n {
            for l in 0..W {
                // k1 + 2 k2 + 2 k3 + k4 in the scalar path's order; 2·k is
                // exact, so fusing it (one instruction, not two) keeps every
                // build's bits.
                let sum = madd::<F>(2.0, k2[i][l], k1[i][l]);
                let sum = madd::<F>(2.0, k3[i][l], sum) + k4[i][l];
                y[i][l] = madd::<F>(sixth, sum, y[i][l]);
            }
        }
        if let Some(lim) = &lp.limits {
            for i in 0..M {
                y[N + i] = clamp(y[N + i], lim.u_min[i], lim.u_max[i]);
            }
        }
        if lp.theta_max.is_some() || lp.lambda_box.is_some() {
            lp.bound_states::<N, M, Q>(&mut y[2 * N + M..]);
        }
    }
}
