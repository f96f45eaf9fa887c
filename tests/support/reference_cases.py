"""The closed loops that the NumPy reference and the package are compared on.

One definition serves the fixture generator (``make_rust_fixtures.py``, whose
fixtures ``cargo test`` checks), the NumPy comparison tests
(``test_against_numpy.py``) and the property tests
(``properties/test_reference_properties.py``), so all of them check the same
cases, to the same tolerance (:data:`TOL_SIM`, :func:`rel_err`).

A case is a dict: ``ctrl`` (the design-family arguments of :class:`bomac.Bomac`),
``plant`` (those of :class:`bomac.Plant`), the command ``r``, ``dt``, ``x0``
(None: zero) and a ``name``. :func:`run_reference` needs only NumPy;
:func:`package_controller` imports the package when called, so the fixture
generator runs without a built package.
"""

from __future__ import annotations

import numpy as np

from reference_numpy import ref_simulate

#: Both sides integrate the same RK4 steps in float64 with differently ordered
#: sums (the package folds Omega* into A once, keeps row-major kernels): they
#: differ by round-off amplified by the adaptive loop, measured at <= 1e-12 on
#: these cases (``pytest -s tests/test_against_numpy.py`` prints it); 1e-9
#: leaves room for that and for BLAS differences, while any change to the law
#: moves the arrays by far more.
TOL_SIM = 1e-9

#: The recorded arrays compared with the reference.
ARRAYS = ["t", "x", "u", "v", "x_m", "x_hat", "e", "e_P", "dK_x", "dK_r", "Omega_P", "Lambda_hat"]


def rel_err(a, b):
    """max|a - b| / max(1, max|b|), b the reference (0 for empty arrays)."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    assert a.shape == b.shape, (a.shape, b.shape)
    if b.size == 0:
        return 0.0
    return float(np.max(np.abs(a - b)) / max(1.0, float(np.max(np.abs(b)))))


#: The paper's turbofan model (section IV), (47).
PAPER_A = np.array([[-6.5499, 5.5686], [0.1298, -3.7204]])
PAPER_B = np.array([[0.4829, 1.9816], [0.6643, -0.01428]])


def paper_case(N=500, dt=1e-3):
    """The paper's turbofan numbers (section IV), Omega* != 0 and Lambda_t != I; N steps."""
    I2 = np.eye(2)
    A, B = PAPER_A, PAPER_B
    ctrl = dict(
        A=A,
        B=B,
        M=-20.0 * I2,
        eps=0.1,
        Am=-10.0 * I2,
        Bm=10.0 * I2,
        Q=10.0,
        W=1850.0,
        Gamma_x=100.0,
        Gamma_r=100.0,
        Gamma_Omega=np.diag([1000.0, 50.0]),
        Gamma_Lambda=np.diag([45.0, 673.0]),
        gamma=0.005,
        kappa=0.005,
        Lambda_hat0=None,
    )
    plant = dict(
        A=A,
        B=B,
        M=-20.0 * I2,
        eps=0.1,
        Omega=0.3 * np.array([[1.0, -0.5], [0.2, 0.4]]),
        Lambda=np.diag([0.8, 1.1]),
    )
    t = dt * np.arange(N + 1)
    r = np.column_stack([-0.3 * np.sin(3.0 * t), -0.15 * t + 0.05 * np.sin(5.0 * t)])
    return dict(name="paper", ctrl=ctrl, plant=plant, r=r, dt=dt, x0=None)


def hurwitz(rng, n, shift):
    """Random matrix whose symmetric part is negative definite (so Hurwitz)."""
    G = rng.normal(size=(n, n))
    S = rng.normal(size=(n, n))
    return -(shift * np.eye(n) + 0.3 * G @ G.T) + 0.5 * (S - S.T)


def spd(rng, n, scale, scalar_chance=0.0, symmetrize=False):
    """Random symmetric positive definite matrix about scale·I (made exactly
    symmetric, 0.5·(S + Sᵀ), if ``symmetrize``); with probability
    ``scalar_chance`` a positive scalar about ``scale`` instead (meaning
    scalar·I). With ``scalar_chance=0`` no draw is spent on that choice."""
    if scalar_chance and rng.random() < scalar_chance:
        return float(scale * rng.uniform(0.5, 1.5))
    G = rng.normal(size=(n, n))
    S = scale * (np.eye(n) + 0.2 * G @ G.T / n)
    return 0.5 * (S + S.T) if symmetrize else S


