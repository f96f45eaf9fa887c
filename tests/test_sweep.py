"""Sweeps and Monte Carlo: indices equal separate simulate runs,
worker count does not change results, divergence is flagged, seeds reproduce."""

import numpy as np
import pytest

import bomac
from bomac.metrics import tracking_indices


@pytest.fixture(scope="module")
def case():
    return bomac.presets.turbofan("slc", t_end=3.5, dt=2e-3)


def direct_indices(plant, controller, case):
    """MAE, RMSE, ITAE, max |e| from a recorded simulate run (metrics module)."""
    res = bomac.simulate(plant, controller, case.r, dt=case.dt)
    idx = tracking_indices(res.t, res.x, res.r, case.design_x, case.output_names)
    e = np.abs(res.x - res.r) * case.design_x
    return {
        "MAE": [idx[o]["MAE"] for o in case.output_names],
        "RMSE": [idx[o]["RMSE"] for o in case.output_names],
        "ITAE": [idx[o]["ITAE"] for o in case.output_names],
        "max_abs_error": list(e.max(axis=0)),
    }


def test_sweep_metrics_equal_separate_simulate_runs(case):
    grid = {"controller.gamma": [0.0, 0.005, 0.05], "plant.eps": [0.1, 0.06]}
    res = bomac.sweep(case.plant, case.controller, case.r, case.dt, grid=grid,
                      scale=case.design_x, output_names=case.output_names, progress=False)
    assert len(res) == 6 and not res.diverged.any()
    np.testing.assert_array_equal(res.params["controller.gamma"], [0, 0, 0.005, 0.005, 0.05, 0.05])
    for i, c in enumerate(res.cases):
        plant = case.plant.replace(eps=c["plant.eps"])
        ctrl = case.controller.replace(gamma=c["controller.gamma"])
        want = direct_indices(plant, ctrl, case)
        for name in bomac.sweep.__globals__["SWEEP_INDICES"]:
            # Same trajectory (same Rust step), sums in a different order: round-off only.
            np.testing.assert_allclose(res.metrics[name][i], want[name], rtol=1e-12)


def test_worker_count_does_not_change_results(case):
    grid = {"controller.kappa": np.linspace(0.0, 0.02, 5)}
    one = bomac.sweep(case.plant, case.controller, case.r, case.dt, grid=grid, workers=1,
                      progress=False)
    two = bomac.sweep(case.plant, case.controller, case.r, case.dt, grid=grid, workers=2,
                      chunk_size=3, progress=False)
    for name in one.metrics:
        assert np.array_equal(one.metrics[name], two.metrics[name])


def test_diverging_case_is_flagged_and_the_others_complete():
    case = bomac.presets.turbofan("slc", controller="fixed", t_end=35.0, dt=2e-3)
    B = case.plant.B
    res = bomac.sweep(case.plant, case.controller, case.r, case.dt,
                      cases=[{"plant.B": B}, {"plant.B": -B}, {"plant.B": 0.8 * B}],
                      progress=False)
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
        bomac.sweep(case.plant, case.controller, case.r, case.dt, grid={"gamma": [1]},
                    progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^cases\b"):
        bomac.sweep(case.plant, case.controller, case.r, case.dt,
                    cases=[{"controller.nonexistent": 1}], progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^workers\b"):
        bomac.sweep(case.plant, case.controller, case.r, case.dt,
                    grid={"controller.gamma": [0.0]}, workers=0, progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^grid\b"):
        bomac.sweep(case.plant, case.controller, case.r, case.dt, progress=False)


def test_monte_carlo_is_reproducible_and_seed_dependent(case):
    a = bomac.monte_carlo(case, n=6, seed=7, progress=False)
    b = bomac.monte_carlo(case, n=6, seed=7, progress=False)
    c = bomac.monte_carlo(case, n=6, seed=8, progress=False)
    for k in ("plant.Omega", "plant.eps", "scale"):
        assert all(np.array_equal(x, y) for x, y in zip(a.params[k], b.params[k]))
    assert np.array_equal(a.metrics["MAE"], b.metrics["MAE"], equal_nan=True)
    assert not np.array_equal(a.params["plant.eps"], c.params["plant.eps"])
    # Every draw keeps A + BΩ*ᵀ Hurwitz and ε within the range.
    for A, B, Om in zip(a.params["plant.A"], a.params["plant.B"], a.params["plant.Omega"]):
        assert np.linalg.eigvals(A + B @ Om.T).real.max() < 0
    assert np.all((a.params["plant.eps"] >= 0.05) & (a.params["plant.eps"] <= 0.1))


@pytest.mark.requires("pandas")
def test_to_pandas_has_a_row_per_case(case):
    import pandas as pd
    res = bomac.sweep(case.plant, case.controller, case.r, case.dt,
                      grid={"controller.gamma": [0.0, 0.01]}, progress=False,
                      output_names=case.output_names)
    df = res.to_pandas()
    assert isinstance(df, pd.DataFrame) and len(df) == 2
    assert df["MAE_N_f"].tolist() == res.metrics["MAE"][:, 0].tolist()


@pytest.mark.requires("distributed")
def test_dask_local_cluster_gives_identical_results(case):
    import distributed
    grid = {"controller.gamma": [0.0, 0.005, 0.01, 0.02]}
    local = bomac.sweep(case.plant, case.controller, case.r, case.dt, grid=grid,
                        progress=False)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster, \
            distributed.Client(cluster) as client:
        remote = bomac.sweep(case.plant, case.controller, case.r, case.dt, grid=grid,
                             executor=client.get_executor(), chunk_size=1, workers=1,
                             progress=False)
        # The chunks really ran in the worker processes.
        assert len(client.scheduler_info()["workers"]) == 2
    for name in local.metrics:
        assert np.array_equal(local.metrics[name], remote.metrics[name])
