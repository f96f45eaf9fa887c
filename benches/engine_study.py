"""Studies on the nonlinear engine: a sweep and the engine-health Monte Carlo.

On the 30 s SLC mission at 1 kHz (30,000 RK4 steps) with the paper's BOMAC
and the engine's default limit protection (``bomac.presets.turbofan("slc",
plant="nonlinear")``), in one process:

(a) a sweep of 8 γ × 8 κ = 64 cases (one engine, shared by every case) on 1
    and 2 workers, interleaved over ``--repeats`` repeats: medians, and the
    speed-up as the median of each repeat's paired ratio;
(b) the share of that sweep's time spent in Python: everything outside the
    core's sweep call (building each case's plant and law, the result),
    measured by timing that call;
(c) ``bomac.presets.health_monte_carlo`` of ``--mc-cases`` (default 1,000)
    engine-health draws on 2 workers, once: its wall time, the time per RK4
    step per case, and how many draws flew the whole mission; and its
    Python share as in (b).

    python benches/engine_study.py [--repeats 3] [--mc-cases 1000]
"""

from __future__ import annotations

import argparse
import statistics
import time
from collections.abc import Callable
from typing import Any

import numpy as np

import bomac
from bomac import _native
from bomac.cli.bench import machine

#: The γ × κ grid of (a): the range of Remark 5's trade-off, 8 values each.
GRID = {
    "controller.gamma": np.linspace(0.0005, 0.02, 8),
    "controller.kappa": np.linspace(0.0005, 0.02, 8),
}


class CoreClock:
    """Wall time spent inside the core's sweep call, summed over calls (from
    any thread: chunks on an executor are timed where they run)."""

    def __init__(self) -> None:
        self.seconds = 0.0
        self._inner: Callable[..., Any] = _native.sweep

    def __enter__(self) -> CoreClock:
        def timed(*args: Any, **kw: Any) -> Any:
            t0 = time.perf_counter()
            try:
                return self._inner(*args, **kw)
            finally:
                self.seconds += time.perf_counter() - t0

        _native.sweep = timed
        return self

    def __exit__(self, *exc: object) -> None:
        _native.sweep = self._inner


def timed_study(run: Callable[[], Any]) -> tuple[float, float, Any]:
    """(wall time s, Python share of it, the study's result) of ``run()``."""
    with CoreClock() as clock:
        t0 = time.perf_counter()
        result = run()
        wall = time.perf_counter() - t0
    return wall, 1.0 - clock.seconds / wall, result


def engine_sweep(case: Any, repeats: int) -> dict[str, float]:
    """(a) and (b): the 64-case sweep on 1 and 2 workers, interleaved."""

    def run(workers: int) -> Any:
        return bomac.sweep(
            case.plant,
            case.controller,
            case.r,
            case.dt,
            grid=GRID,
            workers=workers,
            progress=False,
            scale=case.design_x,
        )

    times: dict[int, list[float]] = {1: [], 2: []}
    shares: list[float] = []
    for _ in range(repeats):
        for workers in (1, 2):
            wall, share, res = timed_study(lambda: run(workers))
            times[workers].append(wall)
            shares.append(share)
    cases, steps = len(res), len(case.t) - 1
    t1, t2 = (statistics.median(times[w]) for w in (1, 2))
    ratios = sorted(a / b for a, b in zip(times[1], times[2]))
    print(
        f"\nengine sweep, {cases} γ × κ cases of the {case.t[-1]:g} s mission "
        f"(median of {repeats}, interleaved):"
    )
    print(f"  1 worker   {t1:7.2f} s   {t1 / (cases * steps) * 1e6:.2f} µs per RK4 step per case")
    print(
        f"  2 workers  {t2:7.2f} s   speed-up {statistics.median(ratios):.2f}x "
        f"(per repeat {', '.join(f'{x:.2f}' for x in ratios)})   diverged {int(res.diverged.sum())}"
    )
    print(
        f"  Python share of the sweep's time: median {100 * statistics.median(shares):.2f} % "
        f"(max {100 * max(shares):.2f} %)"
    )
    return {"t1": t1, "t2": t2, "speedup": statistics.median(ratios)}


def health_mc(case: Any, n: int) -> dict[str, float]:
    """(c): the engine-health Monte Carlo of ``n`` draws on 2 workers, once."""
    wall, share, mc = timed_study(
        lambda: bomac.presets.health_monte_carlo(case, n=n, seed=2026, workers=2, progress=False)
    )
    steps = len(case.t) - 1
    flew = int((~mc.diverged).sum())
    print(
        f"\nengine-health Monte Carlo, {n} draws ({', '.join(bomac.presets.HEALTH_RANGE)} "
        f"uniform in [0.97, 1]), 2 workers, once:"
    )
    print(
        f"  {wall:7.1f} s   {wall * 2 / (n * steps) * 1e6:.2f} µs per RK4 step per case per core"
        f"   {flew} of {n} flew the whole mission"
    )
    print(f"  Python share: {100 * share:.2f} %")
    s = mc.summary()
    print(
        "  MAE p5 / p50 / p95: "
        + "; ".join(
            f"{o} {s['MAE'][o]['p5']:.1f} / {s['MAE'][o]['p50']:.1f} / {s['MAE'][o]['p95']:.1f} rpm"
            for o in mc.output_names
        )
    )
    return {"wall": wall, "share": share, "flew": flew}


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats of (a)")
    ap.add_argument("--mc-cases", type=int, default=1000, help="draws of (c); 0 skips it")
    args = ap.parse_args(argv)
    if args.repeats < 1 or args.mc_cases < 0:
        ap.error("--repeats must be >= 1 and --mc-cases >= 0")
    case = bomac.presets.turbofan("slc", plant="nonlinear")
    print(f"on {machine()}")
    case.simulate(record_every=1000)  # warm: trims cached, extension loaded
    engine_sweep(case, args.repeats)
    if args.mc_cases:
        health_mc(case, args.mc_cases)


if __name__ == "__main__":
    main()
