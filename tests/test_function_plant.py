"""Reliability of the FunctionPlant path (a user's f and h called from the
Rust loop): errors surface as themselves and belong to one run, return values
are checked, a failed step calls f no more, self-references are collected,
and program exit with a run in flight ends quietly (tested in subprocesses).
"""

from __future__ import annotations

import gc
import subprocess
import sys
import textwrap
import threading
import time
import warnings
import weakref
from concurrent.futures import ProcessPoolExecutor, ThreadPoolExecutor
from types import SimpleNamespace

import numpy as np
import pytest

import bomac
from bomac import _core
from builders import local_cluster, raw_zero_input_loop

CTRL = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
R = np.ones((201, 1))  # 200 steps of 0.01 s


def good_f(t, x, u):
    return -x + u


def bad_f(t, x, u):
    if t > 0.5:
        raise ZeroDivisionError("the model broke")
    return -x + u


def plant_of(f, **kw):
    return bomac.FunctionPlant(f, n=1, m=1, M=-20.0, eps=1.0, **kw)


def notes(exc):
    return " ".join(getattr(exc, "__notes__", []))


# ------------------------------------------------ the user's exception, per run
SWEEP_EXECUTORS = ["in-process", "threads", "processes"]


@pytest.mark.parametrize("where", SWEEP_EXECUTORS)
def test_an_exception_in_f_surfaces_from_a_sweep_with_its_case(where):
    plant = plant_of(good_f)
    grid = {"plant.f": [good_f, good_f, bad_f, good_f]}
    kw = dict(grid=grid, workers=1, progress=False, chunk_size=1)
    if where == "in-process":
        kw.update(workers=2, chunk_size=None)
        executor = None
    else:
        executor = (ThreadPoolExecutor if where == "threads" else ProcessPoolExecutor)(2)
    try:
        with pytest.raises(ZeroDivisionError, match="the model broke") as info:
            bomac.sweep(plant, CTRL, R, 0.01, executor=executor, **kw)
    finally:
        if executor is not None:
            executor.shutdown()
    if sys.version_info >= (3, 11):
        assert "in case 2 of the sweep" in notes(info.value)
        assert "t = 0.5" in notes(info.value)


@pytest.mark.requires("distributed")
def test_an_exception_in_f_surfaces_from_a_sweep_on_dask():
    import cloudpickle

    # The workers are other processes: send this module's functions by value.
    cloudpickle.register_pickle_by_value(sys.modules[__name__])
    try:
        with local_cluster(1) as client:
            with pytest.raises(ZeroDivisionError, match="the model broke") as info:
                bomac.sweep(
                    plant_of(good_f),
                    CTRL,
                    R,
                    0.01,
                    grid={"plant.f": [good_f, bad_f]},
                    executor=client.get_executor(),
                    chunk_size=1,
                    workers=1,
                    progress=False,
                )
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
    if sys.version_info >= (3, 11):
        assert "in case 1 of the sweep" in notes(info.value)


class Flaky:
    """An f that raises while ``broken`` is set."""

    def __init__(self):
        self.broken = True

    def __call__(self, t, x, u):
        if self.broken and t > 0.5:
            raise ZeroDivisionError("the model broke")
        return -x + u


def test_a_failed_run_leaves_nothing_for_the_next_run_of_the_plant():
    f = Flaky()
    plant = plant_of(f)
    with pytest.raises(ZeroDivisionError):
        bomac.simulate(plant, CTRL, R, dt=0.01)
    with pytest.raises(ZeroDivisionError):
        bomac.sweep(plant, CTRL, R, 0.01, grid={"plant.eps": [1.0]}, progress=False)
    loop = bomac.ClosedLoop(plant, CTRL, dt=0.01)
    with pytest.raises(ZeroDivisionError):
        for _ in range(100):
            loop.step([1.0])
    f.broken = False
    # Each of these raised the kept exception before: the good result was lost.
    res = bomac.simulate(plant, CTRL, R, dt=0.01)
    assert np.all(np.isfinite(res.x)) and res.t[-1] == pytest.approx(2.0)
    assert not bomac.sweep(
        plant, CTRL, R, 0.01, grid={"plant.eps": [1.0]}, progress=False
    ).diverged[0]
    x = loop.step([1.0])  # the failed step was undone: the loop goes on from t = 0.5
    assert np.all(np.isfinite(x)) and loop.t == pytest.approx(0.51)


