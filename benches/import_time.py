"""How long ``import bomac`` takes, from ``python -X importtime``: the
cumulative microseconds of the ``bomac`` package and of NumPy inside it, the
median of several fresh interpreters, and the heavy optional modules it must
not load (they are imported where used).

    python benches/import_time.py [--runs 11]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys

HEAVY = ("scipy", "matplotlib", "pandas", "cvxpy", "dask", "control")


def one_run() -> tuple[float, float]:
    """(bomac, numpy) cumulative import time in s, one fresh interpreter."""
    err = subprocess.run(
        [sys.executable, "-X", "importtime", "-c", "import bomac"],
        capture_output=True,
        text=True,
        check=True,
    ).stderr
    cumulative = {}
    for line in err.splitlines():
        parts = line.split("|")
        if len(parts) == 3 and parts[1].strip().isdigit():
            cumulative[parts[2].strip()] = int(parts[1]) / 1e6
    return cumulative["bomac"], cumulative.get("numpy", 0.0)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=11)
    args = ap.parse_args()
    runs = [one_run() for _ in range(args.runs)]
    total = statistics.median(r[0] for r in runs)
    numpy = statistics.median(r[1] for r in runs)
    loaded = subprocess.run(
        [
            sys.executable,
            "-c",
            f"import sys, bomac; print([m for m in {HEAVY!r} if m in sys.modules])",
        ],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    print(f"import bomac: median {total:.3f} s over {args.runs} runs (NumPy {numpy:.3f} s of it)")
    print(f"heavy modules loaded by it: {loaded}")


if __name__ == "__main__":
    main()
