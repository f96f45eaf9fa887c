"""Step-by-step use: ClosedLoop.step equals simulate(hold="zero");
RealTimeController with a plant integrated alongside converges to the loop."""

import tracemalloc

import numpy as np
import pytest
from scipy.linalg import expm

import bomac


@pytest.fixture(scope="module")
def case():
    return bomac.presets.turbofan("slc", scenario="uncertain", t_end=3.5)


def test_closed_loop_steps_equal_simulate_zero_hold(case):
    res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, hold="zero")
    loop = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt)
    xs = np.array([loop.step(rk) for rk in case.r[:-1]])
    # The same Rust step on the same state: bit-identical.
    assert np.array_equal(xs, res.x[1:])
    assert np.array_equal(loop.u, res.u[-1])
    assert np.array_equal(loop.adaptive["Lambda_hat"], res.Lambda_hat[-1])
    assert loop.t == pytest.approx(res.t[-1])
    loop.reset()
    assert loop.t == 0.0 and np.array_equal(loop.x, np.zeros(2))
    assert np.array_equal(loop.step(case.r[0]), res.x[1])


def zoh_plant(plant, dt):
    """Exact discretisation of [x; u] with v held over a step (independent of bomac)."""
    n, m = plant.n, plant.m
    BL = plant.B @ plant.Lambda
    A_eff = plant.A + BL @ plant.Omega.T
    EM = plant.eps * plant.M
    F = np.zeros((n + 2 * m, n + 2 * m))
    F[:n, :n], F[:n, n : n + m] = A_eff, BL
    F[n : n + m, n : n + m], F[n : n + m, n + m :] = EM, -EM
    E = expm(F * dt)
    return E[: n + m, : n + m], E[: n + m, n + m :]


def sampled_loop_error(case, dt):
    """max |x| difference over 1 s between simulate (continuous v) and a
    RealTimeController driving an exactly integrated plant with v held."""
    t_end = 1.0
    steps = int(round(t_end / dt))
    t = np.arange(steps + 1) * dt
    r = np.column_stack([-0.2 * np.sin(2 * t), -0.1 * np.sin(3 * t)])
    ref = bomac.simulate(case.plant, case.controller, r, dt=dt, hold="zero")
    ctrl = bomac.RealTimeController(case.controller, dt=dt)
    Phi, Gam = zoh_plant(case.plant, dt)
    z = np.zeros(4)
    xs = [z[:2].copy()]
    for k in range(steps):
        v = ctrl.step(z[:2], r[k])
        z = Phi @ z + Gam @ v
        xs.append(z[:2].copy())
    return np.max(np.abs(np.array(xs) - ref.x))


def test_real_time_controller_converges_to_the_closed_loop(case):
    # A sampled-data loop (x and v held over each step) differs from the
    # continuous loop by O(dt): halving dt halves the error.
    e1 = sampled_loop_error(case, 2e-3)
    e2 = sampled_loop_error(case, 1e-3)
    assert e2 < 1e-3
    assert 1.7 < e1 / e2 < 2.3


def test_real_time_controller_validates_and_resets(case):
    ctrl = bomac.RealTimeController(case.controller, dt=1e-3)
    with pytest.raises(bomac.InvalidInputError, match=r"^x\b"):
        ctrl.step([0.0], [0.0, 0.0])
    with pytest.raises(bomac.InvalidInputError, match=r"^r\b"):
        ctrl.step([0.0, 0.0], [np.nan, 0.0])
    v1 = ctrl.step([0.01, 0.0], [-0.1, 0.0])
    ctrl.step([0.02, 0.0], [-0.1, 0.0])
    ctrl.reset()
    assert np.array_equal(ctrl.step([0.01, 0.0], [-0.1, 0.0]), v1)
    assert ctrl.adaptive["dK_x"].shape == (2, 2)


