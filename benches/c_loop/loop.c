/* The paper's closed loop hand-written in plain C: the limit line of
 * benches/c_limit.py.
 *
 * Written from docs/theory.md ("Closed loop", "Adaptive laws",
 * "Integration", "Indices") and tests/support/reference_numpy.py's
 * ref_simulate, line by line, never from the Rust core: plant (1) with the
 * slow actuator (2), reference model (3), predictor (25)·ε, the command
 * (18)-(20) and the real-time BOMAL law (43), n = m = q = 2, every 2×2
 * product written out. Classic fixed-step RK4 over the 24 states, the command
 * linear between samples (hold="linear"), and the eight whole-run tracking
 * indices of bomac.metrics.tracking_indices per output, accumulated sample by
 * sample (samples 0..N), with a divergence check after every step (any state
 * non-finite or beyond the bound: the case stops, its indices are NaN).
 *
 * Two entry points, plain C ABI (loaded with ctypes):
 *   run_scalar: one case, scalar code, optional recording of every sample;
 *   run_soa:    many cases, W = 4 or 8 at a time in structure-of-arrays
 *               layout (value j of lane l at [j*W + l]); every parameter is
 *               per lane, so a lane group is any W cases, not only a γ×κ grid.
 *               The lane loop holds the whole right-hand side as straight-line
 *               code, which gcc -O3 -march=native vectorises (AVX2: one ymm
 *               register per 4 lanes).
 *
 * Parameter vector of one case (NPARAM doubles, 2×2 matrices row-major),
 * filled by benches/c_limit.py from the case's plant and controller objects:
 *   the true plant  At, Bt, Mt, Omega* (n×m), Lambda_t, C, eps_t;
 *   the controller  Am, Bm, A_P, B_P, K_x, K_r, P, U, Am^-T,
 *                   Gamma_x, Gamma_r, Gamma_Omega, Gamma_Lambda, eps, gamma, kappa,
 *                   Lambda_hat0;
 *   the indices     scale (2), reference (2).
 * Constant products (B_t Λ_t, ε_t M_t, ε A_P − A_m, ε A_m^-T P, ε A_m^-T U)
 * are folded once per run, as any hand-written loop would.
 *
 * Build: gcc -O3 -march=native -shared -fPIC -o loop.so loop.c -lm
 */

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NS 24 /* x, u, x_m, x_hat (2 each), dK_x, dK_r, Omega_P, Lambda_hat (4 each) */
#define NREC 26 /* a recorded sample: the 24 states and v */
#define NI 8    /* indices per output */

/* offsets of the raw parameter vector */
enum {
    P_AT = 0, P_BT = 4, P_MT = 8, P_OMS = 12, P_LT = 16, P_C = 20, P_EPST = 24,
    P_AM = 25, P_BM = 29, P_AP = 33, P_BP = 37, P_KX = 41, P_KR = 45, P_P = 49,
    P_U = 53, P_AMIT = 57, P_GX = 61, P_GR = 65, P_GO = 69, P_GL = 73, P_EPS = 77,
    P_GAMMA = 78, P_KAPPA = 79, P_LH0 = 80, P_SCALE = 84, P_REF = 86,
    NPARAM = 88
};

/* offsets of the folded constants the right-hand side reads */
enum {
    F_AT = 0,   /* A_t */
    F_BL = 4,   /* B_t Λ_t */
    F_OMS = 8,  /* Ω* */
    F_EM = 12,  /* ε_t M_t */
    F_AM = 16, F_BM = 20,
    F_APM = 24, /* ε A_P − A_m */
    F_BP = 28, F_KX = 32, F_KR = 36, F_P = 40, F_U = 44,
    F_SP = 48,  /* ε A_m^-T P: s1's modification is γ (ε A_m^-T P) G v */
    F_SU = 52,  /* ε A_m^-T U: s2's is −κ (ε A_m^-T U) G w */
    F_GX = 56, F_GR = 60, F_GO = 64, F_GL = 68,
    F_EPS = 72, F_GAMMA = 73, F_KAPPA = 74,
    NFOLD = 75
};

