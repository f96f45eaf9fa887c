"""bomac's exceptions carry their data and survive pickling, so they cross
process pools and Dask clusters as the same classes."""

import os
import pickle
import subprocess
import sys
import textwrap
from concurrent.futures import ProcessPoolExecutor

import numpy as np
import pytest

import bomac
from builders import raw_zero_input_loop


def _diverge():
    case = bomac.presets.turbofan("slc", t_end=2.0)
    return bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, divergence_bound=0.5)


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
        _core.PlantCore(np.eye(2), np.eye(2), _core.ActuatorCore(-np.eye(2), -1.0))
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


def test_a_stopped_run_carries_its_stop_in_the_partial_result():
    # The partial result says when and why it stopped (it used to say
    # nothing: meta == {}), and keeps it through a save and load.
    with pytest.raises(bomac.SimulationDiverged) as info:
        _diverge()
    err = info.value
    meta = err.result.meta
    assert meta["diverged_at"] == err.t and meta["diverged_step"] == err.step
    assert meta["diverged_reason"] == str(err)
    assert float(err.result.t[-1]) <= err.t


def test_a_worker_process_error_is_caught_as_the_same_class():
    with ProcessPoolExecutor(max_workers=1) as pool:
        fut = pool.submit(_diverge)
        with pytest.raises(bomac.SimulationDiverged) as info:
            fut.result()
    assert info.value.step >= 1 and len(info.value.result) == info.value.step


def _invalid_plant():
    return bomac.Plant(A=np.eye(2), B=np.eye(2), M=-1.0, eps=-1.0)


def test_a_dask_worker_process_error_is_caught_as_the_same_class():
    distributed = pytest.importorskip(
        "dask.distributed", reason="optional extra 'distributed' not installed"
    )
    with distributed.Client(
        processes=True, n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None
    ) as client:
        diverged = client.submit(_diverge)
        invalid = client.submit(_invalid_plant)
        with pytest.raises(bomac.SimulationDiverged) as div:
            diverged.result()
        with pytest.raises(bomac.InvalidInputError) as bad:
            invalid.result()
        worker_pid = client.run(os.getpid).popitem()[1]
    assert worker_pid != os.getpid()  # raised in another process, not in this one
    assert type(div.value) is bomac.SimulationDiverged
    assert type(bad.value) is bomac.InvalidInputError and bad.value.name == "eps"
    # The same time, step and partial result as the run gives here.
    with pytest.raises(bomac.SimulationDiverged) as here:
        _diverge()
    assert (div.value.t, div.value.step) == (here.value.t, here.value.step)
    np.testing.assert_array_equal(div.value.result.x, here.value.result.x)


PARTIAL_RESULTS = textwrap.dedent("""
    import ctypes, gc, numpy as np, bomac

    class MallInfo2(ctypes.Structure):
        _fields_ = [(k, ctypes.c_size_t) for k in ("arena", "ordblks", "smblks", "hblks",
                    "hblkhd", "usmblks", "fsmblks", "uordblks", "fordblks", "keepcost")]
    libc = ctypes.CDLL(None)
    libc.mallinfo2.restype = MallInfo2

    def in_use_mb():
        gc.collect()
        info = libc.mallinfo2()
        return (info.uordblks + info.hblkhd) / 2**20

    case = bomac.presets.turbofan("slc", t_end=400.0)
    r = case.r.tolist()   # simulate makes its own array of a list: it must not be kept
    before = in_use_mb()
    kept = []
    for _ in range(5):
        try:
            bomac.simulate(case.plant, case.controller, r, dt=case.dt, divergence_bound=0.5)
        except bomac.SimulationDiverged as err:
            kept.append(err.result)
    print(in_use_mb() - before, len(kept), max(len(res) for res in kept))
""")


def _has_mallinfo2():
    import ctypes

    return sys.platform.startswith("linux") and hasattr(ctypes.CDLL(None), "mallinfo2")


@pytest.mark.skipif(not _has_mallinfo2(), reason="measures the heap with glibc's mallinfo2")
def test_partial_results_own_only_their_recorded_samples():
    # Each run sizes its recording for 400,001 samples (~110 MB, written) and
    # converts the command (6 MB); a partial result that kept either would
    # hold it: 5 kept would keep ~30 to ~580 MB in use.
    out = subprocess.run(
        [sys.executable, "-c", PARTIAL_RESULTS], capture_output=True, text=True, timeout=120
    )
    assert out.returncode == 0, out.stderr
    grown_mb, runs, samples = map(float, out.stdout.split())
    assert runs == 5 and samples < 100
    assert grown_mb < 2, out.stdout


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
        loop.reset(x0)  # what the constructor takes, reset takes
    with pytest.raises(bomac.InvalidInputError, match=r"^x0: "):
        loop.reset("ab")
    with pytest.raises(bomac.InvalidInputError, match=r"^seed: "):
        bomac.monte_carlo(case, n=2, seed=-1, progress=False)
    with pytest.raises(bomac.InvalidInputError, match=r"^executor: "):
        bomac.sweep(
            case.plant,
            case.controller,
            case.r,
            case.dt,
            progress=False,
            grid={"controller.gamma": [0.0]},
            executor=object(),
        )
    with pytest.raises(bomac.InvalidInputError, match=r"^t_end: "):
        bomac.presets.mission(dt=1e-3, t_end=-1.0)
    # A byte-order mark is not a syntax error.
    text = tmp_path / "x.toml"
    import pathlib

    src = pathlib.Path(__file__).resolve().parents[1] / "examples" / "turbofan_slc.toml"
    text.write_bytes(b"\xef\xbb\xbf" + src.read_bytes())
    assert bomac.load_case(text).name == "turbofan-slc"


