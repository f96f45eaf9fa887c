"""The limit line: bomac against the paper's closed loop hand-written in plain C.

``benches/c_loop/loop.c`` is the paper's loop (plant (47) with its slow
actuator, reference model, predictor, the BOMAL law (43) with ΔK_x, ΔK_r, Ω_P,
Λ̂), classic RK4 at a fixed step with the command linear between samples, and
the eight whole-run tracking indices per output of
``bomac.metrics.tracking_indices``, written from docs/theory.md and
``tests/support/reference_numpy.py`` (never from the Rust core), built with
``gcc -O3 -march=native -shared -fPIC`` into /tmp (``benches/c_loop/build.sh``;
nothing binary is committed) and loaded with ctypes. Two entry points:
``run_scalar`` (one case, scalar, optionally recording every sample) and
``run_soa`` (W = 4 or 8 cases at a time in structure-of-arrays layout,
vectorised by gcc; every parameter per lane).

On the paper's 30 s SLC mission (``bomac.presets.turbofan("slc")``, dt 1 ms,
30,000 RK4 steps), in one process, interleaved over ``--repeats`` repeats:

(a) ``bomac.simulate`` with record_every=1000 and record_every=1;
(b) ``bomac.sweep`` of 1 case and of 1,000 γ × κ cases, workers=1 and 2;
(c) the C scalar loop without recording and recording every sample;
(d) the C SoA loop on the same 1,000 cases at W = 4 and W = 8 (one thread,
    and W = 8 split over two threads: ctypes releases the GIL);

medians in ns per RK4 step (per case for sweeps) and the ratios bomac/C (the
median of each repeat's ratio of adjacent runs, and their range).

Equal work first: every matrix comes from the case's plant and controller
objects (``case.plant.A``, ``case.controller.design.A_P``, ...), and the C
loop's final state, recorded run and indices must equal ``bomac.simulate``'s,
``bomac.metrics.result_indices``' and the sweep's to a relative 1e-9 (the
worst difference is printed); otherwise no timing is printed.

Run: ``python benches/c_limit.py`` (``--repeats 7``; ``--cases`` for another
sweep size).
"""

from __future__ import annotations

import argparse
import ctypes
import os
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from bench_cases import sweep_case

import bomac
from bomac._simulate import DIVERGENCE_BOUND
from bomac.cli.bench import machine
from bomac.metrics import INDEX_NAMES

HERE = Path(__file__).resolve().parent / "c_loop"
SOURCE = HERE / "loop.c"
BUILD = HERE / "build.sh"
OUT_DIR = Path(os.environ.get("BOMAC_C_LOOP_DIR", "/tmp/bomac_c_loop"))
LIB = OUT_DIR / "loop.so"

#: Layout of loop.c: states, recorded values per sample, indices per output, parameters.
NS, NREC, NI, NPARAM = 24, 26, 8, 88
TOLERANCE = 1e-9
STEADY_WINDOW, HOLD_TOL = 1.0, 1e-12

_dp = ctypes.POINTER(ctypes.c_double)
_lp = ctypes.POINTER(ctypes.c_long)


def load() -> ctypes.CDLL:
    """loop.so, built by build.sh when missing or older than loop.c or build.sh."""
    newest = max(SOURCE.stat().st_mtime, BUILD.stat().st_mtime)
    if not LIB.exists() or LIB.stat().st_mtime < newest:
        subprocess.run(["sh", str(BUILD), str(OUT_DIR)], check=True, capture_output=True)
    lib = ctypes.CDLL(str(LIB))
    lib.run_scalar.restype = ctypes.c_long
    lib.run_scalar.argtypes = [_dp, _dp, ctypes.c_long] + [ctypes.c_double] * 4 + [_dp] * 3
    lib.run_soa.restype = ctypes.c_int
    lib.run_soa.argtypes = (
        [ctypes.c_int, ctypes.c_long, _dp, _dp, ctypes.c_long]
        + [ctypes.c_double] * 4
        + [_dp, _dp, _lp]
    )
    sizes = (ctypes.c_int * 4)()
    lib.loop_sizes(sizes)
    if tuple(sizes) != (NS, NREC, NI, NPARAM):
        sys.exit(f"loop.c's layout {tuple(sizes)} is not this script's {(NS, NREC, NI, NPARAM)}")
    return lib


