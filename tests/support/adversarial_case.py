"""An adversarial loop for the parameter bounds, the tests' own (the Python
twin of rust/tests/adversarial): an open-loop unstable 2×2 plant whose inputs
are 0.4 as effective as the law assumes, high adaptation rates and a ±1
square command. Without bounds ΔK_r, Ω_P and Λ̂ − I grow to several units and
Λ̂ changes sign; with ``theta_max=0.9`` a step that starts just inside the
ball ends outside it unless the post-step bound acts."""

import numpy as np

import bomac

A = np.array([[0.3, 1.0], [0.2, -1.0]])  # eigenvalues +0.44 and -1.14
B = np.array([[1.0, 0.3], [-0.2, 0.8]])
M = -20.0 * np.eye(2)
EPS = 0.1
NAMES = ("dK_x", "dK_r", "Omega_P", "Lambda_hat - I")


def controller(s=0.0, rate=1.0, **kw):
    """BOMAC on the nominal model; ``s`` in [0, 1] moves the rates and γ, κ a
    little, ``rate`` scales every rate; ``kw``: theta_max, lambda_bounds."""
    g = rate * (1.0 + 0.3 * s)
    return bomac.Bomac(
        A=A,
        B=B,
        M=M,
        eps=EPS,
        Am=-4.0 * np.eye(2),
        Bm=4.0 * np.eye(2),
        Q=10.0,
        W=100.0,
        Gamma_x=60.0 * g,
        Gamma_r=60.0 * g,
        Gamma_Omega=150.0 * g,
        Gamma_Lambda=150.0 * g,
        gamma=0.005 * (1.0 + s),
        kappa=0.005 * (1.0 - 0.5 * s),
        **kw,
    )


def plant():
    """The true plant: the nominal A, B with Λ = 0.4 I and Ω* ≠ 0."""
    return bomac.Plant(
        A=A, B=B, M=M, eps=EPS, Omega=[[0.5, -0.25], [0.15, 0.5]], Lambda=0.4 * np.eye(2)
    )


def command(dt, t_end=3.0):
    """Two square waves of amplitude 1 (periods 1 s and 1.5 s) on 0, dt, ..., t_end."""
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    return np.column_stack(
        [
            np.where(np.sin(2 * np.pi * t) >= 0, 1.0, -1.0),
            -np.where(np.sin(2 * np.pi * t / 1.5 + 0.3) >= 0, 1.0, -1.0),
        ]
    )


def run(dt, t_end=3.0, **kw):
    """The adversarial run at step dt (``kw`` for :func:`controller`)."""
    return bomac.simulate(plant(), controller(**kw), command(dt, t_end), dt=dt)


def max_norms(res):
    """Largest Frobenius norm over all samples of ΔK_x, ΔK_r, Ω_P, Λ̂ − I."""
    arrays = (res.dK_x, res.dK_r, res.Omega_P, res.Lambda_hat - np.eye(2))
    return np.array([np.sqrt((a**2).sum(axis=(1, 2))).max() for a in arrays])


def lambda_diagonal(res):
    """Λ̂'s diagonal entries at every sample, (samples, 2)."""
    return res.Lambda_hat[:, [0, 1], [0, 1]]
