"""Property tests (hypothesis) for hardened input: validation and the result contract.

What the property tests try:

1. Random VALID closed loops of random sizes (n in 1..5, m in 1..n, q in 1..4):
   Hurwitz, invertible A = -(S Sᵀ + I/2) + small skew; full-column-rank B
   (perturbed, row-permuted, column-scaled [I; 0]); Am = -diag(d) + small
   (Gershgorin-Hurwitz); Bm random; M = -diag(positive) or a negative scalar;
   ε in [0.05, 1]; Q, W and every Γ random SPD matrices or positive scalars;
   γ, κ in [0, 0.1]; Λ̂(0) near I; true plant with a different εₜ, small Ω*
   and Λₜ near I; r of 2..60 samples; dt in [1e-4, 1e-2]; both holds; random
   x0 and record_every; every controller (Bomac, Ocm, Mrac, Fixed, and a
   random StateSpaceController with k = 0..3 states). ``bomac.simulate``
   never crashes and either returns finite arrays of the documented shapes (time
   first, t = k·record_every·dt, e = x_m − x, e_P = x̂ − x, the fixed
   parameters of non-adaptive/OCM/MRAC laws unchanged) or raises
   ``SimulationDiverged`` with t = step·dt and a finite partial result of the
   right length.
2. On the same configurations: ``ClosedLoop.step`` N times reproduces
   ``simulate(hold="zero")`` bit for bit (and diverges at the same step), and
   ``reset()`` replays it; ``RealTimeController.step`` returns finite (m,)
   commands (its first v equals the recorded v₀, also after ``reset()``) or
   raises ``SimulationDiverged``; ``bomac.sweep`` with two cases (one possibly
   forced to blow up) never raises for divergence, flags it per case, agrees
   with ``simulate`` on case 0, and has NaN indices exactly where it diverged.
   When the build has them: random actuator position/rate limits, sensor noise
   and input disturbances — finite or diverged, u always within its limits.
3. Random INVALID inputs, one argument of Plant / controller / simulate
   corrupted at a time: wrong shapes, empty arrays, NaN/±inf in a random
   entry, non-Hurwitz Am/M, indefinite or non-symmetric Q/W/Γ, singular A or
   rank-deficient B of the design model, negative or zero ε/dt/bound, negative
   γ/κ, bad record_every/hold, strings, None, object arrays, complex arrays,
   3-D arrays, bools, huge values (1e300) and numpy scalar types. Every case
   is rejected with ``InvalidInputError`` (message starting with the
   argument's name) when it must be, and otherwise is either accepted (with a
   correct result) or rejected with ``InvalidInputError`` (or the run
   diverges); no other exception type, never a panic. The same for the
   arguments of ``ClosedLoop.step``/``RealTimeController.step`` (x, r) and
   their constructors, and of ``bomac.sweep`` (workers, chunk_size, cases,
   grid, error, scale, output_names, ...).
4. Integer inputs and nested lists are accepted and give results identical to
   the float64 arrays; Fortran-order, non-contiguous, negative-stride,
   read-only, broadcast and big-endian arrays give identical results.
5. The raw ``bomac._core`` functions (PlantCore, LawCore.adaptive/state_space,
   simulate, ClosedLoopCore, RealTimeCore, sweep) called directly, bypassing
   the Python validation, with one fault at a time or none: inconsistent
   matrix sizes, zero-size dimensions (n, m, q, k = 0), NaN/inf entries,
   wrong dtypes/ndims/types, NaN/negative/zero dt and bounds, record_every =
   0 / negative / 2**64, bad hold/error/kind strings, workers = 0 / negative /
   2**64, mismatched (plant, law) pairs and sweeps mixing loop sizes, bad
   step()/reset() vectors, bad limits/noise/disturbance: only
   ``InvalidInputError`` (or pyo3's TypeError/OverflowError from argument
   conversion; ``SimulationDiverged`` from step) — never a
   ``pyo3_runtime.PanicException``, never a crash; every call with a fault
   is rejected (a draw that is in fact valid, such as ``None`` for an
   optional argument or an ``r`` of another valid length, is not a fault);
   fault-free raw calls succeed and return consistently shaped arrays; any memory layout gives
   identical results in Rust too, and the same as the Python wrappers.
6. Regression tests for the nine validation bugs these properties found (all
   fixed): the ``test_regression_*`` functions at the end.

``BOMAC_PROPERTY_SCALE=20`` multiplies every example count (a long fuzzing run);
the default keeps this file under ~25 s.
"""

from __future__ import annotations

import math
import os
import warnings
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bomac
from bomac import _core

#: BOMAC_PROPERTY_SCALE=20 runs 20x the examples (a long fuzzing run).
SCALE = float(os.environ.get("BOMAC_PROPERTY_SCALE", "1"))


def examples(n: int) -> int:
    return max(1, int(n * SCALE))