static void mm2(const double *a, const double *b, double *c) /* c = a b */
{
    c[0] = a[0] * b[0] + a[1] * b[2];
    c[1] = a[0] * b[1] + a[1] * b[3];
    c[2] = a[2] * b[0] + a[3] * b[2];
    c[3] = a[2] * b[1] + a[3] * b[3];
}

/* The folded constants of one case from its raw parameters. */
static void fold(const double *p, double *f)
{
    memcpy(f + F_AT, p + P_AT, 4 * sizeof(double));
    mm2(p + P_BT, p + P_LT, f + F_BL);
    memcpy(f + F_OMS, p + P_OMS, 4 * sizeof(double));
    for (int i = 0; i < 4; i++) f[F_EM + i] = p[P_EPST] * p[P_MT + i];
    memcpy(f + F_AM, p + P_AM, 4 * sizeof(double));
    memcpy(f + F_BM, p + P_BM, 4 * sizeof(double));
    for (int i = 0; i < 4; i++) f[F_APM + i] = p[P_EPS] * p[P_AP + i] - p[P_AM + i];
    memcpy(f + F_BP, p + P_BP, 4 * sizeof(double));
    memcpy(f + F_KX, p + P_KX, 4 * sizeof(double));
    memcpy(f + F_KR, p + P_KR, 4 * sizeof(double));
    memcpy(f + F_P, p + P_P, 4 * sizeof(double));
    memcpy(f + F_U, p + P_U, 4 * sizeof(double));
    mm2(p + P_AMIT, p + P_P, f + F_SP);
    mm2(p + P_AMIT, p + P_U, f + F_SU);
    for (int i = 0; i < 4; i++) {
        f[F_SP + i] *= p[P_EPS];
        f[F_SU + i] *= p[P_EPS];
    }
    memcpy(f + F_GX, p + P_GX, 4 * sizeof(double));
    memcpy(f + F_GR, p + P_GR, 4 * sizeof(double));
    memcpy(f + F_GO, p + P_GO, 4 * sizeof(double));
    memcpy(f + F_GL, p + P_GL, 4 * sizeof(double));
    f[F_EPS] = p[P_EPS];
    f[F_GAMMA] = p[P_GAMMA];
    f[F_KAPPA] = p[P_KAPPA];
}

/* ------------------------------------------------------------------------
 * The closed loop's right-hand side, lanes l = 0..W-1 of the SoA state s
 * (s[j*W + l]) and folded constants c (c[i*W + l]) at command (r0, r1).
 * ------------------------------------------------------------------------ */
#define S(j) s[(j) * W + l]
#define C(i) c[(i) * W + l]
#define O(j) out[(j) * W + l]