def test_closed_loop_divergence_raises_with_time_and_undoes_the_step():
    case = bomac.presets.turbofan("slc", controller="fixed")
    plant = case.plant.replace(B=-case.plant.B)
    loop = bomac.ClosedLoop(plant, case.controller, dt=1e-2, divergence_bound=10.0)
    good_state, good_t = loop.state, loop.t
    with pytest.raises(bomac.SimulationDiverged, match=r"t = ") as info:
        for rk in case.r[::10]:
            good_state, good_t = loop.state, loop.t
            loop.step(rk)
    err = info.value
    # The failed step is reported and undone: the loop keeps its last good state.
    assert err.step == round(good_t / 1e-2) + 1 and err.t == pytest.approx(good_t + 1e-2)
    assert err.result is None
    assert loop.t == good_t and np.array_equal(loop.state, good_state)
    assert np.all(np.abs(loop.state) <= 10.0)
    loop.reset()
    assert loop.t == 0.0 and np.array_equal(loop.x, np.zeros(2))


def test_real_time_controller_divergence_keeps_the_last_good_state():
    case = bomac.presets.turbofan("slc")
    ctrl = bomac.RealTimeController(case.controller, dt=1e-3, divergence_bound=10.0)
    r = [-0.1, -0.05]
    for _ in range(5):
        ctrl.step([0.0, 0.0], r)
    x_m, adaptive, t = ctrl.x_m, ctrl.adaptive, ctrl.t
    with pytest.raises(bomac.SimulationDiverged) as info:
        ctrl.step([100.0, 100.0], r)  # a wild measurement: the adaptive law blows up
    assert info.value.step == 6 and info.value.t == pytest.approx(6e-3)
    assert ctrl.t == t and np.array_equal(ctrl.x_m, x_m)
    for name, value in adaptive.items():
        assert np.array_equal(ctrl.adaptive[name], value), name
    # It goes on from there with a sane measurement.
    v = ctrl.step([0.0, 0.0], r)
    assert np.all(np.isfinite(v)) and ctrl.t == pytest.approx(6e-3)


# --- The real-time path: out=, argument checks, no allocation per call -------------


@pytest.fixture
def paper():
    return bomac.presets.turbofan("slc")


def _twins(paper):
    """Two RealTimeControllers and two ClosedLoops, each pair in the same state."""
    c = paper.controller
    return (
        [bomac.RealTimeController(c, dt=paper.dt) for _ in range(2)],
        [bomac.ClosedLoop(paper.plant, c, dt=paper.dt) for _ in range(2)],
    )


def test_step_out_writes_and_returns_out(paper):
    (rt, rt2), (cl, cl2) = _twins(paper)
    v, xo = np.full(2, np.nan), np.full(2, np.nan)
    for k in range(50):
        x, r = np.array([0.01 * k, -0.02]), paper.r[10 * k]
        assert rt.step(x, r, out=v) is v
        assert np.array_equal(v, rt2.step(x, r))
        assert cl.step(r, xo) is xo  # out is also the second positional argument
        assert np.array_equal(xo, cl2.step(r))
    assert rt.t == rt2.t and cl.t == cl2.t
    # out may be an input: x and r are read before v is written.
    x = np.array([0.01, -0.02])
    want = rt2.step(x.copy(), paper.r[0])
    assert rt.step(x, paper.r[0], out=x) is x and np.array_equal(x, want)
    assert rt.step(x, paper.r[0], out=None).shape == (2,)


@pytest.mark.parametrize(
    "bad, what",
    [
        ([0.0, 0.0], "list"),
        (np.zeros(3), r"shape \(3,\)"),
        (np.zeros((1, 2)), r"shape \[1, 2\]"),
        (np.zeros(2, np.float32), "float32"),
        (np.zeros(2, ">f8"), ">f8"),
        (np.zeros(4)[::2], "non-contiguous"),
        (np.zeros(2).view(), None),  # a view is fine: contiguous and writeable
        ("ab", "str"),
        (np.zeros(2, complex), "complex"),
    ],
)
def test_step_out_is_checked_and_named(paper, bad, what):
    (rt, _), (cl, _) = _twins(paper)
    if what is None:
        assert rt.step([0.0, 0.0], paper.r[0], out=bad) is bad
        assert cl.step(paper.r[0], out=bad) is bad
        return
    for call in (
        lambda: rt.step([0.0, 0.0], paper.r[0], out=bad),
        lambda: cl.step(paper.r[0], out=bad),
    ):
        with pytest.raises(bomac.InvalidInputError, match=rf"^out: .*{what}") as info:
            call()
        assert info.value.name == "out"
    # A refused out leaves the object as it was: no step was taken.
    assert rt.t == 0.0 and cl.t == 0.0 and np.array_equal(cl.x, np.zeros(2))