def test_two_threads_sharing_a_plant_raise_only_their_own_errors():
    where = threading.local()
    raised = threading.Event()

    def f(t, x, u):
        if getattr(where, "bad", False) and t > 0.2:
            if not raised.is_set():
                raised.set()
                raise ZeroDivisionError("the bad thread's error")
            time.sleep(0.05)  # any later call of the failed run is slow
        return -x + u

    plant = plant_of(f)
    out = {}

    def run(name, bad):
        where.bad = bad
        try:
            if bad:
                bomac.simulate(plant, CTRL, R, dt=0.01)
            else:
                raised.wait(10)  # runs while the bad thread's run fails
                for _ in range(3):
                    bomac.simulate(plant, CTRL, R, dt=0.01)
            out[name] = "ok"
        except Exception as exc:
            out[name] = type(exc).__name__

    threads = [threading.Thread(target=run, args=(n, n == "bad")) for n in ("good", "bad")]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert out == {"good": "ok", "bad": "ZeroDivisionError"}


@pytest.mark.parametrize("exc", [KeyboardInterrupt, SystemExit])
@pytest.mark.parametrize("path", ["simulate", "sweep", "sweep on threads", "ClosedLoop"])
def test_keyboard_interrupt_and_system_exit_from_f_propagate_as_themselves(exc, path):
    def f(t, x, u):
        if t > 0.1:
            raise exc("from f")
        return -x + u

    plant = plant_of(f)
    with pytest.raises(exc, match="from f"):
        if path == "simulate":
            bomac.simulate(plant, CTRL, R, dt=0.01)
        elif path == "ClosedLoop":
            loop = bomac.ClosedLoop(plant, CTRL, dt=0.01)
            for _ in range(100):
                loop.step([1.0])
        else:
            with ThreadPoolExecutor(1) if path == "sweep on threads" else _null() as ex:
                bomac.sweep(
                    plant,
                    CTRL,
                    R,
                    0.01,
                    grid={"plant.eps": [1.0, 0.5]},
                    executor=ex,
                    progress=False,
                )


class _null:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def test_an_exception_in_h_surfaces_with_the_time():
    def h(x, u):
        raise LookupError("h broke")

    plant = plant_of(good_f, h=h, q=1)
    with pytest.raises(LookupError, match="h broke") as info:
        bomac.simulate(plant, CTRL, R, dt=0.01)
    if sys.version_info >= (3, 11):
        assert "function h at t = 0.000000 s" in notes(info.value)


# ------------------------------------------------------ a failed step stops there
def test_no_f_call_follows_the_one_that_raised():
    calls = []

    def f(t, x, u):
        calls.append(t)
        if len(calls) == 6:  # stage 2 of step 2
            raise ZeroDivisionError
        return -x + u

    with pytest.raises(ZeroDivisionError):
        bomac.simulate(plant_of(f), CTRL, R, dt=0.01)
    assert len(calls) == 6  # the rest of the step was not evaluated with NaN


def test_an_f_that_simulates_recursively_fails_in_linear_time():
    calls = []

    def nested(depth):
        def f(t, x, u):
            calls.append(depth)
            if depth == 3:
                raise ZeroDivisionError("deepest")
            bomac.simulate(plant_of(nested(depth + 1)), CTRL, np.ones((3, 1)), dt=0.01)
            return -x + u

        return f

    with pytest.raises(ZeroDivisionError, match="deepest"):
        bomac.simulate(plant_of(nested(0)), CTRL, np.ones((3, 1)), dt=0.01)
    assert calls == [0, 1, 2, 3]  # one call per level (it grew as 4**depth)


# ------------------------------------------------------ outputs checked like states
def h_nan_late(x, u):
    return np.array([np.nan]) if x[0] > 0.3 else x


