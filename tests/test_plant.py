"""bomac.plant: the linear plant's outputs and their names, keywords kept
through ``replace``, and real-world effects: actuator position and rate
limits (stopping the actuator in every RK4 stage), sensor noise, input
disturbance, and bounded adaptation when limits bite."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import bomac
from bomac.turbofan.presets import actuator_limits, mission
from builders import pass_through, plant_3x2x2, plant_4x1x1


@pytest.fixture(scope="module")
def case():
    # The mission to the previous idle (70 %, 85 %), which these limits were
    # chosen against: (47)'s own idle (N_c 75.9 %) needs δW_f = -1.29, a
    # negative fuel flow, so any physical fuel floor would bite there.
    return bomac.presets.turbofan("slc", idle=bomac.presets.LEGACY_IDLE)


#: Limits that bite during the idle ramp of that mission (ours): the
#: nominal run needs up to 0.27 kg/s² of fuel-flow rate, 0.03 m²/s of nozzle
#: rate, and 0.21 kg/s of fuel flow at idle.
BITING = actuator_limits(W_f=(0.3, 1.2), W_f_rate=0.15, A_8_rate=0.02)


def test_no_limits_by_default_and_infinite_limits_change_nothing(case):
    base = case.simulate()
    assert not base.u_at_limit.any() and not base.u_rate_limited.any()
    loose = bomac.simulate(
        case.plant.replace(**actuator_limits(W_f=(0.0, 10.0), W_f_rate=100.0)),
        case.controller,
        case.r,
        dt=case.dt,
    )
    # Limits never reached: the same trajectory to round-off.
    np.testing.assert_allclose(loose.x, base.x, rtol=0, atol=1e-12)


def test_limits_hold_and_are_recorded_during_the_idle_ramp(case):
    res = bomac.simulate(case.plant.replace(**BITING), case.controller, case.r, dt=case.dt)
    W_f = case.design_u[0] * (1 + res.u[:, 0])
    A_8 = case.design_u[1] * (1 + res.u[:, 1])
    assert W_f.min() >= 0.3 - 1e-12 and W_f.max() <= 1.2 + 1e-12
    # Rates: RK4 with the clipped derivative never exceeds the limit.
    assert np.max(np.abs(np.diff(W_f))) / case.dt <= 0.15 * (1 + 1e-9)
    assert np.max(np.abs(np.diff(A_8))) / case.dt <= 0.02 * (1 + 1e-9)
    ramp = (res.t > 5.0) & (res.t < 10.0)
    assert res.u_rate_limited[ramp, 0].mean() > 0.5  # W_f rate-limited on the ramp
    assert res.u_at_limit[res.t > 12.0, 0].any()  # idle fuel flow floor reached
    assert not res.u_at_limit[res.t < 5.0].any()  # nothing bites at FTS
    # Recorded flags agree with the recorded signals.
    at_floor = W_f <= 0.3 + 1e-12
    assert np.array_equal(res.u_at_limit[:, 0], at_floor | (W_f >= 1.2 - 1e-12))


def frob(a):
    return np.sqrt((a**2).sum(axis=tuple(range(1, a.ndim))))


def test_adaptation_stays_bounded_when_limits_bite(case):
    # A long idle hold that the fuel-flow floor makes unreachable: the error
    # persists and the paper's law lets Ω_P drift; projection bounds it.
    t, r = mission(
        dt=1e-3, t_end=150.0, breakpoints=(5.0, 10.0, 140.0, 145.0), idle=bomac.presets.LEGACY_IDLE
    )
    plant = case.plant.replace(**BITING)
    free = bomac.simulate(plant, case.controller, r, dt=1e-3, record_every=50)
    for name in ("dK_x", "dK_r", "Omega_P", "Lambda_hat"):
        assert np.isfinite(getattr(free, name)).all()
    nominal = case.simulate()
    assert frob(free.Omega_P).max() > 10 * frob(nominal.Omega_P).max()  # drift is real
    bounded = bomac.simulate(
        plant, case.controller.replace(theta_max=2.0), r, dt=1e-3, record_every=50
    )
    # The projection acts on the continuous-time law; RK4's stages can carry
    # the discrete state past the ball by O(dt·|θ̇|): 1e-4 relative here.
    for name in ("dK_x", "dK_r", "Omega_P"):
        assert frob(getattr(bounded, name)).max() <= 2.0 * (1 + 1e-4)
    assert frob(bounded.Lambda_hat - np.eye(2)).max() <= 2.0 * (1 + 1e-4)


def test_projection_inactive_inside_the_ball_changes_nothing(case):
    base = case.simulate()
    big = bomac.simulate(case.plant, case.controller.replace(theta_max=1e6), case.r, dt=case.dt)
    assert np.array_equal(base.x, big.x)


def measuring_controller(n=2):
    """v = x as measured: v − x of the record is the sensor noise itself."""
    return bomac.StateSpaceController(
        np.zeros((0, 0)),
        np.zeros((0, 2 * n)),
        np.zeros((n, 0)),
        np.hstack([np.zeros((n, n)), np.eye(n)]),
        Am=-np.eye(n),
        Bm=np.eye(n),
    )


def test_sensor_noise_is_seeded_zero_mean_with_the_given_std():
    plant = bomac.Plant(
        A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1, noise_std=[0.01, 0.002], noise_seed=3
    )
    r = np.zeros((20001, 2))
    ctrl = measuring_controller()
    a = bomac.simulate(plant, ctrl, r, dt=1e-3)
    b = bomac.simulate(plant, ctrl, r, dt=1e-3)
    c = bomac.simulate(plant.replace(noise_seed=4), ctrl, r, dt=1e-3)
    assert np.array_equal(a.v, b.v) and not np.array_equal(a.v, c.v)
    noise = a.v - a.x
    # 20001 samples: std error of the mean σ/√N ≈ 0.007σ; of the std ≈ 0.005σ.
    for j, sigma in enumerate([0.01, 0.002]):
        assert abs(noise[:, j].mean()) < 4 * 0.007 * sigma
    np.testing.assert_allclose(noise.std(axis=0), [0.01, 0.002], rtol=0.03)
    quiet = bomac.simulate(plant.replace(noise_std=0.0), ctrl, r, dt=1e-3)
    assert np.array_equal(quiet.v, quiet.x)


def test_noise_also_drives_the_step_by_step_loop_identically(case):
    plant = case.plant.replace(noise_std=1e-3, noise_seed=11)
    short = case.r[:501]
    res = bomac.simulate(plant, case.controller, short, dt=case.dt, hold="zero")
    loop = bomac.ClosedLoop(plant, case.controller, dt=case.dt)
    xs = np.array([loop.step(rk) for rk in short[:-1]])
    assert np.array_equal(xs, res.x[1:])


def test_input_disturbance_matches_an_independent_integration():
    # Fixed gains on a scalar plant: ẋ = a x + b(u + d), u̇ = εM(u − v),
    # v = k_x x + k_r r, solved by scipy from the equations alone.
    a, b, epsM = -1.0, 2.0, -5.0
    ctrl = bomac.Fixed(A=[[a]], B=[[b]], Am=[[-3.0]], Bm=[[3.0]])
    kx, kr = (-3.0 - a) / b, 3.0 / b
    plant = bomac.Plant(A=[[a]], B=[[b]], M=[[epsM]], eps=1.0)
    dt, T = 1e-3, 2.0
    t = np.arange(int(T / dt) + 1) * dt
    r = np.full((t.size, 1), 0.5)
    dist = 0.3 * np.sin(2 * t)[:, None]
    res = bomac.simulate(plant, ctrl, r, dt=dt, d=dist)

    def f(tt, z):
        x, u = z
        v = kx * x + kr * 0.5
        return [a * x + b * (u + 0.3 * np.sin(2 * tt)), epsM * (u - v)]

    sol = solve_ivp(f, (0, T), [0.0, 0.0], t_eval=t, rtol=1e-11, atol=1e-13)
    # Linear hold of a sine sampled at 1 ms: O(dt²) ≈ 1e-7 input error.
    np.testing.assert_allclose(res.x[:, 0], sol.y[0], atol=1e-6)
    with pytest.raises(bomac.InvalidInputError, match=r"^d\b"):
        bomac.simulate(plant, ctrl, r, dt=dt, d=dist[:-1])


@pytest.mark.parametrize(
    "kw, name",
    [
        (dict(u_min=[0.0, 0.0], u_max=[0.0, 1.0]), "u_min"),
        (dict(u_rate=[-1.0, 1.0]), "u_rate"),
        (dict(u_min=[np.nan, 0.0]), "u_min"),
        (dict(u_max=[1.0, 2.0, 3.0]), "u_max"),
        (dict(noise_std=[-0.1, 0.0]), "noise_std"),
        (dict(noise_std=np.inf), "noise_std"),
        (dict(noise_seed=-1), "noise_seed"),
        (dict(noise_seed=1.5), "noise_seed"),
    ],
)
def test_bad_effect_parameters_name_the_argument(kw, name):
    with pytest.raises(bomac.InvalidInputError, match=rf"^{name}\b"):
        bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1, **kw)


# ------------------------------------------------------------ outputs and names


def test_a_plant_without_names_says_normalised():
    A, B, C = plant_4x1x1()
    plant = bomac.Plant(A=A, B=B, M=-20.0, eps=0.1, C=C)
    assert plant.outputs.names == ("y1",) and plant.outputs.units == ("normalised",)
    assert plant.inputs.names == ("u1",)
    assert "q=1" in repr(plant)


@pytest.mark.parametrize(
    "bad, match",
    [
        (dict(C=np.ones((2, 4))), r"^C: expected shape"),
        (dict(C=np.zeros((0, 3))), r"^C: "),
        (dict(output_names=["a"]), r"^output_names: expected 3 entries"),
        (dict(output_names=["a", "a", "b"]), r"^output_names: names must be distinct"),
        (dict(output_scale=[1.0, -1.0, 1.0]), r"^output_scale: must all be > 0"),
        (dict(input_units="kg"), r"^input_units: must be a sequence"),
    ],
)
def test_bad_outputs_name_the_argument(bad, match):
    A, B, _ = plant_3x2x2()
    with pytest.raises(bomac.InvalidInputError, match=match):
        bomac.Plant(A=A, B=B, M=-20.0, eps=0.1, **bad)


def test_plant_keywords_round_trip_through_replace():
    p = bomac.Plant(
        A=-np.eye(1),
        B=np.eye(1),
        M=-20.0,
        eps=0.1,
        output_units=["deg"],
        output_scale=[2.0],
        output_trim=[5.0],
        output_reference=[90.0],
        input_trim=[0.3],
    )
    q = p.replace(eps=0.05)
    assert q.outputs == p.outputs and q.inputs == p.inputs
    assert q.outputs.trim == (5.0,) and q.outputs.reference == (90.0,) and q.inputs.trim == (0.3,)
    f = bomac.FunctionPlant(
        lambda t, x, u: -x + u, n=1, m=1, M=-20.0, eps=0.1, output_trim=[1.5], input_trim=[2.5]
    )
    assert f.outputs.trim == (1.5,) and f.replace(eps=0.2).inputs.trim == (2.5,)


# ---------------------------------------------------- the position limit in RK4


def test_position_limit_stops_the_actuator_in_every_rk4_stage():
    """Two coupled actuator channels, u' = M (u - v), M = [[-1, 0.2], [0.3, -1]],
    v = r = (1, 0): channel 0 runs into u_max = 0.5 and must rest there with
    u0' = 0 in every RK4 stage (not only be clipped after the step). Then
    channel 1 obeys the linear u1' = -(u1 - u1*), u1* = -0.3 (0.5 - 1) / -1 = -0.15,
    exactly, and RK4 multiplies u1 - u1* by g(-dt), the degree-4 Taylor
    polynomial of exp(-dt), every step. Were stage values of u0 allowed past
    the bound, the coupling M[1, 0] would carry that into u1."""
    M = np.array([[-1.0, 0.2], [0.3, -1.0]])
    plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=M, eps=1.0, u_max=[0.5, np.inf])
    ctrl = pass_through()  # v = r
    dt, N = 1e-2, 400
    r = np.tile([1.0, 0.0], (N + 1, 1))
    res = bomac.simulate(plant, ctrl, r, dt=dt, hold="zero")
    k0 = int(np.argmax(res.u[:, 0] >= 0.5))
    assert 0 < k0 < N // 2
    assert np.all(res.u[k0:, 0] == 0.5)
    g = 1 - dt + dt**2 / 2 - dt**3 / 6 + dt**4 / 24
    steps = np.arange(N + 1 - k0)
    u_star = -0.15
    want = u_star + (res.u[k0, 1] - u_star) * g**steps
    np.testing.assert_allclose(res.u[k0:, 1], want, rtol=0, atol=1e-14)
    assert abs(res.u[k0, 1] - u_star) > 0.02  # u1 is still moving: the test bites
