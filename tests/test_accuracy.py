"""bomac.estimate_error and bomac.suggest_dt against the true error of the runs.

The true error is measured against a run at dt = 0.1 ms of the same mission.
Why 0.1 ms and not finer: its own RK4 error is (0.1/1)⁴ = 1e-4 of the 1 ms
run's (about 1e-12 rpm), and its round-off over 300,000 steps is smaller than
that of a 0.01 ms run (3 million steps), which differs from it by 2.6e-9 rpm,
a quarter of the 1 ms run's whole error (1.2e-8 rpm). The 1 ms error is the
smallest these tests judge, so the reference is good to well under 10 % of it.
"""

from __future__ import annotations

import numpy as np
import pytest

import bomac
from bomac.accuracy import DT_LADDER, refine_command

REF_DT = 1e-4


def true_error(case, r, dt, hold="linear", ref=None):
    """Largest |y − y_ref| per output in rpm, at the dt run's samples."""
    res = bomac.simulate(case.plant, case.controller, r, dt=dt, hold=hold)
    k = int(round(dt / REF_DT))
    return np.max(np.abs(res.y - ref.y[::k]), axis=0) * case.plant.outputs.scale_array


@pytest.fixture(scope="module")
def paper():
    case = bomac.presets.turbofan("slc")
    t, r = bomac.presets.mission(dt=REF_DT)
    ref = bomac.simulate(case.plant, case.controller, r, dt=REF_DT)
    return case, ref


@pytest.mark.parametrize("dt", [1e-3, 5e-3, 2e-2])
def test_estimate_within_factor_two_of_true_error(paper, dt):
    case, ref = paper
    _, r = bomac.presets.mission(dt=dt)
    est = bomac.estimate_error(case.plant, case.controller, r, dt)
    true = true_error(case, r, dt, ref=ref)
    ratio = est.output_error / true
    assert np.all((ratio > 0.5) & (ratio < 2.0)), (est, true)
    assert est.units == ("rpm", "rpm") and est.dt == dt
    assert est.as_dict() == {"N_f": est.output_error[0], "N_c": est.output_error[1]}


def test_estimate_follows_order_four(paper):
    case, _ = paper
    e5, e10 = (
        bomac.estimate_error(case.plant, case.controller, bomac.presets.mission(dt=h)[1], h)
        for h in (5e-3, 1e-2)
    )
    # Halving the step divides an RK4 error by 2⁴ = 16 in the asymptotic range.
    assert np.all(np.abs(e10.output_error / e5.output_error / 16.0 - 1.0) < 0.1)


def test_zero_hold_estimates_the_staircase_mission():
    """With a zero-order hold the staircase on the dt grid is the mission; the
    reference flies that same staircase (each sample held for dt/REF_DT steps)."""
    case = bomac.presets.turbofan("slc", t_end=10.0)
    dt = 5e-3
    k = int(round(dt / REF_DT))
    est = bomac.estimate_error(case.plant, case.controller, case.r[::5], dt, hold="zero")
    staircase = np.repeat(case.r[::5], k, axis=0)[: -(k - 1)]
    ref = bomac.simulate(case.plant, case.controller, staircase, dt=REF_DT, hold="zero")
    true = true_error(case, case.r[::5], dt, hold="zero", ref=ref)
    ratio = est.output_error / true
    assert np.all((ratio > 0.5) & (ratio < 2.0)), (est, true)
    # Sampling the mission afresh at dt/2 would change the staircase by O(dt):
    # the difference of such runs is far above the integration error.
    fresh = bomac.simulate(
        case.plant,
        case.controller,
        bomac.presets.mission(dt=dt / 2, t_end=10.0)[1],
        dt=dt / 2,
        hold="zero",
        record_every=2,
    )
    coarse = bomac.simulate(case.plant, case.controller, case.r[::5], dt=dt, hold="zero")
    drift = np.max(np.abs(fresh.y - coarse.y), axis=0) * case.plant.outputs.scale_array
    assert np.all(drift > 1e3 * est.output_error)


