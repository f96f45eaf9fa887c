"""The engine's reachable (N_f, N_c) steady states at the three flight
conditions, with fan and HPC surge-margin contours, the working line and the
mission's idle: writes docs/figures/reachable_region.png (docs/engine.md).

    python scripts/reachable_region.py [--out PATH]

Every point is a trim of the engine (:func:`bomac.engine.reachable_region`);
about 1,400 trims, a few seconds. The figure is
:func:`bomac.turbofan.figures.reachable_region`, which ``bomac reproduce`` also draws.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from bomac.files import save_figure
from bomac.turbofan.figures import reachable_region

ROOT = Path(__file__).resolve().parents[1]


def main(out: Path) -> None:
    start = time.perf_counter()
    out.parent.mkdir(parents=True, exist_ok=True)
    save_figure(reachable_region(), out, dpi=110)
    print(f"wrote {out} in {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "reachable_region.png")
    main(ap.parse_args().out)
