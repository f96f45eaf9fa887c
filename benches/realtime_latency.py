"""Latency of one real-time step from Python: ``ClosedLoop.step`` (plant and
law) and ``RealTimeController.step`` (the law alone) on the paper's case,
interleaved in blocks in one process, with the garbage collector running and
with it frozen (``gc.freeze()`` then ``gc.disable()``, what a
hardware-in-the-loop rig should do). Prints p50, p99, p99.9 and max per
call, in µs, and the CPU the figures come from.

    python benches/realtime_latency.py [--calls 1000000] [--cpu 0]

``--cpu`` pins the process to one core (``os.sched_setaffinity``) so the
scheduler does not move it mid-measurement.
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import time

import numpy as np

import bomac


def cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def stepper(kind: str, case):
    """A callable doing one step, its arrays allocated once (as a rig would)."""
    r = np.ascontiguousarray(case.r[1], dtype=float)
    if kind == "ClosedLoop.step":
        loop = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt)
        return lambda: loop.step(r)
    ctrl = bomac.RealTimeController(case.controller, dt=case.dt)
    x = np.zeros(case.plant.n)
    return lambda: ctrl.step(x, r)


def measure(step, calls: int) -> np.ndarray:
    """Per-call times in ns, one perf_counter_ns pair around each call."""
    out = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for i in range(calls):
        t0 = clock()
        step()
        out[i] = clock() - t0
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1_000_000, help="calls per kind and GC mode")
    ap.add_argument("--blocks", type=int, default=10, help="interleaved blocks per kind")
    ap.add_argument("--cpu", type=int, default=None, help="pin to this core")
    args = ap.parse_args()
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    case = bomac.presets.turbofan("slc")
    kinds = ("ClosedLoop.step", "RealTimeController.step")
    print(f"CPU: {cpu_name()}; {args.calls} calls of each, in {args.blocks} interleaved blocks")
    print(f"{'step':26s} {'GC':7s} {'p50':>7s} {'p99':>7s} {'p99.9':>7s} {'max':>8s}  µs")
    for frozen in (False, True):
        steps = {k: stepper(k, case) for k in kinds}
        for s in steps.values():
            measure(s, 10_000)  # warm-up
        if frozen:
            gc.collect()
            gc.freeze()
            gc.disable()
        times: dict[str, list[np.ndarray]] = {k: [] for k in kinds}
        block = max(1, args.calls // args.blocks)
        for _ in range(args.blocks):
            for k in kinds:
                times[k].append(measure(steps[k], block))
        if frozen:
            gc.enable()
            gc.unfreeze()
        for k in kinds:
            t = np.concatenate(times[k]) / 1000.0
            p50, p99, p999 = np.percentile(t, [50, 99, 99.9])
            mode = "frozen" if frozen else "running"
            print(f"{k:26s} {mode:7s} {p50:7.2f} {p99:7.2f} {p999:7.2f} {t.max():8.1f}")


if __name__ == "__main__":
    main()