static inline __attribute__((always_inline)) void
deriv(const int W, const double *restrict s, const double *restrict c, double r0, double r1,
      double *restrict out)
{
#pragma GCC ivdep
    for (int l = 0; l < W; l++) {
        const double x0 = S(0), x1 = S(1), u0 = S(2), u1 = S(3);
        const double xm0 = S(4), xm1 = S(5), xh0 = S(6), xh1 = S(7);
        const double kx00 = S(8), kx01 = S(9), kx10 = S(10), kx11 = S(11);  /* ΔK_x, m×n */
        const double kr00 = S(12), kr01 = S(13), kr10 = S(14), kr11 = S(15); /* ΔK_r, m×q */
        const double om00 = S(16), om01 = S(17), om10 = S(18), om11 = S(19); /* Ω_P, n×m */
        const double l00 = S(20), l01 = S(21), l10 = S(22), l11 = S(23);     /* Λ̂, m×m */
        const double eps = C(F_EPS), gamma = C(F_GAMMA), kappa = C(F_KAPPA);

        /* v = (K_x + ΔK_x) x + (K_r + ΔK_r) r − Ω_Pᵀ x   (18)-(20) */
        const double ox0 = om00 * x0 + om10 * x1; /* Ω_Pᵀ x */
        const double ox1 = om01 * x0 + om11 * x1;
        const double v0 = (C(F_KX) + kx00) * x0 + (C(F_KX + 1) + kx01) * x1
                        + (C(F_KR) + kr00) * r0 + (C(F_KR + 1) + kr01) * r1 - ox0;
        const double v1 = (C(F_KX + 2) + kx10) * x0 + (C(F_KX + 3) + kx11) * x1
                        + (C(F_KR + 2) + kr10) * r0 + (C(F_KR + 3) + kr11) * r1 - ox1;

        /* plant ẋ = A_t x + B_t Λ_t (u + Ω*ᵀ x)   (1) */
        const double ua0 = u0 + C(F_OMS) * x0 + C(F_OMS + 2) * x1;
        const double ua1 = u1 + C(F_OMS + 1) * x0 + C(F_OMS + 3) * x1;
        O(0) = C(F_AT) * x0 + C(F_AT + 1) * x1 + C(F_BL) * ua0 + C(F_BL + 1) * ua1;
        O(1) = C(F_AT + 2) * x0 + C(F_AT + 3) * x1 + C(F_BL + 2) * ua0 + C(F_BL + 3) * ua1;
        /* slow actuator u̇ = ε_t M_t (u − v)   (2) */
        const double d0 = u0 - v0, d1 = u1 - v1;
        O(2) = C(F_EM) * d0 + C(F_EM + 1) * d1;
        O(3) = C(F_EM + 2) * d0 + C(F_EM + 3) * d1;
        /* reference model ẋ_m = A_m x_m + B_m r   (3) */
        O(4) = C(F_AM) * xm0 + C(F_AM + 1) * xm1 + C(F_BM) * r0 + C(F_BM + 1) * r1;
        O(5) = C(F_AM + 2) * xm0 + C(F_AM + 3) * xm1 + C(F_BM + 2) * r0 + C(F_BM + 3) * r1;

        const double e0 = xm0 - x0, e1 = xm1 - x1;   /* e = x_m − x */
        const double ep0 = xh0 - x0, ep1 = xh1 - x1; /* e_P = x̂ − x */
        /* G = B_P Λ̂ */
        const double b00 = C(F_BP), b01 = C(F_BP + 1), b10 = C(F_BP + 2), b11 = C(F_BP + 3);
        const double g00 = b00 * l00 + b01 * l10, g01 = b00 * l01 + b01 * l11;
        const double g10 = b10 * l00 + b11 * l10, g11 = b10 * l01 + b11 * l11;

        /* predictor x̂̇ = A_m x̂ + (ε A_P − A_m) x + ε G (v + Ω_Pᵀ x)   (25)·ε */
        const double z0 = v0 + ox0, z1 = v1 + ox1;
        const double gz0 = g00 * z0 + g01 * z1, gz1 = g10 * z0 + g11 * z1;
        O(6) = C(F_AM) * xh0 + C(F_AM + 1) * xh1 + C(F_APM) * x0 + C(F_APM + 1) * x1
             + eps * gz0;
        O(7) = C(F_AM + 2) * xh0 + C(F_AM + 3) * xh1 + C(F_APM + 2) * x0 + C(F_APM + 3) * x1
             + eps * gz1;

        /* s1 = P e + γ ε A_m^-T P G v,  w = v + 2 Ω_Pᵀ x,  s2 = U e_P − κ ε A_m^-T U G w  (43) */
        const double gv0 = g00 * v0 + g01 * v1, gv1 = g10 * v0 + g11 * v1;
        const double w0 = v0 + 2.0 * ox0, w1 = v1 + 2.0 * ox1;
        const double gw0 = g00 * w0 + g01 * w1, gw1 = g10 * w0 + g11 * w1;
        const double s10 = C(F_P) * e0 + C(F_P + 1) * e1
                         + gamma * (C(F_SP) * gv0 + C(F_SP + 1) * gv1);
        const double s11 = C(F_P + 2) * e0 + C(F_P + 3) * e1
                         + gamma * (C(F_SP + 2) * gv0 + C(F_SP + 3) * gv1);
        const double s20 = C(F_U) * ep0 + C(F_U + 1) * ep1
                         - kappa * (C(F_SU) * gw0 + C(F_SU + 1) * gw1);
        const double s21 = C(F_U + 2) * ep0 + C(F_U + 3) * ep1
                         - kappa * (C(F_SU + 2) * gw0 + C(F_SU + 3) * gw1);

        /* d/dt ΔK_x = ε (Gᵀ s1)(Γ_x x)ᵀ,  d/dt ΔK_r = ε (Gᵀ s1)(Γ_r r)ᵀ */
        const double gs0 = eps * (g00 * s10 + g10 * s11);
        const double gs1 = eps * (g01 * s10 + g11 * s11);
        const double gx0 = C(F_GX) * x0 + C(F_GX + 1) * x1;
        const double gx1 = C(F_GX + 2) * x0 + C(F_GX + 3) * x1;
        const double gr0 = C(F_GR) * r0 + C(F_GR + 1) * r1;
        const double gr1 = C(F_GR + 2) * r0 + C(F_GR + 3) * r1;
        O(8) = gs0 * gx0;
        O(9) = gs0 * gx1;
        O(10) = gs1 * gx0;
        O(11) = gs1 * gx1;
        O(12) = gs0 * gr0;
        O(13) = gs0 * gr1;
        O(14) = gs1 * gr0;
        O(15) = gs1 * gr1;
        /* d/dt Ω_P = −ε (Γ_Ω x)(Gᵀ (s1 + s2))ᵀ */
        const double t0 = s10 + s20, t1 = s11 + s21;
        const double gt0 = g00 * t0 + g10 * t1, gt1 = g01 * t0 + g11 * t1;
        const double go0 = -eps * (C(F_GO) * x0 + C(F_GO + 1) * x1);
        const double go1 = -eps * (C(F_GO + 2) * x0 + C(F_GO + 3) * x1);
        O(16) = go0 * gt0;
        O(17) = go0 * gt1;
        O(18) = go1 * gt0;
        O(19) = go1 * gt1;
        /* d/dt Λ̂ = −ε (B_Pᵀ s2)(Γ_Λ (v + Ω_Pᵀ x))ᵀ */
        const double bs0 = -eps * (b00 * s20 + b10 * s21);
        const double bs1 = -eps * (b01 * s20 + b11 * s21);
        const double gl0 = C(F_GL) * z0 + C(F_GL + 1) * z1;
        const double gl1 = C(F_GL + 2) * z0 + C(F_GL + 3) * z1;
        O(20) = bs0 * gl0;
        O(21) = bs0 * gl1;
        O(22) = bs1 * gl0;
        O(23) = bs1 * gl1;
    }
}

