"""One-run comparison of bomac against the alternatives.

Times, on the same machine in one run (medians of repeats):

- the 35 s FTS -> idle -> FTS mission at 1 kHz (35,000 RK4 steps) with
  ``bomac.simulate``, a plain NumPy RK4 loop of the same equations
  (``tests/support/reference_numpy.py``), and ``scipy.integrate.solve_ivp`` (RK45,
  rtol 1e-6) on a NumPy right-hand side;
- a sweep of 50 γ × 50 κ = 2,500 cases of that mission with 1 and 2 workers
  (interleaved repeats, medians);
- ``ClosedLoop.step`` and ``RealTimeController.step`` per call;
- memory flatness: the peak resident memory of fresh processes running a sweep
  and a Monte Carlo study of 1,600 and of 200,000 cases of a 2-step mission
  (``benches/sweep_memory.py``), with what the result itself holds per case;
- per-step flatness: ``ClosedLoop.step`` after 1 M decaying steps against its
  first steps, and ``simulate`` per step at t_end = 3500 s against the 30 s
  mission (interleaved repeats, medians).

- a peer: ``bomac.sweep`` against a hand-written numba kernel of the same loop
  (``benches/numba_peer.py``) on 200 and 1,000 γ × κ cases, 1 and 2 threads,
  ns per RK4 step per case (``--only peer``; needs numba, the ``bench`` extra;
  not part of the default run).

``--all`` adds, in the same run, the peer, the plants beyond the linear
one (``benches/measure_plants.py``), the work-precision comparison with
``bomac.estimate_error`` (``benches/work_precision.py``), the studies on the
nonlinear engine (``benches/engine_study.py``: a 64-case engine sweep on 1
and 2 workers, the Python share of a study, the 1,000-draw engine-health
Monte Carlo), the real-time latency table (``benches/realtime_latency.py``,
p50/p99/p99.9/max, in a child process pinned to one core) and the C limit
line (``benches/c_limit.py``, needs gcc): every figure of the README's speed
tables but the criterion ones (``cargo bench``) from one run. Every section
names the CPU and the sweep kernel's build (its SIMD level) it ran on.

Run: ``python benches/compare.py`` (``--quick`` for a smaller sweep; ``--only
memory``, ``--only flatness`` or ``--only peer`` for one comparison; ``--all``
for everything; the 200,000-case runs take several minutes each).
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from bench_cases import numpy_rhs, sweep_case
from scipy.integrate import solve_ivp

import bomac
from bomac.cli.bench import machine, median_time, per_call

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "support"))
from reference_numpy import ref_simulate  # noqa: E402  (the independent NumPy loop)

MEMORY_SCRIPT = Path(__file__).resolve().parent / "sweep_memory.py"

#: Grids of the numba comparison: γ values × κ values = cases.
PEER_GRIDS = ((10, 20), (25, 40))


def peer_grid(n_gamma: int, n_kappa: int) -> dict[str, np.ndarray]:
    """A γ × κ grid over the range of Remark 5's trade-off."""
    return {
        "controller.gamma": np.linspace(0.0005, 0.02, n_gamma),
        "controller.kappa": np.linspace(0.0005, 0.02, n_kappa),
    }


