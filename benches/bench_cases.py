"""What the benchmark scripts share: one ``bomac.sweep`` call on a preset case,
and the paper's closed loop as a NumPy right-hand side for solve_ivp."""

from __future__ import annotations

import numpy as np

import bomac


def sweep_case(case, **kw) -> bomac.SweepResult:
    """``bomac.sweep`` of ``case``'s plant, controller, command and dt (a preset's
    case, e.g. ``bomac.presets.turbofan("slc")``) without the progress bar;
    ``kw`` are the sweep's other arguments (grid or cases, workers, scale, ...)."""
    return bomac.sweep(case.plant, case.controller, case.r, case.dt, progress=False, **kw)


def numpy_rhs(case):
    """The closed-loop right-hand side in NumPy, for solve_ivp."""
    c, p = case.controller, case.plant
    d = c.design
    n, m = d.B.shape
    eps = d.eps
    Am, Bm, A_P, B_P, P, U = d.Am, d.Bm, d.A_P, d.B_P, d.P, d.U
    Kx, Kr = d.K_x, d.K_r
    Gx, Gr, Go, Gl = c.Gamma_x_, c.Gamma_r_, c.Gamma_Omega_, c.Gamma_Lambda_
    gamma, kappa = c.gamma_, c.kappa_
    AmiT = np.linalg.inv(Am).T
    At = p.A + p.B @ p.Lambda @ p.Omega.T
    Bt = p.B @ p.Lambda
    EM = p.eps * p.M
    t_grid, r_grid = case.t, case.r

    def rhs(t, y):
        r = np.array([np.interp(t, t_grid, r_grid[:, j]) for j in range(r_grid.shape[1])])
        x, u, xm, xh = y[0:2], y[2:4], y[4:6], y[6:8]
        dKx = y[8:12].reshape(m, n)
        dKr = y[12:16].reshape(m, 2)
        Om = y[16:20].reshape(n, m)
        Lam = y[20:24].reshape(m, m)
        v = (Kx + dKx) @ x + (Kr + dKr) @ r - Om.T @ x
        e, ep = xm - x, xh - x
        G = B_P @ Lam
        s1 = P @ e + gamma * eps * AmiT @ P @ G @ v
        w = v + 2 * Om.T @ x
        s2 = U @ ep - kappa * eps * AmiT @ U @ G @ w
        z = v + Om.T @ x
        return np.concatenate(
            [
                At @ x + Bt @ u,
                EM @ (u - v),
                Am @ xm + Bm @ r,
                Am @ xh + (eps * A_P - Am) @ x + eps * G @ z,
                (eps * np.outer(G.T @ s1, Gx @ x)).ravel(),
                (eps * np.outer(G.T @ s1, Gr @ r)).ravel(),
                (-eps * np.outer(Go @ x, G.T @ (s1 + s2))).ravel(),
                (-eps * np.outer(B_P.T @ s2, Gl @ z)).ravel(),
            ]
        )

    y0 = np.zeros(24)
    y0[20:24] = np.eye(2).ravel()
    return rhs, y0