/* The command v of lanes l at state s and command (r0, r1), for recording. */
static void command(const double *s, const double *c, double r0, double r1, double *v)
{
    const int W = 1, l = 0;
    const double ox0 = S(16) * S(0) + S(18) * S(1);
    const double ox1 = S(17) * S(0) + S(19) * S(1);
    v[0] = (C(F_KX) + S(8)) * S(0) + (C(F_KX + 1) + S(9)) * S(1)
         + (C(F_KR) + S(12)) * r0 + (C(F_KR + 1) + S(13)) * r1 - ox0;
    v[1] = (C(F_KX + 2) + S(10)) * S(0) + (C(F_KX + 3) + S(11)) * S(1)
         + (C(F_KR + 2) + S(14)) * r0 + (C(F_KR + 3) + S(15)) * r1 - ox1;
}

/* ------------------------------------------------------------------------
 * What the indices need of the command, found once per call (the command is
 * shared by every case): per sample k, the ramp direction of each output in
 * a hold that a change ended (dir[2k + i], ±1, else 0), the weight of the
 * sample in its hold's steady-state window (win[k], 1 or 0) and whether it
 * closes a hold (closes[k]). Definitions of bomac.metrics.tracking_indices:
 * a hold is a maximal run of >= 2 samples with every channel constant to
 * within tol; its steady-state window is its samples with
 * t_j >= t_i1 − window − 1e-9·max(1, t_i1).
 * ------------------------------------------------------------------------ */
typedef struct {
    double *dir;
    double *win;
    unsigned char *closes;
    int holds;
} Plan;

