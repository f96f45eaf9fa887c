"""Sweeps: indices equal separate simulate runs, worker count does not change
results, divergence is flagged, memory holds one chunk at a time. Cases with
the fixed gains or sensor noise run alone, on the scalar path; most
adaptive-law cases run four at a time in SIMD lanes (the lane path, last
section): every index still equals the one computed from a separate
``simulate`` run, for each law, case counts that are not multiples of four,
cases the lanes leave to the scalar path (sensor noise), a case diverging
mid-run beside others, and the parameter bounds put back after each step.
"""

import sys
from types import SimpleNamespace

import numpy as np
import pytest

import adversarial_case as adv
import bomac
from bomac.metrics import INDEX_NAMES, tracking_indices
from builders import local_cluster
from sweep_checks import (
    assert_diverges_mid_run_beside_the_others,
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
    # The full 30 s mission: every case flies it (squeezed to 3.5 s, to the
    # plant's own idle, BOMAC diverges at some γ and ε).
    return bomac.presets.turbofan("slc", dt=2e-3)


def test_sweep_metrics_equal_separate_simulate_runs(case):
    grid = {"controller.gamma": [0.0, 0.005, 0.05], "plant.eps": [0.1, 0.06]}
    res = case_sweep(case, grid=grid)
    assert len(res) == 6 and not res.diverged.any()
    np.testing.assert_array_equal(res.params["controller.gamma"], [0, 0, 0.005, 0.005, 0.05, 0.05])
    for i, c in enumerate(res.cases):
        plant = case.plant.replace(eps=c["plant.eps"])
        ctrl = case.controller.replace(gamma=c["controller.gamma"])
        want = direct_indices(plant, ctrl, case)
        for name in bomac._sweep.SWEEP_INDICES:
            # Same trajectory (same Rust step), sums in a different order: round-off only.
            np.testing.assert_allclose(res.metrics[name][i], want[name], rtol=rtol(name))


def test_the_sweep_indices_are_the_whole_run_indices_named_once():
    from bomac import _core

    assert bomac._sweep.SWEEP_INDICES == INDEX_NAMES == _core.INDEX_NAMES
    assert "max_abs_error" not in INDEX_NAMES


@pytest.mark.parametrize(
    "kind, cases",
    [
        # The fixed gains: no lane kernel, every case runs alone.
        ("fixed", [{"plant.eps": 0.1}, {"plant.eps": 0.07}, {"plant.B": 1.2 * own_plant().B}]),
        # BOMAL with sensor noise (seeded, so simulate draws the same): alone.
        (
            "bomac",
            [{"plant.noise_std": [1e-4, 2e-4]}, {"plant.noise_std": 3e-4, "plant.eps": 0.08}],
        ),
    ],
)
def test_scalar_path_indices_equal_result_indices_of_simulate(kind, cases):
    # The tests' own plant (percentages of values other than its scales) and
    # a command with a step, ramps and holds.
    plant, ctrl, r, dt = own_plant(), own_controller(kind), own_command(), 2e-3
    res = bomac.sweep(plant, ctrl, r, dt, cases=cases, progress=False)
    assert not res.diverged.any() and res.output_units == ("bar", "K")
    for i, c in enumerate(cases):
        case_plant = plant.replace(**{k.split(".")[1]: v for k, v in c.items()})
        assert_equals_result_indices(res, i, case_plant, ctrl, r, dt)
    # Every index is at work.
    assert (res.metrics["overshoot_pct"] > 0).all()
    assert (res.metrics["final_steady_state_error_pct"] > 0).all()


def test_scalar_path_case_diverging_mid_run_has_nan_indices():
    plant = own_plant()
    cases = [{"plant.eps": 0.1}, {"plant.A": plant.A + 8.0 * np.eye(2)}, {"plant.eps": 0.07}]
    assert_diverges_mid_run_beside_the_others(plant, own_controller("fixed"), cases)


def test_percentages_follow_scale_reference_window_and_tol_as_tracking_indices():
    plant, ctrl, r, dt = own_plant(), own_controller("fixed"), own_command(), 2e-3
    sim = bomac.simulate(plant, ctrl, r, dt=dt)
    for kw, ref_kw in [
        # Another scale: units unknown, percentages of that scale.
        (dict(scale=[2.0, 3.0]), {}),
        (dict(scale=[2.0, 3.0], reference=[1.5, 9.0]), dict(reference_values=[1.5, 9.0])),
        (dict(steady_window=0.3, tol=1e-3), dict(steady_window=0.3, tol=1e-3)),
    ]:
        scale = kw.get("scale", plant.outputs.scale)
        if "scale" not in kw:
            ref_kw.setdefault("reference_values", plant.outputs.reference)
        res = bomac.sweep(plant, ctrl, r, dt, cases=[{}], progress=False, **kw)
        want = tracking_indices(sim.t, sim.y, sim.r, scale, ("p", "T"), **ref_kw)
        for name in INDEX_NAMES:
            got = res.metrics[name][0]
            np.testing.assert_allclose(got, [want[o][name] for o in "pT"], rtol=1e-9, err_msg=name)
    with pytest.raises(bomac.InvalidInputError, match=r"^reference\b"):
        bomac.sweep(plant, ctrl, r, dt, cases=[{}], reference=[1.0, 0.0], progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^steady_window\b"):
        bomac.sweep(plant, ctrl, r, dt, cases=[{}], steady_window=0.0, progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^tol\b"):
        bomac.sweep(plant, ctrl, r, dt, cases=[{}], tol=-1.0, progress=False)


def test_a_command_without_a_hold_has_nan_steady_state_errors():
    plant, ctrl, dt = own_plant(), own_controller("fixed"), 2e-3
    r = np.outer(np.arange(501) * dt, [0.1, -0.05])  # a ramp from start to end
    res = bomac.sweep(plant, ctrl, r, dt, cases=[{}], progress=False)
    assert np.isnan(res.metrics["steady_state_error_pct"]).all()
    assert np.isnan(res.metrics["final_steady_state_error_pct"]).all()
    assert (res.metrics["overshoot_pct"] == 0).all()
    assert_equals_result_indices(res, 0, plant, ctrl, r, dt)


@pytest.mark.parametrize("kind", ["bomac", "ocm", "mrac"])
def test_scalar_overrides_run_the_law_a_rebuilt_controller_gives(kind, monkeypatch):
    # A γ (× κ) grid changes the Rust law's copy instead of building each
    # controller; the indices must be those of controllers built anew, bit
    # for bit, and a bad value must be refused with the same message.
    case = bomac.presets.turbofan("slc", controller=kind, t_end=2.0, dt=2e-3)
    grid = {"controller.gamma": [0.0, 0.004, 0.02]}
    if kind == "bomac":
        grid["controller.kappa"] = [0.0, 0.01]
    bad = {"controller.gamma": [0.01, -1.0]}

    def run_both():
        res = sweep_of(case, grid=grid, workers=1)
        with pytest.raises(bomac.InvalidInputError) as err:
            sweep_of(case, grid=bad)
        return res, str(err.value)

    quick, quick_err = run_both()
    from bomac.controllers import Controller

    monkeypatch.setattr(Controller, "_scalar_changes", lambda self, changes: None)
    built, built_err = run_both()
    assert quick_err == built_err and quick_err.startswith("cases: case 1 (")
    assert "gamma: must be" in quick_err
    for name in quick.metrics:
        assert np.array_equal(quick.metrics[name], built.metrics[name]), name
    assert len(set(quick.metrics["MAE"][:, 0])) == len(quick)  # every case differs


def test_worker_count_does_not_change_results(case):
    grid = {"controller.kappa": np.linspace(0.0, 0.02, 5)}
    one = sweep_of(case, grid=grid, workers=1)
    two = sweep_of(case, grid=grid, workers=2, chunk_size=3)
    for name in one.metrics:
        assert np.array_equal(one.metrics[name], two.metrics[name])


def test_diverging_case_is_flagged_and_the_others_complete():
    case = bomac.presets.turbofan("slc", controller="fixed", t_end=35.0, dt=2e-3)
    B = case.plant.B
    res = sweep_of(case, cases=[{"plant.B": B}, {"plant.B": -B}, {"plant.B": 0.8 * B}])
    assert res.diverged.tolist() == [False, True, False]
    assert 0 < res.diverged_t[1] < 35.0 and np.isnan(res.diverged_t[[0, 2]]).all()
    assert np.isnan(res.metrics["MAE"][1]).all()
    assert np.isfinite(res.metrics["MAE"][[0, 2]]).all()
    # The same divergence time as simulate reports.
    with pytest.raises(bomac.SimulationDiverged) as err:
        bomac.simulate(case.plant.replace(B=-B), case.controller, case.r, dt=case.dt)
    assert err.value.t == pytest.approx(res.diverged_t[1], abs=1e-12)


def test_sweep_rejects_bad_names_and_sizes(case):
    with pytest.raises(bomac.InvalidInputError, match=r"^grid\b"):
        sweep_of(case, grid={"gamma": [1]})
    with pytest.raises(bomac.InvalidInputError, match=r"^cases\b"):
        sweep_of(case, cases=[{"controller.nonexistent": 1}])
    with pytest.raises(bomac.InvalidInputError, match=r"^workers\b"):
        sweep_of(case, grid={"controller.gamma": [0.0]}, workers=0)
    with pytest.raises(bomac.InvalidInputError, match=r"^grid\b"):
        sweep_of(case)


@pytest.mark.parametrize("study", ["sweep", "monte_carlo"])
def test_a_study_holds_one_chunk_of_plants_and_controllers_at_a_time(study, monkeypatch):
    import gc
    import weakref

    from bomac.controllers import Controller
    from bomac.plant import ActuatedPlant

    # By identity: plants and controllers compare (and hash) by their contents.
    alive: weakref.WeakValueDictionary = weakref.WeakValueDictionary()
    for cls in (ActuatedPlant, Controller):

        def replace(self, _real=cls.replace, **changes):
            made = _real(self, **changes)
            alive[id(made)] = made
            return made

        monkeypatch.setattr(cls, "replace", replace)
    module = sys.modules["bomac._sweep"]
    seen = []

    def run_chunk(pairs, *args, _real=module._run_chunk):
        gc.collect()
        seen.append((len(pairs), len(alive)))
        return _real(pairs, *args)

    monkeypatch.setattr(module, "_run_chunk", run_chunk)
    short = bomac.presets.turbofan("slc", t_end=0.004)
    if study == "sweep":
        res = bomac.sweep(
            short.plant,
            short.controller,
            short.r,
            short.dt,
            workers=1,
            grid={"controller.gamma": np.linspace(0, 0.01, 300)},
            chunk_size=25,
            progress=False,
        )
    else:
        res = bomac.monte_carlo(short, n=300, seed=2, workers=1, chunk_size=25, progress=False)
    assert len(res) == 300 and [n for n, _ in seen] == [25] * 12
    # This chunk's cases, and at most the last case built when all were checked.
    assert max(n for _, n in seen) <= 25 + 1, seen


def test_default_chunks_stay_small_whatever_the_case_count():
    spans = sys.modules["bomac._sweep"]._spans
    for total, workers in ((10, 2), (1_600, 2), (200_000, 2), (10**7, 1)):
        sizes = [b - a for a, b in spans(total, workers, None)]
        assert sum(sizes) == total and max(sizes) <= 128 * workers  # the documented cap
        assert all(s % workers == 0 for s in sizes[:-1])


@pytest.mark.requires("pandas")
def test_to_pandas_has_a_row_per_case(case):
    import pandas as pd

    res = sweep_of(case, grid={"controller.gamma": [0.0, 0.01]}, output_names=case.output_names)
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 2
    assert df["MAE_N_f"].tolist() == res.metrics["MAE"][:, 0].tolist()


@pytest.mark.requires("distributed")
def test_dask_local_cluster_gives_identical_results(case):
    grid = {"controller.gamma": [0.0, 0.005, 0.01, 0.02]}
    local = sweep_of(case, grid=grid)
    with local_cluster(2) as client:
        remote = sweep_of(case, grid=grid, executor=client.get_executor(), chunk_size=1, workers=1)
        # The chunks really ran in the worker processes.
        assert len(client.scheduler_info()["workers"]) == 2
    for name in local.metrics:
        assert np.array_equal(local.metrics[name], remote.metrics[name])


def test_heatmap_labels_each_index_in_its_unit():
    import bomac.plot

    plant, ctrl, dt = own_plant(), own_controller(), 2e-3
    r = own_command()[:1001]
    grid = {"controller.gamma": [0.0, 0.01], "controller.kappa": [0.0, 0.01]}
    res = bomac.sweep(plant, ctrl, r, dt, grid=grid, progress=False)
    names = list(grid)
    for index, unit in [("MAE", "(bar)"), ("ITAE", "(bar·s²)"), ("overshoot_pct", "(%)")]:
        fig = bomac.plot.sweep_heatmap(res, *names, index=index)
        assert fig.axes[1].get_ylabel() == f"{index} of p {unit}", index


def test_a_scale_that_is_not_positive_is_refused():
    # Found by an adversarial pass: scale=[0.0] gave MAE, RMSE, IAE, ITAE of 0.
    case = bomac.presets.turbofan("slc", t_end=0.05)
    for bad in ([0.0, 1.0], [-1.0, 1.0]):
        with pytest.raises(bomac.InvalidInputError, match="^scale: must be > 0"):
            sweep_of(case, scale=bad, grid={"controller.gamma": [0.0]})


# -------------------------------------------------------------- the lane path
# Most adaptive-law cases run four at a time in SIMD lanes.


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
    plant = own_plant()
    cases = [{"plant.eps": e} for e in (0.1, 0.09, 0.08, 0.07)]
    cases[1] = {"plant.A": plant.A + 8.0 * np.eye(2)}
    assert_diverges_mid_run_beside_the_others(plant, own_controller(), cases)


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
    with pytest.raises(bomac.InvalidInputError, match=r"^BOMAC_SIMD: must be 'auto', 'baseline'"):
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