def test_every_recorded_signal_is_estimated(paper):
    case, _ = paper
    full = bomac.estimate_error(case.plant, case.controller, case.r, case.dt)
    thin = bomac.estimate_error(case.plant, case.controller, case.r, case.dt, record_every=10)
    assert set(full.signals) >= {"x", "u", "v", "x_hat", "dK_x", "Omega_P", "Lambda_hat", "y"}
    assert full.signals["dK_x"].shape == (2, 2) and full.signals["y"].shape == (2,)
    # y = x here, so the normalised y error times the design values is the
    # output error: the same three factors multiplied in another order, so
    # equal within two roundings.
    np.testing.assert_allclose(
        full.signals["y"] * case.design_x, full.output_error, rtol=4 * np.finfo(float).eps
    )
    # Every 10th sample is a subset of the samples: no larger, and on the 10 ms grid.
    assert np.all(thin.output_error <= full.output_error)
    assert np.allclose(thin.t_worst / 0.01, np.round(thin.t_worst / 0.01))


def test_refine_command_against_interpolation():
    rng = np.random.default_rng(1)
    r = rng.normal(size=(7, 2))
    t = np.arange(7) * 0.1
    t3 = np.arange(19) * (0.1 / 3)
    lin = refine_command(r, "linear", 3)
    assert np.allclose(lin, np.column_stack([np.interp(t3, t, r[:, j]) for j in range(2)]))
    zero = refine_command(r, "zero", 3)
    held = r[np.minimum(np.floor(t3 / 0.1 + 1e-9).astype(int), 6)]
    assert np.array_equal(zero, held)
    assert np.array_equal(refine_command(r, "zero", 1), r)


def test_suggest_dt_meets_tol_and_the_next_step_does_not(paper):
    case, ref = paper
    err = {h: true_error(case, bomac.presets.mission(dt=h)[1], h, ref=ref) for h in (5e-3, 1e-2)}
    # A tolerance between the true errors at 5 and 10 ms (a factor 16 apart).
    tol = float(np.sqrt(err[5e-3].max() * err[1e-2].max()))
    choice = bomac.suggest_dt(case.plant, case.controller, case.r, case.dt, tol=tol)
    assert choice.dt == 5e-3 and float(choice) == 5e-3
    assert np.all(err[5e-3] <= tol) and np.any(err[1e-2] > tol)
    assert [h for h, _, _ in choice.tried] == list(DT_LADDER[: DT_LADDER.index(5e-3) + 1])
    assert choice.tried[-1][2] == "meets tol"


def test_suggest_dt_per_output_tolerance(paper):
    case, _ = paper
    e = bomac.estimate_error(case.plant, case.controller, bomac.presets.mission(dt=0.01)[1], 0.01)
    # N_c's error alone at 10 ms passes a tolerance of twice it; N_f's does not.
    tol = [0.5 * e.output_error[0], 2.0 * e.output_error[1]]
    choice = bomac.suggest_dt(
        case.plant, case.controller, case.r, case.dt, tol=tol, candidates=[0.01, 0.005]
    )
    assert choice.dt == 0.005


def test_suggest_dt_skips_steps_that_cannot_carry_the_command():
    case = bomac.presets.turbofan("slc", t_end=3.0)
    # A ramp corner at 1.003 s lies on the 1 ms grid only.
    t, r = bomac.presets.mission(dt=1e-3, t_end=3.0, breakpoints=(0.5, 1.003, 2.0, 2.5))
    choice = bomac.suggest_dt(
        case.plant,
        case.controller,
        r,
        1e-3,
        tol=1.0,
        candidates=[0.1, 0.002, 0.0015, 0.0014, 0.001],
    )
    reasons = dict((h, why) for h, _, why in choice.tried)
    assert choice.dt == 0.001
    assert reasons[0.1] == reasons[0.002] == "cannot describe the command between its samples"
    assert reasons[0.0015] == "not a multiple or a divisor of the command's step"
    assert reasons[0.0014] == "does not divide the mission"


def test_suggest_dt_passes_a_diverging_step_and_refines_below_the_command_step():
    # Steep ramps: 0.1 s blows up. The previous idle (70 %, 85 %), which the
    # tolerance was set against: the deeper N_c step to (47)'s own idle needs
    # a finer step than 5 ms for 1e-3 rpm.
    case = bomac.presets.turbofan("slc", t_end=3.0, idle=bomac.presets.LEGACY_IDLE)
    choice = bomac.suggest_dt(
        case.plant, case.controller, case.r[::10], 0.01, tol=1e-3, candidates=[0.1, 0.005]
    )
    assert choice.tried[0][2].startswith("diverged at t =")
    assert choice.dt == 0.005  # refined from the 10 ms samples
    direct = bomac.estimate_error(case.plant, case.controller, case.r[::5], 0.005)
    assert np.allclose(choice.estimate.output_error, direct.output_error, rtol=1e-9)