def test_step_out_refuses_a_read_only_array(paper):
    (rt, _), (cl, _) = _twins(paper)
    ro = np.zeros(2)
    ro.flags.writeable = False
    with pytest.raises(bomac.InvalidInputError, match=r"^out: .*read-only"):
        rt.step([0.0, 0.0], paper.r[0], out=ro)
    with pytest.raises(bomac.InvalidInputError, match=r"^out: .*read-only"):
        cl.step(paper.r[0], out=ro)
    assert rt.t == 0.0 and cl.t == 0.0 and np.array_equal(ro, np.zeros(2))


def test_step_argument_errors_name_the_argument(paper):
    (rt, _), (cl, _) = _twins(paper)
    good = np.zeros(2)
    cases = [
        (lambda b: rt.step(b, good), "x"),
        (lambda b: rt.step(good, b), "r"),
        (lambda b: cl.step(b), "r"),
    ]
    for call, name in cases:
        for bad in (np.zeros(3), np.array([np.nan, 0.0]), np.array([0.0, np.inf]), [1.0], "ab"):
            with pytest.raises(bomac.InvalidInputError, match=rf"^{name}: ") as info:
                call(bad)
            assert info.value.name == name, (name, bad)
    assert rt.t == 0.0 and cl.t == 0.0


def test_step_reads_any_float64_layout(paper):
    # Strided, reversed, unaligned and big-endian float64 give the values they hold.
    (rt, rt2), _ = _twins(paper)
    x = np.array([0.01, -0.02])
    buf = np.zeros(2 * 8 + 1, np.uint8)[1:].view(np.float64)  # unaligned
    buf[:] = x
    for layout in (np.repeat(x, 2)[::2], x[::-1].copy()[::-1], buf, x.astype(">f8"), list(x)):
        assert np.array_equal(rt.step(layout, paper.r[0]), rt2.step(x, paper.r[0]))


def test_a_diverged_step_leaves_out_untouched(paper):
    ctrl = bomac.RealTimeController(paper.controller, dt=1e-3, divergence_bound=10.0)
    v = np.full(2, 7.0)
    with pytest.raises(bomac.SimulationDiverged):
        ctrl.step([100.0, 100.0], [-0.1, -0.05], out=v)
    assert np.array_equal(v, [7.0, 7.0]) and ctrl.t == 0.0


def _footprint(call, calls=200):
    """(memory still held, peak) that `calls` calls add, results kept, as
    tracemalloc sees it (Python objects and numpy buffers)."""
    keep, idx = [None] * calls, list(range(calls))
    call()
    tracemalloc.start()
    try:
        base = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for i in idx:
            keep[i] = call()
        held, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return held - base, peak - base


def test_step_allocates_only_its_result_and_nothing_with_out(paper):
    (rt, _), (cl, _) = _twins(paper)
    x, r, v = np.zeros(2), np.ascontiguousarray(paper.r[1]), np.empty(2)
    calls = 200
    # The same loop around nothing (its iterator's 48 bytes are the peak) and
    # around one new array of the result's size.
    nothing = _footprint(lambda: v, calls)
    one_array = _footprint(lambda: v.copy(), calls)
    assert one_array[0] > 64 * calls
    # With out=: not a byte, not even for a moment.
    assert _footprint(lambda: rt.step(x, r, out=v), calls) == nothing
    assert _footprint(lambda: cl.step(r, out=v), calls) == nothing
    # Without: the returned array alone (within 8 bytes a call: a second array
    # would be over 64), and nothing transient beside it.
    for step in (lambda: rt.step(x, r), lambda: cl.step(r)):
        held, peak = _footprint(step, calls)
        assert abs(held - one_array[0]) < 8 * calls, (held, one_array)
        assert peak - held == nothing[1] - nothing[0], (held, peak, nothing)
