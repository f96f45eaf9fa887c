"""Independent plain-NumPy reference of the bomac closed loop.

Written only from the equations (the paper's (1)-(3), (16)-(20), (23)-(27) and
the real-time law (43)) and the documented behaviour of the package's
extensions, as an independent check of the Rust core: it never calls bomac.
Deliberately simple: one Python loop over time, classic RK4, the whole state
carried as a dict of arrays.

Conventions:

    plant      x'   = At x + Bt Lt (u + Om*^T x)
    actuator   u'   = epst Mt (u - v)
    ref model  xm'  = Am xm + Bm r
    predictor  xh'  = Am xh + (eps A_P - Am) x + eps B_P Lh (v + Om_P^T x)
    control    v    = (K_x + dK_x) x + (K_r + dK_r) r - Om_P^T x
    errors     e    = xm - x,   e_P = xh - x

    G  = B_P Lh
    s1 = P e   + gamma eps Am^-T P G v
    w  = v + 2 Om_P^T x
    s2 = U e_P - kappa eps Am^-T U G w
    dK_x' =  eps (G^T s1) (Gx x)^T
    dK_r' =  eps (G^T s1) (Gr r)^T
    Om_P' = -eps (GO x) (G^T (s1 + s2))^T
    Lh'   = -eps (B_P^T s2) (GL (v + Om_P^T x))^T

Variants:
    ocm : the optimal control modification (24), with Theta^T = [Om_P^T - dK_x, -dK_r]
          and Phi = [x; r]:
              Theta' = -eps GT Phi [e^T P B_P S - eps gamma Phi^T Theta B_P^T P Am^-1 B_P]
          GT = blockdiag(Gx, Gr), S = sgn(Lambda) (argument sign_Lambda, default I).
          Theta is kept as dK_x = -Theta_x^T, dK_r = -Theta_r^T with Om_P = 0;
          Lh = S (not estimated); the predictor runs with G = B_P S as a monitor.
    mrac: as ocm, but B for B_P, A for A_P, every eps of the adaptive laws and
          the predictor replaced by 1, P from Am^T P + P Am = -Q, Lh = I.
    fixed: v = K_x x + K_r r (18)-(19).
    statespace: xc' = A_c xc + B_c [r; x], v = C_c xc + D_c [r; x], xc(0) = 0.

Extensions of the package, reproduced here:
    actuator limits: the plant sees clip(u, u_min, u_max) (+ the input
        disturbance d); u' = eps M (u - v) clipped to +-u_rate, and set to 0
        where u is at or past a position bound and u' points further out;
        after every RK4 step u is clipped to [u_min, u_max].
    projection (theta_max): each of dK_x, dK_r, Om_P and Lh - Lh(0), taken as
        one vector, keeps its derivative unless its norm is >= theta_max (to
        within 5e-11 relative, so that a theta on the sphere counts as on it) and
        the derivative points outward (<theta, theta'> > 0); then the radial
        component is removed: theta' -= <theta, theta'> / |theta|^2 theta;
        and after every RK4 step a theta with |theta| > theta_max is scaled
        back onto the sphere, theta *= theta_max / |theta|.
    Lambda_hat bounds (lambda_bounds = (lo, hi), bomac only): with
        s_i = sign(Lh(0)_ii), the rate of Lh_ii is set to 0 where s_i Lh_ii is
        at or below lo and the rate points down (s_i Lh_ii' < 0), or at or
        above hi and points up, after the theta_max projection; after every
        RK4 step (and its theta_max scaling) s_i Lh_ii is clipped to [lo, hi].
    sensor noise: the controller (law, predictor, v) sees x + n_k during step
        k; n_k = std * N(0, 1) drawn per state from :class:`Rng`, n_0 at the
        start, n_{k+1} after step k.  Plant, reference model and the recorded
        e, e_P use the true x.
    input disturbance d: sampled and held like r, added to u in the plant.
"""

import math

