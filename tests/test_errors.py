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


def test_validation_caches_are_thread_safe():
    import sys
    import threading

    case = bomac.presets.turbofan("slc", t_end=0.1)
    errors = []

    def build(seed):
        try:
            for k in range(300):
                case.controller.replace(gamma=0.001 * ((seed * 300 + k) % 97)).sizes
        except Exception as exc:  # noqa: BLE001 - any failure is the finding
            errors.append(exc)

    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        threads = [threading.Thread(target=build, args=(i,)) for i in range(4)]
        for th in threads:
            th.start()
        for th in threads:
            th.join()
    finally:
        sys.setswitchinterval(old)
    assert errors == []


def test_small_argument_errors_name_the_argument(tmp_path):
    case = bomac.presets.turbofan("slc", t_end=0.1)
    loop = bomac.ClosedLoop(case.plant, case.controller, dt=1e-3)
    for x0 in ([0.1, 0.1], (0.1, 0.1), np.array([1, 1]), np.array([0.1, 0.1], np.float32)):
        loop.reset(x0)                      # what the constructor takes, reset takes
    with pytest.raises(bomac.InvalidInputError, match=r"^x0: "):
        loop.reset("ab")
    with pytest.raises(bomac.InvalidInputError, match=r"^seed: "):
        bomac.monte_carlo(case, n=2, seed=-1, progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^executor: "):
        bomac.sweep(case.plant, case.controller, case.r, case.dt, progress=False,
                    grid={"controller.gamma": [0.0]}, executor=object())
    with pytest.raises(bomac.InvalidInputError, match=r"^t_end: "):
        bomac.presets.mission(dt=1e-3, t_end=-1.0)
    # A byte-order mark is not a syntax error.
    text = (tmp_path / "x.toml")
    import pathlib
    src = pathlib.Path(__file__).resolve().parents[1] / "examples" / "turbofan_slc.toml"
    text.write_bytes(b"\xef\xbb\xbf" + src.read_bytes())
    assert bomac.load_case(text).name == "turbofan-slc"


def test_a_divergence_at_a_huge_time_prints_a_short_time():
    case = bomac.presets.turbofan("slc", t_end=0.1)
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(case.plant, case.controller, np.full((3, 2), -0.3), dt=1e300)
    assert len(str(info.value)) < 300 and "e300" in str(info.value)
