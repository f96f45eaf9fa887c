"""bomac.verdicts: the stability verdict of docs/theory.md on cases whose answer is known.

The plants are the tests' own: a roll-attitude model flown through a 20°
step, an LTI loop that grows slowly (×1.1 per second), synthetic error
records with an excursion that recovers, and a run that stops.
"""

import math

import numpy as np
import pytest

import bomac
from bomac import commands, verdicts
from bomac.metrics import result_indices

DEG = 180.0 / math.pi
LN_1_1 = math.log(1.1)  # growth ×1.1 per second


def roll_plant(**kw):
    """Roll attitude φ (rad) and rate p (rad/s), aileron u: φ̇ = p, ṗ = −φ − 1.5p + 2u."""
    return bomac.Plant(
        A=[[0.0, 1.0], [-1.0, -1.5]],
        B=[[0.0], [2.0]],
        M=-1.0,
        eps=20.0,
        C=[[1.0, 0.0]],
        output_names=["phi"],
        output_units=["deg"],
        output_scale=[DEG],
        output_reference=[30.0],
        **kw,
    )


def roll_fixed(plant):
    Am, Bm = bomac.reference_model(plant.A, plant.B, plant.C, poles=[-2.0, -3.0])
    return bomac.Fixed(A=plant.A, B=plant.B, Am=Am, Bm=Bm)


def test_a_20_degree_step_that_settles_is_stable():
    # Finding: |y − r| of a 20° step is 67 % of a 30° reference at the step,
    # which the old envelope on y − r called unstable. y − y_m stays small.
    plant = roll_plant()
    ctrl = roll_fixed(plant)
    t, r = commands.step(dt=1e-3, t_end=10.0, t_step=1.0, amplitude=20.0 / DEG)
    res = bomac.simulate(plant, ctrl, r, dt=1e-3)
    assert 100 * np.max(np.abs(res.y - res.r)) * DEG / 30.0 > 60.0
    v = verdicts.stability(res, plant=plant, controller=ctrl)
    assert (v.verdict, v.stable) == ("stable", True), v.reason
    assert v.spectral_abscissa < 0
    assert abs(res.y[-1, 0] - r[-1, 0]) * DEG < 0.05  # settled on 20°


def slow_growth_loop(rate=LN_1_1, omega=3.0):
    """A loop whose closed-loop eigenvalues are rate ± jω and εM: the plant
    [[rate, ω], [−ω, rate]] with no feedback (a state-space controller of
    zero gains)."""
    plant = bomac.Plant(
        A=[[rate, omega], [-omega, rate]], B=[[1.0], [0.0]], M=-1.0, eps=5.0, C=[[1.0, 0.0]]
    )
    ctrl = bomac.StateSpaceController(
        np.zeros((0, 0)),
        np.zeros((0, 3)),
        np.zeros((1, 0)),
        np.zeros((1, 3)),
        Am=-np.eye(2),
        Bm=[[1.0], [0.0]],
    )
    return plant, ctrl


def test_a_slowly_growing_lti_loop_is_unstable_by_eigenvalue_and_by_fit():
    plant, ctrl = slow_growth_loop()
    r = np.zeros((20001, 1))
    res = bomac.simulate(plant, ctrl, r, dt=1e-3, x0=[0.005, 0.0])
    # It never leaves the ±20 % envelope, and grows 1.1× a second: the old
    # two-window 1.5× test did not fire.
    assert 100 * np.abs(res.y - res.y_m).max() < 20.0
    by_eig = verdicts.stability(res, plant=plant, controller=ctrl)
    assert by_eig.verdict == "unstable"
    assert by_eig.spectral_abscissa == pytest.approx(math.log(1.1), rel=1e-9)
    by_fit = verdicts.stability(res)  # no loop given: the fitted growth decides
    assert by_fit.verdict == "unstable" and math.isnan(by_fit.spectral_abscissa)
    # The peak envelope of a sinusoid times e^{σt} grows at σ; the windows'
    # peaks land on the oscillation's crests to within a period (2 s / 3), so
    # the fitted rate is within a few percent.
    assert by_fit.growth_rate == pytest.approx(math.log(1.1), rel=0.05)


def test_the_closed_loop_matrix_has_the_loops_eigenvalues():
    plant, ctrl = slow_growth_loop(rate=0.2, omega=2.0)
    ev = np.sort_complex(np.linalg.eigvals(verdicts.closed_loop_matrix(plant, ctrl)))
    np.testing.assert_allclose(ev, np.sort_complex([-5.0, 0.2 - 2j, 0.2 + 2j]), atol=1e-12)