static int plan_new(Plan *p, const double *r, long n, double dt, double window, double tol)
{
    const long ns = n + 1;
    p->dir = calloc(2 * ns, sizeof(double));
    p->win = calloc(ns, sizeof(double));
    p->closes = calloc(ns, 1);
    p->holds = 0;
    if (!p->dir || !p->win || !p->closes) return -1;
    long prev_end = 0, k = 0;
    while (k < n) {
        /* steady[k]: r[k] == r[k+1] in every channel */
        if (!(fabs(r[2 * k + 2] - r[2 * k]) <= tol && fabs(r[2 * k + 3] - r[2 * k + 1]) <= tol)) {
            k++;
            continue;
        }
        long i0 = k;
        while (k < n && fabs(r[2 * k + 2] - r[2 * k]) <= tol
               && fabs(r[2 * k + 3] - r[2 * k + 1]) <= tol)
            k++;
        long i1 = k; /* the hold is samples i0..i1 */
        p->holds++;
        if (i0 > 0) {
            for (int ch = 0; ch < 2; ch++) {
                double d = 0.0;
                for (long j = i0 - 1; j >= prev_end; j--) { /* the last change arriving at i0 */
                    double dj = r[2 * j + 2 + ch] - r[2 * j + ch];
                    if (fabs(dj) > tol) {
                        d = dj > 0 ? 1.0 : -1.0;
                        break;
                    }
                }
                for (long j = i0; j <= i1; j++) p->dir[2 * j + ch] = d;
            }
        }
        const double ti1 = (double)i1 * dt;
        const double slack = 1e-9 * (fabs(ti1) > 1.0 ? fabs(ti1) : 1.0);
        for (long j = i0; j <= i1; j++)
            if ((double)j * dt >= ti1 - window - slack) p->win[j] = 1.0;
        p->closes[i1] = 1;
        prev_end = i1;
    }
    return 0;
}

static void plan_free(Plan *p)
{
    free(p->dir);
    free(p->win);
    free(p->closes);
}

/* ------------------------------------------------------------------------
 * One group of W cases from their folded constants c[i*W + l] and initial
 * states s[j*W + l]: RK4 over the N steps, the indices' running sums after
 * every sample, the divergence check after every step. W == 1 may record.
 * ------------------------------------------------------------------------ */
#define MAXW 8

