"""A user's own plant with more states than tracked outputs, end to end:
reference model from the helper, BOMAC, a step command, indices on y = C x,
figures and text with the case's own names and units; the package against
the independent NumPy reference to 1e-10."""

import json
import warnings

import numpy as np
import pytest

import bomac
from bomac.cli import main
from builders import plant_3x2x2, plant_4x1x1
from reference_numpy import ref_simulate

#: Relative agreement with the reference: both run the same RK4 in float64, so
#: only the order of floating-point operations differs (measured ~1e-15).
TOL = 1e-10


#: plant, reference poles, step, adaptation rate (the lag chain's states are up
#: to 24× its output at DC, so it takes slower adaptation).
CASES = {
    "3x2x2": (plant_3x2x2, [-3.0, -4.0, -5.0], dict(t_step=0.2, amplitude=[0.1, -0.05]), 50.0),
    "4x1x1": (plant_4x1x1, [-2.0, -3.0, -4.0, -5.0], dict(t_step=0.2, amplitude=[0.1]), 10.0),
}


def build(name):
    make, poles, step, gain = CASES[name]
    A, B, C = make()
    n, m = B.shape
    Am, Bm = bomac.reference_model(A, B, C, poles=poles)
    q = C.shape[0]
    ctrl_kw = dict(
        A=A,
        B=B,
        M=-20.0,
        eps=0.1,
        Am=Am,
        Bm=Bm,
        Q=10.0,
        W=100.0,
        Gamma_x=gain,
        Gamma_r=gain,
        Gamma_Omega=gain,
        Gamma_Lambda=gain / 2,
        gamma=0.01,
        kappa=0.01,
    )
    omega = 0.2 * np.arange(1, n * m + 1).reshape(n, m) / (n * m)
    plant = bomac.Plant(
        A=A,
        B=B,
        M=-20.0,
        eps=0.08,
        Omega=omega,
        Lambda=0.9,
        C=C,
        output_names=[f"level{i}" for i in range(q)],
        output_units=["mm"] * q,
        output_scale=[50.0] * q,
    )
    t, r = bomac.commands.step(dt=1e-3, t_end=3.0, **step)
    return ctrl_kw, plant, t, r


@pytest.mark.parametrize("name", CASES)
def test_runs_match_the_reference_with_outputs(name):
    ctrl_kw, plant, t, r = build(name)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no matching warning: the reference model matches
        ctrl = bomac.Bomac(**ctrl_kw)
    res = bomac.simulate(plant, ctrl, r, dt=1e-3)
    ref = ref_simulate(
        plant.A,
        plant.B,
        plant.eps,
        plant.M,
        plant.Omega,
        plant.Lambda,
        r=r,
        dt=1e-3,
        **{k: v for k, v in ctrl_kw.items()},
    )
    scale = max(1.0, float(np.abs(ref["x"]).max()))
    assert np.abs(res.x - ref["x"]).max() / scale < TOL
    y_ref = ref["x"] @ plant.C.T
    assert res.y.shape == (len(t), plant.q)
    assert np.abs(res.y - y_ref).max() / scale < TOL
    assert np.abs(res.y_m - ref["x_m"] @ plant.C.T).max() / scale < TOL
    # The output moves toward the step (the reference model has unit DC gain).
    assert np.all(res.y[-1] * r[-1] > 0.2 * r[-1] ** 2)


@pytest.mark.parametrize("name", CASES)
def test_indices_are_on_y_in_the_case_units(name):
    ctrl_kw, plant, t, r = build(name)
    res = bomac.simulate(plant, bomac.Bomac(**ctrl_kw), r, dt=1e-3)
    idx = bomac.metrics.result_indices(res)
    assert list(idx) == list(plant.outputs.names)
    for j, out in enumerate(plant.outputs.names):
        e = 50.0 * (res.y[:, j] - r[:, j])
        assert idx[out]["MAE"] == pytest.approx(np.abs(e).mean(), rel=1e-12)
        assert idx[out]["RMSE"] == pytest.approx(np.sqrt((e**2).mean()), rel=1e-12)
    with pytest.raises(bomac.InvalidInputError, match=r"^y: .*res\.y"):
        bomac.metrics.tracking_indices(res.t, res.x, res.r, [1.0] * plant.q)


def test_sweep_and_realtime_work_with_fewer_outputs_than_states():
    ctrl_kw, plant, t, r = build("3x2x2")
    ctrl = bomac.Bomac(**ctrl_kw)
    sw = bomac.sweep(plant, ctrl, r, 1e-3, grid={"controller.gamma": [0.0, 0.01]}, progress=False)
    assert sw.metrics["MAE"].shape == (2, 2) and sw.output_names == ("level0", "level1")
    assert sw.output_units == ("mm", "mm")
    res = bomac.simulate(plant, ctrl.replace(gamma=0.0), r, dt=1e-3)
    e = np.abs(res.y - res.r) * 50.0
    np.testing.assert_allclose(sw.metrics["MAE"][0], e.mean(axis=0), rtol=1e-12)
    loop = bomac.ClosedLoop(plant, ctrl, dt=1e-3)
    x = [loop.step(rk) for rk in r[:50]]
    zero = bomac.simulate(plant, ctrl, r[:51], dt=1e-3, hold="zero")
    np.testing.assert_array_equal(np.array(x), zero.x[1:])


