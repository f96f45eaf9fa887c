"""bomac's exceptions carry their data and survive pickling, so they cross
process pools and Dask clusters as the same classes."""

import pickle
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import bomac


def _diverge():
    case = bomac.presets.turbofan("slc", t_end=2.0)
    return bomac.simulate(case.plant, case.controller, case.r, dt=case.dt,
                          divergence_bound=0.5)


def test_invalid_input_error_pickles_with_its_name():
    with pytest.raises(bomac.InvalidInputError) as info:
        bomac.Plant(A=np.eye(2), B=np.eye(2), M=-1.0, eps=-1.0)
    err = info.value
    assert err.name == "eps"
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is bomac.InvalidInputError and back.name == "eps"
    assert str(back) == str(err)


def test_errors_raised_in_rust_carry_the_name_too():
    from bomac import _core
    with pytest.raises(bomac.InvalidInputError) as info:
        _core.PlantCore(np.eye(2), np.eye(2), -np.eye(2), -1.0)
    assert info.value.name == "eps"
    assert type(pickle.loads(pickle.dumps(info.value))) is bomac.InvalidInputError


def test_simulation_diverged_pickles_with_time_step_and_result():
    with pytest.raises(bomac.SimulationDiverged) as info:
        _diverge()
    err = info.value
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is bomac.SimulationDiverged
    assert (back.t, back.step) == (err.t, err.step)
    np.testing.assert_array_equal(back.result.x, err.result.x)


def test_a_worker_process_error_is_caught_as_the_same_class():
    with ProcessPoolExecutor(max_workers=1) as pool:
        fut = pool.submit(_diverge)
        with pytest.raises(bomac.SimulationDiverged) as info:
            fut.result()
    assert info.value.step >= 1 and len(info.value.result) == info.value.step
