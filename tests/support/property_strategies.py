"""Shared strategies and helpers of the property tests (hypothesis): random
valid closed loops of random sizes, how they are built and run, and the checks
of the result contract.

Random VALID closed loops of random sizes (n in 1..5, m in 1..n, q in 1..4):
   Hurwitz, invertible A = -(S Sᵀ + I/2) + small skew; full-column-rank B
   (perturbed, row-permuted, column-scaled [I; 0]); Am = -diag(d) + small
   (Gershgorin-Hurwitz); Bm random; M = -diag(positive) or a negative scalar;
   ε in [0.05, 1]; Q, W and every Γ random SPD matrices or positive scalars;
   γ, κ in [0, 0.1]; Λ̂(0) near I; true plant with a different εₜ, small Ω*
   and Λₜ near I; r of 2..60 samples; dt in [1e-4, 1e-2]; both holds; random
   x0 and record_every; every controller (Bomac, Ocm, Mrac, Fixed, and a
   random StateSpaceController with k = 0..3 states). What ``bomac.simulate``
   must do on them (:func:`check_result`) is item 1 of ``test_properties_valid``.

``BOMAC_PROPERTY_SCALE=20`` multiplies every example count (a long fuzzing run).
"""

from __future__ import annotations

import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, event
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bomac
from bomac.controllers import DESIGN_ARGUMENTS

#: BOMAC_PROPERTY_SCALE=20 runs 20x the examples (a long fuzzing run).

SCALE = float(os.environ.get("BOMAC_PROPERTY_SCALE", "1"))


def examples(n: int) -> int:
    return max(1, int(n * SCALE))


SETTINGS = dict(
    deadline=None,
    # CI draws the same examples every run (a submission is not failed by a
    # new draw); a fuzzing run (BOMAC_PROPERTY_SCALE set) draws fresh ones.
    derandomize="BOMAC_PROPERTY_SCALE" not in os.environ,
    suppress_health_check=[
        HealthCheck.too_slow,
        HealthCheck.data_too_large,
        HealthCheck.filter_too_much,
    ],
)
KINDS = ("bomac", "ocm", "mrac", "fixed", "statespace")
CONTROLLERS = {
    "bomac": bomac.Bomac,
    "ocm": bomac.Ocm,
    "mrac": bomac.Mrac,
    "fixed": bomac.Fixed,
    "statespace": bomac.StateSpaceController,
}
#: Constructor arguments each controller takes (Bomac: the design family's
#: but sign_Lambda, theta_max and lambda_bounds, which keep their defaults).
CTRL_ARGS = {
    "bomac": tuple(
        a for a in DESIGN_ARGUMENTS if a not in ("sign_Lambda", "theta_max", "lambda_bounds")
    ),
    "ocm": ("A", "B", "M", "eps", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "gamma"),
    "mrac": ("A", "B", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "Gamma_Omega", "gamma"),
    "fixed": ("A", "B", "Am", "Bm"),
    "statespace": ("A_c", "B_c", "C_c", "D_c", "Am", "Bm"),
}
PLANT_ARGS = ("A", "B", "M", "eps", "Omega", "Lambda")
SIM_ARGS = ("r", "dt", "hold", "x0", "record_every", "divergence_bound")


# ----------------------------------------------------------------- strategies
def fl(lo: float, hi: float) -> st.SearchStrategy[float]:
    return st.floats(lo, hi, allow_nan=False, allow_infinity=False)


def mat(rows: int, cols: int, lo: float = -1.0, hi: float = 1.0):
    return hnp.arrays(np.float64, (rows, cols), elements=fl(lo, hi))


@st.composite
def spd(draw, size: int, lo: float, hi: float):
    """A positive scalar (meaning scalar·I) or an exactly symmetric SPD matrix."""
    c = draw(fl(lo, hi))
    if draw(st.booleans()):
        return c
    S = draw(mat(size, size))
    G = c * (np.eye(size) + S @ S.T / size)
    return 0.5 * (G + G.T)


