"""Physical units as trim + scale·deviation: signals, the engine's own trim,
plots, tables and actuator limits."""

import numpy as np
import pytest

import bomac
import bomac.plot
from bomac.signals import Signals
from bomac.turbofan.presets import actuator_limits
from builders import pass_through

CONDITION = (1.0, 10000.0)  # Ma 1.0, 10 km: the engine's trim is far from the paper's design

#: The paper's design values, typed here (section IV), not read from the package.
PAPER_X = np.array([10065.0, 12832.0])
PAPER_U = np.array([1.144, 0.298058])


@pytest.fixture(scope="module")
def engine():
    return bomac.engine.EnginePlant(mach=CONDITION[0], altitude_m=CONDITION[1])


@pytest.fixture(scope="module")
def point():
    """The engine's trim at the condition, solved by the module-level function
    (not through the plant's signals)."""
    return bomac.engine.trim(*CONDITION)


# ------------------------------------------------------------------ Signals


def test_defaults_trim_zero_scale_one_reference_the_scale():
    s = Signals.make("output", 2, units=["deg", "m"], scale=[2.0, 4.0])
    assert s.trim == (0.0, 0.0) and s.reference == (2.0, 4.0) and s.reference_is_scale
    y = np.array([[0.5, -0.25], [0.0, 1.0]])
    np.testing.assert_array_equal(s.to_physical(y), [[1.0, -1.0], [0.0, 4.0]])
    np.testing.assert_array_equal(s.to_normalised(s.to_physical(y)), y)


def test_trim_and_scale_map_both_ways():
    s = Signals.make("input", 2, scale=[1.144, 0.17], trim=[0.627, 0.17], reference=[1.0, 0.2])
    u = np.array([0.1, -0.2])
    np.testing.assert_allclose(s.to_physical(u), [0.627 + 0.1144, 0.17 - 0.034], rtol=1e-15)
    assert s.to_physical(u[1], 1) == pytest.approx(0.17 - 0.034, rel=1e-15)
    assert s.to_normalised(0.17 + 0.017, 1) == pytest.approx(0.1, rel=1e-12)
    assert s.percent_of(1) == "% of 0.2 normalised" and not s.reference_is_scale


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        (dict(trim=[0.0]), r"^output_trim: expected 2 values"),
        (dict(trim=[0.0, np.nan]), r"^output_trim: "),
        (dict(reference=[1.0, 0.0]), r"^output_reference: must all be > 0"),
        (dict(reference=[1.0, 2.0, 3.0]), r"^output_reference: expected 2 values"),
    ],
)
def test_bad_trim_or_reference_is_refused_by_name(kwargs, message):
    with pytest.raises(bomac.InvalidInputError, match=message):
        Signals.make("output", 2, **kwargs)
    plant_kw = {f"output_{k}": v for k, v in kwargs.items()}
    with pytest.raises(bomac.InvalidInputError, match=message):
        bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1, **plant_kw)


def test_signals_saved_without_trim_load_with_trim_zero():
    # A result written before trims existed has names, units and scales only.
    s = Signals(names=("a",), units=("m",), scale=(3.0,))
    assert s.trim == (0.0,) and s.reference == (3.0,)
    assert s == Signals.make("output", 1, names=["a"], units=["m"], scale=[3.0])


# ---------------------------------------------------------- the linear case


def test_linear_turbofan_keeps_the_papers_meaning():
    case = bomac.presets.turbofan("slc", t_end=1.0)
    for sig, design in ((case.plant.outputs, PAPER_X), (case.plant.inputs, PAPER_U)):
        np.testing.assert_array_equal(sig.trim_array, design)
        np.testing.assert_array_equal(sig.scale_array, design)
        assert sig.reference_is_scale
    res = case.simulate(record_every=10)
    df = res.to_pandas()
    # physical = design·(1 + y), the paper's (47) scaling, to rounding
    np.testing.assert_allclose(df["N_f (rpm)"], PAPER_X[0] * (1 + res.y[:, 0]), rtol=1e-15)
    np.testing.assert_allclose(df["v_A_8 (m²)"], PAPER_U[1] * (1 + res.v[:, 1]), rtol=1e-15)
    # percentages: 100·|y − r| as before
    idx = bomac.metrics.result_indices(res)
    want = 100 * np.abs(res.y[:, 1] - res.r[:, 1]).max()
    assert idx["N_c"]["max_dynamic_error_pct"] == want


