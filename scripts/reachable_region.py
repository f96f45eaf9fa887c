"""The engine's reachable (N_f, N_c) steady states at the three flight
conditions, with fan and HPC surge-margin contours, the working line and the
mission's idle: writes docs/figures/reachable_region.png (docs/engine.md).

    python scripts/reachable_region.py [--out PATH]

Every point is a trim of the engine (:func:`bomac.engine.reachable_region`);
about 1,400 trims, a few seconds.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from bomac import engine, presets

ROOT = Path(__file__).resolve().parents[1]
N_F = np.arange(0.60, 1.0001, 0.02)
A8 = np.arange(0.56, 1.4001, 0.04)


def main(out: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    start = time.perf_counter()
    conds = list(presets.CONDITIONS)
    fig, axes = plt.subplots(1, len(conds), figsize=(5.2 * len(conds), 4.8), sharey=True)
    design_nc = engine.trim()["N_c"]
    for ax, cond in zip(np.atleast_1d(axes), conds):
        mach, alt = presets.CONDITIONS[cond]
        reg = engine.reachable_region(mach, alt, N_F, A8)
        x, y = 100 * reg.N_f, 100 * reg.N_c
        ok = np.isfinite(y)
        ax.scatter(x[ok], y[ok], s=4, c="0.75", label="a trim (N_f, A₈ grid)")
        for field, color, levels in (
            ("fan_surge_margin", "tab:blue", [5, 10, 15, 25, 35, 50]),
            ("hpc_surge_margin", "tab:red", [15, 20, 25, 30]),
        ):
            z = np.where(ok, getattr(reg, field), np.nan)
            cs = ax.contour(x, y, z, levels=levels, colors=color, linewidths=0.9)
            ax.clabel(cs, fmt="%g %%", fontsize=7)
        wl = []
        for n in N_F:
            try:
                wl.append((n, engine.working_line_trim(float(n), mach, alt)["N_c"]))
            except ValueError:  # no trim at this speed and condition
                continue
        ax.plot(
            [100 * n for n, _ in wl],
            [100 * nc / design_nc for _, nc in wl],
            "k-",
            lw=1.6,
            label="working line (A₈ on schedule)",
        )
        idle = engine.working_line_trim(engine.IDLE_N_F, mach, alt)
        ax.plot(100 * engine.IDLE_N_F, 100 * idle["N_c"] / design_nc, "ko", ms=7, label="idle")
        legacy = 100 * (1 + presets.LEGACY_IDLE[1])
        ax.plot(100 * engine.IDLE_N_F, legacy, "kx", ms=8, mew=2, label="previous idle (85 %)")
        ax.set_title(f"{cond}: Ma {mach:g}, {alt / 1000:g} km")
        ax.set_xlabel("N_f (% of design)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("N_c (% of design)")
    axes[0].plot([], [], color="tab:blue", label="fan SM (%)")
    axes[0].plot([], [], color="tab:red", label="HPC SM (%)")
    axes[0].legend(fontsize=7, loc="lower right")
    fig.suptitle(
        "Steady states the engine can hold (A₈ 0.56–1.40·A₈d); our model, not the paper's engine"
    )
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=110)
    print(f"wrote {out} in {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "figures" / "reachable_region.png")
    main(ap.parse_args().out)