def f_nan_late(t, x, u):
    return np.array([np.inf]) if t > 0.5 else -x + u


@pytest.mark.parametrize(
    "kw, name",
    [(dict(f=good_f, h=h_nan_late, q=1), "h"), (dict(f=f_nan_late), "f")],
)
def test_a_non_finite_output_of_f_or_h_is_a_divergence_that_names_it(kw, name):
    plant = plant_of(**kw)
    with pytest.raises(bomac.SimulationDiverged, match=rf"{name} returned a non-finite") as info:
        bomac.simulate(plant, CTRL, R, dt=0.01)
    partial = info.value.result
    assert 0 < info.value.t < 2.0 and np.all(np.isfinite(partial.y))
    res = bomac.sweep(plant, CTRL, R, 0.01, grid={"plant.eps": [1.0, 0.5]}, progress=False)
    assert res.diverged.all() and np.all(res.diverged_t > 0)
    assert np.isnan(res.metrics["MAE"]).all()
    if name == "f":
        loop = bomac.ClosedLoop(plant, CTRL, dt=0.01)
        with pytest.raises(bomac.SimulationDiverged, match="f returned a non-finite"):
            for _ in range(100):
                loop.step([1.0])


BAD_RETURNS = {
    "bytes": (b"a", "got bytes"),
    "str": ("a", "got str"),
    "None": (None, "got NoneType"),
    "complex array": (np.array([1.0 + 2.0j]), "of dtype complex128"),
    "complex list": ([1.0 + 2.0j], "of dtype complex128"),
    "masked array": (np.ma.masked_array([1.0], mask=[True]), "a masked array"),
    "object array": (np.array([object()]), "of dtype object"),
    "bool array": (np.array([True]), "of dtype bool"),
    "column": (np.ones((1, 1)), r"of shape \(1, 1\)"),
    "too many": ([1.0, 2.0], r"of shape \(2,\)"),
    "scalar": (1.0, "got float"),
}


@pytest.mark.parametrize("what", list(BAD_RETURNS))
@pytest.mark.parametrize("path", ["simulate", "sweep", "ClosedLoop", "linearize"])
def test_f_must_return_real_numbers_of_its_shape(what, path):
    value, says = BAD_RETURNS[what]
    plant = plant_of(lambda t, x, u: value)
    match = rf"^f: must return a 1-D float array \(or a list\) of 1 real numbers, .*{says}"
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a complex value dropped with a warning is not enough
        with pytest.raises(bomac.InvalidInputError, match=match) as info:
            if path == "simulate":
                bomac.simulate(plant, CTRL, R, dt=0.01)
            elif path == "sweep":
                bomac.sweep(plant, CTRL, R, 0.01, grid={"plant.eps": [1.0]}, progress=False)
            elif path == "ClosedLoop":
                bomac.ClosedLoop(plant, CTRL, dt=0.01).step([1.0])
            else:
                bomac.linearize(plant, [0.0], [0.0])
    assert info.value.name == "f"


@pytest.mark.parametrize("what", ["complex array", "masked array", "too many"])
def test_h_must_return_real_numbers_of_its_shape(what):
    value, says = BAD_RETURNS[what]
    plant = plant_of(good_f, h=lambda x, u: value, q=1)
    with pytest.raises(bomac.InvalidInputError, match=rf"^h: .*{says}"):
        bomac.simulate(plant, CTRL, R, dt=0.01)


@pytest.mark.parametrize(
    "value",
    [np.array([1.0], np.float32), np.array([1], np.int64), [1], (1.0,), [np.float64(1.0)]],
    ids=["float32", "int", "int list", "tuple", "numpy scalars"],
)
def test_real_returns_of_any_real_dtype_are_taken(value):
    plant = plant_of(lambda t, x, u: value)
    res = bomac.simulate(plant, CTRL, R, dt=0.01)
    np.testing.assert_allclose(res.x[:, 0], res.t, rtol=1e-12)  # xdot = 1