def test_fixed_gains_close_the_loop_as_an_independent_assembly():
    plant = roll_plant(Omega=[[0.3], [-0.2]], Lambda=0.7)
    ctrl = roll_fixed(roll_plant())
    K = ctrl.K_x  # v = K_x x + K_r r
    A_t = plant.A + plant.B @ plant.Lambda @ plant.Omega.T
    top = np.hstack([A_t, plant.B @ plant.Lambda])
    bottom = np.hstack([-plant.eps * plant.M @ K, plant.eps * plant.M])
    expected = np.linalg.eigvals(np.vstack([top, bottom]))
    got = np.linalg.eigvals(verdicts.closed_loop_matrix(plant, ctrl))
    np.testing.assert_allclose(np.sort_complex(got), np.sort_complex(expected), atol=1e-12)


def _mission_arrays():
    """A hold (0–10 s), a ramp to 1 (10–12 s) and a hold (12–30 s), at 100 Hz."""
    t = np.arange(3001) * 0.01
    r = np.clip((t - 10.0) / 2.0, 0.0, 1.0)
    return t, r


def test_an_excursion_that_recovers_is_not_unstable():
    # An MRAC-like record: the error grows ×1.1/s over the first hold's second
    # half, leaves the envelope (35 %) during the ramp and decays in the last
    # hold. The old rule called it unstable from the envelope exit.
    t, r = _mission_arrays()
    err = 0.01 * np.exp(math.log(1.1) * np.clip(t - 5.0, 0, None)) * np.cos(4 * t)
    err = np.where(t > 10.0, 0.35 * np.exp(-((t - 11.0) ** 2)) + 0.02 * np.exp(-(t - 10.0)), err)
    v = verdicts.stability(t, r + err, r, y_m=r)
    assert (v.verdict, v.stable) == ("recovered", True), v.reason
    assert "left the ±20 % envelope" in v.reason and "grows" in v.reason
    first, last = v.hold_growth_rates
    assert first[2] == pytest.approx(math.log(1.1), rel=0.1) and last[2] < 0
    assert v.growth_rate == last[2] and v.t_unstable == pytest.approx(5.0, abs=0.02)


def test_growth_on_the_last_hold_is_unstable_and_noise_is_not():
    t, r = _mission_arrays()
    grow = 1e-3 * np.exp(0.08 * np.clip(t - 12.0, 0, None)) * np.sin(5 * t)
    v = verdicts.stability(t, r + grow, r, y_m=r)
    assert v.verdict == "unstable" and v.growth_rate == pytest.approx(0.08, rel=0.1)
    assert v.t_unstable == pytest.approx(21.0, abs=0.02)  # the last hold's second half
    # The same growth below the floor (1e-9 %): numerical noise, not a trend.
    v = verdicts.stability(t, r + 1e-11 * grow, r, y_m=r)
    assert v.verdict == "stable"


def test_without_a_reference_model_the_envelope_skips_the_commands_own_transient():
    t, r = _mission_arrays()
    lag = np.where((t > 10.0) & (t < 14.0), 0.5, 0.0)  # 50 % behind during the ramp
    assert verdicts.stability(t, r + lag, r).verdict == "stable"
    late = np.where(t > 25.0, 0.3, 0.0)  # 30 % off at the end of the last hold
    assert verdicts.stability(t, r + late, r).verdict == "unstable"


def test_a_stopped_run_is_diverged_and_its_indices_are_nan():
    # Finding: a stopped run's partial result read as stable, with a 9e-15 %
    # steady-state error.
    plant = bomac.Plant(A=[[40.0]], B=[[1.0]], M=-1.0, eps=5.0)
    ctrl = bomac.StateSpaceController(
        np.zeros((0, 0)),
        np.zeros((0, 2)),
        np.zeros((1, 0)),
        np.zeros((1, 2)),
        Am=[[-1.0]],
        Bm=[[1.0]],
    )
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(plant, ctrl, np.zeros((5001, 1)), dt=1e-3, x0=[1e-3])
    res = info.value.result
    v = verdicts.stability(res)
    assert (v.verdict, v.stable) == ("diverged", False)
    assert v.t_unstable == pytest.approx(info.value.t)
    idx = result_indices(res)["y1"]
    assert all(math.isnan(x) for x in idx.values()), idx


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(envelope_pct=0.0), "envelope_pct"),
        (dict(floor_pct=-1.0), "floor_pct"),
        (dict(min_fit_s=math.nan), "min_fit_s"),
        (dict(growth_rate_per_s="x"), "growth_rate_per_s"),
        (dict(y_m=np.zeros((5, 1))), "y_m"),
    ],
)
def test_bad_arguments_name_themselves(kwargs, name):
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(bomac.InvalidInputError, match=name):
        verdicts.stability(t, np.zeros(11), np.zeros(11), **kwargs)


