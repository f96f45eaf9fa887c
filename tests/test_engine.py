"""bomac.engine: trims that tell the truth (finite margins, negative where
surged, or a refusal that says why), an EnginePlant that refuses a trim it
cannot hold, and the feasibility check of a held pair of speeds (a fold no
nozzle area passes, a margin below the minimum) with the region it reaches."""

import itertools
import math

import numpy as np
import pytest

import bomac
from bomac import engine, presets
from builders import engine_design

#: Corners of the envelope and the inputs (ours): Mach, altitude m, N_f as a
#: fraction of design, A8/A8d, health.
CORNERS = list(
    itertools.product(
        (0.0, 1.0), (0.0, 10000.0), (0.6, 0.8, 1.0), (0.5, 0.7, 1.0, 1.6), (None, engine.DEGRADED)
    )
)


def test_no_trim_over_the_corners_returns_nan():
    # Each corner either trims, with every value finite (margins negative
    # where the point is surged), or is refused with InvalidInputError.
    trimmed = refused = surged = 0
    for mach, alt, nf, a8, health in CORNERS:
        try:
            t = engine.trim(mach, alt, N_f=nf * engine.DESIGN_N_F, A_8=a8, health=health)
        except bomac.InvalidInputError as err:
            assert str(err).split(":")[0] in ("N_f", "target", "A_8"), str(err)
            refused += 1
            continue
        assert all(math.isfinite(v) for v in t.values()), (mach, alt, nf, a8, t)
        trimmed += 1
        surged += min(t["fan_surge_margin"], t["hpc_surge_margin"]) < 0
    # The grid reaches all three outcomes, so each branch above was exercised.
    assert trimmed and refused and surged


def test_a_surged_trim_reports_its_negative_margin_and_the_plant_refuses_it():
    # N_f 70 % with the nozzle closed to 0.7·A8d is past the fan's surge line.
    t = engine.trim(N_f=0.7 * engine.DESIGN_N_F, A_8=0.7)
    assert t["fan_surge_margin"] < 0
    with pytest.raises(bomac.InvalidInputError, match=r"^A_8: .*fan surge: surge margin fell"):
        engine.EnginePlant(N_f=0.7 * engine.DESIGN_N_F, A_8=0.7)
    # "flag" starts there and records the margin instead.
    flagged = engine.EnginePlant(N_f=0.7 * engine.DESIGN_N_F, A_8=0.7, on_limit="flag")
    assert flagged.trim()["fan_surge_margin"] == pytest.approx(t["fan_surge_margin"])


def test_the_working_line_trims_hold():
    # On its schedule the engine builds at every condition (no refusal).
    for mach, alt in bomac.presets.CONDITIONS.values():
        for nf in (0.7, 0.85, 1.0):
            t = engine.working_line_trim(nf, mach, alt)
            assert min(t["fan_surge_margin"], t["hpc_surge_margin"]) > 0
            engine.EnginePlant(
                mach, alt, N_f=nf * engine.DESIGN_N_F, A_8=t["A_8"] / t["A_8_design"]
            )


# ------------------------------------------------------- linearize at (x0, u0)
def test_linearize_the_engine_at_its_trim_given_as_zeros():
    plant = engine.EnginePlant(mach=0.5, altitude_m=5000.0)
    lin = bomac.linearize(plant, x0=[0.0, 0.0], u0=[0.0, 0.0])
    ref = bomac.linearize(plant)
    assert (lin.A == ref.A).all() and (lin.B == ref.B).all()


def test_linearize_the_engine_at_a_steady_state_off_its_trim():
    import numpy as np

    plant = engine.EnginePlant()
    u0 = np.array([-0.2, 0.02])  # less fuel, the nozzle opened a little
    x0 = plant.steady_state(u0)
    assert x0[0] < -0.02 and x0[1] < -0.02  # both spools slower
    lin = bomac.linearize(plant, x0=x0, u0=u0)
    assert np.array_equal(lin.x0, x0) and np.array_equal(lin.u0, u0)
    assert not np.allclose(lin.A, bomac.linearize(plant).A, rtol=1e-2)
    # An independent check, in this plant's units: along the steady states
    # A·dx + B·du = 0, so dx/du = −A⁻¹B, here by central differences of steady_state.
    h = 1e-4
    slope = np.column_stack(
        [(plant.steady_state(u0 + h * e) - plant.steady_state(u0 - h * e)) / (2 * h)
         for e in np.eye(2)]
    )  # fmt: skip
    np.testing.assert_allclose(slope, -np.linalg.solve(lin.A, lin.B), rtol=2e-3, atol=1e-5)


def test_the_engine_derivative_refuses_a_state_its_gas_path_cannot_hold():
    plant = engine.EnginePlant()
    with pytest.raises(bomac.InvalidInputError, match=r"^x: .*below 30 % of design"):
        plant.derivative(0.0, [-0.9, 0.0], [0.0, 0.0])  # the fan at 10 % speed
    with pytest.raises(bomac.InvalidInputError, match="^x: contains NaN"):
        plant.derivative(0.0, [float("nan"), 0.0], [0.0, 0.0])