@pytest.mark.parametrize(
    "f, says",
    [
        (lambda t, x, u: None, "got NoneType"),
        (lambda t, x, u: np.array([np.nan]), r"A\[0, 0\] = nan is not finite"),
        (lambda t, x, u: np.array([1.0, 2.0, 3.0]), r"of shape \(3,\)"),
        (lambda t, x, u: np.where(x >= 0, x, np.nan), r"A\[0, 0\] = nan is not finite"),
    ],
    ids=["None", "NaN", "three values", "NaN on one side"],
)
def test_linearize_refuses_non_finite_or_mis_shaped_jacobians(f, says):
    with pytest.raises(bomac.InvalidInputError, match=says):
        bomac.linearize(plant_of(f), [0.0], [0.0])


# ------------------------------------------------------------------------ leaks
class SelfReferencing:
    """A model that owns its plant, whose f is the model's own method."""

    def __init__(self):
        self.plant = plant_of(self.f)
        self.loop = None

    def f(self, t, x, u):
        return -x + u


@pytest.mark.parametrize("use", ["simulate", "sweep", "ClosedLoop"])
def test_a_self_referencing_function_plant_is_collected(use):
    model = SelfReferencing()
    if use == "simulate":
        bomac.simulate(model.plant, CTRL, R, dt=0.01)
    elif use == "sweep":
        bomac.sweep(model.plant, CTRL, R, 0.01, grid={"plant.eps": [1.0]}, progress=False)
    else:
        model.loop = bomac.ClosedLoop(model.plant, CTRL, dt=0.01)
        model.loop.step([1.0])
    gone = weakref.ref(model)
    del model
    gc.collect()
    assert gone() is None


def test_the_cores_report_their_functions_to_the_collector():
    def f(t, x, u):
        return -x + u

    plant = plant_of(f)
    core = plant._core()
    assert f in gc.get_referents(core)
    loop = bomac.ClosedLoop(plant, CTRL, dt=0.01)
    assert f in gc.get_referents(loop)


# ------------------------------------------------------------------ monte carlo
def test_monte_carlo_of_a_function_plant_or_the_engine_says_it_needs_a_linear_plant():
    fcase = SimpleNamespace(plant=plant_of(good_f), controller=CTRL, r=R, dt=0.01)
    engine = bomac.presets.turbofan("slc", plant="nonlinear", t_end=0.5)
    for case, kind in ((fcase, "FunctionPlant"), (engine, type(engine.plant).__name__)):
        with pytest.raises(bomac.InvalidInputError, match=r"^case: monte_carlo draws s·A") as info:
            bomac.monte_carlo(case, n=2, seed=1, progress=False)
        assert info.value.name == "case" and f"case.plant is a {kind}" in str(info.value)
        assert "linear bomac.Plant" in str(info.value)


# ------------------------------------------------------------- cancel from a thread
def slow_f(t, x, u):
    t0 = time.perf_counter()
    while time.perf_counter() - t0 < 1e-3:
        pass
    return -x + u


@pytest.mark.parametrize("what", ["simulate", "sweep", "sweep on threads", "linear simulate"])
def test_a_cancel_token_stops_a_run_in_another_thread(what):
    token = bomac.CancelToken()
    box = {}
    plant = bomac.presets.turbofan("slc").plant if what == "linear simulate" else plant_of(slow_f)
    ctrl = bomac.presets.turbofan("slc").controller if what == "linear simulate" else CTRL
    q = ctrl.sizes[2]

    def run():
        try:
            if what.endswith("simulate"):
                r = np.zeros((3_000_001 if what == "linear simulate" else 100_001, q))
                bomac.simulate(plant, ctrl, r, dt=1e-3, record_every=1000, cancel=token)
            else:
                ex = ThreadPoolExecutor(2) if what == "sweep on threads" else _null()
                with ex as executor:
                    bomac.sweep(
                        plant,
                        ctrl,
                        np.zeros((100_001, 1)),
                        1e-3,
                        grid={"plant.eps": [1.0, 0.5, 0.7, 0.9]},
                        workers=1,
                        chunk_size=1,
                        executor=executor,
                        progress=False,
                        cancel=token,
                    )
            box["out"] = "finished"
        except bomac.Cancelled as exc:
            box["out"] = "cancelled"
            box["exc"] = exc
        box["at"] = time.perf_counter()

    thread = threading.Thread(target=run)
    thread.start()
    time.sleep(0.3)
    token.cancel()
    cancelled_at = time.perf_counter()
    thread.join(timeout=60)
    assert box.get("out") == "cancelled"
    # A step of 4 ms (1 ms per f call) or 4096 linear steps: well under 0.5 s.
    assert box["at"] - cancelled_at < 0.5
    assert token.cancelled


