"""bomac.turbofan.presets: the missions the plant can hold (the idle of each
plant is one of its steady states with margin, and a command it cannot hold is
refused with the reason), and the mission as a command profile.

The checks are independent of the functions under test: the linear idle
against a closed-form solve of (47)'s steady state, the engine's against a
trim with the other target (fuel flow given, both speeds solved) and an
open-loop run of the engine held at the idle inputs.
"""

from __future__ import annotations

import numpy as np
import pytest

import bomac
from bomac import commands, engine, presets
from bomac.turbofan.atmosphere import similarity_scale
from builders import engine_design, pass_through

CONDITIONS = list(presets.CONDITIONS)


def _idle_hold(case: presets.TurbofanCase) -> np.ndarray:
    """The command in the middle of the idle hold (10-20 s)."""
    return case.r[np.searchsorted(case.t, 15.0)]


def test_turbofan_mission_is_a_profile():
    _, frac = commands.profile([(0, 0.0), (5, 0.0), (10, 1.0), (20, 1.0), (25, 0.0)], 1e-3, 35.0)
    # An explicit idle, and the default: (47)'s own idle.
    t, r = presets.mission(dt=1e-3, t_end=35.0, idle=(-0.30, -0.15))
    assert np.array_equal(r, frac * np.array([-0.30, -0.15]))
    t, r = presets.mission(dt=1e-3, t_end=35.0)
    assert np.array_equal(r, frac * np.array(presets.idle_command()))


# --- the linear model (47) -----------------------------------------------------------


@pytest.mark.parametrize("condition", CONDITIONS)
@pytest.mark.parametrize("scenario", presets.SCENARIOS)
def test_linear_idle_is_a_steady_state_of_47_with_the_nozzle_at_trim(condition, scenario):
    case = presets.turbofan(condition, scenario, t_end=30.0)
    idle = _idle_hold(case)
    s = similarity_scale(*presets.CONDITIONS[condition])
    A, B = presets.TURBOFAN["A"] * s, presets.TURBOFAN["B"] * s
    if scenario == "uncertain":
        A = A + B @ presets.uncertainty_omega(A, B).T
    # Closed form: with δA8 = 0 and N_f at 70 %, A x + B (δW_f, 0) = 0 is two
    # linear equations in (x₂, δW_f).
    x1 = -0.30
    x2, dwf = np.linalg.solve(np.column_stack([A[:, 1], B[:, 0]]), -A[:, 0] * x1)
    np.testing.assert_allclose(idle, [x1, x2], rtol=0, atol=1e-12)
    assert np.abs(A @ idle + B @ [dwf, 0.0]).max() < 1e-12
    # (47)'s working line: ΔN_c/ΔN_f ≈ 0.80, N_c ≈ 76 % at N_f = 70 %.
    assert idle[1] / idle[0] == pytest.approx(0.80, abs=0.01)
    assert 100 * (1 + idle[1]) == pytest.approx(76.0, abs=0.5)


def test_the_flight_condition_scale_leaves_the_linear_idle_unchanged():
    idles = {c: tuple(_idle_hold(presets.turbofan(c, t_end=30.0))) for c in CONDITIONS}
    for idle in idles.values():
        assert idle == pytest.approx(presets.idle_command(), rel=1e-13)


def test_the_mission_holds_fts_and_idle_exactly():
    t, r = presets.mission(dt=1e-3)
    holds = presets.check_mission(presets.turbofan("slc", t_end=1.0).plant, t, r)
    assert [(h.t_start, h.t_end) for h in holds] == [(0.0, 5.0), (10.0, 20.0), (25.0, 30.0)]
    assert holds[0].r == holds[2].r == (0.0, 0.0)
    assert holds[1].r == pytest.approx(presets.idle_command())
    assert holds[1].u[1] == pytest.approx(0.0, abs=1e-12)  # the nozzle stays at trim