import numpy as np
import scipy.linalg


def as_matrix(value, size):
    """Scalar -> value * I(size); otherwise a float64 2-D array."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0:
        return float(arr) * np.eye(size)
    return np.array(arr, dtype=float).reshape(size, size)


def lyapunov(F, Q):
    """Solve F^T X + X F = -Q."""
    # scipy solves  a X + X a^H = q ; take a = F^T, q = -Q.
    X = scipy.linalg.solve_continuous_lyapunov(F.T, -Q)
    return 0.5 * (X + X.T)


def ref_design(A, B, M, eps, Am, Bm, Q, W):
    """Design quantities: B^+, (16) A_P, B_P, (19) K_x, K_r, (39) P, U."""
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    Am = np.asarray(Am, dtype=float)
    Bm = np.asarray(Bm, dtype=float)
    n, m = B.shape
    M = as_matrix(M, m)
    Q = as_matrix(Q, n)
    W = as_matrix(W, n)

    B_plus = np.linalg.inv(B.T @ B) @ B.T
    A_inv = np.linalg.inv(A)
    A_P = A_inv @ B @ M @ B_plus @ A
    B_P = A_inv @ B @ M

    K_x = np.linalg.lstsq(B, Am - A, rcond=None)[0]
    K_r = np.linalg.lstsq(B, Bm, rcond=None)[0]

    F = Am / eps
    P = lyapunov(F, Q)
    U = lyapunov(F, W)
    return dict(A_P=A_P, B_P=B_P, K_x=K_x, K_r=K_r, P=P, U=U)


def controller_matrices(variant, A, B, M, eps, Am, Bm, Q, W=None):
    """The matrices each variant's laws use (G-building matrix, drift, P, U, eps)."""
    n, m = np.asarray(B).shape
    if variant in ("bomac", "ocm"):
        d = ref_design(A, B, M, eps, Am, Bm, Q, W if W is not None else 1.0)
        return dict(
            A_P=d["A_P"],
            B_P=d["B_P"],
            K_x=d["K_x"],
            K_r=d["K_r"],
            P=d["P"],
            U=d["U"],
            eps=float(eps),
        )
    if variant == "mrac":
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        Am = np.asarray(Am, dtype=float)
        K_x = np.linalg.lstsq(B, Am - A, rcond=None)[0]
        K_r = np.linalg.lstsq(B, np.asarray(Bm, dtype=float), rcond=None)[0]
        P = lyapunov(Am, as_matrix(Q, n))
        return dict(
            A_P=A.copy(),
            B_P=B.copy(),
            K_x=K_x,
            K_r=K_r,
            P=P,
            U=np.zeros((n, n)),
            eps=1.0,
        )
    raise ValueError(f"unknown variant {variant!r}")


# ----------------------------------------------------------------------------
# seeded normal draws: xoshiro256++ seeded through SplitMix64, Box-Muller
# ----------------------------------------------------------------------------

_MASK = (1 << 64) - 1


def _rotl(x, k):
    return ((x << k) | (x >> (64 - k))) & _MASK


class Rng:
    """xoshiro256++ (Blackman & Vigna) seeded by four SplitMix64 outputs.

    uniform() = ((next >> 11) + 1) / 2^53, in (0, 1]; normal() is Box-Muller:
    with u1, u2 drawn in that order, r = sqrt(-2 ln u1), th = 2 pi u2, it
    returns r cos th and keeps r sin th for the next call.
    """

    def __init__(self, seed):
        st = int(seed) & _MASK
        s = []
        for _ in range(4):
            st = (st + 0x9E3779B97F4A7C15) & _MASK
            z = st
            z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & _MASK
            z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & _MASK
            s.append(z ^ (z >> 31))
        self.s = s
        self.spare = None

    def next_u64(self):
        s = self.s
        result = (_rotl((s[0] + s[3]) & _MASK, 23) + s[0]) & _MASK
        t = (s[1] << 17) & _MASK
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = _rotl(s[3], 45)
        return result

    def uniform(self):
        return (float(self.next_u64() >> 11) + 1.0) * (1.0 / float(1 << 53))

    def normal(self):
        if self.spare is not None:
            z, self.spare = self.spare, None
            return z
        r = math.sqrt(-2.0 * math.log(self.uniform()))
        th = 2.0 * math.pi * self.uniform()
        self.spare = r * math.sin(th)
        return r * math.cos(th)