def test_a_cancelled_token_stops_monte_carlo_and_a_sweep_on_a_process_pool():
    token = bomac.CancelToken()
    token.cancel()
    with pytest.raises(bomac.Cancelled):
        bomac.monte_carlo(
            bomac.presets.turbofan("slc", t_end=0.5), n=2, seed=1, progress=False, cancel=token
        )
    with ProcessPoolExecutor(1) as ex, pytest.raises(bomac.Cancelled):
        bomac.sweep(
            plant_of(good_f), CTRL, R, 0.01, grid={"plant.eps": [1.0]}, executor=ex, cancel=token
        )


def test_a_cancel_token_pickles_as_a_fresh_token_and_is_checked():
    import pickle

    token = bomac.CancelToken()
    token.cancel()
    assert not pickle.loads(pickle.dumps(token)).cancelled
    with pytest.raises(bomac.InvalidInputError, match="^cancel: must be a bomac.CancelToken"):
        bomac.simulate(plant_of(good_f), CTRL, R, dt=0.01, cancel=threading.Event())
    with pytest.raises(bomac.Cancelled) as info:
        bomac.simulate(plant_of(good_f), CTRL, R, dt=0.01, cancel=token)
    assert info.value.step == 0 and info.value.t == 0.0


# ------------------------------------------------------- exit with a run in flight
EXIT_SCRIPT = textwrap.dedent("""
    import os, signal, sys, threading, time
    import numpy as np
    import bomac

    signal.signal(signal.SIGINT, signal.default_int_handler)

    def busy_f(t, x, u):
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 1e-3:
            pass
        return -x + u

    def sleepy_f(t, x, u):  # releases the GIL inside f, as I/O would
        time.sleep(1e-3)
        return -x + u

    fctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    fr = np.zeros((100_001, 1))
    case = bomac.presets.turbofan("slc")

    def plant(f):
        return bomac.FunctionPlant(f, n=1, m=1, M=-20.0, eps=1.0)

    def linear():
        bomac.simulate(case.plant, case.controller, np.zeros((4_000_001, 2)), dt=1e-3,
                       record_every=100_000)

    def function():
        bomac.simulate(plant(busy_f), fctrl, fr, dt=1e-3)

    def sleepy_function():
        bomac.simulate(plant(sleepy_f), fctrl, fr, dt=1e-3)

    def sleepy_sweep():
        bomac.sweep(plant(sleepy_f), fctrl, fr, 1e-3, workers=2,
                    grid={"plant.eps": [1.0, 0.5]}, progress=False)

    def function_sweep():
        bomac.sweep(plant(busy_f), fctrl, fr, 1e-3, workers=2,
                    grid={"plant.eps": [1.0, 0.5]}, progress=False)

    def thread_pool_sweep():
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(2) as ex:
            bomac.sweep(plant(sleepy_f), fctrl, fr, 1e-3, workers=1,
                        grid={"plant.eps": [1.0, 0.5, 0.7, 0.9]}, chunk_size=1,
                        executor=ex, progress=False)

    WORK, DAEMON, WAIT = WHAT
    if WORK == "thread_pool_sweep":
        print("main running", flush=True)
        thread_pool_sweep()  # Ctrl-C here, and again while it exits
    else:
        threading.Thread(target=globals()[WORK], daemon=DAEMON).start()
        time.sleep(WAIT)
        # Exits with the run in flight (a non-daemon thread is waited for:
        # Ctrl-C twice ends that).
        print("main done", flush=True)
""")