def test_a_divergence_at_a_huge_time_prints_a_short_time():
    case = bomac.presets.turbofan("slc", t_end=0.1)
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(case.plant, case.controller, np.full((3, 2), -0.3), dt=1e300)
    assert len(str(info.value)) < 300 and "e300" in str(info.value)


# ------------------------------------------------------------ structured invalid input
def test_a_rust_raised_error_carries_its_kind_and_facts():
    from bomac import _core

    with pytest.raises(bomac.InvalidInputError) as info:
        _core.PlantCore(np.eye(2), np.eye(2), _core.ActuatorCore(-np.eye(2), -1.0))
    err = info.value
    assert isinstance(err, ValueError) and type(err) is bomac.InvalidInputError
    assert str(err) == "eps: must be a finite number > 0, got -1"
    assert (err.name, err.kind, err.facts) == ("eps", "not_positive", {"got": -1.0})


def test_the_public_api_passes_the_core_s_kind_through():
    case = bomac.presets.turbofan("slc", t_end=0.1)
    loop = bomac.ClosedLoop(case.plant, case.controller, dt=1e-3)
    with pytest.raises(bomac.InvalidInputError) as info:
        loop.reset([1.0])  # checked by the core only
    err = info.value
    assert str(err) == "x0: expected 2 values, got 1"
    assert (err.name, err.kind) == ("x0", "length")
    assert err.facts == {"expected": 2, "got": 1, "each": None}
    with pytest.raises(bomac.InvalidInputError) as info:
        loop.reset("ab")
    assert (info.value.kind, info.value.facts["got"]) == ("type", "str")


def test_a_wrongly_shaped_argument_is_a_shape_error_with_both_shapes():
    from bomac import _core

    plant, law = raw_zero_input_loop()
    with pytest.raises(bomac.InvalidInputError) as info:
        _core.simulate(plant, law, np.zeros((3, 1)), np.zeros(1), 0.1, d=np.zeros((7, 0)))
    err = info.value
    assert (err.name, err.kind) == ("d", "shape")
    assert err.facts == {
        "expected": (3, 0),
        "got": (7, 0),
        "note": "as many samples as r, one column per actuator",
    }
    assert str(err).startswith("d: expected shape (3, 0) (as many samples as r")


def test_a_part_of_an_argument_keeps_the_inner_kind_and_gives_the_path():
    # A sweep case whose law does not fit its plant: "cases: case 1: plant: …".
    from bomac import _core

    plant, law = raw_zero_input_loop()
    other = _core.PlantCore(
        a=-np.eye(2), b=np.zeros((2, 0)), actuator=_core.ActuatorCore(np.zeros((0, 0)), 1.0)
    )
    with pytest.raises(bomac.InvalidInputError) as info:
        _core.sweep(
            [(plant, law), (other, law)],
            np.zeros((3, 1)),
            np.zeros(1),
            0.1,
            "linear",
            np.ones(1),
            "command",
            1,
        )
    err = info.value
    assert str(err).startswith("cases: case 1: plant: has n = 2, m = 0 but the controller")
    assert (err.name, err.kind) == ("cases", "mismatch")
    assert err.facts["at"] == ("case 1", "plant")
    assert err.facts["ours"] == {"n": 2, "m": 0} and err.facts["theirs"] == {"n": 1, "m": 0}


def test_a_structured_error_pickles_with_name_kind_and_facts():
    from bomac import _core

    with pytest.raises(bomac.InvalidInputError) as info:
        _core.PlantCore(np.eye(2), np.eye(2), _core.ActuatorCore(-np.eye(2), -1.0))
    err = info.value
    err.add_note("a note")
    back = pickle.loads(pickle.dumps(err))
    assert type(back) is bomac.InvalidInputError and isinstance(back, ValueError)
    assert str(back) == str(err)
    assert (back.name, back.kind, back.facts) == (err.name, err.kind, err.facts)
    assert back.__notes__ == ["a note"]


def test_python_raised_errors_are_custom():
    with pytest.raises(bomac.InvalidInputError) as info:
        bomac.Plant(A=np.eye(2), B=np.eye(2), M=1.0, eps=1.0)  # not Hurwitz: Python's check
    err = info.value
    assert (err.name, err.kind, err.facts) == ("M", "custom", {})
    back = pickle.loads(pickle.dumps(err))
    assert (back.name, back.kind, back.facts) == ("M", "custom", {})


def test_the_class_is_constructible_from_python():
    err = bomac.InvalidInputError("x: bad")
    assert isinstance(err, ValueError) and str(err) == "x: bad"
    assert (err.name, err.kind, err.facts) == (None, "custom", {})
    facts = {"min": 0.0, "max": None}
    err = bomac.InvalidInputError("x: bad", name="x", kind="out_of_range", facts=facts)
    assert (err.name, err.kind, err.facts) == ("x", "out_of_range", facts)
    assert err.facts is not facts  # a copy
    back = pickle.loads(pickle.dumps(err))
    assert (str(back), back.name, back.kind, back.facts) == ("x: bad", "x", "out_of_range", facts)
    assert bomac.InvalidInputError.__module__ == "bomac._core"
    made = bomac.errors.invalid("x", "must be even", kind="parity", facts={"got": 3})
    assert (str(made), made.name, made.kind, made.facts) == (
        "x: must be even",
        "x",
        "parity",
        {"got": 3},
    )
