"""Independent plain-NumPy reference of the bomac closed loop.

Written only from SPEC.md section 1 (equations) and section 3 (variants), as an
independent check of the Rust core.  Deliberately simple: one Python loop over
time, classic RK4, the whole state carried as a dict of arrays.

Conventions (SPEC section 1):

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

Variants (SPEC section 3):
    ocm : Lh fixed at I (Lh' = 0), Om_P' uses s1 only.
    mrac: as ocm, but B for B_P, A for A_P, every eps of the adaptive laws and
          the predictor replaced by 1, and P from Am^T P + P Am = -Q.
"""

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
    """Design quantities of SPEC section 1."""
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
            A_P=d["A_P"], B_P=d["B_P"], K_x=d["K_x"], K_r=d["K_r"],
            P=d["P"], U=d["U"], eps=float(eps),
        )
    if variant == "mrac":
        A = np.asarray(A, dtype=float)
        B = np.asarray(B, dtype=float)
        Am = np.asarray(Am, dtype=float)
        K_x = np.linalg.lstsq(B, Am - A, rcond=None)[0]
        K_r = np.linalg.lstsq(B, np.asarray(Bm, dtype=float), rcond=None)[0]
        P = lyapunov(Am, as_matrix(Q, n))
        return dict(
            A_P=A.copy(), B_P=B.copy(), K_x=K_x, K_r=K_r,
            P=P, U=np.zeros((n, n)), eps=1.0,
        )
    raise ValueError(f"unknown variant {variant!r}")


def ref_simulate(
    At, Bt, epst, Mt, Omega_star, Lambda_t,
    A, B, M, eps, Am, Bm, Q, W, Gamma_x, Gamma_r, Gamma_Omega,
    r, dt, Gamma_Lambda=None, gamma=0.0, kappa=0.0, Lambda_hat0=None,
    hold="linear", x0=None, variant="bomac",
):
    """Closed-loop simulation by classic RK4.

    True plant: At, Bt, epst, Mt, Omega_star (n x m), Lambda_t (m x m).
    Controller (nominal): A, B, M, eps, Am, Bm, Q, W, Gammas, gamma, kappa.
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

    c = controller_matrices(variant, A, B, M, eps, Am, Bm, Q, W)
    A_P, B_P, K_x, K_r, P, U, e_c = (
        c["A_P"], c["B_P"], c["K_x"], c["K_r"], c["P"], c["U"], c["eps"]
    )
    Am_invT = np.linalg.inv(Am).T
    Gx = as_matrix(Gamma_x, n)
    Gr = as_matrix(Gamma_r, q)
    GO = as_matrix(Gamma_Omega, n)
    GL = np.zeros((m, m)) if Gamma_Lambda is None else as_matrix(Gamma_Lambda, m)

    if variant == "bomac":
        Lh0 = np.eye(m) if Lambda_hat0 is None else as_matrix(Lambda_hat0, m)
    else:
        Lh0 = np.eye(m)

    x0 = np.zeros(n) if x0 is None else np.asarray(x0, dtype=float).reshape(n)

    def control(s, rr):
        return (K_x + s["dK_x"]) @ s["x"] + (K_r + s["dK_r"]) @ rr - s["Omega_P"].T @ s["x"]

    def deriv(s, rr):
        x, u, xm, xh = s["x"], s["u"], s["x_m"], s["x_hat"]
        OmP, Lh = s["Omega_P"], s["Lambda_hat"]
        v = control(s, rr)
        e = xm - x
        eP = xh - x
        G = B_P @ Lh

        d = {}
        d["x"] = At @ x + Bt @ Lambda_t @ (u + Omega_star.T @ x)
        d["u"] = epst * (Mt @ (u - v))
        d["x_m"] = Am @ xm + Bm @ rr
        d["x_hat"] = Am @ xh + (e_c * A_P - Am) @ x + e_c * (G @ (v + OmP.T @ x))

        s1 = P @ e + gamma * e_c * (Am_invT @ (P @ (G @ v)))
        w = v + 2.0 * (OmP.T @ x)
        s2 = U @ eP - kappa * e_c * (Am_invT @ (U @ (G @ w)))

        d["dK_x"] = e_c * np.outer(G.T @ s1, Gx @ x)
        d["dK_r"] = e_c * np.outer(G.T @ s1, Gr @ rr)
        if variant == "bomac":
            d["Omega_P"] = -e_c * np.outer(GO @ x, G.T @ (s1 + s2))
            d["Lambda_hat"] = -e_c * np.outer(B_P.T @ s2, GL @ (v + OmP.T @ x))
        else:
            d["Omega_P"] = -e_c * np.outer(GO @ x, G.T @ s1)
            d["Lambda_hat"] = np.zeros((m, m))
        return d

    def add(s, d, h):
        return {k: s[k] + h * d[k] for k in s}

    state = dict(
        x=x0.copy(), u=np.zeros(m), x_m=x0.copy(), x_hat=x0.copy(),
        dK_x=np.zeros((m, n)), dK_r=np.zeros((m, q)),
        Omega_P=np.zeros((n, m)), Lambda_hat=Lh0.copy(),
    )

    names = ["x", "u", "x_m", "x_hat", "dK_x", "dK_r", "Omega_P", "Lambda_hat"]
    out = {k: np.zeros((N + 1,) + state[k].shape) for k in names}
    out["v"] = np.zeros((N + 1, m))

    def record(k, s):
        for name in names:
            out[name][k] = s[name]
        out["v"][k] = control(s, r[k])

    record(0, state)
    for k in range(N):
        r0 = r[k]
        if hold == "linear":
            r_half = 0.5 * (r[k] + r[k + 1])
            r1 = r[k + 1]
        elif hold == "zero":
            r_half = r[k]
            r1 = r[k]
        else:
            raise ValueError(f"unknown hold {hold!r}")
        k1 = deriv(state, r0)
        k2 = deriv(add(state, k1, dt / 2), r_half)
        k3 = deriv(add(state, k2, dt / 2), r_half)
        k4 = deriv(add(state, k3, dt), r1)
        state = {
            key: state[key] + dt / 6.0 * (k1[key] + 2 * k2[key] + 2 * k3[key] + k4[key])
            for key in state
        }
        record(k + 1, state)

    out["t"] = dt * np.arange(N + 1)
    out["e"] = out["x_m"] - out["x"]
    out["e_P"] = out["x_hat"] - out["x"]
    return out