def vectorised() -> list[str]:
    """gcc's -fopt-info-vec lines of the build, source line and what it did."""
    path = OUT_DIR / "vec.txt"
    if not path.exists():
        return []
    src = SOURCE.read_text().splitlines()
    seen: dict[str, str] = {}
    for line in path.read_text().splitlines():
        parts = line.split(":")
        if len(parts) < 5 or "vectorized" not in line:
            continue
        no = int(parts[1])
        what = parts[-1].strip()
        key = f"line {no}: {what}"
        seen.setdefault(key, src[no - 1].strip()[:60])
    return [f"{k}   [{v}]" for k, v in seen.items()]


def params(plant, controller) -> np.ndarray:
    """loop.c's parameter vector of one case, from its plant and controller objects."""
    d = controller.design
    for name in ("theta_max_", "lambda_bounds_"):
        if getattr(controller, name) is not None:
            sys.exit(f"loop.c has no projection: controller.{name} must be None")
    if plant.has_limits or np.any(np.asarray(plant.noise_std) != 0):
        sys.exit("loop.c has no actuator limits and no sensor noise")
    if (plant.n, plant.m, plant.q) != (2, 2, 2):
        sys.exit("loop.c is the paper's 2×2 loop")
    Lh0 = controller.Lambda_hat0_
    mats = [
        plant.A, plant.B, plant.M, plant.Omega, plant.Lambda, plant.C, [plant.eps],
        d.Am, d.Bm, d.A_P, d.B_P, d.K_x, d.K_r, d.P, d.U, np.linalg.inv(d.Am).T,
        controller.Gamma_x_, controller.Gamma_r_, controller.Gamma_Omega_,
        controller.Gamma_Lambda_, [d.eps], [controller.gamma_], [controller.kappa_],
        np.eye(2) if Lh0 is None else Lh0,
        plant.outputs.scale, plant.outputs.reference,
    ]  # fmt: skip
    out = np.concatenate([np.asarray(m, dtype=float).ravel() for m in mats])
    assert out.shape == (NPARAM,), out.shape
    return out