def _run_exit_script(work, daemon, sigints, wait=0.2):
    import signal

    code = EXIT_SCRIPT.replace("WHAT", repr((work, daemon, wait)))
    proc = subprocess.Popen(
        [sys.executable, "-c", code],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout is not None
    proc.stdout.readline()  # the script is past its imports
    for delay in sigints:
        time.sleep(delay)
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
    try:
        out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        pytest.fail(f"the process did not exit: {err[-2000:]}")
    return proc.returncode, err


@pytest.mark.parametrize(
    "work", ["linear", "function", "sleepy_function", "function_sweep", "sleepy_sweep"]
)
def test_a_daemon_thread_in_a_run_at_program_exit_ends_quietly(work):
    # The linear run's crash (a pyo3 panic: the interpreter not initialized)
    # depends on timing: the run had just started when the program exited
    # in about half the tries. (A thread-pool executor's threads are not
    # daemons: Python waits for their chunks at exit, as for any thread.)
    for _ in range(4 if work == "linear" else 1):
        rc, err = _run_exit_script(work, True, [], wait=0.1 if work == "linear" else 0.2)
        assert rc == 0, err
        assert "panicked" not in err and "FATAL" not in err and "Traceback" not in err, err


@pytest.mark.parametrize(
    "work, sigints",
    [
        ("function", [0.5, 0.3]),
        ("sleepy_function", [0.5, 0.3]),
        ("sleepy_sweep", [0.5, 0.3]),
        ("thread_pool_sweep", [0.7, 0.3]),
    ],
)
def test_ctrl_c_twice_with_a_run_in_flight_exits_without_a_crash(work, sigints):
    rc, err = _run_exit_script(work, False, sigints)
    # KeyboardInterrupt ends the process (code 1, or killed by SIGINT as
    # Python does on an uncaught KeyboardInterrupt); never an abort (-6).
    assert rc in (0, 1, -2, 130), (rc, err)
    assert "panicked" not in err and "FATAL" not in err, err


# ------------------------------------------------------------ raw core checks
def test_the_raw_core_checks_the_disturbance_rows_when_m_is_zero():
    plant, law = raw_zero_input_loop()
    r = np.zeros((3, 1))
    _core.simulate(plant, law, r, np.zeros(1), 0.1, d=np.zeros((3, 0)))
    with pytest.raises(bomac.InvalidInputError, match=r"^d: expected shape \(3, 0\)"):
        _core.simulate(plant, law, r, np.zeros(1), 0.1, d=np.zeros((7, 0)))


# ------------------------------------------------------------ flush-to-zero
def test_e_and_e_p_are_the_recorded_differences_where_those_are_subnormal():
    case = bomac.presets.turbofan("slc", t_end=2.0)
    x0 = [1e-304, -1e-304]
    res = bomac.simulate(case.plant, case.controller, np.zeros((2001, 2)), dt=1e-3, x0=x0)
    diff = res.x_hat - res.x
    assert ((diff != 0) & (np.abs(diff) < np.finfo(float).tiny)).any()  # the case in point
    np.testing.assert_array_equal(res.e_P, diff)  # not flushed to ±0 inside the run
    np.testing.assert_array_equal(res.e, res.x_m - res.x)


def test_a_decaying_state_freezes_near_1e_305_under_flush_to_zero_as_the_readme_says():
    plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-1.0, eps=1.0)
    ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    res = bomac.simulate(
        plant, ctrl, np.zeros((60_001, 1)), dt=1e-3, x0=[1e-290], record_every=10_000
    )
    last = np.abs(res.x[-3:, 0])
    # In IEEE arithmetic it would be 1e-290·e^-60 ≈ 1e-316 by now, and falling.
    assert np.all(last == last[0]) and 1e-306 < last[0] < 1e-304


def test_a_size_beyond_any_plant_is_named():
    # From an adversarial pass: n = 10**20 failed inside NumPy.
    with pytest.raises(bomac.InvalidInputError, match=r"^n: must be an integer in \[1, 10000\]"):
        bomac.FunctionPlant(lambda t, x, u: -x, n=10**20, m=1, M=-20.0, eps=0.1)