def numba_peer(repeats: int, t_end: float) -> None:
    """bomac.sweep against the hand-written numba kernel (benches/numba_peer.py) on
    the same γ × κ cases, 1 and 2 threads, interleaved repeats, medians; numba's
    compile time apart (its warm-up call is not timed)."""
    try:
        import numba
        import numba_peer as peer
    except ImportError as exc:
        sys.exit(f"--only peer needs numba: pip install 'bomac[bench]' ({exc})")
    case = bomac.presets.turbofan("slc", t_end=t_end)
    steps = len(case.t) - 1
    c = peer.loop_parameters(case.plant, bomac.presets.TURBOFAN)
    compile_s = peer.compile_kernel(c, case.r, case.dt, case.design_x)
    print(
        f"\nnumba {numba.__version__} peer against bomac.sweep, the {t_end:g} s mission at "
        f"{case.dt * 1e3:g} ms ({steps:,} RK4 steps per case); numba compile {compile_s:.1f} s "
        f"(not timed below); median of {repeats} interleaved repeats, ns per RK4 step per case:"
    )
    print(
        "(numba/bomac: how many times faster bomac is, the median of each repeat's ratio "
        "of adjacent runs, and their range; speed-up: 1 thread / 2 threads, likewise)"
    )
    print(
        f"  {'cases':>6s} {'threads':>7s} {'bomac._sweep':>12s} {'numba':>8s} {'numba/bomac':>12s}"
        f" {'range':>11s}"
    )
    for n_gamma, n_kappa in PEER_GRIDS:
        grid = peer_grid(n_gamma, n_kappa)
        gg, kk = (a.ravel() for a in np.meshgrid(*grid.values(), indexing="ij"))
        cases = len(gg)
        times: dict[tuple[str, int], list[float]] = {}
        worst = 0.0
        for _ in range(repeats):
            for threads in (1, 2):  # interleaved: a slow spell hits both tools
                t0 = time.perf_counter()
                sw = sweep_case(case, grid=grid, workers=threads)
                times.setdefault(("bomac", threads), []).append(time.perf_counter() - t0)
                numba.set_num_threads(threads)
                t0 = time.perf_counter()
                mae = peer.mae_cases(c, gg, kk, case.r, case.dt, case.design_x)
                times.setdefault(("numba", threads), []).append(time.perf_counter() - t0)
                worst = max(worst, float(np.max(np.abs(mae / sw.metrics["MAE"] - 1.0))))
        for threads in (1, 2):
            b, nb = (
                statistics.median(times[(tool, threads)]) / (cases * steps) * 1e9
                for tool in ("bomac", "numba")
            )
            ratios = paired(times[("numba", threads)], times[("bomac", threads)])
            print(
                f"  {cases:6d} {threads:7d} {b:12.1f} {nb:8.1f} {statistics.median(ratios):12.2f}"
                f" {min(ratios):5.2f}-{max(ratios):.2f}"
            )
        for tool in ("bomac", "numba"):
            ups = paired(times[(tool, 1)], times[(tool, 2)])
            print(
                f"  {'':6s} {tool} 2-thread speed-up {statistics.median(ups):.2f} "
                f"({min(ups):.2f}-{max(ups):.2f})"
            )
        print(f"  {'':6s} (MAE agree to {worst:.1e} relative)")
    numba.set_num_threads(numba.config.NUMBA_NUM_THREADS)


def paired(num: list[float], den: list[float]) -> list[float]:
    """num[i] / den[i]: ratios of runs made side by side (one repeat each), so a
    slow spell of a shared machine hits both sides of a ratio alike."""
    return [a / b for a, b in zip(num, den)]


