"""bomac.protection: limiters on monitored outputs, min–max selection, the
engine's default protection, pseudo-control hedging, and on_limit="flag"."""

import numpy as np
import pytest

import bomac
from bomac.errors import InvalidInputError
from bomac.protection import Protection, Regulator, Schedule
from bomac.turbofan.engine import EnginePlant, default_protection
from bomac.turbofan.protection import LIMITS, SCHEDULE_FACTORS, nozzle_range, working_line_ratio

T = bomac.presets.TURBOFAN
DT = 1e-3


def step_command(size, t_on=1.0, t_off=15.0, t_end=30.0):
    """A step of ``size`` (one value per output) from t_on to t_off."""
    t, frac = bomac.commands.profile(
        [(0, 0), (t_on, 0), (t_on + DT, 1), (t_off, 1), (t_off + DT, 0)], DT, t_end
    )
    return t, frac * np.asarray(size)[None, :]


def recovery_time(res, t_off, tol_pct=1.0):
    """Seconds after t_off until |y − r| stays below tol_pct % for good."""
    err = np.abs(res.y - res.r).max(axis=1) * 100
    late = np.flatnonzero((res.t > t_off) & (err > tol_pct))
    return 0.0 if late.size == 0 else float(res.t[late[-1]] - t_off)


# --------------------------------------------------------------- hedging


def saturated_plant():
    """(47) with fuel allowed to rise 4 % at most: a 10 % N_f step cannot be held."""
    return bomac.Plant(
        A=T["A"], B=T["B"], M=T["M"], eps=T["eps"], u_min=[-1.0, -0.1], u_max=[0.04, 0.1]
    )


def test_hedging_stops_mrac_winding_up_against_an_actuator_limit():
    # Unhedged, MRAC's gains wind up while fuel is saturated (10 s of an
    # infeasible command) and it is still off by > 1 % 10 s after the command
    # is feasible again; hedged, it is back within 1 % in under 1 s.
    _, r = step_command([0.10, 0.08])
    ctrl = bomac.presets.make_controller("mrac")
    plain = bomac.simulate(saturated_plant(), ctrl, r, dt=DT, record_every=10)
    hedged_plant = saturated_plant().with_protection(Protection(hedge=True))
    hedged = bomac.simulate(hedged_plant, ctrl, r, dt=DT, record_every=10)
    assert recovery_time(plain, 15.0) > 10.0
    assert recovery_time(hedged, 15.0) < 1.0
    assert np.abs(hedged.dK_x).max() < 0.1 * np.abs(plain.dK_x).max()


def test_hedging_keeps_bomacs_input_effectiveness_estimate_positive():
    # Unhedged, BOMAC's Λ̂₂₂ changes sign while fuel is saturated (the
    # control direction flips); hedged, both diagonal entries stay > 0.3.
    _, r = step_command([0.10, 0.08])
    ctrl = bomac.presets.make_controller("bomac")
    plain = bomac.simulate(saturated_plant(), ctrl, r, dt=DT, record_every=10)
    hedged = bomac.simulate(
        saturated_plant().with_protection(Protection()), ctrl, r, dt=DT, record_every=10
    )
    assert plain.Lambda_hat[:, 1, 1].min() < 0.0
    assert min(hedged.Lambda_hat[:, 0, 0].min(), hedged.Lambda_hat[:, 1, 1].min()) > 0.3


def test_hedging_changes_nothing_while_no_limit_acts():
    # A feasible command never meets the limits: hedged and plain runs agree
    # bit for bit (the hedge is exactly zero).
    _, r = step_command([0.001, 0.0008])
    ctrl = bomac.presets.make_controller("bomac")
    plain = bomac.simulate(saturated_plant(), ctrl, r, dt=DT, record_every=100)
    hedged = bomac.simulate(
        saturated_plant().with_protection(Protection()), ctrl, r, dt=DT, record_every=100
    )
    np.testing.assert_array_equal(plain.x, hedged.x)
    np.testing.assert_array_equal(plain.Lambda_hat, hedged.Lambda_hat)


# ------------------------------------------------------- engine limiters


@pytest.fixture(scope="module")
def engine_run():
    """The paper's BOMAC on the engine at SLC with the default protection."""
    case = bomac.presets.turbofan("slc", plant="nonlinear")
    plant = case.plant.replace(protection="default")
    return bomac.simulate(plant, case.controller, case.r, dt=case.dt, record_every=10)