# ----------------------------------------------------------------------------
# ideal gains of Remark 3
# ----------------------------------------------------------------------------


def ref_ideal_gains(A, B, M, eps, Am, Bm, Omega_star, Lambda_t=None):
    """Delta K_x*, Delta K_r* of Remark 3 for the true Omega*, Lambda_t.

    The true input matrix of the reduced model, B_P Lambda = (A^-1 - Psi^T) B L M,
    with Psi^T = A^-1 B L (I + Om^T A^-1 B L)^-1 Om^T A^-1 (Lemma 1 on
    (A + B L Om^T)^-1, (13)-(14), B L in place of B), and the right inverse
    X^-R = (X^T X)^-1 X^T:
        dK_x* = X^-R (Am/eps - A_P) - K_x,   dK_r* = X^-R Bm/eps - K_r.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    M = as_matrix(M, m)
    Am = np.asarray(Am, dtype=float)
    Bm = np.asarray(Bm, dtype=float)
    Om = np.asarray(Omega_star, dtype=float).reshape(n, m)
    L = np.eye(m) if Lambda_t is None else as_matrix(Lambda_t, m)
    d = ref_design(A, B, M, eps, Am, Bm, 1.0, 1.0)
    Ai = np.linalg.inv(A)
    BL = B @ L
    Psi_T = Ai @ BL @ np.linalg.inv(np.eye(m) + Om.T @ Ai @ BL) @ Om.T @ Ai
    X = (Ai - Psi_T) @ BL @ M
    X_R = np.linalg.inv(X.T @ X) @ X.T
    dKx = X_R @ (Am / eps - d["A_P"]) - d["K_x"]
    dKr = X_R @ Bm / eps - d["K_r"]
    return dKx, dKr, X


# ----------------------------------------------------------------------------
# closed loop
# ----------------------------------------------------------------------------


def _project(theta, dtheta, bound):
    """Remove the outward radial part of dtheta where |theta| >= bound."""
    norm2 = float(np.sum(theta * theta))
    dot = float(np.sum(theta * dtheta))
    # On the sphere from |theta|^2 >= bound^2 (1 - 1e-10): a theta scaled back
    # onto it after a step counts as on it whatever the rounding of its norm.
    if norm2 >= bound * bound * (1.0 - 1e-10) and dot > 0.0:
        return dtheta - (dot / norm2) * theta
    return dtheta


def _scale_back(theta, bound):
    """theta scaled radially onto the sphere |theta| = bound if it is outside."""
    norm = math.sqrt(float(np.sum(theta * theta)))
    return theta * (bound / norm) if norm > bound else theta


def _lambda_box(Lh0, lambda_bounds):
    """The interval [lo_i, hi_i] of each Lh_ii: lambda_bounds times sign(Lh0_ii)."""
    lo, hi = lambda_bounds
    s = np.sign(np.diag(Lh0))
    return np.where(s > 0, lo, -hi), np.where(s > 0, hi, -lo)


def ref_simulate(
    At,
    Bt,
    epst,
    Mt,
    Omega_star,
    Lambda_t,
    A=None,
    B=None,
    M=None,
    eps=None,
    Am=None,
    Bm=None,
    Q=None,
    W=None,
    Gamma_x=None,
    Gamma_r=None,
    Gamma_Omega=None,
    r=None,
    dt=None,
    Gamma_Lambda=None,
    gamma=0.0,
    kappa=0.0,
    Lambda_hat0=None,
    hold="linear",
    x0=None,
    variant="bomac",
    theta_max=None,
    lambda_bounds=None,
    sign_Lambda=None,
    u_min=None,
    u_max=None,
    u_rate=None,
    noise_std=None,
    noise_seed=0,
    d=None,
    statespace=None,
):
    """Closed-loop simulation by classic RK4.

    True plant: At, Bt, epst, Mt, Omega_star (n x m), Lambda_t (m x m), the
    optional actuator limits u_min, u_max, u_rate (m,), sensor noise noise_std
    (n,) with noise_seed, and input disturbance d ((N+1, m) samples).
    Controller: variant "bomac", "ocm", "mrac" (nominal A, B, M, eps, Am, Bm,
    Q, W, Gammas, gamma, kappa, Lambda_hat0, theta_max, lambda_bounds), "fixed" (A, B, Am,
    Bm) or "statespace" (statespace=(A_c, B_c, C_c, D_c), Am, Bm).
    r: (N+1, q) samples at t_k = k dt.  Returns dict of arrays, time first.
    """
    At = np.asarray(At, dtype=float)
    Bt = np.asarray(Bt, dtype=float)
    n, m = Bt.shape
    Mt = as_matrix(Mt, m)
    Omega_star = np.zeros((n, m)) if Omega_star is None else np.asarray(Omega_star, float)
    Lambda_t = np.eye(m) if Lambda_t is None else as_matrix(Lambda_t, m)
    Am = np.asarray(Am, dtype=float)
    Bm = np.asarray(Bm, dtype=float)
    r = np.asarray(r, dtype=float)
    if r.ndim == 1:
        r = r[:, None]
    N = r.shape[0] - 1
    q = r.shape[1]
    adaptive = variant in ("bomac", "ocm", "mrac")

    limited = not (u_min is None and u_max is None and u_rate is None)
    lo = np.full(m, -np.inf) if u_min is None else np.broadcast_to(np.asarray(u_min, float), (m,))
    hi = np.full(m, np.inf) if u_max is None else np.broadcast_to(np.asarray(u_max, float), (m,))
    rate = (
        np.full(m, np.inf) if u_rate is None else np.broadcast_to(np.asarray(u_rate, float), (m,))
    )
    std = np.zeros(n) if noise_std is None else np.broadcast_to(np.asarray(noise_std, float), (n,))
    noisy = bool(np.any(std > 0))
    dist = None if d is None else np.asarray(d, dtype=float).reshape(N + 1, m)

    if adaptive:
        c = controller_matrices(variant, A, B, M, eps, Am, Bm, Q, W)
        A_P, B_P, K_x, K_r, P, U, e_c = (
            c["A_P"],
            c["B_P"],
            c["K_x"],
            c["K_r"],
            c["P"],
            c["U"],
            c["eps"],
        )
        Am_invT = np.linalg.inv(Am).T
        Gx = as_matrix(Gamma_x, n)
        Gr = as_matrix(Gamma_r, q)
        GO = as_matrix(Gamma_Omega, n)
        GL = np.zeros((m, m)) if Gamma_Lambda is None else as_matrix(Gamma_Lambda, m)
        if variant == "bomac" and Lambda_hat0 is not None:
            Lh0 = as_matrix(Lambda_hat0, m)
        elif variant == "ocm" and sign_Lambda is not None:
            Lh0 = np.diag(np.asarray(sign_Lambda, dtype=float).reshape(m))
        else:
            Lh0 = np.eye(m)
        if lambda_bounds is not None:
            if variant != "bomac":
                raise ValueError("lambda_bounds: only bomac estimates Lambda_hat")
            box_lo, box_hi = _lambda_box(Lh0, lambda_bounds)
        GT = scipy.linalg.block_diag(Gx, Gr)
        nc = 0
    elif variant == "fixed":
        K_x = np.linalg.lstsq(np.asarray(B, float), Am - np.asarray(A, float), rcond=None)[0]
        K_r = np.linalg.lstsq(np.asarray(B, float), Bm, rcond=None)[0]
        Ac, Bc, Cc, Dc = np.zeros((0, 0)), np.zeros((0, q + n)), np.zeros((m, 0)), None
        nc = 0
    elif variant == "statespace":
        Ac, Bc, Cc, Dc = (np.asarray(a, dtype=float) for a in statespace)
        nc = Ac.shape[0]
        Ac, Bc, Cc, Dc = (
            Ac.reshape(nc, nc),
            Bc.reshape(nc, q + n),
            Cc.reshape(m, nc),
            Dc.reshape(m, q + n),
        )
    else:
        raise ValueError(f"unknown variant {variant!r}")

    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)

    def control(s, rr, xs):
        if variant == "fixed":
            return K_x @ xs + K_r @ rr
        if variant == "statespace":
            return Cc @ s["x_c"] + Dc @ np.concatenate([rr, xs])
        return (K_x + s["dK_x"]) @ xs + (K_r + s["dK_r"]) @ rr - s["Omega_P"].T @ xs

    def deriv(s, rr, dd, noise):
        x, u, xm = s["x"], s["u"], s["x_m"]
        xs = x + noise  # what the controller measures
        v = control(s, rr, xs)
        out = {}
        u_seen = np.clip(u, lo, hi) if limited else u
        if dd is not None:
            u_seen = u_seen + dd
        out["x"] = At @ x + Bt @ Lambda_t @ (u_seen + Omega_star.T @ x)
        du = epst * (Mt @ (u - v))
        if limited:
            du = np.clip(du, -rate, rate)
            du = np.where(((u >= hi) & (du > 0)) | ((u <= lo) & (du < 0)), 0.0, du)
        out["u"] = du
        out["x_m"] = Am @ xm + Bm @ rr
        if variant == "statespace":
            out["x_c"] = Ac @ s["x_c"] + Bc @ np.concatenate([rr, xs])
        if not adaptive:
            return out

        xh, OmP, Lh = s["x_hat"], s["Omega_P"], s["Lambda_hat"]
        e = xm - xs
        eP = xh - xs
        G = B_P @ Lh
        out["x_hat"] = Am @ xh + (e_c * A_P - Am) @ xs + e_c * (G @ (v + OmP.T @ xs))

        s1 = P @ e + gamma * e_c * (Am_invT @ (P @ (G @ v)))
        w = v + 2.0 * (OmP.T @ xs)
        s2 = U @ eP - kappa * e_c * (Am_invT @ (U @ (G @ w)))

        dKx = e_c * np.outer(G.T @ s1, Gx @ xs)
        dKr = e_c * np.outer(G.T @ s1, Gr @ rr)
        if variant == "bomac":
            dOm = -e_c * np.outer(GO @ xs, G.T @ (s1 + s2))
            dLh = -e_c * np.outer(B_P.T @ s2, GL @ (v + OmP.T @ xs))
        elif variant == "ocm":
            Theta = np.vstack([OmP - s["dK_x"].T, -s["dK_r"].T])
            Phi = np.concatenate([xs, rr])
            row = (
                e @ P @ B_P @ Lh0
                - e_c * gamma * (Phi @ Theta) @ B_P.T @ P @ np.linalg.inv(Am) @ B_P
            )
            dTheta = -e_c * GT @ np.outer(Phi, row)
            dKx, dKr = -dTheta[:n].T, -dTheta[n:].T
            dOm = np.zeros((n, m))
            dLh = np.zeros((m, m))
        else:
            dOm = -e_c * np.outer(GO @ xs, G.T @ s1)
            dLh = np.zeros((m, m))
        if theta_max is not None:
            dKx = _project(s["dK_x"], dKx, theta_max)
            dKr = _project(s["dK_r"], dKr, theta_max)
            dOm = _project(OmP, dOm, theta_max)
            dLh = _project(Lh - Lh0, dLh, theta_max)
        if lambda_bounds is not None:
            d = np.diag(dLh).copy()
            Lii = np.diag(Lh)
            d[((Lii <= box_lo) & (d < 0)) | ((Lii >= box_hi) & (d > 0))] = 0.0
            dLh = dLh - np.diag(np.diag(dLh)) + np.diag(d)
        out.update(dK_x=dKx, dK_r=dKr, Omega_P=dOm, Lambda_hat=dLh)
        return out

    def add(s, dv, h):
        return {k: s[k] + h * dv[k] for k in s}

    state = dict(x=x0.copy(), u=np.zeros(m), x_m=x0.copy())
    if adaptive:
        state.update(
            x_hat=x0.copy(),
            dK_x=np.zeros((m, n)),
            dK_r=np.zeros((m, q)),
            Omega_P=np.zeros((n, m)),
            Lambda_hat=Lh0.copy(),
        )
    if variant == "statespace":
        state["x_c"] = np.zeros(nc)

    rng = Rng(noise_seed)

    def draw():
        if not noisy:
            return np.zeros(n)
        return np.array([std[i] * rng.normal() for i in range(n)])

    names = ["x", "u", "x_m", "x_hat", "dK_x", "dK_r", "Omega_P", "Lambda_hat"]
    shapes = dict(
        x=(n,),
        u=(m,),
        x_m=(n,),
        x_hat=(n,),
        dK_x=(m, n),
        dK_r=(m, q),
        Omega_P=(n, m),
        Lambda_hat=(m, m),
    )
    out = {k: np.zeros((N + 1,) + shapes[k]) for k in names}
    out["v"] = np.zeros((N + 1, m))

    def record(k, s, noise):
        for name in names:
            if name in s:
                out[name][k] = s[name]
        if not adaptive:  # no predictor: x_hat = x; Lh = I
            out["x_hat"][k] = s["x"]
            out["Lambda_hat"][k] = np.eye(m)
        out["v"][k] = control(s, r[k], s["x"] + noise)

    noise = draw()
    record(0, state, noise)
    for k in range(N):
        if dist is None:
            d0 = d_half = d1 = None
        if hold == "linear":
            r0, r_half, r1 = r[k], 0.5 * (r[k] + r[k + 1]), r[k + 1]
            if dist is not None:
                d0, d_half, d1 = dist[k], 0.5 * (dist[k] + dist[k + 1]), dist[k + 1]
        elif hold == "zero":
            r0 = r_half = r1 = r[k]
            if dist is not None:
                d0 = d_half = d1 = dist[k]
        else:
            raise ValueError(f"unknown hold {hold!r}")
        k1 = deriv(state, r0, d0, noise)
        k2 = deriv(add(state, k1, dt / 2), r_half, d_half, noise)
        k3 = deriv(add(state, k2, dt / 2), r_half, d_half, noise)
        k4 = deriv(add(state, k3, dt), r1, d1, noise)
        state = {
            key: state[key] + dt / 6.0 * (k1[key] + 2 * k2[key] + 2 * k3[key] + k4[key])
            for key in state
        }
        if limited:
            state["u"] = np.clip(state["u"], lo, hi)
        if adaptive and theta_max is not None:
            for key in ("dK_x", "dK_r", "Omega_P"):
                state[key] = _scale_back(state[key], theta_max)
            state["Lambda_hat"] = Lh0 + _scale_back(state["Lambda_hat"] - Lh0, theta_max)
        if lambda_bounds is not None:
            Lh = state["Lambda_hat"].copy()
            idx = np.arange(m)
            Lh[idx, idx] = np.clip(Lh[idx, idx], box_lo, box_hi)
            state["Lambda_hat"] = Lh
        if noisy:
            noise = draw()
        record(k + 1, state, noise)

    out["t"] = dt * np.arange(N + 1)
    out["e"] = out["x_m"] - out["x"]
    out["e_P"] = out["x_hat"] - out["x"]
    return out