# ---------------------------------------------------------------- thresholds, exactly
# Times are binary fractions (dt = 1/128 s) and errors exactly representable
# where a case sits on a boundary, so each verdict is exact.
DT = 1.0 / 128.0


def grid(t_end):
    return np.arange(int(round(t_end * 128)) + 1) * DT


def test_an_error_of_exactly_the_envelope_is_inside_it_and_the_reason_names_the_channel():
    t = grid(2.0)
    r = np.zeros((t.size, 2))
    dev = np.column_stack([np.full(t.shape, 0.25), np.where(t >= 1.0, 0.3, 0.0)])
    v = verdicts.stability(t, r + dev, r, y_m=r, envelope_pct=25.0)
    assert v.verdict == "unstable"  # outside at the end
    assert v.reason == "y2 left the ±25 % envelope: 30 % at t = 1 s, and is outside it at the end"
    dev[t > 1.5, 1] = 0.0
    v = verdicts.stability(t, r + dev, r, y_m=r, envelope_pct=25.0)
    assert (v.verdict, v.t_unstable) == ("unstable", 1.0)  # t > 1 s is the run's last second
    v = verdicts.stability(
        grid(3.0),
        np.zeros(385),
        np.zeros(385),
        y_m=np.r_[np.zeros(128), np.full(10, -0.3), np.zeros(247)],
        envelope_pct=25.0,
    )
    assert (v.verdict, v.t_unstable) == ("recovered", 1.0)


@pytest.mark.parametrize("hold_s, fitted", [(4.0, True), (4.0 - DT, False)])
def test_a_hold_is_fitted_when_its_second_half_is_at_least_min_fit_s(hold_s, fitted):
    t = grid(hold_s)
    dev = 0.01 * np.exp(0.5 * t)
    v = verdicts.stability(t, dev, np.zeros(t.size), y_m=np.zeros(t.size))
    assert (v.verdict == "unstable") is fitted
    assert math.isnan(v.growth_rate) is not fitted


@pytest.mark.parametrize("factor, unstable", [(0.9, False), (1.1, True)])
def test_the_growth_threshold(factor, unstable):
    t = grid(8.0)
    dev = 0.01 * np.exp(factor * verdicts.GROWTH_RATE_PER_S * t)
    assert (verdicts.stability(t, dev, np.zeros(t.size)).verdict == "unstable") is unstable


def test_a_growth_ending_exactly_on_the_floor_is_not_counted():
    t = grid(8.0)
    dev = 0.0005 * np.exp(0.5 * (t - 8.0))  # ends at 0.05 %, the floor
    assert verdicts.stability(t, dev, np.zeros(t.size)).verdict == "stable"
    assert verdicts.stability(t, dev, np.zeros(t.size), floor_pct=0.049).verdict == "unstable"


# ---------------------------------------------------------------- inputs that would lie
@pytest.mark.parametrize(
    "y, match",
    [
        (np.exp(-np.linspace(0, 1, 11)) + 1j, "complex"),
        (np.ma.masked_array(np.zeros(11), mask=[True] + [False] * 10), "masked"),
        ("abc", "real numbers"),
    ],
)
def test_complex_masked_or_text_samples_are_refused_by_name(y, match):
    # Found by an adversarial pass: complex y was read as its real part.
    t = np.linspace(0.0, 1.0, 11)
    with pytest.raises(bomac.InvalidInputError, match=f"^y: .*{match}"):
        verdicts.stability(t, y, np.zeros(11))


def test_a_loop_of_other_sizes_than_the_result_is_refused():
    plant, ctrl = slow_growth_loop()
    res = bomac.simulate(plant, ctrl, np.zeros((101, 1)), dt=1e-3, x0=[0.005, 0.0])
    other = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-1.0, eps=1.0)
    with pytest.raises(bomac.InvalidInputError, match="^plant: has n=2, m=2"):
        verdicts.stability(res, plant=other, controller=ctrl)
    with pytest.raises(bomac.InvalidInputError, match="^plant: must be a bomac plant"):
        verdicts.stability(res, plant="x")