SETTINGS = dict(
    deadline=None,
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
#: Constructor arguments each controller takes.
CTRL_ARGS = {
    "bomac": (
        "A",
        "B",
        "M",
        "eps",
        "Am",
        "Bm",
        "Q",
        "W",
        "Gamma_x",
        "Gamma_r",
        "Gamma_Omega",
        "Gamma_Lambda",
        "gamma",
        "kappa",
        "Lambda_hat0",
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


# ====================================================== 1. valid configurations
@settings(max_examples=examples(120), **SETTINGS)
@given(cfg=configs())
def test_simulate_random_valid_configurations(cfg):
    plant, ctrl = build(cfg)
    assert ctrl.sizes == (cfg["n"], cfg["m"], cfg["q"])
    run_checked(cfg, plant, ctrl)


@settings(max_examples=examples(80), **SETTINGS)
@given(cfg=configs(max_samples=30), data=st.data())
def test_closed_loop_and_realtime_step_random_valid_configurations(cfg, data):
    n, m, q = cfg["n"], cfg["m"], cfg["q"]
    plant, ctrl = build(cfg)
    sim = {**cfg["sim"], "hold": "zero", "record_every": 1}
    cfg = {**cfg, "sim": sim}
    outcome, ref = run_checked(cfg, plant, ctrl)
    res = ref if outcome == "ok" else ref.result
    r = np.asarray(sim["r"], dtype=float).reshape(-1, q)
    steps = r.shape[0] - 1
    dt, x0 = sim["dt"], sim["x0"]

    # ClosedLoop: N steps reproduce simulate(hold="zero") exactly.
    bound = sim["divergence_bound"]
    loop = bomac.ClosedLoop(plant, ctrl, dt=dt, x0=x0, divergence_bound=bound)
    done = 0
    for k in range(steps):
        try:
            x = loop.step(r[k])
        except bomac.SimulationDiverged:
            assert outcome == "diverged" and ref.step == k + 1, "diverged at a different step"
            break
        assert outcome == "ok" or k + 1 < ref.step, "ClosedLoop did not diverge with simulate"
        assert x.shape == (n,) and x.dtype == np.float64
        np.testing.assert_array_equal(x, res.x[k + 1])
        done = k + 1
    else:
        assert outcome == "ok"
        assert loop.t == pytest.approx(steps * dt, rel=1e-12)
        np.testing.assert_array_equal(loop.x, res.x[-1])
        np.testing.assert_array_equal(loop.u, res.u[-1])
        np.testing.assert_array_equal(loop.x_m, res.x_m[-1])
        ad = loop.adaptive
        if cfg["kind"] in ("fixed", "statespace"):
            assert ad is None
        else:
            np.testing.assert_array_equal(ad["x_hat"], res.x_hat[-1])
            for name in ("dK_x", "dK_r", "Omega_P", "Lambda_hat"):
                np.testing.assert_array_equal(ad[name], getattr(res, name)[-1])
    assert done <= steps
    loop.reset()  # back to t = 0 and x0
    assert loop.t == 0.0
    if steps and (outcome == "ok" or ref.step > 1):
        np.testing.assert_array_equal(loop.step(r[0]), res.x[1])

    # RealTimeController fed the recorded (or random) measurements.
    rt = bomac.RealTimeController(ctrl, dt=dt, x0=x0, divergence_bound=bound)
    xs = data.draw(mat(steps, n, -1.0, 1.0))
    xs[: len(res)] = res.x[: min(len(res), steps)]
    for k in range(steps):
        try:
            v = rt.step(xs[k], r[k])
        except bomac.SimulationDiverged:
            break
        assert v.shape == (m,) and np.all(np.isfinite(v))
        if k == 0:
            np.testing.assert_array_equal(v, res.v[0])
        assert rt.t == pytest.approx((k + 1) * dt, rel=1e-12)
        assert rt.x_m.shape == (n,) and np.all(np.isfinite(rt.x_m))
        if k == 0:
            rt.reset()  # the same first step again
            assert rt.t == 0.0
            np.testing.assert_array_equal(rt.step(xs[0], r[0]), v)
        ad = rt.adaptive
        if cfg["kind"] in ("fixed", "statespace"):
            assert ad is None
        else:
            shapes = dict(x_hat=(n,), dK_x=(m, n), dK_r=(m, q), Omega_P=(n, m), Lambda_hat=(m, m))
            for name, shape in shapes.items():
                assert ad[name].shape == shape and np.all(np.isfinite(ad[name]))


@settings(max_examples=examples(60), **SETTINGS)
@given(cfg=configs(max_samples=40), data=st.data())
def test_sweep_two_cases_flags_divergence(cfg, data):
    n, q = cfg["n"], cfg["q"]
    plant, ctrl = build(cfg)
    sim = cfg["sim"]
    forced = data.draw(st.booleans())
    x0 = sim["x0"]
    if forced:
        x0 = 0.1 * np.ones(n)
        # |1 + z + z²/2 + z³/6 + z⁴/24| at z = 200: ~7e7 per step; 0.1·7e7 > 1e6.
        second = {"plant.A": (200.0 / sim["dt"]) * np.eye(n)}
    else:
        second = {"plant.eps": plant.eps * data.draw(fl(0.5, 1.0))}
    error = data.draw(st.sampled_from(["reference", "command"] if q == n else ["reference"]))
    outcome, res = attempt(
        lambda: bomac.sweep(
            plant,
            ctrl,
            sim["r"],
            sim["dt"],
            cases=[{"plant.eps": plant.eps}, second],
            workers=2,
            progress=False,
            hold=sim["hold"],
            x0=x0,
            error=error,
        )
    )
    assert outcome == "ok", f"sweep raised {res!r}"
    event(f"sweep diverged: {res.diverged.tolist()}")
    assert len(res) == 2
    assert res.diverged.dtype == np.bool_ and res.diverged.shape == (2,)
    assert res.diverged_t.shape == (2,)
    for name in ("MAE", "RMSE", "ITAE", "max_abs_error"):
        arr = res.metrics[name]
        assert arr.shape == (2, n)
        assert np.all(np.isfinite(arr[~res.diverged]))
        assert np.all(np.isnan(arr[res.diverged]))
    assert np.all(np.isfinite(res.diverged_t[res.diverged]))
    assert np.all(np.isnan(res.diverged_t[~res.diverged]))
    if forced:
        assert res.diverged[1]
    # Case 0 is the base loop: same divergence as simulate.
    ref_outcome, ref = attempt(
        lambda: bomac.simulate(plant, ctrl, sim["r"], dt=sim["dt"], hold=sim["hold"], x0=x0)
    )
    assert ref_outcome != "invalid"
    assert bool(res.diverged[0]) == (ref_outcome == "diverged")
    if ref_outcome == "diverged":
        assert res.diverged_t[0] == ref.t


# ========================================================= 3. invalid inputs
def _entry(draw, shape):
    return tuple(draw(st.integers(0, s - 1)) for s in shape)


def _as_array(value, shape):
    """The argument as a float array of its full shape (scalar·I expanded)."""
    if value is None:
        return np.zeros(shape)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 and len(shape) == 2:
        arr = float(arr) * np.eye(shape[0])
    return arr.copy()


def _valid_shape(name, shape, correct):
    """Whether an array of ``shape`` is acceptable where ``correct`` is expected."""
    if name == "r":  # any number of samples >= 2; 1-D when q = 1
        q = correct[1]
        return (len(shape) == 2 and shape[1] == q and shape[0] >= 2) or (
            q == 1 and len(shape) == 1 and shape[0] >= 2
        )
    return shape == correct


def _wrong_shape(draw, name, correct):
    """A shape that is not acceptable for argument ``name`` (and not a scalar)."""

    def ok(s):
        return not _valid_shape(name, s, correct)

    shape = draw(
        st.one_of(
            st.tuples(st.integers(0, 6)),
            st.tuples(st.integers(0, 6), st.integers(0, 6)),
            st.tuples(st.integers(1, 2), st.integers(0, 4), st.integers(0, 4)),
        ).filter(ok)
    )
    return shape


SPD_ARGS = {"Q", "W", "Gamma_x", "Gamma_r", "Gamma_Omega", "Gamma_Lambda"}
SCALAR_OK = SPD_ARGS | {"M", "Lambda", "Lambda_hat0"}  # a scalar means scalar·I
OPTIONAL = {"Omega", "Lambda", "Lambda_hat0", "x0"}
POSITIVE = {"eps", "dt", "divergence_bound"}
NONNEG = {"gamma", "kappa"}


def _shape_of(cfg, target, name):
    n, m, q = cfg["n"], cfg["m"], cfg["q"]
    k = np.asarray(cfg["ctrl"].get("A_c", np.zeros((0, 0)))).shape[0]
    rows = np.asarray(cfg["sim"]["r"]).shape[0]
    return {
        "A": (n, n),
        "B": (n, m),
        "M": (m, m),
        "Am": (n, n),
        "Bm": (n, q),
        "Q": (n, n),
        "W": (n, n),
        "Gamma_x": (n, n),
        "Gamma_r": (q, q),
        "Gamma_Omega": (n, n),
        "Gamma_Lambda": (m, m),
        "Omega": (n, m),
        "Lambda": (m, m),
        "Lambda_hat0": (m, m),
        "A_c": (k, k),
        "B_c": (k, q + n),
        "C_c": (m, k),
        "D_c": (m, q + n),
        "r": (rows, q),
        "x0": (n,),
    }.get(name)


@st.composite
def corruption(draw, cfg, target, name, value):
    """(new value, must_reject, label) for one argument."""
    shape = _shape_of(cfg, target, name)
    if name == "hold":
        bad = draw(st.sampled_from(["cubic", "", "LINEAR", None, 1, True, b"zero", ["linear"]]))
        return bad, True, f"hold={bad!r}"
    if name == "record_every":
        bad = draw(
            st.sampled_from(
                [0, -1, -5, 1.0, 2.5, "2", None, True, False, np.float64(1.0), [1], np.array([2])]
            )
        )
        return bad, True, f"record_every={bad!r}"
    if shape is None:  # eps, dt, bound, gamma, kappa
        kinds = [
            "nan",
            "neg",
            "string",
            "none",
            "bool",
            "complex",
            "list",
            "array1",
            "object",
            "huge",
            "numpy_scalar",
        ]
        if name in POSITIVE:
            kinds.append("zero")
        how = draw(st.sampled_from(kinds))
        x = float(value)
        if how == "nan":
            return draw(st.sampled_from([math.nan, math.inf, -math.inf])), True, how
        if how == "neg":
            return -draw(fl(1e-12, 1e6)), True, how
        if how == "zero":
            return draw(st.sampled_from([0.0, -0.0, 0])), True, how
        if how == "string":
            return draw(st.sampled_from(["0.1", "abc", ""])), True, how
        if how == "none":
            return None, True, how
        if how == "bool":
            return draw(st.booleans()), True, how
        if how == "complex":
            return complex(x, draw(fl(0.1, 1.0))), True, how
        if how == "list":
            return [x], True, how
        if how == "array1":
            return np.array([x]), True, how
        if how == "object":
            return np.array(x, dtype=object), True, how
        if how == "huge":
            return draw(st.sampled_from([1e300, 1e200, 1.7e308])), False, how
        # numpy scalar types / 0-d arrays / Fractions are just numbers.
        return (
            draw(
                st.sampled_from(
                    [
                        np.float32(x),
                        np.float64(x),
                        np.array(x),
                        Fraction(x).limit_denominator(10**6),
                    ]
                )
            ),
            False,
            how,
        )

    # Array-valued arguments.
    kinds = [
        "nan",
        "shape",
        "empty",
        "string",
        "none",
        "object",
        "object_none",
        "complex",
        "3d",
        "bool",
        "bool_array",
        "huge",
    ]
    if (target, name) in {("ctrl", "Am"), ("ctrl", "M"), ("plant", "M")}:
        kinds.append("nonhurwitz")
    if name in SPD_ARGS:
        kinds.append("indefinite")
        if shape[0] >= 2:
            kinds.append("nonsymmetric")
    if (target, name) in {("ctrl", "A"), ("ctrl", "B")}:
        kinds.append("singular")
    if (target, name) in {("plant", "A"), ("plant", "B")}:
        kinds.append("plant_singular")  # the true plant may be singular
    how = draw(st.sampled_from(kinds))
    full = _as_array(value, shape)
    if name == "r" and full.ndim == 1:
        full = full[:, None]
    if how == "nan":
        if full.size == 0:  # k = 0 blocks: a 1x1 NaN instead
            full = np.ones((1,) * max(full.ndim, 1))
        full[_entry(draw, full.shape)] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        return full, True, how
    if how in ("shape", "empty"):
        if how == "shape":
            new = _wrong_shape(draw, name, shape)
        else:
            new = draw(st.sampled_from([(0,), (0, 0), (0, max(shape[-1], 1)), (1, 0)]))
            assume(not _valid_shape(name, new, shape))
        bad = draw(hnp.arrays(np.float64, new, elements=fl(-2.0, 2.0)))
        if how == "empty" and draw(st.booleans()):
            bad = bad.tolist()  # [] / [[]]
        return bad, True, f"{how} {new}"
    if how == "string":
        return draw(st.sampled_from(["abc", "1.0", "", ["1", "2"], [["a"]]])), True, how
    if how == "none":
        return None, name not in OPTIONAL, how
    if how == "object":
        return full.astype(object), True, how
    if how == "object_none":
        lst = full.astype(object)
        if lst.size == 0:
            return [None], True, how
        lst[_entry(draw, lst.shape)] = None
        return lst.tolist(), True, how
    if how == "complex":
        z = full.astype(complex)
        if z.size == 0:
            return np.array([1j]), True, how
        z[_entry(draw, z.shape)] += 1j * draw(fl(0.1, 2.0))
        return z, True, how
    if how == "3d":
        return full[None, ...], True, how
    if how == "bool":
        return draw(st.booleans()), True, how
    if how == "bool_array":
        return full != 0, False, how
    if how == "huge":
        if draw(st.booleans()) and full.size:
            full[_entry(draw, full.shape)] = draw(st.sampled_from([1e300, -1e300, 1e200]))
        else:
            full = full * draw(st.sampled_from([1e300, 1e150, -1e300]))
        return full, False, how
    if how == "nonhurwitz":
        worst = float(np.max(np.linalg.eigvals(full).real))
        return full + (draw(fl(0.0, 5.0)) - worst) * np.eye(shape[0]), True, how
    if how == "indefinite":
        lo = float(np.min(np.linalg.eigvalsh(full)))
        s = draw(fl(0.01, 10.0)) * max(1.0, abs(lo))
        if draw(st.booleans()) and np.ndim(value) == 0:
            return -draw(st.sampled_from([0.0, 1.0, 1e-3])) * abs(float(value)), True, how
        return full - (lo + s) * np.eye(shape[0]), True, how
    if how == "nonsymmetric":
        i, j = draw(st.permutations(range(shape[0])))[:2]
        full[i, j] += draw(fl(0.01, 1.0)) * max(1.0, float(np.max(np.abs(full))))
        return full, True, how
    if how in ("singular", "plant_singular"):
        if name == "A" or full.shape[1] == 1:
            full[:, _entry(draw, (full.shape[1],))[0]] = 0.0
        else:
            i, j = draw(st.permutations(range(full.shape[1])))[:2]
            full[:, i] = full[:, j]
        return full, how == "singular", how
    raise AssertionError(how)


NAMED_BY_MESSAGE = {
    "nan",
    "string",
    "none",
    "object",
    "object_none",
    "complex",
    "3d",
    "bool",
    "neg",
    "zero",
    "list",
    "array1",
    "nonhurwitz",
    "indefinite",
    "nonsymmetric",
    "singular",
}


@settings(max_examples=examples(150), **SETTINGS)
@given(cfg=configs(max_n=3, max_samples=8), data=st.data())
def test_invalid_inputs_rejected_with_invalid_input_error(cfg, data):
    kind = cfg["kind"]
    targets = (
        [("ctrl", a) for a in CTRL_ARGS[kind]]
        + [("plant", a) for a in PLANT_ARGS]
        + [("sim", a) for a in SIM_ARGS]
    )
    target, name = data.draw(st.sampled_from(targets))
    kw = {"ctrl": dict(cfg["ctrl"]), "plant": dict(cfg["plant"]), "sim": dict(cfg["sim"])}
    bad, must_reject, label = data.draw(corruption(cfg, target, name, kw[target].get(name)))
    kw[target][name] = bad
    outcome, value = pipeline(kind, kw["ctrl"], kw["plant"], kw["sim"])
    event(f"{'must' if must_reject else 'may'} reject: {outcome}")
    if must_reject:
        assert outcome == "invalid", (
            f"{target}.{name} ({label}) = {bad!r} was not rejected: {outcome} {value!r}"
        )
        assert isinstance(value, ValueError)
        if label in NAMED_BY_MESSAGE:  # the message starts with the argument's name
            assert str(value).startswith(f"{name}:"), (label, name, str(value))
    elif outcome == "ok" and label != "huge":
        steps = np.asarray(kw["sim"]["r"]).shape[0] - 1
        check_result(value, {**cfg, **kw}, steps // kw["sim"]["record_every"] + 1)


STEP_BAD = [
    # (label, bad value from the correct vector, must be rejected)
    ("short", lambda v: v[:-1], True),
    ("long", lambda v: np.append(v, 0.0), True),
    ("nan", lambda v: np.where(np.arange(v.size) == 0, np.nan, v), True),
    ("inf", lambda v: np.where(np.arange(v.size) == v.size - 1, -np.inf, v), True),
    ("string", lambda v: "abc", True),
    ("list_of_str", lambda v: [str(x) for x in v], True),
    ("none", lambda v: None, True),
    ("dict", lambda v: {0: 1.0}, True),
    ("2d", lambda v: v[None, :], True),
    ("nested_list", lambda v: [[x] for x in v], True),
    ("3d", lambda v: v[None, None, :], True),
    ("object_none", lambda v: [None] * v.size, True),
    ("int_list", lambda v: [int(round(x)) for x in v], False),
    ("tuple", lambda v: tuple(v), False),
    ("float32", lambda v: v.astype(np.float32), False),
    ("object_floats", lambda v: v.astype(object), False),
    ("bool_list", lambda v: [bool(x) for x in v], False),
    ("strided", lambda v: np.repeat(v, 2)[::2], False),
    ("reversed", lambda v: v[::-1].copy()[::-1], False),
    ("big_endian", lambda v: v.astype(">f8"), False),
    ("huge", lambda v: v * 1e300, False),
]


@pytest.mark.parametrize("which", ["loop_r", "rt_x", "rt_r"])
@pytest.mark.parametrize("label, make, must_reject", STEP_BAD, ids=[b[0] for b in STEP_BAD])
@settings(max_examples=examples(4), **SETTINGS)
@given(cfg=configs(max_n=3, max_samples=5), data=st.data())
def test_invalid_step_arguments(which, label, make, must_reject, cfg, data):
    n, q = cfg["n"], cfg["q"]
    plant, ctrl = build(cfg)
    dt = cfg["sim"]["dt"]
    x = data.draw(mat(1, n))[0]
    r = data.draw(mat(1, q))[0]
    good = {"loop_r": r, "rt_x": x, "rt_r": r}[which]
    bad = make(good.copy())

    def call(arg):
        if which == "loop_r":
            return bomac.ClosedLoop(plant, ctrl, dt=dt).step(arg)
        rt = bomac.RealTimeController(ctrl, dt=dt)
        return rt.step(arg, r) if which == "rt_x" else rt.step(x, arg)

    outcome, value = attempt(lambda: call(bad))
    if must_reject:
        assert outcome == "invalid", f"{which}={bad!r} ({label}) accepted: {value!r}"
    elif outcome == "ok" and label in (
        "int_list",
        "tuple",
        "strided",
        "reversed",
        "big_endian",
        "object_floats",
    ):
        ref = np.asarray(bad, dtype=float)
        ref_out, ref_val = attempt(lambda: call(ref))
        assert ref_out == "ok"
        np.testing.assert_array_equal(value, ref_val)


@settings(max_examples=examples(60), **SETTINGS)
@given(cfg=configs(max_n=3, max_samples=5), data=st.data())
def test_invalid_constructor_arguments_of_step_objects(cfg, data):
    plant, ctrl = build(cfg)
    n = cfg["n"]
    name = data.draw(st.sampled_from(["dt", "divergence_bound", "x0", "plant", "controller"]))
    kw = dict(dt=cfg["sim"]["dt"], x0=None, divergence_bound=1e6)
    if name in ("dt", "divergence_bound"):
        bad, must, _ = data.draw(corruption(cfg, "sim", name, kw[name]))
    elif name == "x0":
        bad, must, _ = data.draw(corruption(cfg, "sim", "x0", np.zeros(n)))
    else:
        bad = data.draw(st.sampled_from([None, "plant", 1.0, object(), ctrl, plant]))
        must = bad is not {"plant": plant, "controller": ctrl}[name]
    for which in ("loop", "rt"):
        if which == "rt" and name == "plant":
            continue
        args = dict(plant=plant, controller=ctrl, **kw)
        args[name] = bad
        if which == "loop":
            outcome, value = attempt(lambda: bomac.ClosedLoop(**args))
        else:
            args.pop("plant")
            outcome, value = attempt(lambda: bomac.RealTimeController(**args))
        if must:
            assert outcome == "invalid", f"{which} {name}={bad!r}: {outcome} {value!r}"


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


SWEEP_BAD = [
    dict(workers=0),
    dict(workers=-1),
    dict(workers=1.5),
    dict(workers="2"),
    dict(workers=True),
    dict(chunk_size=0),
    dict(chunk_size=-3),
    dict(chunk_size=2.0),
    dict(cases=[]),
    dict(cases=[1]),
    dict(cases=[{"foo": 1}]),
    dict(cases=[{"controller.nope": 1}]),
    dict(cases=[{"plant.eps": -1.0}]),
    dict(cases=[{"plant.eps": float("nan")}]),
    dict(cases=[{"controller.gamma": -0.1}]),
    dict(cases=[{"plant.A": np.eye(3)}]),
    dict(cases=[{"controller.Q": "abc"}]),
    dict(cases=[{"plant.Omega": np.full((2, 2), np.nan)}]),
    dict(cases=None, grid={}),
    dict(cases=None, grid={"plant.eps": []}),
    dict(cases=None, grid={"plant.eps": "ab"}),
    dict(cases=None, grid={"eps": [0.1]}),
    dict(cases=None, grid=[("plant.eps", [0.1])]),
    dict(grid={"plant.eps": [0.1]}),
    dict(cases=None),
    dict(error="bad"),
    dict(error=None),
    dict(hold="cubic"),
    dict(dt=0.0),
    dict(dt=-1e-3),
    dict(dt=float("nan")),
    dict(dt="1e-3"),
    dict(scale=np.ones(3)),
    dict(scale=[1.0, np.nan]),
    dict(scale="ab"),
    dict(output_names=["a"]),
    dict(x0=np.ones(3)),
    dict(x0=[np.inf, 0]),
    dict(r=np.ones((1, 2))),
    dict(r=np.ones((5, 3))),
    dict(r=np.full((5, 2), np.nan)),
    dict(r="abc"),
    dict(divergence_bound=0.0),
    dict(divergence_bound=np.inf),
    dict(plant="plant"),
    dict(controller=None),
]


@pytest.mark.parametrize(
    "bad",
    [*SWEEP_BAD, dict(cases=5), dict(output_names=5)],
    ids=lambda d: ",".join(f"{k}" for k in d),
)
def test_invalid_sweep_arguments(bad):
    plant, ctrl, r = _small_case()
    kw = dict(
        plant=plant,
        controller=ctrl,
        r=r,
        dt=1e-3,
        cases=[{"plant.eps": 0.3}],
        workers=1,
        progress=False,
    )
    kw.update(bad)
    outcome, value = attempt(lambda: bomac.sweep(**kw))
    assert outcome == "invalid", f"{bad} not rejected: {outcome} {value!r}"


# ============================================= 4. ints, lists, memory layouts
@st.composite
def int_configs(draw):
    """A valid loop written with Python ints and nested lists."""
    n = draw(st.integers(1, 4))
    m = draw(st.integers(1, n))
    q = draw(st.integers(1, 3))
    kind = draw(st.sampled_from(KINDS))

    def lower(size, diag, off):
        out = [[0] * size for _ in range(size)]
        for i in range(size):
            out[i][i] = draw(st.integers(*diag))
            for j in range(i):
                out[i][j] = draw(st.integers(*off))
        return out

    def ints(rows, cols, lo, hi):
        return [[draw(st.integers(lo, hi)) for _ in range(cols)] for _ in range(rows)]

    def spd_int(size):
        c = draw(st.integers(1, 20))
        if draw(st.booleans()):
            return c
        return [[c * ((size if i == j else 0) + 1) for j in range(size)] for i in range(size)]

    A = lower(n, (-5, -1), (-2, 2))
    B = ints(n, m, -2, 2)
    for i in range(m):
        for j in range(m):
            B[i][j] = draw(st.sampled_from([-1, 1])) if i == j else (B[i][j] if j < i else 0)
    Am = lower(n, (-10, -1), (-1, 1))
    Bm = ints(n, q, -3, 3)
    M = (
        -draw(st.integers(1, 5))
        if draw(st.booleans())
        else [[-draw(st.integers(1, 5)) if i == j else 0 for j in range(m)] for i in range(m)]
    )
    pool = dict(
        A=A,
        B=B,
        M=M,
        eps=1,
        Am=Am,
        Bm=Bm,
        Q=spd_int(n),
        W=spd_int(n),
        Gamma_x=spd_int(n),
        Gamma_r=spd_int(q),
        Gamma_Omega=spd_int(n),
        Gamma_Lambda=spd_int(m),
        gamma=draw(st.sampled_from([0, 1])),
        kappa=draw(st.sampled_from([0, 1])),
        Lambda_hat0=draw(st.sampled_from([None, 1, "eye"])),
    )
    if pool["Lambda_hat0"] == "eye":
        pool["Lambda_hat0"] = [[int(i == j) for j in range(m)] for i in range(m)]
    if kind == "statespace":
        k = draw(st.integers(0, 2))
        ctrl = dict(
            A_c=lower(k, (-3, -1), (-1, 1)) if k else np.zeros((0, 0), dtype=int),
            B_c=ints(k, q + n, -1, 1) if k else np.zeros((0, q + n), dtype=int),
            C_c=ints(m, k, -1, 1) if k else np.zeros((m, 0), dtype=int),
            D_c=ints(m, q + n, -1, 1),
            Am=Am,
            Bm=Bm,
        )
    else:
        ctrl = {a: pool[a] for a in CTRL_ARGS[kind]}
    plant = dict(
        A=A,
        B=B,
        M=M,
        eps=1,
        Omega=draw(st.sampled_from([None, "zeros"])),
        Lambda=draw(st.sampled_from([None, 1, 2])),
    )
    if plant["Omega"] == "zeros":
        plant["Omega"] = [[0] * m for _ in range(n)]
    rows = draw(st.integers(2, 30))
    sim = dict(
        r=ints(rows, q, -2, 2),
        dt=draw(st.sampled_from([1e-3, 2e-3, 5e-3])),
        hold=draw(st.sampled_from(["linear", "zero"])),
        x0=draw(st.sampled_from([None, [1] * n, [0] * n])),
        record_every=1,
    )
    return dict(n=n, m=m, q=q, kind=kind, ctrl=ctrl, plant=plant, sim=sim)


def to_float(v):
    if v is None or isinstance(v, str):
        return v
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        return float(v)
    return np.asarray(v, dtype=np.float64)


def same_outcome(a, b):
    (oa, va), (ob, vb) = a, b
    assert oa == ob, (a, b)
    if oa == "invalid":
        assert str(va) == str(vb)
        return
    if oa == "diverged":
        assert (va.step, va.t) == (vb.step, vb.t)
        va, vb = va.result, vb.result
    for name in spec_shapes(1, 1, 1):
        np.testing.assert_array_equal(getattr(va, name), getattr(vb, name), err_msg=name)


@settings(max_examples=examples(60), **SETTINGS)
@given(cfg=int_configs())
def test_int_and_nested_list_inputs_equal_float_inputs(cfg):
    kind = cfg["kind"]
    as_int = pipeline(kind, cfg["ctrl"], cfg["plant"], cfg["sim"])
    assert as_int[0] != "invalid", f"int/list inputs rejected: {as_int[1]}"
    fl_kw = {
        part: {k: to_float(v) for k, v in cfg[part].items()} for part in ("ctrl", "plant", "sim")
    }
    fl_kw["sim"]["record_every"] = 1
    same_outcome(as_int, pipeline(kind, fl_kw["ctrl"], fl_kw["plant"], fl_kw["sim"]))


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


@settings(max_examples=examples(60), **SETTINGS)
@given(cfg=configs(max_n=4, max_samples=20), data=st.data())
def test_memory_layouts_give_identical_results(cfg, data):
    kind = cfg["kind"]
    ref = pipeline(kind, cfg["ctrl"], cfg["plant"], cfg["sim"])
    kw = {
        part: {k: relayout(data.draw, v) for k, v in cfg[part].items()}
        for part in ("ctrl", "plant", "sim")
    }
    same_outcome(ref, pipeline(kind, kw["ctrl"], kw["plant"], kw["sim"]))


# ------------------------- actuator limits, sensor noise, input disturbance
@settings(max_examples=examples(60), **SETTINGS)
@given(cfg=configs(max_n=4, max_samples=30), data=st.data())
def test_limits_noise_and_disturbance_random_valid_configurations(cfg, data):
    n, m, q = cfg["n"], cfg["m"], cfg["q"]
    d = data.draw

    def per_channel(size, lo, hi, none_value):
        how = d(st.sampled_from(["none", "scalar", "vector", "inf"]))
        if how == "none":
            return None, np.full(size, none_value)
        if how == "inf":
            return none_value, np.full(size, none_value)
        if how == "scalar":
            v = d(fl(lo, hi))
            return v, np.full(size, v)
        v = d(hnp.arrays(np.float64, (size,), elements=fl(lo, hi)))
        return v, v

    u_min, lo = per_channel(m, -2.0, -0.01, -np.inf)
    u_max, hi = per_channel(m, 0.01, 2.0, np.inf)
    u_rate, _ = per_channel(m, 0.1, 100.0, np.inf)
    noise, _ = per_channel(n, 0.0, 0.1, 0.0)
    extra = dict(
        u_min=u_min,
        u_max=u_max,
        u_rate=u_rate,
        noise_std=noise,
        noise_seed=d(st.integers(0, 2**64 - 1)),
    )
    plant = bomac.Plant(**cfg["plant"], **extra)
    ctrl = quiet(CONTROLLERS[cfg["kind"]], **cfg["ctrl"])
    rows = np.asarray(cfg["sim"]["r"]).shape[0]
    dist = None if d(st.booleans()) else d(mat(rows, m, -0.5, 0.5))
    sim = dict(cfg["sim"])
    steps, every = rows - 1, sim["record_every"]
    outcome, value = attempt(lambda: bomac.simulate(plant, ctrl, **sim, d=dist))
    assert outcome != "invalid", f"valid configuration rejected: {value}"
    res = value if outcome == "ok" else value.result
    count = steps // every + 1 if outcome == "ok" else (value.step - 1) // every + 1
    check_result(res, cfg, count)
    assert np.all(res.u >= lo) and np.all(res.u <= hi), "u left its position limits"
    for flag in ("u_at_limit", "u_rate_limited"):
        arr = getattr(res, flag)
        assert arr.shape == (count, m) and arr.dtype == np.bool_
    if not (np.isfinite(lo).any() or np.isfinite(hi).any()):
        assert not res.u_at_limit.any()

    # The step objects and a sweep over a limited, noisy plant.
    loop = bomac.ClosedLoop(plant, ctrl, dt=sim["dt"], x0=sim["x0"])
    r = np.asarray(sim["r"], dtype=float).reshape(-1, q)
    for k in range(steps):
        try:
            x = loop.step(r[k])
        except bomac.SimulationDiverged:
            break
        assert x.shape == (n,) and np.all(np.isfinite(x))
        assert np.all(loop.u >= lo) and np.all(loop.u <= hi)
    outcome, res = attempt(
        lambda: bomac.sweep(
            plant,
            ctrl,
            sim["r"],
            sim["dt"],
            cases=[{}, {"plant.u_rate": 1.0}],
            workers=2,
            progress=False,
            hold=sim["hold"],
            x0=sim["x0"],
            error="reference",
        )
    )
    assert outcome == "ok", f"sweep raised {res!r}"
    assert res.diverged.shape == (2,)


# ================================================== 5. raw bomac._core fuzzing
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


def _good_array(draw, shape, kind="rand"):
    arr = draw(hnp.arrays(np.float64, shape, elements=fl(-1.0, 1.0)))
    if len(shape) == 2 and shape[0] == shape[1]:
        if kind == "am":  # invertible, Hurwitz
            arr = arr * 0.1 - 2.0 * np.eye(shape[0])
        elif kind == "eye":
            arr = arr * 0.1 + np.eye(shape[0])
    if arr.ndim == 2 and draw(st.integers(0, 4)) == 0:
        arr = np.asfortranarray(arr)
    return arr


def _bad_array(draw, shape):
    """A wrong type / dtype / ndim (pyo3 TypeError), a wrong shape, or a NaN/inf."""
    how = draw(st.sampled_from(["type", "shape", "shape", "nan"]))
    if how == "type":
        return draw(
            st.sampled_from(
                [
                    None,
                    "abc",
                    [[1.0]],
                    1.0,
                    np.ones(shape, dtype=np.int64),
                    np.ones(shape, np.float32),
                    np.ones((1, *shape)),
                    np.ones(shape, dtype=complex),
                    np.ones(shape, dtype=object),
                    np.ones(shape, ">f8"),
                    np.ones(shape, dtype=bool),
                ]
                + ([np.ones(shape[:1])] if len(shape) == 2 else [np.ones((1, 1))])
            )
        )
    if how == "nan" and math.prod(shape):
        arr = np.ones(shape)
        arr[_entry(draw, shape)] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        return arr
    new = draw(st.tuples(*[st.integers(0, 4) for _ in shape]).filter(lambda s: s != shape))
    return draw(hnp.arrays(np.float64, new, elements=fl(-1.0, 1.0)))


def _args(draw, arrays, scalars):
    """Keyword arguments with at most one fault; returns (kwargs, faulty name or None).

    ``arrays``: name -> (shape, kind); ``scalars``: name -> (good values, bad values)."""
    names = list(arrays) + list(scalars)
    fault = draw(st.one_of(st.none(), st.sampled_from(names)))
    kw = {}
    for name, (shape, kind) in arrays.items():
        kw[name] = _bad_array(draw, shape) if name == fault else _good_array(draw, shape, kind)
    for name, (good, bad) in scalars.items():
        kw[name] = draw(st.sampled_from(bad if name == fault else good))
    return kw, fault


def _benign_r(fault, kw, q):
    """Whether a 'faulty' r drawn as a wrong shape is in fact a valid command:
    float64, 2-D, q columns, at least 2 rows, finite, as long as any d."""
    r = kw.get("r")
    if (
        fault != "r"
        or not isinstance(r, np.ndarray)
        or r.dtype != np.float64
        or not r.dtype.isnative
        or r.ndim != 2
    ):
        return False
    rows_ok = "d" not in kw or (
        isinstance(kw["d"], np.ndarray) and kw["d"].ndim == 2 and kw["d"].shape[0] == r.shape[0]
    )
    return r.shape[1] == q and r.shape[0] >= 2 and bool(np.all(np.isfinite(r))) and rows_ok


def _raw_vector(size):
    """A step() argument: right or wrong length, list or array, or not a vector."""
    return st.one_of(
        st.lists(fl(-1, 1), min_size=size, max_size=size),
        hnp.arrays(np.float64, (size,), elements=fl(-1, 1)),
        st.lists(fl(-1, 1), max_size=4),
        st.sampled_from(
            [
                None,
                "ab",
                [np.nan] * max(size, 1),
                [np.inf] * max(size, 1),
                np.ones((size, 1)),
                np.ones(size)[::-1],
                1.0,
                {},
                [[1.0]],
            ]
        ),
    )


@settings(max_examples=examples(200), **SETTINGS)
@given(data=st.data())
def test_raw_core_never_panics(data):
    d = data.draw
    n, m, q, k = (
        d(st.integers(0, 3)),
        d(st.integers(0, 3)),
        d(st.integers(0, 3)),
        d(st.integers(0, 2)),
    )
    pos_good, pos_bad = [0.5, 1.0, 1e-3, 1e300], [0.0, -1.0, np.nan, np.inf, -np.inf]

    # Plant (possibly of other sizes than the law: a mismatched pair).
    pn, pm = (n, m) if d(st.integers(0, 4)) else (d(st.integers(0, 3)), d(st.integers(0, 3)))
    pkw, pfault = _args(
        d,
        {"a": ((pn, pn), "am"), "b": ((pn, pm), "rand"), "m": ((pm, pm), "am")},
        {"eps": (pos_good, pos_bad)},
    )
    extra_fault = False
    for name, shape, kind in (("omega", (pn, pm), "rand"), ("lambda_", (pm, pm), "eye")):
        if d(st.booleans()):  # optional: absent or given
            if pfault is None and not extra_fault and d(st.integers(0, 5)) == 0:
                pkw[name] = _bad_array(d, shape)
                extra_fault = pkw[name] is not None  # None is "absent": valid
            else:
                pkw[name] = _good_array(d, shape, kind)
    if d(st.booleans()):
        lim_fault = pfault is None and not extra_fault and d(st.integers(0, 3)) == 0
        lo = d(hnp.arrays(np.float64, (pm,), elements=fl(-2.0, -0.01)))
        lim = dict(u_min=lo, u_max=-lo, u_rate=np.full(pm, d(st.sampled_from([0.5, np.inf]))))
        if lim_fault:
            which = d(st.sampled_from(sorted(lim)))
            lim[which] = d(
                st.sampled_from(
                    [
                        np.full(pm + 1, 1.0),
                        np.full(max(pm, 1), np.nan),
                        None,
                        np.ones((pm, 1)),
                        np.zeros(max(pm, 1)) if which == "u_rate" else np.full(max(pm, 1), np.nan),
                    ]
                )
            )
            extra_fault = True
        pkw.update(lim)
    if d(st.booleans()):
        std_fault = pfault is None and not extra_fault and d(st.integers(0, 3)) == 0
        pkw["noise_std"] = (
            d(
                st.sampled_from(
                    [
                        np.full(pn + 1, 0.1),
                        np.full(max(pn, 1), -0.1),
                        np.full(max(pn, 1), np.inf),
                        np.full(max(pn, 1), np.nan),
                    ]
                )
            )
            if std_fault
            else d(hnp.arrays(np.float64, (pn,), elements=fl(0.0, 0.1)))
        )
        pkw["noise_seed"] = d(
            st.sampled_from([0, 1, 2**64 - 1] + ([-1, 2**64] if std_fault else []))
        )
        extra_fault = extra_fault or std_fault
    ok_p, plant = raw(_core.PlantCore, **pkw)
    if pfault is None and not extra_fault:
        assert ok_p, f"valid PlantCore rejected: {plant}"
    else:
        assert not ok_p, f"PlantCore accepted a fault ({pfault or 'omega/lambda/limits/noise'})"

    # Law.
    adaptive = d(st.booleans())
    if adaptive:
        arrays = {
            "am": ((n, n), "am"),
            "bm": ((n, q), "rand"),
            "a_c": ((n, n), "am"),
            "b_c": ((n, m), "rand"),
            "k_x": ((m, n), "rand"),
            "k_r": ((m, q), "rand"),
            "p": ((n, n), "eye"),
            "u": ((n, n), "eye"),
            "gamma_x": ((n, n), "eye"),
            "gamma_r": ((q, q), "eye"),
            "gamma_omega": ((n, n), "eye"),
            "gamma_lambda": ((m, m), "eye"),
            "lambda_hat0": ((m, m), "eye"),
        }
        scalars = {
            "kind": (["bomac", "ocm", "mrac"], ["nope", "BOMAC", ""]),
            "eps_c": (pos_good, pos_bad),
            "gamma": ([0.0, 0.01], [-1.0, np.nan]),
            "kappa": ([0.0, 0.01], [-1e-9, np.inf]),
        }
        lkw, lfault = _args(d, arrays, scalars)
        ok_l, law = raw(_core.LawCore.adaptive, **lkw)
    else:
        arrays = {
            "a_c": ((k, k), "am"),
            "b_c": ((k, q + n), "rand"),
            "c_c": ((m, k), "rand"),
            "d_c": ((m, q + n), "rand"),
            "am": ((n, n), "am"),
            "bm": ((n, q), "rand"),
        }
        lkw, lfault = _args(d, arrays, {})
        ok_l, law = raw(_core.LawCore.state_space, **lkw)
    if lfault is None:
        assert ok_l, f"valid LawCore rejected: {law}"
        assert law.sizes == (n, m, q)
    elif adaptive and lfault == "bm" and ok_l:
        # The raw adaptive LawCore checks Bm against Am only: a Bm with another
        # column count than K_r is refused where the law is used (every use
        # below must reject it, as for a mismatched pair).
        event("raw: Bm/K_r mismatch deferred to use")
    else:
        assert not ok_l, f"LawCore accepted the fault in {lfault}: {lkw[lfault]!r}"
    if not (ok_p and ok_l):
        return
    valid_pair = (pn, pm) == (n, m) and pfault is None and lfault is None
    event(f"raw: built, {'valid' if valid_pair else 'mismatched'} pair")

    every_good, every_bad = [1, 2, 7, 2**64 - 1], [0, -1, 2**64]
    skw, sfault = _args(
        d,
        {"r": ((d(st.integers(2, 6)), q), "rand"), "x0": ((n,), "rand")},
        {
            "dt": ([1e-3, 1e-2, 0.5, 1e300], pos_bad),
            "hold": (["linear", "zero"], ["cubic", "", "ZERO"]),
            "record_every": (every_good, every_bad),
            "divergence_bound": ([1e6, 1.0, 1e-3, 1e300], pos_bad),
        },
    )
    if d(st.booleans()):
        rows = skw["r"].shape[0] if isinstance(skw["r"], np.ndarray) and skw["r"].ndim else 2
        if sfault is None and d(st.integers(0, 3)) == 0:
            skw["d"] = _bad_array(d, (rows, m))
            sfault = "d" if skw["d"] is not None else None  # None is "absent": valid
        else:
            skw["d"] = _good_array(d, (rows, m))
    ok, out = raw(_core.simulate, plant=plant, law=law, **skw)
    event(f"raw simulate: {'ok' if ok else type(out).__name__}")
    if valid_pair and sfault is None and q > 0:
        assert ok, f"valid raw simulate rejected: {out}"
    if not valid_pair or q == 0 or (sfault is not None and not _benign_r(sfault, skw, q)):
        assert not ok, f"raw simulate accepted a fault ({sfault or 'sizes'})"
    if ok:
        arrays_out, div = out
        count = arrays_out["t"].shape[0]
        for name, shape in spec_shapes(n, m, q).items():
            if name != "r":
                assert arrays_out[name].shape == (count, *shape), name
        steps = skw["r"].shape[0] - 1
        every = skw["record_every"]
        if div is None:
            assert count == steps // every + 1
            assert all(np.all(np.isfinite(arrays_out[a])) for a in ("x", "u", "x_m", "x_hat"))
        else:
            step, t, message = div
            assert isinstance(message, str) and 1 <= step <= steps
            assert count == (step - 1) // every + 1

    ckw, cfault = _args(
        d,
        {"x0": ((n,), "rand")},
        {"dt": ([1e-3, 0.5], pos_bad), "divergence_bound": ([1e6, 1.0], pos_bad)},
    )
    ok, loop = raw(_core.ClosedLoopCore, plant=plant, law=law, **ckw)
    if valid_pair and cfault is None:
        assert ok, f"valid ClosedLoopCore rejected: {loop}"
    else:
        assert not ok, f"ClosedLoopCore accepted a fault ({cfault or 'sizes'})"
    if ok:
        for _ in range(d(st.integers(1, 3))):
            ok_s, x = raw(loop.step, d(_raw_vector(q)), diverged_ok=True)
            if ok_s:
                assert x.shape == (n,)
        raw(
            loop.reset,
            d(
                st.one_of(
                    st.none(),
                    st.just(np.zeros(n)),
                    st.sampled_from([np.zeros(n + 1), np.full(n + 1, np.nan)]),
                )
            ),
        )
        loop.state, loop.adaptive, loop.x, loop.u, loop.x_m, loop.t  # getters never fail

    ok, rt = raw(_core.RealTimeCore, law=law, **ckw)
    if lfault is None and cfault is None:
        assert ok, f"valid RealTimeCore rejected: {rt}"
    else:
        assert not ok, f"RealTimeCore accepted the fault in {cfault}"
    if ok:
        for _ in range(d(st.integers(1, 3))):
            ok_s, v = raw(rt.step, d(_raw_vector(n)), d(_raw_vector(q)), diverged_ok=True)
            if ok_s:
                assert v.shape == (m,)
        raw(
            rt.reset,
            d(
                st.one_of(
                    st.none(),
                    st.just(np.zeros(n)),
                    st.sampled_from([np.zeros(n + 1), np.full(n + 1, np.nan)]),
                )
            ),
        )
        rt.adaptive, rt.x_m, rt.t

    other = d(st.sampled_from(["same", "same", "empty", "mixed"]))
    cases = {"same": [(plant, law)] * d(st.integers(1, 3)), "empty": []}.get(other)
    if cases is None:
        p2 = _core.PlantCore(a=-np.eye(1), b=np.eye(1), m=-np.eye(1), eps=1.0)
        l2 = _core.LawCore.state_space(
            a_c=np.zeros((0, 0)),
            b_c=np.zeros((0, 2)),
            c_c=np.zeros((1, 0)),
            d_c=np.zeros((1, 2)),
            am=-np.eye(1),
            bm=np.eye(1),
        )
        cases = [(plant, law), (p2, l2), (p2, law)]
    wkw, wfault = _args(
        d,
        {"r": ((d(st.integers(2, 6)), q), "rand"), "x0": ((n,), "rand"), "scale": ((n,), "rand")},
        {
            "dt": ([1e-3, 0.5], pos_bad),
            "hold": (["linear", "zero"], ["x"]),
            "error": (["reference"] + (["command"] if q == n else []), ["bad"]),
            "workers": ([1, 2], [0, -1, 2**64]),
            "divergence_bound": ([1e6, 1.0], pos_bad),
        },
    )
    ok, res = raw(_core.sweep, cases=cases, **wkw)
    event(f"raw sweep: {'ok' if ok else type(res).__name__}")
    if valid_pair and wfault is None and other == "same" and q > 0:
        assert ok, f"valid raw sweep rejected: {res}"
    # A non-finite scale is not yet refused by the raw sweep (it gives NaN
    # indices): test_raw_sweep_rejects_non_finite_scale, a strict xfail.
    nan_scale = (
        wfault == "scale"
        and isinstance(wkw["scale"], np.ndarray)
        and wkw["scale"].shape == (n,)
        and not np.all(np.isfinite(wkw["scale"]))
    )
    if (
        other == "same"
        and not nan_scale
        and (not valid_pair or q == 0 or (wfault is not None and not _benign_r(wfault, wkw, q)))
    ):
        assert not ok, f"raw sweep accepted a fault ({wfault or 'sizes'})"
    if other == "mixed" and (n, m, q) != (1, 1, 1):
        assert not ok, "a sweep mixing loop sizes was accepted"
    if ok:
        c = len(cases)
        assert res["diverged"].shape == (c,) and res["diverged_t"].shape == (c,)
        for name in ("MAE", "RMSE", "ITAE", "max_abs_error"):
            assert res[name].shape == (c, n if c else 0)


@settings(max_examples=examples(40), **SETTINGS)
@given(cfg=configs(max_n=4, max_samples=15, kinds=("bomac", "statespace")), data=st.data())
def test_raw_core_memory_layouts_identical(cfg, data):
    plant, ctrl = build(cfg)
    layouts = tuple(k for k in LAYOUTS if k != "big_endian")  # pyo3: TypeError, by design
    lay = lambda a: LAYOUTS[data.draw(st.sampled_from(layouts))](np.asarray(a, dtype=float))
    if cfg["kind"] == "bomac":
        dz = ctrl.design

        def law(f):
            return _core.LawCore.adaptive(
                kind="bomac",
                am=f(dz.Am),
                bm=f(dz.Bm),
                a_c=f(dz.A_P),
                b_c=f(dz.B_P),
                eps_c=dz.eps,
                k_x=f(dz.K_x),
                k_r=f(dz.K_r),
                p=f(dz.P),
                u=f(dz.U),
                gamma_x=f(ctrl.Gamma_x_),
                gamma_r=f(ctrl.Gamma_r_),
                gamma_omega=f(ctrl.Gamma_Omega_),
                gamma_lambda=f(ctrl.Gamma_Lambda_),
                gamma=ctrl.gamma_,
                kappa=ctrl.kappa_,
                lambda_hat0=f(ctrl.Lambda_hat0_),
            )
    else:

        def law(f):
            return _core.LawCore.state_space(
                a_c=f(ctrl.A_c_),
                b_c=f(ctrl.B_c_),
                c_c=f(ctrl.C_c_),
                d_c=f(ctrl.D_c_),
                am=f(ctrl.Am_),
                bm=f(ctrl.Bm_),
            )

    def plant_core(f):
        return _core.PlantCore(
            a=f(plant.A),
            b=f(plant.B),
            m=f(plant.M),
            eps=plant.eps,
            omega=f(plant.Omega),
            lambda_=f(plant.Lambda),
        )

    q = cfg["q"]
    r = np.asarray(cfg["sim"]["r"], dtype=float).reshape(-1, q)
    x0 = np.zeros(cfg["n"]) if cfg["sim"]["x0"] is None else cfg["sim"]["x0"]
    ident = lambda a: np.ascontiguousarray(a, dtype=float)
    run = lambda f, g: _core.simulate(
        plant=plant_core(f),
        law=law(f),
        r=g(r),
        x0=g(x0),
        dt=cfg["sim"]["dt"],
        hold=cfg["sim"]["hold"],
    )
    a, div_a = quiet(run, ident, ident)
    # The Python wrapper passes exactly these arrays.
    b0, div_b0 = quiet(
        _core.simulate,
        plant=plant._core(),
        law=ctrl._core(),
        r=r,
        x0=x0,
        dt=cfg["sim"]["dt"],
        hold=cfg["sim"]["hold"],
    )
    b, div_b = quiet(run, lay, lay)
    assert div_a == div_b == div_b0
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
        np.testing.assert_array_equal(a[name], b0[name], err_msg=name)


# ====================================================== 6. regressions
# Each reproduces one package bug the properties above found (all fixed): the bad
# input must now be an InvalidInputError naming it, not a stray exception.
def _one(v=1.0):
    return v * np.eye(1)


@pytest.mark.parametrize("eps, Am", [(5e-324, -1.0), (1e-310, -1.0), (0.05, -1e308)])
def test_regression_design_tiny_eps_or_huge_am_raises_plain_valueerror(eps, Am):
    with pytest.raises(bomac.InvalidInputError):
        bomac.design(A=-_one(), B=_one(), M=-1.0, eps=eps, Am=Am * _one(), Bm=_one(), Q=1.0, W=1.0)


def test_regression_design_with_b_whose_gram_matrix_underflows_names_b():
    # B = 1e-170: BᵀB = 1e-340 underflows to 0, so B⁺ does not exist in float64
    # (this used to escape as numpy's LinAlgError).
    with pytest.raises(bomac.InvalidInputError, match=r"^B: "):
        bomac.design(
            A=-_one(), B=_one(1e-170), M=-1.0, eps=0.5, Am=-_one(), Bm=_one(), Q=1.0, W=1.0
        )


def test_regression_step_accepts_complex_arrays():
    ctrl = bomac.Fixed(A=-_one(), B=_one(), Am=-2 * _one(), Bm=2 * _one())
    rt = bomac.RealTimeController(ctrl, dt=1e-3)
    with pytest.raises(bomac.InvalidInputError):
        rt.step(np.array([1 + 5j]), [0.0])


def test_regression_step_accepts_bytes():
    ctrl = bomac.Fixed(A=-np.eye(2), B=np.eye(2), Am=-2 * np.eye(2), Bm=2 * np.eye(2))
    plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-1.0, eps=0.5)
    loop = bomac.ClosedLoop(plant, ctrl, dt=1e-3)
    with pytest.raises(bomac.InvalidInputError):
        loop.step(b"ab")


@pytest.mark.parametrize("which", ["simulate", "sweep"])
def test_regression_huge_integer_arguments_overflow(which):
    plant, ctrl, r = _small_case()
    if which == "simulate":
        # Any record_every beyond N + 1 records sample 0 alone: accepted as such.
        res = bomac.simulate(plant, ctrl, r, dt=1e-3, record_every=2**70)
        assert len(res) == 1 and res.t[0] == 0.0
    else:
        with pytest.raises(bomac.InvalidInputError, match=r"^workers\b"):
            bomac.sweep(plant, ctrl, r, 1e-3, cases=[{}], workers=2**70, progress=False)


@pytest.mark.xfail(
    strict=True,
    raises=AssertionError,
    reason="the raw _core.sweep checks the length of scale, not its values",
)
@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_raw_sweep_rejects_non_finite_scale(bad):
    p = _core.PlantCore(a=-np.eye(1), b=np.eye(1), m=-np.eye(1), eps=1.0)
    law = _core.LawCore.state_space(
        a_c=np.zeros((0, 0)),
        b_c=np.zeros((0, 2)),
        c_c=np.zeros((1, 0)),
        d_c=np.ones((1, 2)),
        am=-np.eye(1),
        bm=np.eye(1),
    )
    ok, _ = raw(
        _core.sweep,
        cases=[(p, law)],
        r=np.ones((4, 1)),
        x0=np.zeros(1),
        scale=np.array([bad]),
        dt=1e-3,
        hold="linear",
        error="reference",
        workers=1,
        divergence_bound=1e6,
    )
    assert not ok, "a non-finite scale was accepted"


def test_regression_raw_sweep_accepts_r_with_wrong_column_count():
    plant = _core.PlantCore(a=-_one(), b=_one(), m=-_one(), eps=1.0)
    law = _core.LawCore.state_space(
        a_c=np.zeros((0, 0)),
        b_c=np.zeros((0, 2)),
        c_c=np.zeros((1, 0)),
        d_c=np.zeros((1, 2)),
        am=-_one(),
        bm=_one(),
    )
    with pytest.raises(bomac.InvalidInputError):
        _core.sweep(
            cases=[(plant, law)],
            r=np.ones((3, 2)),
            x0=np.zeros(1),
            dt=0.1,
            hold="linear",
            scale=np.ones(1),
            error="reference",
            workers=1,
        )


@pytest.mark.parametrize(
    "bad",
    [
        dict(omega_bound="x"),
        dict(omega_bound=None),
        dict(eps_range=(0.1,)),
        dict(eps_range=5),
        dict(scale_range=(1.0, np.inf)),
    ],
    ids=lambda d: next(iter(d)),
)
def test_regression_monte_carlo_bad_ranges(bad):
    case = bomac.presets.turbofan("slc", t_end=0.01)
    with pytest.raises(bomac.InvalidInputError):
        bomac.monte_carlo(case, n=2, seed=1, progress=False, workers=1, **bad)


def test_regression_ideal_gains_singular_uncertainty():
    d = bomac.design(
        A=-np.eye(2),
        B=np.eye(2),
        M=-1.0,
        eps=0.5,
        Am=-2 * np.eye(2),
        Bm=2 * np.eye(2),
        Q=1.0,
        W=1.0,
    )
    with pytest.raises(bomac.InvalidInputError):
        bomac.ideal_gains(d, np.eye(2))  # A + BΩᵀ = 0
