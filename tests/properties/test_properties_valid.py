"""Property tests on valid input: ``simulate``, the step objects and sweeps on
random valid closed loops (built by :mod:`property_strategies`).

1. On random VALID closed loops of random sizes (n in 1..5, m in 1..n, q in
   1..4; every controller, both holds; what :func:`property_strategies.configs`
   draws is listed in that module's docstring) ``bomac.simulate``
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
3. Integer inputs and nested lists are accepted and give results identical to
   the float64 arrays; Fortran-order, non-contiguous, negative-stride,
   read-only, broadcast and big-endian arrays give identical results.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bomac
from property_strategies import (
    CONTROLLERS,
    CTRL_ARGS,
    KINDS,
    SETTINGS,
    attempt,
    build,
    check_result,
    configs,
    examples,
    fl,
    mat,
    pipeline,
    quiet,
    relayout,
    run_checked,
    spec_shapes,
)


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


def _sweep(plant, ctrl, sim, cases, x0, error="reference"):
    """:func:`attempt` of ``bomac.sweep`` of ``cases`` on the drawn loop (its r, dt
    and hold), 2 workers."""
    return attempt(
        lambda: bomac.sweep(
            plant,
            ctrl,
            sim["r"],
            sim["dt"],
            cases=cases,
            workers=2,
            progress=False,
            hold=sim["hold"],
            x0=x0,
            error=error,
        )
    )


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
    cases = [{"plant.eps": plant.eps}, second]
    outcome, res = _sweep(plant, ctrl, sim, cases, x0=x0, error=error)
    assert outcome == "ok", f"sweep raised {res!r}"
    event(f"sweep diverged: {res.diverged.tolist()}")
    assert len(res) == 2
    assert res.diverged.dtype == np.bool_ and res.diverged.shape == (2,)
    assert res.diverged_t.shape == (2,)
    for name, arr in res.metrics.items():
        assert arr.shape == (2, n)
        # A command without a hold has no steady state, and outputs that are
        # not one per command no overshoot: NaN.
        if name in ("MAE", "RMSE", "IAE", "ITAE", "max_dynamic_error_pct"):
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
    outcome, res = _sweep(plant, ctrl, sim, [{}, {"plant.u_rate": 1.0}], x0=sim["x0"])
    assert outcome == "ok", f"sweep raised {res!r}"
    assert res.diverged.shape == (2,)
