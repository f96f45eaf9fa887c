"""Quick performance figures of this machine (``bomac bench``).

The full comparison against NumPy and SciPy is ``benches/compare.py``; the
criterion benchmark of one Rust step is ``cargo bench``.
"""

from __future__ import annotations

import os
import platform
import statistics
import time
from collections.abc import Callable

import numpy as np

from .. import _native
from .._sweep import sweep
from ..realtime import ClosedLoop, RealTimeController
from ..turbofan import presets

__all__ = ["median_time", "per_call", "run_bench"]


def median_time(fn: Callable[[], object], repeats: int) -> float:
    """Median wall time of ``fn()`` over ``repeats`` calls, s.

    Parameters
    ----------
    fn : callable
        Called with no arguments.
    repeats : int
        Number of timed calls.

    Returns
    -------
    float
        Median seconds per call.

    Examples
    --------
    Every call is timed, and the middle time is returned: three calls that
    sleep 20 ms take a median of 20 ms (plus scheduling noise, well under 0.2 s).

    >>> calls = []
    >>> t = median_time(lambda: (calls.append(1), time.sleep(0.02)), 3)
    >>> len(calls), 0.02 <= t < 0.2
    (3, True)
    """
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def per_call(fn: Callable[[], object], calls: int, repeats: int = 5) -> float:
    """Median over ``repeats`` of the mean time per call of ``calls`` calls, s.

    Parameters
    ----------
    fn : callable
        Called with no arguments.
    calls : int
        Calls per timed block.
    repeats : int, default 5
        Timed blocks; the median block time is used.

    Returns
    -------
    float
        Seconds per call.

    Examples
    --------
    The block time is divided by ``calls``: 5 calls of 10 ms each in a block
    are 10 ms per call, not 50 ms.

    >>> calls = []
    >>> t = per_call(lambda: (calls.append(1), time.sleep(0.01)), calls=5, repeats=3)
    >>> len(calls), 0.01 <= t < 0.05
    (15, True)
    """

    def block() -> None:
        for _ in range(calls):
            fn()

    return median_time(block, repeats) / calls


def cpu_name() -> str:
    """The CPU's model name (Linux's /proc/cpuinfo, else the platform's)."""
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def machine() -> str:
    """What a figure was measured on: the CPU, its cores and the sweep's SIMD
    kernel build (the CPU's best, or ``BOMAC_SIMD``'s choice).

    Examples
    --------
    >>> "sweep kernel" in machine()
    True
    """
    return f"{cpu_name()}, {os.cpu_count()} cores, sweep kernel {_native.simd_kernel()}"


def run_bench(sweep_side: int = 10, calls: int = 100_000) -> dict[str, float]:
    """Times the paper's mission, the step-by-step calls and a sweep.

    Parameters
    ----------
    sweep_side : int, default 10
        The sweep is a ``sweep_side`` × ``sweep_side`` grid over γ and κ.
    calls : int, default 100000
        Calls per timed block of :meth:`ClosedLoop.step` and
        :meth:`RealTimeController.step`.

    Returns
    -------
    dict
        ``simulate_s``, ``closed_loop_step_s``, ``real_time_step_s``,
        ``sweep_1_worker_s``, ``sweep_2_workers_s``, ``sweep_cases``.

    Examples
    --------
    The run takes a few seconds, so it is not run here. It returns a dict of
    seconds (per run, per step, per sweep) and the number of sweep cases:

    >>> from bomac.cli.bench import run_bench
    >>> out = run_bench(sweep_side=4, calls=10_000)  # doctest: +SKIP
    >>> sorted(out)  # doctest: +SKIP, +NORMALIZE_WHITESPACE
    ['closed_loop_step_s', 'real_time_step_s', 'simulate_s', 'sweep_1_worker_s',
     'sweep_2_workers_s', 'sweep_cases']
    >>> out["sweep_cases"]  # doctest: +SKIP
    16.0
    """
    case = presets.turbofan("slc")
    out: dict[str, float] = {"simulate_s": median_time(case.simulate, 5)}
    loop = ClosedLoop(case.plant, case.controller, dt=case.dt)
    rt = RealTimeController(case.controller, dt=case.dt)
    r, x = np.array([-0.1, -0.05]), np.zeros(2)
    out["closed_loop_step_s"] = per_call(lambda: loop.step(r), calls)
    out["real_time_step_s"] = per_call(lambda: rt.step(x, r), calls)
    g = np.linspace(0.0005, 0.02, sweep_side)
    grid = {"controller.gamma": g, "controller.kappa": g}
    for workers, key in ((1, "sweep_1_worker_s"), (2, "sweep_2_workers_s")):
        out[key] = median_time(
            lambda: sweep(
                case.plant,
                case.controller,
                case.r,
                case.dt,
                grid=grid,
                workers=workers,
                progress=False,
            ),
            1,
        )
    out["sweep_cases"] = float(sweep_side**2)
    return out