@st.composite
def configs(draw, max_n: int = 5, max_samples: int = 60, kinds=KINDS):
    """A valid closed loop: controller kwargs, plant kwargs, simulate kwargs."""
    n = draw(st.integers(1, max_n))
    m = draw(st.integers(1, n))
    q = draw(st.integers(1, 4))
    kind = draw(st.sampled_from(kinds))
    I = np.eye(n)
    S, K = draw(mat(n, n)), draw(mat(n, n))
    A = -(S @ S.T + 0.5 * I) + 0.3 * (K - K.T)
    E = np.zeros((n, m))
    E[:m, :m] = np.eye(m)
    B = E + (0.9 / m) * draw(mat(n, m))  # top block: sigma_min >= 0.1
    perm = draw(st.permutations(range(n)))
    B = B[list(perm)] * draw(hnp.arrays(np.float64, (m,), elements=fl(0.2, 3.0)))
    Am = -np.diag(draw(hnp.arrays(np.float64, (n,), elements=fl(0.5, 20.0)))) + draw(
        mat(n, n, -0.08, 0.08)
    )  # Gershgorin: Re(lambda) <= -0.1
    Bm = draw(mat(n, q, -3.0, 3.0))
    if draw(st.booleans()):
        M = -draw(fl(0.5, 30.0))
    else:
        M = -np.diag(draw(hnp.arrays(np.float64, (m,), elements=fl(0.5, 30.0))))
    eps = draw(fl(0.05, 1.0))
    nominal = dict(A=A, B=B, M=M, eps=eps, Am=Am, Bm=Bm)
    lam0 = None if draw(st.booleans()) else np.eye(m) + draw(mat(m, m, -0.2, 0.2))
    adaptive = dict(
        Q=draw(spd(n, 0.1, 100.0)),
        W=draw(spd(n, 0.1, 100.0)),
        Gamma_x=draw(spd(n, 0.01, 50.0)),
        Gamma_r=draw(spd(q, 0.01, 50.0)),
        Gamma_Omega=draw(spd(n, 0.01, 50.0)),
        Gamma_Lambda=draw(spd(m, 0.01, 50.0)),
        gamma=draw(fl(0.0, 0.1)),
        kappa=draw(fl(0.0, 0.1)),
        Lambda_hat0=lam0,
    )
    if kind == "statespace":
        k = draw(st.integers(0, 3))
        Sc = draw(mat(k, k))
        K_x, *_ = np.linalg.lstsq(B, Am - A, rcond=None)
        K_r, *_ = np.linalg.lstsq(B, Bm, rcond=None)
        ctrl = dict(
            A_c=-(Sc @ Sc.T + 0.5 * np.eye(k)),
            B_c=draw(mat(k, q + n)),
            C_c=draw(mat(m, k)),
            D_c=np.hstack([K_r, K_x]) + 0.1 * draw(mat(m, q + n)),
            Am=Am,
            Bm=Bm,
        )
    else:
        pool = {**nominal, **adaptive}
        ctrl = {name: pool[name] for name in CTRL_ARGS[kind]}
    plant = dict(
        A=A,
        B=B,
        M=M,
        eps=eps * draw(fl(0.5, 1.0)),
        Omega=None if draw(st.booleans()) else draw(mat(n, m, -0.3, 0.3)),
        Lambda=None if draw(st.booleans()) else np.eye(m) + draw(mat(m, m, -0.2, 0.2)),
    )
    rows = draw(st.integers(2, max_samples))
    r = draw(mat(rows, q))
    if q == 1 and draw(st.booleans()):
        r = r[:, 0]  # 1-D r is accepted when q = 1
    sim = dict(
        r=r,
        dt=draw(fl(1e-4, 1e-2)),
        hold=draw(st.sampled_from(["linear", "zero"])),
        x0=None if draw(st.booleans()) else draw(mat(1, n, -0.5, 0.5))[0],
        record_every=draw(st.sampled_from([1, 1, 1, 2, 3])),
        divergence_bound=1e6 if draw(st.integers(0, 3)) else draw(fl(1.5, 5.0)),
    )
    return dict(n=n, m=m, q=q, kind=kind, ctrl=ctrl, plant=plant, sim=sim)


