"""Sweeps: indices equal separate simulate runs, worker count does not change
results, divergence is flagged, memory holds one chunk at a time. The lane
path (several cases per SIMD lane group) is in test_sweep_lanes.py; the
cases here with the fixed gains or sensor noise run alone, on the scalar path."""

import sys

import numpy as np
import pytest

import bomac
from bomac.metrics import INDEX_NAMES, tracking_indices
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
    plant, ctrl, r, dt = own_plant(), own_controller("fixed"), own_command(), 2e-3
    unstable = plant.A + 8.0 * np.eye(2)
    cases = [{"plant.eps": 0.1}, {"plant.A": unstable}, {"plant.eps": 0.07}]
    res = bomac.sweep(plant, ctrl, r, dt, cases=cases, progress=False)
    assert res.diverged.tolist() == [False, True, False]
    with pytest.raises(bomac.SimulationDiverged) as err:
        bomac.simulate(plant.replace(A=unstable), ctrl, r, dt=dt)
    assert 1.0 < err.value.t < 7.0 and res.diverged_t[1] == err.value.t
    for name in INDEX_NAMES:
        assert np.isnan(res.metrics[name][1]).all(), name
    for i in (0, 2):
        assert_equals_result_indices(res, i, plant.replace(eps=cases[i]["plant.eps"]), ctrl, r, dt)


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
        bomac.sweep(
            case.plant, case.controller, case.r, case.dt, grid={"gamma": [1]}, progress=False
        )
    with pytest.raises(bomac.InvalidInputError, match=r"^cases\b"):
        bomac.sweep(
            case.plant,
            case.controller,
            case.r,
            case.dt,
            cases=[{"controller.nonexistent": 1}],
            progress=False,
        )
    with pytest.raises(bomac.InvalidInputError, match=r"^workers\b"):
        bomac.sweep(
            case.plant,
            case.controller,
            case.r,
            case.dt,
            grid={"controller.gamma": [0.0]},
            workers=0,
            progress=False,
        )
    with pytest.raises(bomac.InvalidInputError, match=r"^grid\b"):
        bomac.sweep(case.plant, case.controller, case.r, case.dt, progress=False)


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
    import distributed

    grid = {"controller.gamma": [0.0, 0.005, 0.01, 0.02]}
    local = sweep_of(case, grid=grid)
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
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
            bomac.sweep(
                case.plant,
                case.controller,
                case.r,
                case.dt,
                scale=bad,
                progress=False,
                grid={"controller.gamma": [0.0]},
            )