def peak_rss_mb(what: str, cases: int) -> tuple[float, float, float]:
    """(peak, before the call, result data) in MB of a new interpreter that runs
    one ``what`` ("sweep" or "monte_carlo") of ``cases`` 2-step missions."""
    out = subprocess.run(
        [sys.executable, str(MEMORY_SCRIPT), what, str(cases)],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    peak, before, data = map(float, out.split())
    return peak, before, data


def memory_flatness(small: int, large: int) -> None:
    """Peak RSS at ``small`` and ``large`` cases, their ratio, and what the result
    holds per case (intrinsic) against the rest (overhead)."""
    print(f"\npeak RSS of a fresh process, {small:,} vs {large:,} cases of a 2-step mission (MB):")
    for what in ("sweep", "monte_carlo"):
        (p1, b1, d1), (p2, b2, d2) = peak_rss_mb(what, small), peak_rss_mb(what, large)
        per_case = (d2 - d1) * 2**20 / (large - small)
        over1, over2 = p1 - b1 - d1, p2 - b2 - d2
        print(
            f"  {what:12s} {p1:7.1f} -> {p2:7.1f}   ratio {p2 / p1:.2f}   "
            f"result data {d2:.1f} ({per_case:.0f} B/case)   overhead beyond the "
            f"result {over1:.1f} -> {over2:.1f}   ratio without the result "
            f"{(p2 - d2) / (p1 - d1):.2f}"
        )


def step_flatness(aged_steps: int = 1_000_000, block: int = 20_000, repeats: int = 7) -> None:
    """Per-call cost of ClosedLoop.step after ``aged_steps`` decaying steps
    (x0 = 0.01, r = 0) against its first steps, and simulate's per-step cost at
    t_end = 3500 s against the 30 s mission; interleaved repeats, medians."""
    case = bomac.presets.turbofan("slc")
    r0, x0 = np.zeros(2), np.array([0.01, 0.01])
    fresh = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt, x0=x0)
    aged = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt, x0=x0)
    for _ in range(aged_steps):
        aged.step(r0)

    def steps(loop):
        t0 = time.perf_counter()
        for _ in range(block):
            loop.step(r0)
        return (time.perf_counter() - t0) / block

    first, later = [], []
    for _ in range(repeats):
        fresh.reset(x0)
        first.append(steps(fresh))
        later.append(steps(aged))
    f, a = statistics.median(first), statistics.median(later)
    print(
        f"\nClosedLoop.step, x0 = [0.01, 0.01], r = 0 (median of {repeats} x {block:,} "
        f"calls, interleaved):"
    )
    print(f"  {'first steps':24s}{f * 1e6:6.3f} us")
    print(
        f"  {f'after {aged_steps:,} steps':24s}{a * 1e6:6.3f} us   ratio {a / f:.2f} "
        f"(target <= 1.5)"
    )

    long, short = (bomac.presets.turbofan("slc", t_end=t) for t in (3500.0, 30.0))

    def per_step(c, runs):
        t0 = time.perf_counter()
        for _ in range(runs):
            bomac.simulate(c.plant, c.controller, c.r, dt=c.dt, record_every=1000)
        return (time.perf_counter() - t0) / (runs * (len(c.t) - 1))

    at_long, at_short = [], []
    for _ in range(repeats):
        at_long.append(per_step(long, 1))
        at_short.append(per_step(short, 20))
    lo, sh = statistics.median(at_long), statistics.median(at_short)
    print(f"simulate per step, record_every = 1000 (median of {repeats}, interleaved):")
    print(f"  {'30 s mission':24s}{sh * 1e9:6.1f} ns")
    print(f"  {'t_end = 3500 s':24s}{lo * 1e9:6.1f} ns   ratio {lo / sh:.2f} (target <= 1.5)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10 x 10 sweep instead of 50 x 50")
    ap.add_argument(
        "--repeats", type=int, default=3, help="timed sweeps per worker count (default: 3)"
    )
    ap.add_argument(
        "--only",
        choices=("memory", "flatness", "peer"),
        help="run only the memory, the per-step flatness or the numba peer comparison "
        "(peer: needs the bench extra)",
    )
    ap.add_argument(
        "--all",
        action="store_true",
        help="also the numba peer, the plants and the work-precision comparison, in this run",
    )
    ap.add_argument(
        "--peer-t-end",
        type=float,
        default=30.0,
        help="mission length of the numba peer comparison, s (default: 30)",
    )
    ap.add_argument(
        "--cases",
        type=int,
        nargs=2,
        default=(1_600, 200_000),
        metavar=("SMALL", "LARGE"),
        help="case counts of the memory comparison (default: 1600 200000)",
    )
    args = ap.parse_args()
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")
    if not 1 <= args.cases[0] < args.cases[1]:
        ap.error("--cases must be 1 <= SMALL < LARGE")
    if args.only == "peer":
        numba_peer(args.repeats, args.peer_t_end)
        return
    if args.only is not None:
        memory_flatness(*args.cases) if args.only == "memory" else step_flatness()
        return
    case = bomac.presets.turbofan("slc", t_end=35.0)  # the mission the README quotes
    print(f"on {machine()}")
    print(
        f"bomac {bomac.__version__}; mission {case.t[-1]:g} s at dt = {case.dt} s "
        f"({len(case.t) - 1} steps)"
    )

    t_bomac = median_time(case.simulate, 7)
    P = bomac.presets.TURBOFAN
    pl = case.plant

    def numpy_loop():
        ref_simulate(
            pl.A,
            pl.B,
            pl.eps,
            pl.M,
            pl.Omega,
            pl.Lambda,
            P["A"],
            P["B"],
            P["M"],
            P["eps"],
            P["Am"],
            P["Bm"],
            P["Q"],
            P["W"],
            P["Gamma_x"],
            P["Gamma_r"],
            P["Gamma_Omega"],
            case.r,
            case.dt,
            Gamma_Lambda=P["Gamma_Lambda"],
            gamma=P["gamma"],
            kappa=P["kappa"],
        )

    t_numpy = median_time(numpy_loop, 1)
    rhs, y0 = numpy_rhs(case)
    sol_holder = {}

    def scipy_run():
        sol_holder["sol"] = solve_ivp(
            rhs, (0, case.t[-1]), y0, method="RK45", rtol=1e-6, t_eval=case.t
        )

    t_scipy = median_time(scipy_run, 1)
    res = case.simulate()
    sol = sol_holder["sol"]
    agree = np.max(np.abs(sol.y[0:2].T - res.x))
    print("\n35 s mission, single run (median):")
    print(f"  bomac.simulate            {t_bomac * 1e3:9.1f} ms")
    print(f"  plain NumPy RK4 loop      {t_numpy * 1e3:9.1f} ms   ratio {t_numpy / t_bomac:7.0f}x")
    print(
        f"  solve_ivp RK45 rtol 1e-6  {t_scipy * 1e3:9.1f} ms   ratio {t_scipy / t_bomac:7.0f}x"
        f"   (max |x - x_bomac| = {agree:.1e})"
    )

    k = 10 if args.quick else 50
    grid = {
        "controller.gamma": np.linspace(0.0005, 0.02, k),
        "controller.kappa": np.linspace(0.0005, 0.02, k),
    }
    times: dict[int, list[float]] = {1: [], 2: []}
    for _ in range(args.repeats):
        for workers in (1, 2):  # interleaved, so a slow spell of the machine hits both
            t0 = time.perf_counter()
            sw = sweep_case(case, grid=grid, workers=workers, scale=case.design_x)
            times[workers].append(time.perf_counter() - t0)
    t1, t2 = (statistics.median(times[w]) for w in (1, 2))
    ratios = sorted(a / b for a, b in zip(times[1], times[2]))
    print(f"\nsweep {k} x {k} = {k * k} cases of the mission (median of {args.repeats}):")
    print(f"  1 worker   {t1:7.2f} s")
    print(
        f"  2 workers  {t2:7.2f} s   speed-up {t1 / t2:.2f}x "
        f"(per repeat {', '.join(f'{x:.2f}' for x in ratios)})   "
        f"diverged {int(sw.diverged.sum())}"
    )

    memory_flatness(*args.cases)
    step_flatness()

    loop = bomac.ClosedLoop(case.plant, case.controller, dt=case.dt)
    rt = bomac.RealTimeController(case.controller, dt=case.dt)
    r = np.array([-0.1, -0.05])
    x = np.zeros(2)
    per = per_call(lambda: loop.step(r), 200_000)
    per_rt = per_call(lambda: rt.step(x, r), 200_000)
    print("\nper call from Python (median of 5 x 200k calls):")
    print(f"  ClosedLoop.step          {per * 1e6:6.2f} us")
    print(f"  RealTimeController.step  {per_rt * 1e6:6.2f} us")
    if args.all:
        the_rest(args)


def the_rest(args: argparse.Namespace) -> None:
    """``--all``: the peer, the plants and work-precision, after the rest."""
    import runpy

    numba_peer(args.repeats, args.peer_t_end)
    here = Path(__file__).resolve().parent
    print("\nplants beyond the linear one (benches/measure_plants.py):")
    runpy.run_path(str(here / "measure_plants.py"), run_name="__main__")
    print("\nwork-precision (benches/work_precision.py):")
    import work_precision

    work_precision.main(["--repeats", str(args.repeats)])
    print("\nstudies on the nonlinear engine (benches/engine_study.py):")
    import engine_study

    engine_study.main(["--repeats", str(args.repeats)])
    print("\nreal-time latency (benches/realtime_latency.py, its own process, pinned):")
    sys.stdout.flush()
    cpu = str(max(0, (os.cpu_count() or 1) - 1))  # the last core: the shell's is often 0
    latency = [sys.executable, str(here / "realtime_latency.py"), "--calls", "300000", "--cpu", cpu]
    subprocess.run(latency, check=True)
    print("\nthe C limit line (benches/c_limit.py):")
    import c_limit

    c_limit.main(["--repeats", str(max(args.repeats, 5))])


if __name__ == "__main__":
    main()