# -------------------------------------------------------------------- helpers
def quiet(fn, *args, **kwargs):
    """Calls fn with warnings silenced (least-squares matching, overflow)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return fn(*args, **kwargs)


def build(cfg):
    ctrl = quiet(CONTROLLERS[cfg["kind"]], **cfg["ctrl"])
    plant = bomac.Plant(**cfg["plant"])
    return plant, ctrl


def attempt(fn):
    """("ok", value) / ("invalid", err) / ("diverged", err); anything else —
    another exception type, a PanicException — propagates and fails the test."""
    try:
        return "ok", quiet(fn)
    except bomac.InvalidInputError as err:
        return "invalid", err
    except bomac.SimulationDiverged as err:
        return "diverged", err


def pipeline(kind, ctrl_kw, plant_kw, sim_kw):
    def run():
        ctrl = CONTROLLERS[kind](**ctrl_kw)
        plant = bomac.Plant(**plant_kw)
        return bomac.simulate(plant, ctrl, **sim_kw)

    return attempt(run)


#: The result arrays of ``bomac.simulate`` and their per-sample shapes.
def spec_shapes(n, m, q):
    return dict(
        t=(),
        x=(n,),
        x_m=(n,),
        x_hat=(n,),
        e=(n,),
        e_P=(n,),
        u=(m,),
        v=(m,),
        dK_x=(m, n),
        dK_r=(m, q),
        Omega_P=(n, m),
        Lambda_hat=(m, m),
        r=(q,),
    )


def check_result(res, cfg, count):
    n, m, q = cfg["n"], cfg["m"], cfg["q"]
    sim = cfg["sim"]
    every, dt = int(sim["record_every"]), float(sim["dt"])
    assert len(res) == count
    for name, shape in spec_shapes(n, m, q).items():
        arr = getattr(res, name)
        assert isinstance(arr, np.ndarray) and arr.dtype == np.float64, name
        assert arr.shape == (count, *shape), (name, arr.shape, (count, *shape))
        assert np.all(np.isfinite(arr)), f"{name} is not finite"
    np.testing.assert_allclose(res.t, np.arange(count) * every * dt, rtol=1e-13, atol=0)
    np.testing.assert_array_equal(res.e, res.x_m - res.x)
    np.testing.assert_array_equal(res.e_P, res.x_hat - res.x)
    r2 = np.asarray(sim["r"], dtype=float).reshape(-1, q)
    np.testing.assert_array_equal(res.r, r2[::every][:count])
    x0 = np.zeros(n) if sim["x0"] is None else np.asarray(sim["x0"], dtype=float)
    np.testing.assert_array_equal(res.x[0], x0)
    np.testing.assert_array_equal(res.x_m[0], x0)
    np.testing.assert_array_equal(res.u[0], np.zeros(m))
    kind = cfg["kind"]
    if kind in ("fixed", "statespace"):
        np.testing.assert_array_equal(res.x_hat, res.x)
        assert not res.dK_x.any() and not res.dK_r.any() and not res.Omega_P.any()
        np.testing.assert_array_equal(res.Lambda_hat, np.broadcast_to(np.eye(m), (count, m, m)))
    else:
        np.testing.assert_array_equal(res.x_hat[0], x0)
        if kind in ("mrac", "ocm"):  # OCM's Λ̂ slot holds sgnΛ, I by default
            lam = np.eye(m)
        else:
            lam0 = cfg["ctrl"].get("Lambda_hat0")
            lam = np.eye(m) if lam0 is None else np.asarray(lam0, dtype=float)
            if lam.ndim == 0:
                lam = float(lam) * np.eye(m)
        if kind in ("mrac", "ocm"):  # Λ̂ fixed
            # Runs flush subnormals to zero (FTZ/DAZ): a subnormal entry of
            # Λ̂(0) is kept at sample 0 (a copy) and reads 0 after a step.
            fixed = np.broadcast_to(lam, (count, m, m)).copy()
            fixed[1:] = np.where(np.abs(lam) < np.finfo(float).tiny, 0.0, lam)
            np.testing.assert_array_equal(res.Lambda_hat, fixed)
            if kind == "ocm":  # (24) adapts Ω_Pᵀ − ΔK_x in ΔK_x
                assert not res.Omega_P.any()
        else:
            np.testing.assert_array_equal(res.Lambda_hat[0], lam)


def run_checked(cfg, plant, ctrl):
    """Runs simulate and checks every documented property of the outcome."""
    sim = cfg["sim"]
    steps = np.asarray(sim["r"]).shape[0] - 1
    every = sim["record_every"]
    outcome, value = attempt(lambda: bomac.simulate(plant, ctrl, **sim))
    event(f"simulate {cfg['kind']}: {outcome}")
    assert outcome != "invalid", f"valid configuration rejected: {value}"
    if outcome == "ok":
        check_result(value, cfg, steps // every + 1)
    else:
        err = value
        assert 1 <= err.step <= steps
        assert err.t == pytest.approx(err.step * sim["dt"], rel=1e-12)
        assert isinstance(err.result, bomac.SimulationResult)
        check_result(err.result, cfg, (err.step - 1) // every + 1)
        if every == 1:
            assert len(err.result) == err.step
    return outcome, value


def _small_case():
    A = np.array([[-1.0, 0.2], [0.0, -2.0]])
    B = np.array([[1.0, 0.0], [0.3, 1.0]])
    ctrl = bomac.Bomac(
        A=A,
        B=B,
        M=-5.0,
        eps=0.5,
        Am=-3 * np.eye(2),
        Bm=3 * np.eye(2),
        Q=1.0,
        W=2.0,
        Gamma_x=1.0,
        Gamma_r=1.0,
        Gamma_Omega=1.0,
        Gamma_Lambda=1.0,
        gamma=0.01,
        kappa=0.01,
    )
    plant = bomac.Plant(A=A, B=B, M=-5.0, eps=0.4)
    r = np.ones((6, 2))
    return plant, ctrl, r


RAW_ALLOWED = (bomac.InvalidInputError, TypeError, OverflowError)


def raw(fn, *args, diverged_ok=False, **kwargs):
    """(True, value) or (False, err) for an allowed error; fails on anything else."""
    try:
        return True, quiet(fn, *args, **kwargs)
    except (KeyboardInterrupt, SystemExit):
        raise
    except BaseException as err:  # PanicException derives from BaseException
        assert type(err).__name__ != "PanicException", f"Rust panic in {fn}: {err!r}"
        allowed = RAW_ALLOWED + ((bomac.SimulationDiverged,) if diverged_ok else ())
        assert isinstance(err, allowed), f"{fn} raised {type(err).__name__}: {err}"
        return False, err


def _entry(draw, shape):
    return tuple(draw(st.integers(0, s - 1)) for s in shape)


LAYOUTS = {
    "fortran": np.asfortranarray,
    "strided": lambda a: (
        np.repeat(np.repeat(a, 2, axis=0), 3, axis=-1)[::2, ::3]
        if a.ndim == 2
        else np.repeat(a, 2)[::2]
    ),
    "negative": lambda a: np.flip(a).copy()[::-1, ::-1] if a.ndim == 2 else a[::-1].copy()[::-1],
    "readonly": lambda a: (lambda b: (b.setflags(write=False), b)[1])(a.copy()),
    "big_endian": lambda a: a.astype(">f8"),
    "broadcast": lambda a: np.broadcast_to(a, a.shape),
    "transposed": lambda a: np.ascontiguousarray(a.T).T,
}


def relayout(draw, value, allowed=tuple(LAYOUTS)):
    if not isinstance(value, np.ndarray) or value.dtype != np.float64:
        return value
    return LAYOUTS[draw(st.sampled_from(allowed))](value)


def _one(v=1.0):
    return v * np.eye(1)