static inline __attribute__((always_inline)) void
run_group(const int W, const double *restrict c, const double *restrict prm, double *restrict s,
          const double *restrict r, long n, double dt, double bound, const Plan *plan,
          double *restrict idx /* [W][2][NI] */, long *restrict div_step,
          double *restrict rec /* (n+1) × NREC or NULL */, const double *raw_C /* per lane C */)
{
    double k1[NS * MAXW], k2[NS * MAXW], k3[NS * MAXW], k4[NS * MAXW], tmp[NS * MAXW];
    /* per lane and output: sums of |e|, e², ITAE, max|dev|, overshoot, steady (current,
     * worst, last), previous t|e| */
    double sab[2 * MAXW], ssq[2 * MAXW], itae[2 * MAXW], mdev[2 * MAXW], ovs[2 * MAXW];
    double stc[2 * MAXW], stw[2 * MAXW], stl[2 * MAXW], ptae[2 * MAXW];
    double cy[4 * MAXW], sc[2 * MAXW];
    int live = W;
    for (int l = 0; l < W; l++) {
        div_step[l] = -1;
        for (int i = 0; i < 4; i++) cy[i * W + l] = raw_C[l * NPARAM + P_C + i];
        for (int i = 0; i < 2; i++) sc[i * W + l] = raw_C[l * NPARAM + P_SCALE + i];
    }
    for (int i = 0; i < 2 * W; i++) {
        sab[i] = ssq[i] = itae[i] = mdev[i] = ovs[i] = 0.0;
        stc[i] = stw[i] = stl[i] = ptae[i] = 0.0;
    }
    const double half = 0.5 * dt, sixth = dt / 6.0;

    for (long k = 0;; k++) {
        /* sample k: y = C x, dev = y − r_k, e = dev·scale */
        const double ra = r[2 * k], rb = r[2 * k + 1], tk = (double)k * dt;
        const double da = plan->dir[2 * k], db = plan->dir[2 * k + 1], wk = plan->win[k];
#pragma GCC ivdep
        for (int l = 0; l < W; l++) {
            const double x0 = s[l], x1 = s[W + l];
            const double dev0 = cy[l] * x0 + cy[W + l] * x1 - ra;
            const double dev1 = cy[2 * W + l] * x0 + cy[3 * W + l] * x1 - rb;
            const double a0 = fabs(dev0 * sc[l]), a1 = fabs(dev1 * sc[W + l]);
            sab[l] += a0;
            sab[W + l] += a1;
            ssq[l] += a0 * a0;
            ssq[W + l] += a1 * a1;
            const double f0 = tk * a0, f1 = tk * a1;
            itae[l] += 0.5 * (ptae[l] + f0) * dt; /* 0 at k = 0: t_0 = 0 */
            itae[W + l] += 0.5 * (ptae[W + l] + f1) * dt;
            ptae[l] = f0;
            ptae[W + l] = f1;
            const double m0 = fabs(dev0), m1 = fabs(dev1);
            mdev[l] = m0 > mdev[l] ? m0 : mdev[l];
            mdev[W + l] = m1 > mdev[W + l] ? m1 : mdev[W + l];
            const double o0 = da * dev0, o1 = db * dev1;
            ovs[l] = o0 > ovs[l] ? o0 : ovs[l];
            ovs[W + l] = o1 > ovs[W + l] ? o1 : ovs[W + l];
            const double w0 = wk * m0, w1 = wk * m1;
            stc[l] = w0 > stc[l] ? w0 : stc[l];
            stc[W + l] = w1 > stc[W + l] ? w1 : stc[W + l];
        }
        if (plan->closes[k]) {
            for (int i = 0; i < 2 * W; i++) {
                stw[i] = stc[i] > stw[i] ? stc[i] : stw[i];
                stl[i] = stc[i];
                stc[i] = 0.0;
            }
        }
        if (rec) { /* W == 1 */
            double *o = rec + k * NREC;
            memcpy(o, s, NS * sizeof(double));
            command(s, c, ra, rb, o + NS);
        }
        if (k == n) break;

        /* one RK4 step, the command linear between r_k and r_{k+1} */
        const double rc = r[2 * k + 2], rd = r[2 * k + 3];
        const double rh0 = 0.5 * (ra + rc), rh1 = 0.5 * (rb + rd);
        deriv(W, s, c, ra, rb, k1);
#pragma GCC ivdep
        for (int j = 0; j < NS * W; j++) tmp[j] = s[j] + half * k1[j];
        deriv(W, tmp, c, rh0, rh1, k2);
#pragma GCC ivdep
        for (int j = 0; j < NS * W; j++) tmp[j] = s[j] + half * k2[j];
        deriv(W, tmp, c, rh0, rh1, k3);
#pragma GCC ivdep
        for (int j = 0; j < NS * W; j++) tmp[j] = s[j] + dt * k3[j];
        deriv(W, tmp, c, rc, rd, k4);
#pragma GCC ivdep
        for (int j = 0; j < NS * W; j++)
            s[j] += sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);

        /* divergence: any state non-finite or beyond the bound (a NaN fails a <= bound) */
        double out[MAXW];
        for (int l = 0; l < W; l++) out[l] = 0.0;
        for (int j = 0; j < NS; j++) {
#pragma GCC ivdep
            for (int l = 0; l < W; l++) out[l] += fabs(s[j * W + l]) <= bound ? 0.0 : 1.0;
        }
        int bad = 0;
        for (int l = 0; l < W; l++) bad |= out[l] != 0.0;
        if (bad) {
            for (int l = 0; l < W; l++)
                if (out[l] != 0.0 && div_step[l] < 0) {
                    div_step[l] = k + 1;
                    live--;
                }
            if (live == 0) break;
        }
    }

    /* the indices per lane and output, bomac.metrics.INDEX_NAMES order */
    const double cnt = (double)(n + 1);
    for (int l = 0; l < W; l++) {
        for (int i = 0; i < 2; i++) {
            double *o = idx + (l * 2 + i) * NI;
            const int a = i * W + l;
            if (div_step[l] >= 0) {
                for (int j = 0; j < NI; j++) o[j] = NAN;
                continue;
            }
            const double pct = 100.0 * fabs(prm[l * NPARAM + P_SCALE + i])
                             / prm[l * NPARAM + P_REF + i];
            o[0] = sab[a] / cnt;
            o[1] = sqrt(ssq[a] / cnt);
            o[2] = sab[a] * dt;
            o[3] = itae[a];
            o[4] = pct * mdev[a];
            o[5] = pct * ovs[a];
            o[6] = plan->holds > 0 ? pct * stw[a] : NAN;
            o[7] = plan->holds > 0 ? pct * stl[a] : NAN;
        }
    }
}

