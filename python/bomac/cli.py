"""The ``bomac`` command line."""

from __future__ import annotations

import argparse
import sys
from typing import Sequence

from . import presets
from .metrics import tracking_indices
from .paper import TABLES

__all__ = ["main"]


def _cmd_run(args: argparse.Namespace) -> int:
    if args.config:
        from .casefile import load_case
        case = load_case(args.config)
    else:
        case = presets.turbofan(condition=args.condition, scenario=args.scenario,
                                controller=args.controller, dt=args.dt, t_end=args.t_end)
    res = case.simulate()
    idx = tracking_indices(res.t, res.x, res.r, case.design_x, case.output_names)
    print(f"bomac {case.controller.kind}: condition={case.condition} scenario={case.scenario} "
          f"dt={case.dt} s, {len(res) - 1} steps, t_end={res.t[-1]:g} s")
    print("Our indices (this package's linear plant); the paper's Tables 1-2 (its nonlinear "
          "engine, SLC) in brackets where it gives them:")
    header = f"{'output':6} {'MAE rpm':>16} {'RMSE rpm':>16} {'ITAE rpm*s^2':>18} " \
             f"{'max dyn err %':>14} {'overshoot %':>12} {'steady err %':>13}"
    print(header)
    for name in case.output_names:
        row = idx[name]
        paper = TABLES.get(name, {}).get(case.controller.kind) if case.condition == "slc" else None

        def cell(key: str, width: int) -> str:
            ours = f"{row[key]:.2f}"
            if paper and key in paper:
                ours += f" [{paper[key]:.2f}]"
            return f"{ours:>{width}}"

        print(f"{name:6} {cell('MAE', 16)} {cell('RMSE', 16)} {cell('ITAE', 18)} "
              f"{row['max_dynamic_error_pct']:>14.3f} {row['overshoot_pct']:>12.3f} "
              f"{row['steady_state_error_pct']:>13.4f}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bomac``."""
    p = argparse.ArgumentParser(
        prog="bomac",
        description="Bi-objective optimal modification adaptive control (BOMAC) of plants with "
                    "slow actuators: run the paper's turbofan case, reproduce its study, sweep "
                    "designs.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="simulate one case and print its tracking indices",
                         description="Simulate the turbofan FTS -> idle -> FTS mission (or a "
                                     "case file) and print MAE/RMSE/ITAE (rpm), max dynamic "
                                     "error, overshoot and steady-state error (%) for N_f, N_c.")
    run.add_argument("--condition", default="slc", choices=sorted(presets.CONDITIONS),
                     help="flight condition (default: slc)")
    run.add_argument("--scenario", default="nominal", choices=presets.SCENARIOS,
                     help="true plant relative to the design model (default: nominal)")
    run.add_argument("--controller", default="bomac", choices=["bomac", "ocm", "mrac", "fixed"],
                     help="controller (default: bomac)")
    run.add_argument("--dt", type=float, default=1e-3, help="RK4 step, s (default: 0.001)")
    run.add_argument("--t-end", type=float, default=35.0, help="mission length, s (default: 35)")
    run.add_argument("--config", metavar="CASE.toml", help="run a case file instead of a preset")
    run.set_defaults(func=_cmd_run)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``bomac`` console script."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except ValueError as exc:
        print(f"bomac: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