@pytest.mark.parametrize(
    "call, name",
    [
        (lambda c: bomac.estimate_error(c.plant, c.controller, c.r, -1.0), "dt"),
        (lambda c: bomac.estimate_error(c.plant, c.controller, c.r, 1e-3, step=2), "step"),
        (lambda c: bomac.estimate_error(c.plant, c.controller, c.r, 1e-3, hold="cubic"), "hold"),
        (lambda c: bomac.estimate_error(c.plant, c.controller, c.r[:, :1], 1e-3), "r"),
        (
            lambda c: bomac.estimate_error(c.plant, c.controller, c.r, 1e-3, record_every=0),
            "record_every",
        ),
        (
            lambda c: bomac.estimate_error(
                c.plant.replace(noise_std=1e-4), c.controller, c.r, 1e-3
            ),
            "plant",
        ),
        (lambda c: bomac.estimate_error("plant", c.controller, c.r, 1e-3), "plant"),
        (lambda c: bomac.suggest_dt(c.plant, c.controller, c.r, 1e-3, tol=0.0), "tol"),
        (lambda c: bomac.suggest_dt(c.plant, c.controller, c.r, 1e-3, tol=[1.0, 1.0, 1.0]), "tol"),
        (
            lambda c: bomac.suggest_dt(c.plant, c.controller, c.r, 1e-3, tol=1.0, candidates=[]),
            "candidates",
        ),
        (
            lambda c: bomac.suggest_dt(
                c.plant, c.controller, c.r, 1e-3, tol=1.0, candidates=[0.01, -1.0]
            ),
            "candidates",
        ),
        (
            lambda c: bomac.suggest_dt(
                c.plant, c.controller, c.r, 1e-3, tol=1e-14, candidates=[0.01]
            ),
            "tol",
        ),
    ],
)
def test_bad_input_names_the_argument(call, name):
    case = bomac.presets.turbofan("slc", t_end=1.0)
    with pytest.raises(bomac.InvalidInputError) as info:
        call(case)
    assert str(info.value).startswith(f"{name}:")


# ------------------------------------------------------------- rk4_step_bound
def test_rk4_step_bound_is_the_fastest_mode_of_the_linearised_loop():
    from bomac.loop import RK4_STABILITY_LIMIT, rk4_step_bound

    A = np.array([[-1.0, 0.5], [0.0, -2.0]])
    B = np.array([[1.0], [0.5]])
    Am, Bm = bomac.reference_model(A, B, [[1.0, 0.0]], poles=[-3.0, -4.0])
    plant = bomac.Plant(A=A, B=B, M=-20.0, eps=0.5, C=[[1.0, 0.0]])
    for ctrl in (
        bomac.Fixed(A=A, B=B, Am=Am, Bm=Bm),
        bomac.Bomac(A=A, B=B, M=-20.0, eps=0.5, Am=Am, Bm=Bm, Q=1.0, W=1.0, Gamma_x=1.0,
                    Gamma_r=1.0, Gamma_Omega=1.0, Gamma_Lambda=1.0, gamma=0.0, kappa=0.0),
    ):  # fmt: skip
        K_x = ctrl.K_x if isinstance(ctrl, bomac.Fixed) else ctrl.design.K_x
        E = -10.0 * np.eye(1)  # εM
        loop = np.block([[A, B], [-E @ K_x, E]])
        rho = max(np.abs(np.linalg.eigvals(loop)).max(), np.abs(np.linalg.eigvals(Am)).max())
        bound, rate = rk4_step_bound(plant, ctrl)
        assert rate == pytest.approx(rho, rel=1e-12)
        assert bound == pytest.approx(RK4_STABILITY_LIMIT / rho, rel=1e-12)
    # A nonlinear plant: its linearisation at x = 0, u = 0.
    f = lambda t, x, u: np.array([-50.0 * x[0] - x[0] ** 3 + u[0]])  # noqa: E731
    nl = bomac.FunctionPlant(f, n=1, m=1, M=-1.0, eps=1.0)
    bound, rate = rk4_step_bound(nl, bomac.Fixed(A=[[-50.0]], B=[[1.0]], Am=[[-50.0]], Bm=[[50.0]]))
    assert rate == pytest.approx(50.0, rel=1e-6)