def test_linear_actuator_limits_default_unchanged():
    lim = actuator_limits(W_f=(0.3, 1.2), A_8=(0.2, 0.35), W_f_rate=0.15, A_8_rate=0.02)
    np.testing.assert_allclose(lim["u_min"], [0.3, 0.2] / PAPER_U - 1, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lim["u_max"], [1.2, 0.35] / PAPER_U - 1, rtol=0, atol=1e-15)
    np.testing.assert_allclose(lim["u_rate"], [0.15, 0.02] / PAPER_U, rtol=1e-15)
    case = bomac.presets.turbofan("slc")
    assert actuator_limits(W_f=(0.3, 1.2), plant=case.plant)["u_min"][0] == lim["u_min"][0]


def test_case_file_declares_the_same_signals_as_the_preset():
    example = bomac.load_case("examples/turbofan_slc.toml")
    preset = bomac.presets.turbofan("slc")
    assert example.plant.outputs == preset.plant.outputs
    assert example.plant.inputs == preset.plant.inputs


# ----------------------------------------------------------------- the engine


def test_engine_run_starts_at_the_engines_own_trim(point):
    case = bomac.presets.turbofan("ma1.0-h10", plant="nonlinear", controller="fixed")
    res = bomac.simulate(case.plant, case.controller, np.zeros((201, 2)), dt=1e-3)
    df = res.to_pandas()
    first = df.iloc[0]
    assert first["W_f (kg/s)"] == pytest.approx(point["W_f"], rel=1e-14)
    assert first["A_8 (m²)"] == pytest.approx(point["A_8"], rel=1e-14)
    assert first["N_c (rpm)"] == pytest.approx(point["N_c"], rel=1e-14)
    assert first["N_f (rpm)"] == pytest.approx(point["N_f"], rel=1e-14)
    # ... not the paper's design values
    assert abs(first["W_f (kg/s)"] - PAPER_U[0]) > 0.3
    assert abs(first["A_8 (m²)"] - PAPER_U[1]) > 0.1
    # the actuator figure draws the same values
    fig = bomac.plot.actuators(res, case)
    for a, key in zip(fig.axes, ("W_f", "A_8")):
        for line in a.get_lines():
            assert line.get_ydata()[0] == pytest.approx(point[key], rel=1e-14)


def test_engine_signals_scale_is_design_speeds_fuel_and_its_own_a8d(engine, point):
    design = bomac.engine.trim()  # SLC, design fan speed: the design point
    assert engine.outputs.trim == (point["N_f"], point["N_c"])
    assert engine.outputs.scale == (design["N_f"], design["N_c"])
    assert engine.inputs.trim == (point["W_f"], point["A_8"])
    assert engine.inputs.scale == (design["W_f"], point["A_8_design"])
    assert engine.inputs.scale[1] != PAPER_U[1]


def test_engine_physical_values_are_the_engines_steady_state(engine):
    # Open loop, constant u = (+2 %, +5 %): at steady state the physical
    # W_f, A8 the result shows are inputs of a trim whose speeds are the
    # physical N_f, N_c the result shows. Wrong trims or scales (e.g. the
    # paper's 0.298058 m² for A8d) would not close this loop.
    u = np.array([0.02, 0.05])
    res = bomac.simulate(engine, pass_through(), np.tile(u, (12001, 1)), dt=1e-3, record_every=100)
    assert np.abs(res.y[-1] - res.y[-2]).max() < 1e-8  # settled
    end = res.to_pandas().iloc[-1]
    steady = bomac.engine.trim(
        *CONDITION, W_f=end["W_f (kg/s)"], A_8=end["A_8 (m²)"] / engine.trim()["A_8_design"]
    )
    assert end["N_f (rpm)"] == pytest.approx(steady["N_f"], abs=0.01)
    assert end["N_c (rpm)"] == pytest.approx(steady["N_c"], abs=0.01)


def test_to_pandas_in_both_unit_systems_by_hand(engine, point):
    res = bomac.simulate(engine, pass_through(), np.tile([0.01, -0.02], (301, 1)), dt=1e-3)
    phys, norm = res.to_pandas(), res.to_pandas(units="normalised")
    assert list(phys.columns[:6]) == [
        "N_f (rpm)",
        "r_N_f (rpm)",
        "N_f_m (rpm)",
        "N_c (rpm)",
        "r_N_c (rpm)",
        "N_c_m (rpm)",
    ]
    A8d, design = point["A_8_design"], bomac.engine.trim()  # design point: SLC, design N_f
    hand = {
        "N_c (rpm)": point["N_c"] + design["N_c"] * res.y[:, 1],
        "r_N_f (rpm)": point["N_f"] + design["N_f"] * res.r[:, 0],
        "W_f (kg/s)": point["W_f"] + design["W_f"] * res.u[:, 0],
        "v_A_8 (m²)": point["A_8"] + A8d * res.v[:, 1],
    }
    for column, want in hand.items():
        np.testing.assert_allclose(phys[column], want, rtol=1e-15, err_msg=column)
    np.testing.assert_array_equal(norm["N_c (normalised)"], res.y[:, 1])
    np.testing.assert_array_equal(norm["v_A_8 (normalised)"], res.v[:, 1])
    np.testing.assert_array_equal(phys["x1 (normalised)"], norm["x1 (normalised)"])
    np.testing.assert_array_equal(phys["T_4 (K)"], res.z[:, 0])
    with pytest.raises(bomac.InvalidInputError, match=r"^units: "):
        res.to_pandas(units="si")