def test_a_linear_hold_outside_the_actuator_limits_is_refused_and_one_inside_accepted():
    plant = presets.turbofan("slc", t_end=1.0).plant
    t, r = presets.mission(dt=0.1, idle=presets.LEGACY_IDLE)
    # (47) holds (70 %, 85 %) only with δW_f, δA8 = -B⁻¹A x: the nozzle 38 % closed.
    u_need = -np.linalg.solve(plant.B, plant.A @ np.asarray(presets.LEGACY_IDLE))
    assert u_need[1] < -0.3
    tight = plant.replace(u_min=[-2.0, -0.3])
    with pytest.raises(bomac.InvalidInputError) as err:
        presets.check_mission(tight, t, r)
    assert err.value.name == "r"
    assert "A_8 u2" in str(err.value) and "below u_min = -0.3" in str(err.value)
    labelled = presets.check_mission(tight, t, r, refuse=False)
    assert [h.feasible for h in labelled] == [True, False, True]
    np.testing.assert_allclose(labelled[1].u, u_need, atol=1e-12)
    # The plant's own idle needs the nozzle at trim: inside the same limits.
    t, r = presets.mission(dt=0.1, plant=tight)
    assert all(h.feasible for h in presets.check_mission(tight, t, r))


def test_the_linear_preset_flies_an_explicit_idle_it_can_hold():
    # The preset's (47) has no actuator limits: it holds (70 %, 85 %), with
    # the nozzle closed, so the explicit idle is flown as given ...
    case = presets.turbofan("slc", t_end=30.0, idle=presets.LEGACY_IDLE)
    assert _idle_hold(case).tolist() == list(presets.LEGACY_IDLE)
    # ... and refused, naming the argument, where limits forbid it.
    narrow = case.plant.replace(u_min=[-0.5, -0.5])
    with pytest.raises(bomac.InvalidInputError, match=r"^idle: the hold at t = 0–1 s"):
        presets.check_mission(narrow, [0.0, 1.0], [presets.LEGACY_IDLE] * 2, name="idle")


# --- the nonlinear engine ------------------------------------------------------------


@pytest.fixture(scope="module", params=CONDITIONS)
def engine_idle(request):
    """The engine case's idle at a condition, in physical units, and its plant."""
    case = presets.turbofan(request.param, plant="nonlinear", t_end=30.0)
    plant = case.plant
    here, design = plant.trim(), engine_design()
    idle = _idle_hold(case)
    N_f = here["N_f"] + idle[0] * design["N_f"]
    N_c = here["N_c"] + idle[1] * design["N_c"]
    return request.param, plant, idle, N_f, N_c


def test_engine_idle_is_70_percent_fan_speed(engine_idle):
    _, _, _, N_f, _ = engine_idle
    assert N_f == pytest.approx(0.70 * engine_design()["N_f"], rel=1e-12)


def test_engine_idle_is_a_trim_with_margin(engine_idle):
    condition, plant, idle, N_f, N_c = engine_idle
    mach, alt = presets.CONDITIONS[condition]
    a8 = engine.a8_on_schedule(engine.corrected_fan_speed(N_f / engine_design()["N_f"], mach, alt))
    at_speed = engine.trim(mach, alt, N_f=N_f, A_8=a8)
    # The other trim target: fuel flow given, both speeds solved for.
    by_fuel = engine.trim(mach, alt, W_f=at_speed["W_f"], A_8=a8)
    assert by_fuel["residual"] < 1e-9
    assert by_fuel["N_f"] == pytest.approx(N_f, rel=1e-7)
    assert by_fuel["N_c"] == pytest.approx(N_c, rel=1e-7)
    assert by_fuel["fan_surge_margin"] >= 15.0
    assert by_fuel["hpc_surge_margin"] >= 15.0
    # Below the legacy idle's N_c: that one is past what any nozzle holds.
    assert N_c / engine_design()["N_c"] < 1 + presets.LEGACY_IDLE[1]