class CLoop:
    """The two entry points of loop.c on one command ``r`` at step ``dt``."""

    def __init__(self, lib: ctypes.CDLL, r: np.ndarray, dt: float):
        self.lib = lib
        self.r = np.ascontiguousarray(r, dtype=float)
        self.n = self.r.shape[0] - 1
        self.dt = dt

    def scalar(self, p: np.ndarray, record: bool = False):
        """(final state (24,), indices (2, 8), recorded (N+1, 26) or None, diverged step)."""
        state, idx = np.empty(NS), np.empty((2, NI))
        rec = np.empty((self.n + 1, NREC)) if record else None
        div = self.lib.run_scalar(
            p.ctypes.data_as(_dp), self.r.ctypes.data_as(_dp), self.n, self.dt,
            STEADY_WINDOW, HOLD_TOL, DIVERGENCE_BOUND,
            state.ctypes.data_as(_dp), idx.ctypes.data_as(_dp),
            None if rec is None else rec.ctypes.data_as(_dp),
        )  # fmt: skip
        return state, idx, rec, div

    def soa(self, W: int, ps: np.ndarray, threads: int = 1):
        """(final states (cases, 24), indices (cases, 2, 8), diverged step per case)."""
        ps = np.ascontiguousarray(ps)
        cases = ps.shape[0]
        states, idx = np.empty((cases, NS)), np.empty((cases, 2, NI))
        div = np.empty(cases, dtype=np.int64)

        def part(a: int, b: int) -> None:
            rc = self.lib.run_soa(
                W, b - a, ps[a:].ctypes.data_as(_dp), self.r.ctypes.data_as(_dp), self.n,
                self.dt, STEADY_WINDOW, HOLD_TOL, DIVERGENCE_BOUND,
                states[a:].ctypes.data_as(_dp), idx[a:].ctypes.data_as(_dp),
                div[a:].ctypes.data_as(_lp),
            )  # fmt: skip
            if rc != 0:
                raise RuntimeError(f"run_soa returned {rc}")

        if threads == 1:
            part(0, cases)
        else:  # whole lane groups per thread
            groups = -(-cases // W)
            cuts = [min(cases, W * (groups * i // threads)) for i in range(threads + 1)]
            pool = [threading.Thread(target=part, args=(a, b)) for a, b in zip(cuts, cuts[1:])]
            for t in pool:
                t.start()
            for t in pool:
                t.join()
        return states, idx, div


def rel(a, b) -> float:
    """Largest |a − b| / |b| elementwise (0 where both are 0)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    d = np.abs(a - b)
    den = np.abs(b)
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.where(d == 0, 0.0, d / den)
    return float(np.max(r))


def rel_signal(a, b) -> float:
    """Largest |a − b| over a recorded signal relative to its largest |b|."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def final_state(res) -> np.ndarray:
    """bomac's last sample in loop.c's state order."""
    parts = [res.x, res.u, res.x_m, res.x_hat, res.dK_x, res.dK_r, res.Omega_P, res.Lambda_hat]
    return np.concatenate([np.asarray(p[-1]).ravel() for p in parts])


def indices_of(metrics: dict, i: int) -> np.ndarray:
    """(2, 8) indices of case i of a sweep's metrics, INDEX_NAMES order."""
    return np.array([[metrics[k][i, o] for k in INDEX_NAMES] for o in range(2)])


def equal_work(case, loop: CLoop, cases: list[dict], sw1, sw_many) -> dict[str, float]:
    """Worst relative differences of the C loop against bomac; exits if any is > 1e-9."""
    res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, record_every=1)
    p = params(case.plant, case.controller)
    state, idx, rec, div = loop.scalar(p, record=True)
    state0, idx0, _, _ = loop.scalar(p)
    ri = bomac.metrics.result_indices(res)
    ref_idx = np.array([[ri[name][k] for k in INDEX_NAMES] for name in res.outputs.names])
    worst = {}
    worst["scalar final state vs simulate (elementwise)"] = rel(state, final_state(res))
    worst["scalar, no recording = recording (bitwise: 0)"] = max(rel(state0, state), rel(idx0, idx))
    signals = [res.x, res.u, res.x_m, res.x_hat, res.dK_x, res.dK_r, res.Omega_P, res.Lambda_hat]
    off = 0
    rec_worst = 0.0
    for s in signals:
        w = int(np.prod(s.shape[1:]))
        rec_worst = max(rec_worst, rel_signal(rec[:, off : off + w], s.reshape(len(s), w)))
        off += w
    rec_worst = max(rec_worst, rel_signal(rec[:, NS:], res.v))
    worst["scalar recorded run vs simulate record_every=1 (per signal, of its max)"] = rec_worst
    worst["scalar indices vs metrics.result_indices(simulate)"] = rel(idx, ref_idx)
    worst["scalar indices vs sweep of 1 case"] = rel(idx, indices_of(sw1.metrics, 0))
    ps = np.array([params(case.plant, case.controller.replace(**c)) for c in cases])
    sweep_idx = np.array([indices_of(sw_many.metrics, i) for i in range(len(cases))])
    for W in (4, 8):
        st, ix, dv = loop.soa(W, ps)
        worst[f"SoA W={W} indices vs sweep of {len(cases)} cases"] = rel(ix, sweep_idx)
        picks = [0, len(cases) // 2, len(cases) - 1]
        worst[f"SoA W={W} final states vs scalar (cases {picks})"] = max(
            rel(st[i], loop.scalar(ps[i])[0]) for i in picks
        )
        if np.any(dv >= 0) or np.any(sw_many.diverged):
            sys.exit("a case diverged: not the work this benchmark compares")
    print(f"equal work (relative differences; tolerance {TOLERANCE:g}):")
    for k, v in worst.items():
        print(f"  {k:72s} {v:9.2e}")
    if div >= 0 or not all(v <= TOLERANCE for v in worst.values()):
        sys.exit("the C loop does not do bomac's work: no timings")
    return worst


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=7, help="interleaved repeats (default 7, >= 5)")
    ap.add_argument(
        "--cases", type=int, nargs=2, default=(25, 40), metavar=("N_GAMMA", "N_KAPPA"),
        help="the γ × κ grid of the sweeps (default 25 40: 1,000 cases)",
    )  # fmt: skip
    args = ap.parse_args(argv)
    if args.repeats < 5:
        ap.error("--repeats must be at least 5")

    lib = load()
    case = bomac.presets.turbofan("slc")
    steps = len(case.t) - 1
    loop = CLoop(lib, case.r, case.dt)
    grid = {
        "controller.gamma": np.linspace(0.0005, 0.02, args.cases[0]),
        "controller.kappa": np.linspace(0.0005, 0.02, args.cases[1]),
    }
    sw_many = sweep_case(case, grid=grid, workers=1)
    cases = [
        {"gamma": float(g), "kappa": float(k)}
        for g, k in zip(sw_many.params["controller.gamma"], sw_many.params["controller.kappa"])
    ]
    ncases = len(cases)
    sw1 = sweep_case(case, cases=[{}], workers=1)

    print(f"on {machine()}; gcc {gcc_version()}, -O3 -march=native")
    print(
        f"bomac {bomac.__version__}; the paper's SLC mission, {case.t[-1]:g} s at dt = "
        f"{case.dt * 1e3:g} ms ({steps:,} RK4 steps); sweeps of {ncases:,} γ × κ cases"
    )
    equal_work(case, loop, cases, sw1, sw_many)

    p = params(case.plant, case.controller)
    ps = np.array([params(case.plant, case.controller.replace(**c)) for c in cases])

    def sim(every):
        return lambda: bomac.simulate(
            case.plant, case.controller, case.r, dt=case.dt, record_every=every
        )

    runs = {  # name: (callable, cases it integrates)
        "bomac.simulate record_every=1000": (sim(1000), 1),
        "bomac.simulate record_every=1": (sim(1), 1),
        "bomac.sweep 1 case": (lambda: sweep_case(case, cases=[{}], workers=1), 1),
        f"bomac.sweep {ncases} cases, 1 worker": (
            lambda: sweep_case(case, grid=grid, workers=1),
            ncases,
        ),
        f"bomac.sweep {ncases} cases, 2 workers": (
            lambda: sweep_case(case, grid=grid, workers=2),
            ncases,
        ),
        "C scalar, no recording": (lambda: loop.scalar(p), 1),
        "C scalar, recording every step": (lambda: loop.scalar(p, record=True), 1),
        f"C SoA W=4, {ncases} cases, 1 thread": (lambda: loop.soa(4, ps), ncases),
        f"C SoA W=8, {ncases} cases, 1 thread": (lambda: loop.soa(8, ps), ncases),
        f"C SoA W=4, {ncases} cases, 2 threads": (lambda: loop.soa(4, ps, threads=2), ncases),
        f"C SoA W=8, {ncases} cases, 2 threads": (lambda: loop.soa(8, ps, threads=2), ncases),
    }
    times: dict[str, list[float]] = {k: [] for k in runs}
    for f, _ in runs.values():  # warm-up
        f()
    for _ in range(args.repeats):
        for name, (f, _) in runs.items():  # interleaved: a slow spell hits neighbours alike
            t0 = time.perf_counter()
            f()
            times[name].append(time.perf_counter() - t0)

    per = {k: statistics.median(v) / (runs[k][1] * steps) * 1e9 for k, v in times.items()}
    print(f"\nns per RK4 step (per case for sweeps), median of {args.repeats} interleaved repeats:")
    for k, v in per.items():
        print(f"  {k:40s} {v:9.1f}")

    names = list(runs)
    pairs = [
        (names[0], names[5]),
        (names[1], names[6]),
        (names[2], names[5]),
        (names[3], names[5]),
        (names[3], names[7]),
        (names[3], names[8]),
        (names[4], names[9]),
        (names[4], names[10]),
    ]
    print("\nbomac / C, per step (median of the repeats' ratios; their range):")
    for a, b in pairs:
        ratios = [(ta / runs[a][1]) / (tb / runs[b][1]) for ta, tb in zip(times[a], times[b])]
        print(
            f"  {a:40s} / {b:38s} {statistics.median(ratios):6.2f}"
            f"  ({min(ratios):.2f}-{max(ratios):.2f})"
        )
    print("\ngcc -fopt-info-vec (loop.c):")
    for line in vectorised():
        print(f"  {line}")


def gcc_version() -> str:
    out = subprocess.run(["gcc", "-dumpfullversion"], capture_output=True, text=True)
    return out.stdout.strip()


if __name__ == "__main__":
    main()