def test_linearize_the_engine_off_its_steady_states_differentiates_the_core_derivative(
    monkeypatch,
):
    import numpy as np

    plant = engine.EnginePlant(mach=0.5, altitude_m=5000.0, health=engine.DEGRADED)
    A, B = plant.linearization()
    calls = []

    def derivative(mach, altitude_m, x, u, n_f, w_f, a8, health):  # the core's signature
        calls.append((mach, altitude_m, n_f, w_f, a8, health))
        return A @ x + B @ u + np.array([x[0] ** 2, x[0] * u[1]])

    monkeypatch.setattr(bomac._native, "engine_derivative", derivative)
    x0, u0 = np.array([0.03, -0.01]), np.array([0.05, 0.02])
    lin = bomac.linearize(plant, x0=x0, u0=u0)
    np.testing.assert_allclose(lin.A, A + [[2 * x0[0], 0.0], [u0[1], 0.0]], atol=1e-8)
    np.testing.assert_allclose(lin.B, B + [[0.0, 0.0], [0.0, x0[0]]], atol=1e-8)
    np.testing.assert_allclose(lin.C, np.eye(2), atol=1e-12)
    assert set(calls) == {(0.5, 5000.0, engine.DESIGN_N_F, None, 1.0, (0.97, 0.97, 0.97, 0.97))}


def test_the_core_derivative_agrees_with_the_linearisation_at_steady_states():
    import numpy as np

    plant = engine.EnginePlant()
    np.testing.assert_allclose(plant.derivative(0.0, [0.0, 0.0], [0.0, 0.0]), 0.0, atol=1e-9)
    near = bomac.linearize(plant, x0=[1e-7, 0.0], u0=[0.0, 0.0])  # not a steady state
    ref = bomac.linearize(plant)
    np.testing.assert_allclose(near.A, ref.A, rtol=1e-4, atol=1e-6)
    np.testing.assert_allclose(near.B, ref.B, rtol=1e-4, atol=1e-6)


# ------------------------------------------------- feasibility and reachable region


@pytest.mark.parametrize("condition", list(presets.CONDITIONS))
def test_the_feasibility_check_refuses_the_legacy_idle_and_says_why(condition):
    mach, alt = presets.CONDITIONS[condition]
    res = engine.feasible(0.70, 0.85, mach, alt)
    assert not res.feasible and not bool(res)
    assert "is not a steady state" in res.reason and "the highest N_c any A8 holds" in res.reason
    # The fold: an independent scan over A8 at N_f = 70 % tops out at the
    # N_c the check reports, below 85 %, with the fan margin small there.
    scan = []
    for a8 in np.arange(0.50, 1.201, 0.01):
        try:
            tr = engine.trim(mach, alt, N_f=0.70 * engine.DESIGN_N_F, A_8=float(a8))
        except ValueError:
            continue
        if min(tr["fan_surge_margin"], tr["hpc_surge_margin"]) >= 0:  # not surged
            scan.append((tr["N_c"] / engine_design()["N_c"], a8, tr["fan_surge_margin"]))
    top, a8_top, fan_top = max(scan)
    assert top < 0.85
    assert res.trim is not None and res.trim["N_c"] / engine_design()["N_c"] >= top - 1e-9
    assert abs(res.A_8 - a8_top) < 0.02
    assert f"{100 * res.trim['N_c'] / engine_design()['N_c']:.1f} %" in res.reason
    assert fan_top < 20.0  # the fan margin collapses at the fold


def test_a_held_pair_below_the_minimum_margin_is_refused_with_the_margin():
    # N_c between the working line and the fold: a trim exists, with the
    # nozzle closed, but the fan margin falls below a strict minimum. The
    # fold's N_c comes from an independent scan over A8.
    wl = engine.working_line_trim(0.70)["N_c"] / engine_design()["N_c"]
    scan = []
    for a8 in np.arange(0.70, 1.101, 0.01):
        try:
            tr = engine.trim(N_f=0.70 * engine.DESIGN_N_F, A_8=float(a8))
        except ValueError:
            continue
        if min(tr["fan_surge_margin"], tr["hpc_surge_margin"]) >= 0:  # not surged
            scan.append(tr["N_c"] / engine_design()["N_c"])
    between = wl + 0.5 * (max(scan) - wl)
    res = engine.feasible(0.70, between, min_margin=30.0)
    assert res.trim is not None and not res.feasible
    assert res.fan_surge_margin < 30.0
    assert "holds" in res.reason and "fan surge margin is below 30 %" in res.reason
    assert engine.feasible(0.70, between, min_margin=5.0).feasible


def test_the_a8_schedule_is_read_through_one_function():
    speeds, ratios = zip(*engine.A8_SCHEDULE)
    assert list(speeds) == sorted(speeds)
    for sp, ratio in engine.A8_SCHEDULE:
        assert engine.a8_on_schedule(sp) == pytest.approx(ratio)
    assert engine.a8_on_schedule(speeds[0] - 1.0) == ratios[0]  # held beyond the ends


def test_the_reachable_region_contains_the_working_line_and_not_the_legacy_idle():
    nf = np.array([0.70, 0.85, 1.00])
    a8 = np.arange(0.60, 1.301, 0.02)
    reg = engine.reachable_region(0.0, 0.0, nf, a8)
    assert reg.N_c.shape == (3, a8.size)
    j = int(np.argmin(np.abs(a8 - 1.0)))
    assert reg.N_c[2, j] == pytest.approx(1.0, abs=1e-9)  # the design point
    at_a8d = engine.trim(N_f=0.70 * engine.DESIGN_N_F, A_8=1.0)
    assert reg.N_c[0, j] == pytest.approx(at_a8d["N_c"] / engine_design()["N_c"], rel=1e-9)
    assert np.nanmax(reg.N_c[0]) < 0.85  # the legacy idle is outside the region
    finite = np.isfinite(reg.N_f)
    np.testing.assert_allclose(reg.N_f[finite], np.broadcast_to(nf[:, None], finite.shape)[finite])
    assert np.all(np.isfinite(reg.fan_surge_margin) == finite)