def _case_toml(tmp_path, name="3x2x2"):
    """The case as a file: the 3×2×2 plant tracks a level and a temperature,
    the 4×1×1 lag chain one level."""
    make, poles, step, gain = CASES[name]
    A, B, C = make()
    Am, Bm = bomac.reference_model(A, B, C, poles=poles)
    q = C.shape[0]
    knots = [[0.0] * q, [0.0] * q, step["amplitude"], step["amplitude"]]
    names, units, values = (["level", "temperature"], ["mm", "degC"], [50.0, 20.0])
    names, units, values = names[:q], units[:q], values[:q]

    def mat(M):
        return (
            "["
            + ", ".join(
                "[" + ", ".join(repr(float(v)) for v in row) + "]" for row in np.atleast_2d(M)
            )
            + "]"
        )

    text = f"""
[case]
name = "tank"
dt = 0.001
t_end = 0.6

[plant]
A = {mat(A)}
B = {mat(B)}
C = {mat(C)}
M = -20.0
eps = 0.1

[controller]
kind = "bomac"
A = {mat(A)}
B = {mat(B)}
M = -20.0
eps = 0.1
Am = {mat(Am)}
Bm = {mat(Bm)}
Q = 10.0
W = 100.0
Gamma_x = {gain}
Gamma_r = {gain}
Gamma_Omega = {gain}
Gamma_Lambda = {gain / 2}
gamma = 0.01
kappa = 0.01

[command]
t = [0.0, 0.2, 0.201, 0.6]
r = {mat(knots)}

[output]
names = {names!r}
units = {units!r}
design_values = {values!r}
""".replace("'", '"')
    path = tmp_path / f"tank{name}.toml"
    path.write_text(text)
    return path


def test_the_lag_chain_runs_from_a_case_file_through_the_cli(tmp_path, capsys):
    path = _case_toml(tmp_path, "4x1x1")
    case = bomac.load_case(path)
    assert (case.plant.n, case.plant.m, case.plant.q) == (4, 1, 1)
    out = tmp_path / "chain"
    assert main(["run", "--config", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "rpm" not in text and "level" in text and "mm" in text
    doc = json.loads((out / "indices.json").read_text())
    idx = bomac.metrics.result_indices(case.simulate())
    assert doc["indices"][0]["MAE"] == pytest.approx(idx["level"]["MAE"], rel=1e-12)


def test_case_file_and_cli_speak_the_case_units_never_rpm(tmp_path, capsys):
    path = _case_toml(tmp_path)
    case = bomac.load_case(path)
    assert case.plant.q == 2 and case.plant.n == 3
    assert case.outputs.units == ("mm", "degC")
    out = tmp_path / "out"
    assert main(["run", "--config", str(path), "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "rpm" not in text and "N_f" not in text and "paper" not in text.lower()
    assert "level" in text and "degC" in text
    doc = json.loads((out / "indices.json").read_text())
    assert [row["output"] for row in doc["indices"]] == ["level", "temperature"]
    res = case.simulate()
    idx = bomac.metrics.result_indices(res)
    assert doc["indices"][0]["MAE"] == pytest.approx(idx["level"]["MAE"], rel=1e-12)
    assert (out / "response.png").stat().st_size > 10_000
    assert "rpm" not in (out / "indices.csv").read_text()
    sw = tmp_path / "sw"
    assert (
        main(
            [
                "sweep",
                "--config",
                str(path),
                "--grid",
                "controller.gamma=0:0.01:2",
                "--out",
                str(sw),
                "--no-progress",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "rpm" not in text and "mm" in text
    assert (
        (sw / "sweep.csv")
        .read_text()
        .splitlines()[0]
        .endswith("final_steady_state_error_pct_temperature")
    )


def test_figures_carry_the_case_names_and_units(tmp_path):
    import bomac.plot

    case = bomac.load_case(_case_toml(tmp_path))
    res = case.simulate()
    fig = bomac.plot.response(res, case)
    labels = [a.get_ylabel() for a in fig.axes]
    assert labels[0] == "level (mm)" and labels[1] == "temperature (degC)"
    assert all("rpm" not in lab and "N_" not in lab for lab in labels)
    fig = bomac.plot.actuators(res, case)
    assert [a.get_ylabel() for a in fig.axes] == ["u1 (normalised)", "u2 (normalised)"]
    fig = bomac.plot.comparison({"bomac": res}, case)
    assert "rpm" not in " ".join(a.get_ylabel() for a in fig.axes)