def test_actuator_limits_on_the_engine_use_its_trim_and_a8d(engine, point):
    lo, hi = 0.95 * point["A_8"], 1.08 * point["A_8"]  # m²
    lim = actuator_limits(A_8=(lo, hi), W_f=(0.5, 0.9), W_f_rate=0.2, A_8_rate=0.01, plant=engine)
    A8d, W_fd = point["A_8_design"], bomac.engine.trim()["W_f"]
    np.testing.assert_allclose(
        lim["u_min"], [(0.5 - point["W_f"]) / W_fd, (lo - point["A_8"]) / A8d], rtol=1e-13
    )
    np.testing.assert_allclose(
        lim["u_max"], [(0.9 - point["W_f"]) / W_fd, (hi - point["A_8"]) / A8d], rtol=1e-13
    )
    np.testing.assert_allclose(lim["u_rate"], [0.2 / W_fd, 0.01 / A8d], rtol=1e-15)
    by_signals = actuator_limits(A_8=(lo, hi), signals=engine.inputs)
    np.testing.assert_array_equal(by_signals["u_max"][1], lim["u_max"][1])
    # The limit holds in m²: drive A8 open loop past it.
    limited = engine.replace(**actuator_limits(A_8=(lo, hi), plant=engine))
    u = np.array([0.0, 0.3])
    res = bomac.simulate(limited, pass_through(), np.tile(u, (3001, 1)), dt=1e-3)
    a8 = res.to_pandas()["A_8 (m²)"].to_numpy()
    assert a8.max() == pytest.approx(hi, rel=1e-12) and res.u_at_limit[-1, 1]


def test_actuator_limits_refuses_a_plant_of_other_inputs():
    tank = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-20.0, eps=0.1)
    with pytest.raises(bomac.InvalidInputError, match=r"^plant: must have the turbofan's"):
        actuator_limits(W_f=(0.1, 0.2), plant=tank)
    with pytest.raises(bomac.InvalidInputError, match=r"^A_8: must have min < max"):
        actuator_limits(A_8=(0.2, 0.1))


# ------------------------------------------------------- a zero-trim angle


@pytest.fixture(scope="module")
def roll():
    """A roll angle φ in degrees: trim 0, scale 57.29578 deg per normalised unit
    (one radian), percentages of a 30° reference."""
    plant = bomac.Plant(
        A=[[-2.0]],
        B=[[2.0]],
        M=-20.0,
        eps=0.1,
        output_names=["phi"],
        output_units=["deg"],
        output_scale=[57.29578],
        output_reference=[30.0],
    )
    ctrl = bomac.Fixed(A=[[-2.0]], B=[[2.0]], Am=[[-4.0]], Bm=[[4.0]])
    t, r = bomac.commands.step(dt=1e-3, t_end=3.0, t_step=0.5, amplitude=[0.2])
    case = bomac.Case(plant=plant, controller=ctrl, dt=1e-3, t=t, r=r, name="roll")
    return case, case.simulate()


def test_zero_trim_angle_plots_around_zero(roll):
    case, res = roll
    fig = bomac.plot.response(res, case)
    top = fig.axes[0]
    command = top.get_lines()[0].get_ydata()
    np.testing.assert_allclose(command, 57.29578 * res.r[:, 0], rtol=1e-15)
    assert command[0] == 0.0 and command[-1] == pytest.approx(11.459156)
    lo, hi = top.get_ylim()
    assert lo < 1.0 and hi < 20.0  # around 0°, not around 57.3°


def test_zero_trim_angle_tabulates_around_zero_with_percentages_of_the_reference(roll):
    _, res = roll
    df = res.to_pandas()
    np.testing.assert_allclose(df["phi (deg)"], 57.29578 * res.y[:, 0], rtol=1e-15)
    assert df["phi (deg)"].iloc[0] == 0.0
    idx = bomac.metrics.result_indices(res)["phi"]
    err = 57.29578 * (res.y[:, 0] - res.r[:, 0])  # deg
    assert idx["MAE"] == pytest.approx(np.abs(err).mean(), rel=1e-12)
    assert idx["max_dynamic_error_pct"] == pytest.approx(100 * np.abs(err).max() / 30.0, rel=1e-12)