@pytest.mark.parametrize("mission", list(bomac.report.STRESS_MISSIONS))
def test_bomac_flies_the_stress_missions_with_margins(mission):
    # The report's stress missions (a 60 s idle hold; 1 s ramps), every
    # condition and engine scenario: the whole mission with surge margins
    # >= 5 % and T₄ <= its limit + 10 K.
    breakpoints, t_end = bomac.report.STRESS_MISSIONS[mission]
    for condition in bomac.presets.CONDITIONS:
        for scenario in bomac.presets.ENGINE_SCENARIOS:
            case = bomac.presets.turbofan(
                condition, scenario, plant="nonlinear", t_end=t_end, breakpoints=breakpoints
            )
            res = case.simulate(record_every=10)
            lim = bomac.metrics.limit_indices(res)
            where = (condition, scenario)
            assert lim["min"]["fan surge margin (%)"] >= 5.0, where
            assert lim["min"]["HPC surge margin (%)"] >= 5.0, where
            assert lim["max"]["T_4 (K)"] <= LIMITS["T_4_max"] + 10.0, where


def test_the_recorded_owner_is_the_limiter_whose_bound_was_applied(engine_run):
    # Where the acceleration schedule owns fuel flow, the applied command is
    # the schedule's bound computed here from the recorded P₃ and corrected
    # N_c: W_f = 1.25·(W_f/P₃)_wl(N_c,corr)·P₃, in normalised units.
    res = engine_run
    k_acc = res.limiters.index("acceleration schedule")
    rows = np.flatnonzero(res.limiter[:, 0] == k_acc)
    assert rows.size > 100
    ncc, ratio = working_line_ratio()
    labels = list(res.monitored)
    p3 = res.z[rows, labels.index("P_3 (kPa)")]
    nc_corr = res.z[rows, labels.index("corrected N_c (% of design)")]
    w_f = SCHEDULE_FACTORS["accel"] * np.interp(nc_corr, ncc, ratio) * p3
    expected = (w_f - res.inputs.trim[0]) / res.inputs.scale[0]
    np.testing.assert_allclose(res.v_applied[rows, 0], expected, rtol=0, atol=1e-12)
    # Where the controller owns it, nothing was changed.
    own = res.limiter[:, 0] == -1
    np.testing.assert_array_equal(res.v_applied[own, 0], res.v[own, 0])


@pytest.mark.parametrize("scenario", bomac.presets.ENGINE_SCENARIOS)
def test_bomac_flies_the_engine_mission_with_margins_at_every_condition(scenario):
    # With its default protection (the preset's) the paper's controller
    # completes the mission at the three conditions in every engine scenario,
    # surge margins >= 5 % and T₄ <= its limit + 10 K at every sample
    # (docs/engine.md, "Limit protection").
    for condition in bomac.presets.CONDITIONS:
        case = bomac.presets.turbofan(condition, scenario, plant="nonlinear")
        assert case.plant.protection is not None
        res = case.simulate(record_every=10)
        assert res.t[-1] == pytest.approx(case.t[-1])
        assert res.z[:, 2].min() >= 5.0 and res.z[:, 3].min() >= 5.0, condition
        assert res.z[:, 0].max() <= LIMITS["T_4_max"] + 10.0, condition
        # The nozzle stays in its range schedule (the command is bounded; the
        # slow actuator's output lags it, so 1 % of travel is allowed).
        speeds, lo, hi = nozzle_range()
        a8 = res.inputs.trim[1] + res.inputs.scale[1] * res.u[:, 1]
        nf_corr = res.z[:, list(res.monitored).index("corrected N_f (% of design)")]
        assert (a8 <= 1.01 * np.interp(nf_corr, speeds, hi)).all(), condition
        assert (a8 >= 0.99 * np.interp(nf_corr, speeds, lo)).all(), condition


def test_a_fan_margin_regulator_opens_the_nozzle_to_hold_its_limit():
    # A command that closes the nozzle (N_c up, N_f held: A₈ must shrink)
    # takes the fan margin 4 points down in its transient; the regulator
    # opens the nozzle and keeps the dip within 1 point of its limit.
    base = EnginePlant(on_limit="flag")
    start = base.trim()["fan_surge_margin"]
    limit = start - 4.0
    reg = Regulator("fan SM", "A_8", "fan surge margin", limit, "min", 0.03, "lower")
    ctrl = bomac.presets.make_controller("fixed")
    _, r = step_command([0.0, 0.02], t_off=29.0)
    free = bomac.simulate(base, ctrl, r, dt=DT, record_every=10)
    held = bomac.simulate(base.with_protection(Protection([reg])), ctrl, r, dt=DT, record_every=10)
    assert free.z[:, 2].min() < limit - 2.0
    assert held.z[:, 2].min() > limit - 1.0
    # The regulator owned the nozzle exactly while the free run was past the limit.
    past = free.z[:, 2] < limit
    assert (held.limiter[past, 1] == 0).mean() > 0.9


