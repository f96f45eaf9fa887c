"""Step-by-step use: ClosedLoop.step equals simulate(hold="zero");
RealTimeController with a plant integrated alongside converges to the loop."""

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