def random_gains(rng, n, m, q, gain, W=50.0, **kw):
    """Random SPD weights and adaptation rates (:func:`spd`, which takes ``kw``),
    drawn in this order: Q about 5·I, W about ``W``·I, Γ_x, Γ_r, Γ_Λ about
    ``gain``·I and Γ_Ω about 2·``gain``·I."""
    return dict(
        Q=spd(rng, n, 5.0, **kw),
        W=spd(rng, n, W, **kw),
        Gamma_x=spd(rng, n, gain, **kw),
        Gamma_r=spd(rng, q, gain, **kw),
        Gamma_Omega=spd(rng, n, 2 * gain, **kw),
        Gamma_Lambda=spd(rng, m, gain, **kw),
    )


def random_case(n, m, q, seed, N=200, dt=1e-3, gain=300.0):
    """A random non-square loop of n states, m inputs, q commands; N steps."""
    rng = np.random.default_rng(seed)
    A = hurwitz(rng, n, 2.0)
    B = rng.normal(size=(n, m)) + np.eye(n, m)
    M = hurwitz(rng, m, 10.0)
    eps = float(rng.uniform(0.1, 0.5))
    Am = hurwitz(rng, n, 5.0)
    Bm = rng.normal(size=(n, q))
    model = dict(A=A, B=B, M=M, eps=eps, Am=Am, Bm=Bm)
    ctrl = dict(
        **model,
        **random_gains(rng, n, m, q, gain),
        gamma=0.01,
        kappa=0.02,
        Lambda_hat0=np.eye(m) + 0.05 * rng.normal(size=(m, m)),
    )
    plant = dict(
        A=A * (1.0 + 0.05 * rng.normal(size=(n, n))),
        B=B * (1.0 + 0.05 * rng.normal(size=(n, m))),
        M=M * (1.0 + 0.05 * rng.normal()),
        eps=eps * 1.1,
        Omega=0.1 * rng.normal(size=(n, m)),
        Lambda=np.eye(m) + 0.1 * rng.normal(size=(m, m)),
    )
    t = dt * np.arange(N + 1)
    freqs = rng.uniform(1.0, 6.0, size=q)
    phases = rng.uniform(0, 2 * np.pi, size=q)
    amps = rng.uniform(0.5, 1.5, size=q)
    r = amps * np.sin(np.outer(t, freqs) + phases) + 0.3 * np.outer(t, rng.normal(size=q))
    x0 = 0.05 * rng.normal(size=n)
    return dict(
        name=f"random n={n} m={m} q={q} seed={seed}", ctrl=ctrl, plant=plant, r=r, dt=dt, x0=x0
    )


def run_reference(case, variant, hold, **ext):
    """The NumPy reference's run of ``case``; ext: theta_max, lambda_bounds, statespace, d,
    u_min, u_max, u_rate, noise_std, noise_seed."""
    c, p = case["ctrl"], case["plant"]
    return ref_simulate(
        p["A"],
        p["B"],
        p["eps"],
        p["M"],
        p["Omega"],
        p["Lambda"],
        **c,
        r=case["r"],
        dt=case["dt"],
        hold=hold,
        x0=case["x0"],
        variant=variant,
        **ext,
    )


def package_controller(c, variant, theta_max=None, statespace=None, lambda_bounds=None):
    """The package's controller for the design arguments ``c``.

    The adaptive and fixed controllers take the whole design family and ignore
    the arguments they do not use, so each gets all of ``c``.
    """
    import bomac

    if variant == "statespace":
        return bomac.StateSpaceController(*statespace, Am=c["Am"], Bm=c["Bm"])
    if variant == "fixed":
        return bomac.Fixed(**c)
    cls = dict(bomac=bomac.Bomac, ocm=bomac.Ocm, mrac=bomac.Mrac)[variant]
    return cls(**c, theta_max=theta_max, lambda_bounds=lambda_bounds)


#: The plant arguments among the extensions.
PLANT_EXT = ("u_min", "u_max", "u_rate", "noise_std", "noise_seed")


def run_package(case, variant, hold, dt=None, r=None, **ext):
    """The package's run of ``case`` (dt, r: instead of the case's); ext as
    for :func:`run_reference`."""
    import bomac

    p = case["plant"]
    plant = bomac.Plant(**p, **{k: ext[k] for k in PLANT_EXT if k in ext})
    ctrl = package_controller(
        case["ctrl"],
        variant,
        ext.get("theta_max"),
        ext.get("statespace"),
        ext.get("lambda_bounds"),
    )
    return bomac.simulate(
        plant,
        ctrl,
        case["r"] if r is None else r,
        dt=case["dt"] if dt is None else dt,
        hold=hold,
        x0=case["x0"],
        d=ext.get("d"),
    )