#: Each default regulator driven against its limit: (its name, a step command
#: that crosses the limit unprotected, a limit of its own or None for the
#: default, other regulators it needs to keep the gas path solvable, the
#: tolerance it holds the limit within, in z's units).
REGULATOR_CASES = [
    ("N_c max", [0.03, 0.03], None, (), 0.2),
    ("T_4 max", [0.03, 0.03], 1780.0, (), 2.0),
    ("HPC surge margin min", [-0.2, -0.16], None, (), 0.5),
    ("fan surge margin min", [-0.2, -0.16], None, (), 1.0),
    ("fuel-air ratio min", [-0.2, -0.16], None, ("fan surge margin min",), 2e-4),
]


@pytest.mark.parametrize("name, r, limit, others, tol", REGULATOR_CASES)
def test_each_default_regulator_holds_its_limit_when_driven_against_it(name, r, limit, others, tol):
    # A fast step the unprotected engine answers by crossing the limit (on
    # "flag", so the crossing is recorded, not stopped at); with the regulator
    # the monitored output stays within tol of its limit, and the regulator
    # owns its input for part of the run.
    import dataclasses

    regs = {reg.name: reg for reg in default_protection().regulators}
    reg = regs[name] if limit is None else dataclasses.replace(regs[name], limit=limit)
    t, frac = bomac.commands.profile([(0, 0), (0.5, 0), (0.5 + DT, 1), (8, 1)], DT, 8.0)
    cmd = frac * np.asarray(r)[None, :]
    ctrl = bomac.presets.make_controller("bomac")
    base = EnginePlant(on_limit="flag")
    col = [i for i, lab in enumerate(bomac.engine.MONITORED) if lab.split(" (")[0] == reg.output]
    worst = np.max if reg.kind == "max" else np.min
    sign = 1.0 if reg.kind == "max" else -1.0
    free = bomac.simulate(base, ctrl, cmd, dt=DT, record_every=10)
    assert sign * (worst(free.z[:, col[0]]) - reg.limit) > 2 * tol
    held_plant = base.with_protection(Protection([reg, *(regs[o] for o in others)]))
    held = bomac.simulate(held_plant, ctrl, cmd, dt=DT, record_every=10)
    assert sign * (worst(held.z[:, col[0]]) - reg.limit) <= tol
    assert (held.limiter == 0).any()


# ------------------------------------------------------------ on_limit


def test_flag_mode_records_what_stop_mode_stops_on():
    # Unprotected, the paper's BOMAC surges the HPC on re-acceleration at
    # Ma 1.0 / 10 km; "flag" flies on and records the margin crossing zero at
    # that time.
    case = bomac.presets.turbofan("ma1.0-h10", plant="nonlinear", protection=False)
    with pytest.raises(bomac.SimulationDiverged, match="surge") as stopped:
        bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, record_every=10)
    flagged = bomac.simulate(
        case.plant.replace(on_limit="flag"), case.controller, case.r, dt=case.dt, record_every=10
    )
    assert flagged.t[-1] == pytest.approx(case.t[-1])
    margins = flagged.z[:, 2:4].min(axis=1)
    first = flagged.t[np.flatnonzero(margins < 0)[0]]
    assert abs(first - stopped.value.t) <= 0.011


# ------------------------------------------------------------- bad input


def test_bad_limiters_are_refused_naming_what_is_wrong():
    with pytest.raises(InvalidInputError, match="kind must be"):
        Regulator("x", 0, 0, 1.0, "maximum", 1.0, "upper")
    with pytest.raises(InvalidInputError, match="gain must be"):
        Regulator("x", 0, 0, 1.0, "max", -1.0, "upper")
    with pytest.raises(InvalidInputError, match="x must increase"):
        Schedule("s", 0, 0, [1.0, 0.5], [1.0, 2.0], "upper")
    with pytest.raises(InvalidInputError, match="distinct"):
        Protection([Regulator("x", 0, 0, 1.0, "max", 1.0, "upper")] * 2)
    reg = Regulator("x", "W_f", "no such output", 1.0, "max", 1.0, "upper")
    with pytest.raises(InvalidInputError, match="'no such output' is not one of"):
        EnginePlant().with_protection(Protection([reg]))
    # A linear plant has no monitored outputs for a regulator to watch.
    with pytest.raises(InvalidInputError, match="out of range"):
        saturated_plant().with_protection(
            Protection([Regulator("x", 0, 0, 1.0, "max", 1.0, "upper")])
        )
    with pytest.raises(InvalidInputError, match="on_limit"):
        EnginePlant(on_limit="ignore")


def test_the_default_protection_names_its_limits():
    p = default_protection()
    assert set(p.names) >= {"T_4 max", "acceleration schedule", "deceleration schedule"}
    assert p.hedge