def test_engine_is_at_rest_at_its_idle_with_the_idle_inputs(engine_idle):
    # Open loop: the engine started at the idle speeds with its inputs held
    # at the idle fuel flow and nozzle stays there: the derivative of the
    # gas-path model (not the trim solver) vanishes at the idle. A point off
    # the steady state would drift toward one at the rotor time constants
    # (0.2-0.6 s). The plant is trimmed at 71 % fan speed, close enough to
    # idle that the gas path solves at the first step, before the fast
    # actuator (5 ms) has moved the fuel flow from its trim to idle.
    condition, plant, idle, N_f, N_c = engine_idle
    mach, alt = presets.CONDITIONS[condition]
    design = engine_design()
    a8 = engine.a8_on_schedule(engine.corrected_fan_speed(N_f / design["N_f"], mach, alt))
    idle_fuel = engine.trim(mach, alt, N_f=N_f, A_8=a8)["W_f"]
    near = engine.EnginePlant(mach, alt, N_f=0.71 * engine.DESIGN_N_F, A_8=a8, M=-20.0, eps=50.0)
    here = near.trim()
    x_idle = [(N_f - here["N_f"]) / design["N_f"], (N_c - here["N_c"]) / design["N_c"]]
    u_idle = [(idle_fuel - here["W_f"]) / design["W_f"], 0.0]
    hold = pass_through()  # v = r: a static controller, no states
    res = bomac.simulate(near, hold, np.tile(u_idle, (2001, 1)), dt=1e-3, x0=x_idle)
    drift = np.abs(res.x[-1] - x_idle).max()
    assert drift < 1e-4, f"{condition}: drifted {drift:.2e} from the idle in 2 s"
    settled = res.t >= 0.1  # after the actuator's transient
    assert res.z[settled, 2].min() >= 15.0 and res.z[settled, 3].min() >= 15.0


def test_the_feasibility_check_accepts_the_engine_idle(engine_idle):
    condition, plant, idle, N_f, N_c = engine_idle
    mach, alt = presets.CONDITIONS[condition]
    d = engine_design()
    res = engine.feasible(N_f / d["N_f"], N_c / d["N_c"], mach, alt)
    assert res.feasible and bool(res)
    scheduled = engine.a8_on_schedule(engine.corrected_fan_speed(N_f / d["N_f"], mach, alt))
    assert res.A_8 == pytest.approx(scheduled, abs=1e-6)  # the schedule's nozzle
    assert min(res.fan_surge_margin, res.hpc_surge_margin) >= 15.0
    assert res.reason.startswith(f"N_c {100 * N_c / d['N_c']:.1f} % at N_f 70.0 % holds")


def test_the_engine_preset_refuses_the_legacy_idle_before_the_run():
    with pytest.raises(bomac.InvalidInputError) as err:
        presets.turbofan("slc", plant="nonlinear", idle=presets.LEGACY_IDLE)
    assert err.value.name == "idle"
    msg = str(err.value)
    assert "N_c 85.0 % at N_f 70.0 % is not a steady state at Ma 0, 0 m" in msg
    assert "the highest N_c any A8 holds is 84.0 %" in msg or "highest N_c" in msg
    # check=False flies it anyway (to reproduce the results pinned with it).
    case = presets.turbofan("slc", plant="nonlinear", idle=presets.LEGACY_IDLE, check=False)
    assert _idle_hold(case).tolist() == list(presets.LEGACY_IDLE)


def test_feasibility_rejects_bad_input():
    with pytest.raises(bomac.InvalidInputError, match="^N_c: must be a fraction"):
        engine.feasible(0.7, 12000.0)
    with pytest.raises(bomac.InvalidInputError, match="^a8_range"):
        engine.feasible(0.7, 0.75, a8_range=(1.0, 0.5))
    with pytest.raises(bomac.InvalidInputError, match="^plant"):
        presets.idle_command("engine")
    with pytest.raises(bomac.InvalidInputError, match="^idle"):
        presets.turbofan(idle=(0.1, 0.2, 0.3))
