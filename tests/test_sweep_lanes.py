"""Sweeps run most adaptive-law cases four at a time in SIMD lanes: every
index still equals the one computed from a separate ``simulate`` run, for each
law, case counts that are not multiples of four, cases the lanes leave to the
scalar path (sensor noise), a case diverging mid-run beside others, and the
parameter bounds put back after each step."""

from types import SimpleNamespace

import numpy as np
import pytest

import adversarial_case as adv
import bomac
from bomac.metrics import INDEX_NAMES
from sweep_checks import (
    assert_equals_result_indices,
    case_sweep,
    direct_indices,
    own_command,
    own_controller,
    own_plant,
    rtol,
    sweep_of,
)


@pytest.fixture(scope="module")
def case():
    # The full 30 s mission: every case flies it (squeezed to 3 s, to the
    # plant's own idle, BOMAC diverges in some).
    return bomac.presets.turbofan("slc", dt=2e-3)


@pytest.mark.parametrize("law", ["bomac", "ocm", "mrac"])
def test_every_law_equals_separate_simulate_runs(case, law):
    ctrl = bomac.presets.turbofan("slc", controller=law, dt=2e-3).controller
    # 7 cases (a group of 4 and one of 3) varying the plant, each case's own
    # lane parameters; the last with sensor noise, which runs on its own.
    B = case.plant.B
    cases = [{"plant.eps": e, "plant.B": s * B} for e, s in [(0.1, 1.0), (0.06, 0.9), (0.08, 1.1)]]
    cases += [{"plant.u_max": [0.05, 0.2], "plant.u_rate": [0.3, 0.5]}, {"plant.eps": 0.05}]
    cases += [{"plant.Omega": 0.2 * np.eye(2)}, {"plant.noise_std": [1e-4, 1e-4]}]
    res = case_sweep(case, ctrl, cases=cases)
    assert not res.diverged.any()
    for i, c in enumerate(cases):
        want = direct_indices(case.plant.replace(**{k[6:]: v for k, v in c.items()}), ctrl, case)
        for name in bomac._sweep.SWEEP_INDICES:
            # The same floating-point steps; the indices' sums are in another order.
            np.testing.assert_allclose(res.metrics[name][i], want[name], rtol=rtol(name))


def test_lane_path_indices_equal_result_indices_of_simulate():
    # The tests' own plant (percentages of values other than its scales), a
    # command with a step, ramps and holds, and 6 BOMAL cases of one
    # structure: a lane group of 4 and one of 2.
    plant, ctrl, r, dt = own_plant(), own_controller(), own_command(), 2e-3
    grid = {"controller.gamma": [0.0, 0.005, 0.02], "plant.eps": [0.1, 0.07]}
    res = bomac.sweep(plant, ctrl, r, dt, grid=grid, progress=False)
    assert not res.diverged.any() and len(res) == 6
    for i, c in enumerate(res.cases):
        case_plant = plant.replace(eps=c["plant.eps"])
        assert_equals_result_indices(
            res, i, case_plant, ctrl.replace(gamma=c["controller.gamma"]), r, dt
        )
    assert (res.metrics["overshoot_pct"] > 0).all()
    assert (res.metrics["final_steady_state_error_pct"] > 0).all()


def test_lane_path_case_diverging_mid_run_has_nan_indices_beside_the_others():
    plant, ctrl, r, dt = own_plant(), own_controller(), own_command(), 2e-3
    unstable = plant.A + 8.0 * np.eye(2)
    cases = [{"plant.eps": e} for e in (0.1, 0.09, 0.08, 0.07)]
    cases[1] = {"plant.A": unstable}
    res = bomac.sweep(plant, ctrl, r, dt, cases=cases, progress=False)
    assert res.diverged.tolist() == [False, True, False, False]
    with pytest.raises(bomac.SimulationDiverged) as err:
        bomac.simulate(plant.replace(A=unstable), ctrl, r, dt=dt)
    assert 1.0 < err.value.t < 7.0 and res.diverged_t[1] == err.value.t
    for name in INDEX_NAMES:
        assert np.isnan(res.metrics[name][1]).all(), name
    for i in (0, 2, 3):
        assert_equals_result_indices(res, i, plant.replace(eps=cases[i]["plant.eps"]), ctrl, r, dt)


