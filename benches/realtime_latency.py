"""Latency of one real-time step from Python: ``ClosedLoop.step`` (plant and
law) and ``RealTimeController.step`` (the law alone) on the paper's case,
interleaved in blocks in one process, with the garbage collector running and
with it frozen (``gc.freeze()`` then ``gc.disable()``, what a
hardware-in-the-loop rig should do); each with a new result array per call
and with ``out=`` (an array allocated once: no allocation at all). Prints
p50, p99, p99.9 and max per call, in µs, the tail ratios p99/p50 and
p99.9/p50, the ratio of the two steps' p50 in the same run, and the CPU.

    python benches/realtime_latency.py [--calls 1000000] [--cpu 0]

``--cpu`` pins the process to one core (``os.sched_setaffinity``) so the
scheduler does not move it mid-measurement; ``--fifo P`` runs it at real-time
priority P (``SCHED_FIFO``, as a rig would, needs CAP_SYS_NICE), so other
processes on that core do not preempt it.
"""

from __future__ import annotations

import argparse
import gc
import os
import time

import numpy as np

import bomac
from bomac.cli.bench import machine


def stepper(kind: str, case):
    """A callable doing one step, its arrays allocated once (as a rig would)."""
    r = np.ascontiguousarray(case.r[1], dtype=float)
    out = np.empty(case.plant.n)
    if kind.startswith("ClosedLoop.step"):
        loop = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt)
        if kind.endswith("(out=)"):
            return lambda: loop.step(r, out=out)
        return lambda: loop.step(r)
    ctrl = bomac.RealTimeController(case.controller, dt=case.dt)
    x = np.zeros(case.plant.n)
    if kind.endswith("(out=)"):
        return lambda: ctrl.step(x, r, out=out)
    return lambda: ctrl.step(x, r)


def has_out(case) -> bool:
    """Whether this bomac's step takes out= (releases before 2026-12-20 did not)."""
    try:
        stepper("RealTimeController.step (out=)", case)()
    except TypeError:
        return False
    return True


def measure(step, calls: int) -> np.ndarray:
    """Per-call times in ns, one perf_counter_ns pair around each call."""
    out = np.empty(calls, dtype=np.int64)
    clock = time.perf_counter_ns
    for i in range(calls):
        t0 = clock()
        step()
        out[i] = clock() - t0
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=1_000_000, help="calls per kind and GC mode")
    ap.add_argument("--blocks", type=int, default=10, help="interleaved blocks per kind")
    ap.add_argument("--cpu", type=int, default=None, help="pin to this core")
    ap.add_argument("--fifo", type=int, default=None, help="SCHED_FIFO at this priority")
    args = ap.parse_args(argv)
    if args.cpu is not None:
        os.sched_setaffinity(0, {args.cpu})
    if args.fifo is not None:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(args.fifo))
    case = bomac.presets.turbofan("slc")
    kinds: tuple[str, ...] = ("ClosedLoop.step", "RealTimeController.step")
    if has_out(case):
        kinds += tuple(f"{k} (out=)" for k in kinds)
    pinned = f"pinned to CPU {args.cpu}" if args.cpu is not None else "not pinned"
    if args.fifo is not None:
        pinned += f", SCHED_FIFO {args.fifo}"
    print(f"{machine()}; {pinned}; {args.calls} calls of each, in {args.blocks} interleaved blocks")
    print(
        f"{'step':32s} {'GC':7s} {'p50':>7s} {'p99':>7s} {'p99.9':>7s} {'max':>8s}  µs"
        "   p99/p50 p99.9/p50"
    )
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
        mode = "frozen" if frozen else "running"
        p50s = {}
        for k in kinds:
            t = np.concatenate(times[k]) / 1000.0
            p50, p99, p999 = np.percentile(t, [50, 99, 99.9])
            p50s[k] = p50
            print(
                f"{k:32s} {mode:7s} {p50:7.3f} {p99:7.3f} {p999:7.3f} {t.max():8.1f}"
                f"       {p99 / p50:5.2f} {p999 / p50:7.2f}"
            )
        for suffix in ("", " (out=)"):
            rt, cl = f"RealTimeController.step{suffix}", f"ClosedLoop.step{suffix}"
            if rt in p50s:
                print(
                    f"  p50 RealTimeController / ClosedLoop{suffix} ({mode}): "
                    f"{p50s[rt] / p50s[cl]:.2f}"
                )


if __name__ == "__main__":
    main()
