"""Ctrl-C stops long runs (simulate, sweeps of one, many or the default
chunks, monte_carlo, reproduce, and all of these with a FunctionPlant whose f
takes 1 ms) within half a second, with KeyboardInterrupt (tested in a
subprocess that sends itself SIGINT); a run in another thread stops when the
main thread cancels its CancelToken."""

import subprocess
import sys
import textwrap

import pytest

SCRIPT = textwrap.dedent("""
    import os, signal, threading, time
    import numpy as np
    import bomac

    # A process started in the background inherits SIGINT ignored; a user's
    # terminal delivers it. Install Python's handler as a terminal session has it.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    case = bomac.presets.turbofan("slc", t_end=1.0)
    def long_simulate():
        r = np.zeros((3_500_001, 2))
        bomac.simulate(case.plant, case.controller, r, dt=1e-3, record_every=1000)
    def long_sweep(chunk_size):
        r = np.zeros((2_000_001, 2))
        bomac.sweep(case.plant, case.controller, r, 1e-3, progress=False, workers=2,
                    grid={"controller.gamma": np.linspace(0, 0.01, 40)},
                    chunk_size=chunk_size)
    def long_sweep_on_threads():
        # Executor threads get no signal: the chunks running there must stop
        # too, or leaving the with-block waits for them.
        from concurrent.futures import ThreadPoolExecutor
        r = np.zeros((2_000_001, 2))
        with ThreadPoolExecutor(2) as ex:
            bomac.sweep(case.plant, case.controller, r, 1e-3, progress=False, workers=1,
                        grid={"controller.gamma": np.linspace(0, 0.01, 40)},
                        chunk_size=4, executor=ex)
    def long_monte_carlo():
        bomac.monte_carlo(bomac.presets.turbofan("slc", t_end=2000.0), n=40, seed=1,
                          workers=2, progress=False)
    def long_reproduce():
        import tempfile
        with tempfile.TemporaryDirectory() as out:
            from bomac.report import reproduce
            reproduce(out, conditions=["slc"], plants=["linear"], progress=False)
    def slow_f(t, x, u):
        t0 = time.perf_counter()
        while time.perf_counter() - t0 < 1e-3:
            pass
        return -x + u
    fplant = bomac.FunctionPlant(slow_f, n=1, m=1, M=-20.0, eps=1.0)
    fctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    fr = np.zeros((100_001, 1))  # 400 s of f calls
    def function_simulate():
        bomac.simulate(fplant, fctrl, fr, dt=1e-3)
    def function_sweep(executor=None):
        alone = executor is None
        bomac.sweep(fplant, fctrl, fr, 1e-3, progress=False, workers=2 if alone else 1,
                    grid={"plant.eps": [1.0, 0.5, 0.7, 0.9]}, chunk_size=None if alone else 1,
                    executor=executor)
    def function_sweep_on_threads():
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(2) as ex:
            function_sweep(ex)
    def function_simulate_in_a_thread():
        # Signals reach the main thread only: it cancels the run's token.
        token = bomac.CancelToken()
        def run():
            try:
                bomac.simulate(fplant, fctrl, fr, dt=1e-3, cancel=token)
            except bomac.Cancelled:
                pass
        thread = threading.Thread(target=run)
        thread.start()
        try:
            while thread.is_alive():
                thread.join(0.05)
        except KeyboardInterrupt:
            token.cancel()
            thread.join()
            raise
    work = {"simulate": long_simulate,
            "sweep, one chunk": lambda: long_sweep(40),
            "sweep, chunks of 2": lambda: long_sweep(2),
            "sweep, default chunks": lambda: long_sweep(None),
            "sweep, thread-pool executor": long_sweep_on_threads,
            "monte_carlo": long_monte_carlo,
            "reproduce": long_reproduce,
            "function plant simulate": function_simulate,
            "function plant sweep": function_sweep,
            "function plant sweep, thread-pool executor": function_sweep_on_threads,
            "function plant simulate in a thread": function_simulate_in_a_thread}[WHAT]
    # Timed from the signal itself: on a loaded machine the timer thread can
    # start late, which says nothing about how fast the run stops.
    sent = []
    def send():
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)
    threading.Timer(0.5, send).start()
    t0 = time.perf_counter()
    try:
        work()
        print("finished", time.perf_counter() - t0)
    except KeyboardInterrupt:
        print("interrupted", time.perf_counter() - sent[0])
""")


@pytest.mark.parametrize(
    "what",
    [
        "simulate",
        "sweep, one chunk",
        "sweep, chunks of 2",
        "sweep, default chunks",
        "sweep, thread-pool executor",
        "monte_carlo",
        "reproduce",
        "function plant simulate",
        "function plant sweep",
        "function plant sweep, thread-pool executor",
        "function plant simulate in a thread",
    ],
)
def test_sigint_stops_a_long_run_promptly(what):
    code = SCRIPT.replace("WHAT", repr(what))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    word, seconds = out.stdout.split()
    # Uninterrupted, these take ~1 s (simulate), 4-10 s (sweeps: 40 missions of
    # 2,000 s; monte_carlo), over a minute (reproduce) and 400 s per case
    # (FunctionPlant, 4 ms a step) on this machine. The time includes leaving
    # the with-block of a thread-pool executor, whose running chunks must
    # have stopped too.
    assert word == "interrupted", out.stdout
    assert float(seconds) < 0.5