def test_a_case_diverging_mid_run_leaves_the_others_in_its_lanes(case):
    A, B = case.plant.A, case.plant.B
    # The second case's plant is far too unstable for its slow actuator: it
    # diverges at some step; the three beside it in its lane group go on.
    plants = [{"plant.B": s * B} for s in (1.0, 1.0, 0.8, 1.2, 0.9)]
    plants[1] = {"plant.A": A + 15.0 * np.eye(2)}
    res = sweep_of(case, cases=plants, scale=case.design_x)
    assert res.diverged.tolist() == [False, True, False, False, False]
    with pytest.raises(bomac.SimulationDiverged) as err:
        bomac.simulate(
            case.plant.replace(A=A + 15.0 * np.eye(2)), case.controller, case.r, dt=case.dt
        )
    assert 0 < err.value.t < case.t[-1]
    assert res.diverged_t[1] == err.value.t
    assert np.isnan(res.metrics["MAE"][1]).all()
    for i in (0, 2, 3, 4):
        want = direct_indices(case.plant.replace(B=plants[i]["plant.B"]), case.controller, case)
        np.testing.assert_allclose(res.metrics["ITAE"][i], want["ITAE"], rtol=1e-12)


def test_bomac_simd_picks_the_kernel_build_and_refuses_what_it_cannot_run(case, monkeypatch):
    grid = {"controller.gamma": [0.0, 0.004, 0.02], "controller.kappa": [0.0, 0.01]}
    default = sweep_of(case, grid=grid).metrics["MAE"]
    ran = []
    for name in ("auto", "baseline", "avx2", "avx512"):
        monkeypatch.setenv("BOMAC_SIMD", name)
        try:
            mae = sweep_of(case, grid=grid).metrics["MAE"]
        except bomac.InvalidInputError as err:
            # Only a build this CPU lacks may be refused, and by the variable's name.
            assert name in ("avx2", "avx512") and err.name == "BOMAC_SIMD"
            assert str(err).startswith(f"BOMAC_SIMD: this CPU does not run the {name} build")
            continue
        ran.append(name)
        # Every build runs each case's own steps: equal within the last bits.
        np.testing.assert_allclose(mae, default, rtol=1e-12)
        if name == "auto":
            assert np.array_equal(mae, default)
    assert ran[:2] == ["auto", "baseline"]
    monkeypatch.setenv("BOMAC_SIMD", "sse9")
    with pytest.raises(bomac.InvalidInputError, match=r"^BOMAC_SIMD: must be auto, baseline"):
        sweep_of(case, grid=grid)


@pytest.mark.filterwarnings("ignore::bomac.DesignWarning")
def test_the_parameter_bounds_act_in_the_lanes_as_in_separate_simulate_runs():
    # tests/support/adversarial_case.py: without the post-step bound theta_max = 0.9
    # is overshot at this step (|Lambda_hat - I| up to 1.14, Lambda_hat_ii < 0).
    dt = 1e-3
    case = SimpleNamespace(
        plant=adv.plant(), r=adv.command(dt), dt=dt, design_x=np.ones(2), output_names=("y1", "y2")
    )
    ctrl = adv.controller(theta_max=0.9, lambda_bounds=(0.25, 1.6))
    # 6 cases with both bounds (a lane group of 4 and one of 2), 3 with the
    # ball alone (another lane key), each with its own rates and gamma, kappa.
    cases = [
        {"controller.gamma": 0.005 * (1 + s), "controller.kappa": 0.005 * (1 - s / 2)}
        for s in np.linspace(0.0, 1.0, 6)
    ]
    cases += [
        {"controller.lambda_bounds": None, "controller.Gamma_Lambda": g} for g in (150, 120, 180)
    ]
    res = case_sweep(case, ctrl, cases=cases)
    plant = case.plant
    assert res.diverged.sum() == 0
    for i, c in enumerate(cases):
        one = ctrl.replace(**{k[11:]: v for k, v in c.items()})
        run = bomac.simulate(plant, one, case.r, dt=dt)
        # The bounds act in every case.
        assert np.all(adv.max_norms(run)[1:] >= 0.9 * (1 - 1e-9))
        assert np.all(adv.max_norms(run) <= 0.9 * (1 + 1e-12))
        if i < 6:
            assert adv.lambda_diagonal(run).min() == 0.25
        want = direct_indices(plant, one, case)
        for name in bomac._sweep.SWEEP_INDICES:
            np.testing.assert_allclose(res.metrics[name][i], want[name], rtol=1e-12)