/* ------------------------------------------------------------------------
 * Entry points
 * ------------------------------------------------------------------------ */

/* One case. params: NPARAM doubles; r: (n+1)×2 samples at t_k = k dt.
 * Writes the final state (24: x, u, x_m, x_hat, dK_x, dK_r, Omega_P,
 * Lambda_hat, matrices row-major) into state_out, the indices (2 outputs ×
 * 8) into idx_out and, when rec is not NULL, every sample's 24 states and v
 * into rec ((n+1) × 26). Returns the step at which the case diverged, or -1;
 * -2 if out of memory. */
long run_scalar(const double *params, const double *r, long n, double dt, double window,
                double tol, double bound, double *state_out, double *idx_out, double *rec)
{
    Plan plan;
    if (plan_new(&plan, r, n, dt, window, tol)) {
        plan_free(&plan);
        return -2;
    }
    double c[NFOLD], s[NS] = {0};
    fold(params, c);
    memcpy(s + 20, params + P_LH0, 4 * sizeof(double)); /* Λ̂(0) = Λ̂₀; x(0) = 0 */
    long div;
    run_group(1, c, params, s, r, n, dt, bound, &plan, idx_out, &div, rec, params);
    memcpy(state_out, s, NS * sizeof(double));
    plan_free(&plan);
    return div;
}

#define SOA_GROUP(WW)                                                                          \
    static void soa_group_##WW(const double *c, const double *prm, double *s, const double *r, \
                               long n, double dt, double bound, const Plan *plan, double *idx, \
                               long *div)                                                      \
    {                                                                                          \
        run_group(WW, c, prm, s, r, n, dt, bound, plan, idx, div, NULL, prm);                  \
    }
SOA_GROUP(4)
SOA_GROUP(8)

/* ncases cases (params: ncases × NPARAM), W = 4 or 8 at a time (the last
 * group padded with copies of the last case). Writes the final states
 * (ncases × 24), the indices (ncases × 2 × 8) and the step each case
 * diverged at (-1: finished). Returns 0, -1 for a bad W, -2 out of memory. */
int run_soa(int W, long ncases, const double *params, const double *r, long n, double dt,
            double window, double tol, double bound, double *states_out, double *idx_out,
            long *div_out)
{
    if (W != 4 && W != 8) return -1;
    Plan plan;
    if (plan_new(&plan, r, n, dt, window, tol)) {
        plan_free(&plan);
        return -2;
    }
    double c[NFOLD * MAXW], s[NS * MAXW], f[NFOLD], prm[NPARAM * MAXW];
    double idx[MAXW * 2 * NI];
    long div[MAXW];
    for (long g = 0; g < ncases; g += W) {
        for (int l = 0; l < W; l++) {
            const long cs = g + l < ncases ? g + l : ncases - 1;
            memcpy(prm + l * NPARAM, params + cs * NPARAM, NPARAM * sizeof(double));
            fold(prm + l * NPARAM, f);
            for (int i = 0; i < NFOLD; i++) c[i * W + l] = f[i];
            for (int j = 0; j < NS; j++) s[j * W + l] = 0.0;
            for (int j = 0; j < 4; j++) s[(20 + j) * W + l] = prm[l * NPARAM + P_LH0 + j];
        }
        if (W == 4)
            soa_group_4(c, prm, s, r, n, dt, bound, &plan, idx, div);
        else
            soa_group_8(c, prm, s, r, n, dt, bound, &plan, idx, div);
        for (int l = 0; l < W && g + l < ncases; l++) {
            for (int j = 0; j < NS; j++) states_out[(g + l) * NS + j] = s[j * W + l];
            memcpy(idx_out + (g + l) * 2 * NI, idx + l * 2 * NI, 2 * NI * sizeof(double));
            div_out[g + l] = div[l];
        }
    }
    plan_free(&plan);
    return 0;
}

/* Sizes, so the Python side can check its layout against this file's. */
int loop_sizes(int *out)
{
    out[0] = NS;
    out[1] = NREC;
    out[2] = NI;
    out[3] = NPARAM;
    return 0;
}
