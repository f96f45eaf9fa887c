"""Peak RSS of a fresh process running one sweep or Monte Carlo study of N
cases of a 2-step mission (indices only), and how much of it the result holds:

    python benches/sweep_memory.py sweep 1600; python benches/sweep_memory.py sweep 200000
    python benches/sweep_memory.py monte_carlo 200000

Prints ``peak_mb before_mb result_mb``: the peak RSS, the RSS just before the
call (interpreter, NumPy, bomac, the case) and the bytes of the returned
result's per-case data (indices, flags, swept values), all in MB.
"""

import resource
import sys

import numpy as np
from bench_cases import sweep_case

import bomac
from bomac._sweep import ParamColumns


def held_params(res: bomac.SweepResult) -> list[np.ndarray]:
    """The parameter columns the result holds now: a study whose cases are
    made on demand (a grid, Monte Carlo draws) builds a column only when read."""
    params = res.params
    if isinstance(params, ParamColumns):
        return list(params._built.values())
    return list(params.values())


def result_bytes(res: bomac.SweepResult) -> int:
    """Bytes of the per-case data a result holds: arrays and the values they point to."""
    arrays = [*res.metrics.values(), *held_params(res), res.diverged, res.diverged_t]
    total = 0
    for arr in arrays:
        total += arr.nbytes
        if arr.dtype == object:
            total += sum(sys.getsizeof(v) for v in arr)
    return total


def rss_mb() -> float:
    with open("/proc/self/status") as status:
        line = next(s for s in status if s.startswith("VmRSS:"))
    return int(line.split()[1]) / 1024


def main() -> None:
    what, n = sys.argv[1], int(sys.argv[2])
    case = bomac.presets.turbofan("slc", t_end=0.002)
    before = rss_mb()
    if what == "sweep":
        res = sweep_case(case, grid={"controller.gamma": np.linspace(0.0, 0.02, n)})
    else:
        res = bomac.monte_carlo(case, n=n, seed=1, progress=False, **bomac.presets.TURBOFAN_DRAW)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print(f"{peak:.1f} {before:.1f} {result_bytes(res) / 2**20:.1f}")


if __name__ == "__main__":
    main()
