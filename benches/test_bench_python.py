"""pytest-benchmark timings of the Python-facing calls (off in the normal run).

Run: ``python -m pytest benches/test_bench_python.py --benchmark-enable``.
"""

import numpy as np
import pytest

import bomac


@pytest.fixture(scope="module")
def case():
    return bomac.presets.turbofan("slc", t_end=35.0)


def test_simulate_35s_mission(benchmark, case):
    res = benchmark(case.simulate)
    assert res.x.shape == (35001, 2)


def test_closed_loop_step(benchmark, case):
    loop = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt)
    r = np.array([-0.1, -0.05])
    x = benchmark(loop.step, r)
    assert np.isfinite(x).all()


def test_real_time_controller_step(benchmark, case):
    ctrl = bomac.RealTimeController(case.controller, dt=case.dt)
    x, r = np.zeros(2), np.array([-0.1, -0.05])
    v = benchmark(ctrl.step, x, r)
    assert v.shape == (2,)


def test_sweep_100_cases(benchmark, case):
    grid = {
        "controller.gamma": np.linspace(0.001, 0.02, 10),
        "controller.kappa": np.linspace(0.001, 0.02, 10),
    }
    res = benchmark.pedantic(
        bomac.sweep,
        args=(case.plant, case.controller, case.r, case.dt),
        kwargs=dict(grid=grid, progress=False),
        rounds=3,
    )
    assert len(res) == 100


def test_design(benchmark):
    P = bomac.presets.TURBOFAN
    bomac._design._DESIGN_CACHE.clear()

    def fresh():
        bomac._design._DESIGN_CACHE.clear()
        return bomac.design(P["A"], P["B"], P["M"], P["eps"], P["Am"], P["Bm"], P["Q"], P["W"])

    d = benchmark(fresh)
    assert d.P.shape == (2, 2)
