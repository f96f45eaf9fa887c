"""Work-precision of bomac's fixed-step RK4 against scipy's adaptive solvers.

Error against time on the paper's case and 30 s mission: ``bomac.simulate`` at
dt ∈ {0.5, 1, 2, 5, 10, 20} ms, and ``scipy.integrate.solve_ivp`` (RK45, DOP853,
and LSODA with ``max_step``) over a range of tolerances. The error of a run is
the largest |y − y_ref| of the tracked outputs (N_f, N_c, in rpm) over the
samples every run shares (every 20 ms), against bomac at dt = 1e-5 s. Every run
records only those samples (bomac with ``record_every``, solve_ivp with
``t_eval``), so none pays for output the others do not make.

solve_ivp needs the closed loop's right-hand side: by default the numba kernel
of ``benches/numba_peer.py`` (compiled once, before timing), so the comparison
is of the integrators rather than of Python arithmetic; ``--rhs numpy`` uses
the plain NumPy one of ``benches/bench_cases.py`` instead (much slower per
evaluation).

LSODA's default ``max_step`` is unusable here: the first 5 s are an exact
equilibrium (r = 0, x = 0), its step grows past the whole mission, it never
sees the ramps and returns x ≡ 0 reporting success. The script checks and
prints that run, and otherwise gives LSODA ``max_step`` = 0.1 s.

Printed: the table, the reference's own uncertainty (the 1e-5 s run against a
1e-4 s run: round-off of 3 million steps), the ratio of solve_ivp's time to
bomac's at equal error (each curve's Pareto front interpolated log-log), and
``bomac.estimate_error`` at each dt beside the measured error.
``--plot FILE.png`` saves the curves.

Run: ``python benches/work_precision.py [--rhs numpy] [--repeats 3] [--plot wp.png]``.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

import bomac

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_cases import numpy_rhs  # noqa: E402  (the plain NumPy right-hand side)

BOMAC_DTS = (5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2)
REF_DT = 1e-5
SAMPLE_DT = 0.02  # the samples every run shares
RTOLS = (1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9, 1e-10)
METHODS = {"RK45": {}, "DOP853": {}, "LSODA": {"max_step": 0.1}}
ERROR_LEVELS = (1e-3, 3e-4, 1e-4, 3e-5, 1e-5, 1e-6, 1e-7)


def numba_rhs(case):
    """The closed loop's right-hand side for solve_ivp, from the numba peer's kernel."""
    import numba
    import numba_peer as peer

    c = peer.loop_parameters(case.plant, bomac.presets.TURBOFAN)
    gamma, kappa = bomac.presets.TURBOFAN["gamma"], bomac.presets.TURBOFAN["kappa"]
    r, dt = np.ascontiguousarray(case.r), case.dt
    deriv = peer.deriv

    @numba.njit
    def f(t, y):
        # The command linear between its samples, as bomac reads it.
        k = min(max(int(t / dt), 0), r.shape[0] - 2)
        a = t / dt - k
        r0 = r[k, 0] + a * (r[k + 1, 0] - r[k, 0])
        r1 = r[k, 1] + a * (r[k + 1, 1] - r[k, 1])
        out = np.empty(peer.NSTATE)
        deriv(np.ascontiguousarray(y), r0, r1, c, gamma, kappa, out)
        return out

    y0 = np.zeros(peer.NSTATE)
    y0[20] = y0[23] = 1.0  # Λ̂(0) = I
    f(0.0, y0)  # compile before any timing
    return f, y0


def timed(fn, repeats):
    """(median seconds, last result) of ``repeats`` calls."""
    times, out = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def bomac_runs(case, ref_y, repeats):
    """(label, seconds, steps, error) of bomac at each dt."""
    rows = []
    for dt in BOMAC_DTS:
        _, r = bomac.presets.mission(dt=dt, t_end=case.t[-1])
        every = int(round(SAMPLE_DT / dt))
        sec, res = timed(
            lambda: bomac.simulate(case.plant, case.controller, r, dt=dt, record_every=every),
            repeats,
        )
        err = float(np.max(np.abs(res.y - ref_y) * case.design_x))
        rows.append((f"dt = {dt * 1e3:g} ms", sec, len(r) - 1, err))
    return rows


def scipy_runs(rhs, y0, t_eval, ref_y, scale, method, options, repeats):
    """(label, seconds, evaluations, error) of solve_ivp at each rtol."""
    rows = []
    for rtol in RTOLS:
        sec, sol = timed(
            lambda: solve_ivp(
                rhs,
                (0.0, t_eval[-1]),
                y0,
                method=method,
                rtol=rtol,
                atol=1e-3 * rtol,
                t_eval=t_eval,
                **options,
            ),
            repeats,
        )
        err = float(np.max(np.abs(sol.y[:2].T - ref_y) * scale)) if sol.success else math.nan
        rows.append((f"rtol = {rtol:.0e}", sec, sol.nfev, err))
    return rows


def pareto(rows):
    """(error, seconds) of the points no faster point beats in error, by error."""
    best, front = math.inf, []
    for _, sec, _, err in sorted(rows, key=lambda row: row[1]):
        if err < best:
            best = err
            front.append((err, sec))
    return sorted(front)


def time_at(front, level):
    """Seconds at error ``level`` on a front, log-log interpolated (None outside it)."""
    errs = [e for e, _ in front]
    if not errs or not min(errs) <= level <= max(errs):
        return None
    return math.exp(np.interp(math.log(level), np.log(errs), np.log([s for _, s in front])))


def lsoda_default(rhs, y0, t_eval, scale):
    """LSODA with its default max_step: does it see the mission at all?"""
    sol = solve_ivp(rhs, (0.0, t_eval[-1]), y0, method="LSODA", rtol=1e-6, atol=1e-9, t_eval=t_eval)
    peak = float(np.max(np.abs(sol.y[:2]) * scale[:, None]))
    print(
        f"\nLSODA, default max_step, rtol 1e-6: success={sol.success}, {sol.nfev} "
        f"evaluations, largest |N_f|, |N_c| deviation {peak:g} rpm"
        + ("  <- x = 0 throughout: it stepped over the mission" if peak == 0.0 else "")
    )


def plot(path, curves):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6, 4.5))
    for name, rows in curves.items():
        pts = [(sec, err) for _, sec, _, err in rows if np.isfinite(err)]
        ax.loglog(*zip(*pts), "o-", label=name)
    ax.set_xlabel("time per mission (s)")
    ax.set_ylabel("max |y - y_ref| (rpm)")
    ax.set_title("work-precision, paper's case, 30 s mission")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"\nsaved {path}")


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--rhs",
        choices=("numba", "numpy"),
        default="numba",
        help="solve_ivp's right-hand side (default: numba, the bench extra)",
    )
    ap.add_argument("--repeats", type=int, default=3, help="timed runs per point (median)")
    ap.add_argument("--plot", metavar="FILE.png", help="save the curves")
    args = ap.parse_args(argv)
    case = bomac.presets.turbofan("slc")
    t_eval = case.t[:: int(round(SAMPLE_DT / case.dt))]
    _, r_ref = bomac.presets.mission(dt=REF_DT)
    ref = bomac.simulate(
        case.plant, case.controller, r_ref, dt=REF_DT, record_every=int(round(SAMPLE_DT / REF_DT))
    )
    _, r_chk = bomac.presets.mission(dt=1e-4)
    chk = bomac.simulate(case.plant, case.controller, r_chk, dt=1e-4, record_every=200)
    floor = float(np.max(np.abs(chk.y - ref.y) * case.design_x))
    rhs, y0 = numba_rhs(case) if args.rhs == "numba" else numpy_rhs(case)
    print(
        f"bomac {bomac.__version__}; the 30 s mission, error = max |y - y_ref| of N_f, N_c "
        f"(rpm) at the {len(t_eval)} samples every {SAMPLE_DT * 1e3:g} ms; reference: bomac "
        f"at dt = {REF_DT:g} s (against dt = 1e-4 s: {floor:.1e} rpm, so errors below about "
        f"1e-8 rpm are not resolved); solve_ivp right-hand side: {args.rhs}, atol = 1e-3 rtol; "
        f"medians of {args.repeats}"
    )
    # bomac's runs take milliseconds: more repeats for the same trust in the median.
    curves = {"bomac RK4": bomac_runs(case, ref.y, max(args.repeats, 7))}
    with warnings.catch_warnings(record=True) as caught:
        # Over the first 5 s (an exact equilibrium) RK45's and DOP853's steps grow
        # unchecked; the first ones into the ramp overflow before they are rejected.
        # Counted, not printed.
        warnings.simplefilter("always", RuntimeWarning)
        for method, options in METHODS.items():
            name = method + "".join(f" {k}={v}" for k, v in options.items())
            curves[name] = scipy_runs(
                rhs, y0, t_eval, ref.y, case.design_x, method, options, args.repeats
            )
    print(
        f"\n{'solver':24s} {'setting':15s} {'time (ms)':>10s} {'steps/evals':>12s} "
        f"{'error (rpm)':>12s}"
    )
    for name, rows in curves.items():
        for label, sec, work, err in rows:
            print(f"{name:24s} {label:15s} {sec * 1e3:10.2f} {work:12d} {err:12.2e}")
    if caught:
        print(f"({len(caught)} RuntimeWarnings of overflowing, rejected trial steps)")
    lsoda_default(rhs, y0, t_eval, case.design_x)
    ours = pareto(curves["bomac RK4"])
    print("\ntime of solve_ivp / time of bomac at equal error (log-log interpolation):")
    print(f"  {'error (rpm)':>12s}" + "".join(f"{n.split()[0]:>10s}" for n in list(curves)[1:]))
    for level in ERROR_LEVELS:
        t_ours = time_at(ours, level)
        cells = []
        for name in list(curves)[1:]:
            t_them = time_at(pareto(curves[name]), level)
            ok = t_ours is not None and t_them is not None
            cells.append(f"{t_them / t_ours:9.0f}x" if ok else f"{'-':>10s}")
        print(f"  {level:12.0e}" + "".join(cells))
    estimates(case, ref.y, curves["bomac RK4"])
    if args.plot:
        plot(args.plot, curves)


def estimates(case, ref_y, rows):
    """bomac.estimate_error at each dt beside the error measured above."""
    print("\nbomac.estimate_error (step doubling) beside the measured error, rpm:")
    print(f"  {'dt':>8s} {'N_f est.':>10s} {'N_c est.':>10s} {'max est.':>10s} {'measured':>10s}")
    for dt, (_, _, _, err) in zip(BOMAC_DTS, rows):
        _, r = bomac.presets.mission(dt=dt, t_end=case.t[-1])
        est = bomac.estimate_error(
            case.plant, case.controller, r, dt, record_every=int(round(SAMPLE_DT / dt))
        )
        e = est.output_error
        print(f"  {dt * 1e3:6g} ms {e[0]:10.2e} {e[1]:10.2e} {e.max():10.2e} {err:10.2e}")


if __name__ == "__main__":
    main()
