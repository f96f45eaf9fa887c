"""The ``bomac`` command line."""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from ..metrics import limit_indices, result_indices
from ..turbofan import presets
from ..turbofan.paper import TABLES
from ..verdicts import stability

__all__ = ["main"]


#: ``bomac run`` flags that pick a preset (unset ones take presets.turbofan's defaults).
_RUN_PRESET_FLAGS = (
    "condition",
    "scenario",
    "controller",
    "dt",
    "t_end",
    "plant",
    "protection",
    "on_limit",
)


def _load_run_case(args: argparse.Namespace) -> Any:
    """The case of ``bomac run`` / ``bomac sweep``: a case file or a preset."""
    preset = {
        name: getattr(args, name)
        for name in _RUN_PRESET_FLAGS
        if getattr(args, name, None) is not None
    }
    if getattr(args, "config", None):
        if preset:
            # A case file fixes all of these; silently dropping a flag would
            # run a different case from the one asked for.
            given = ", ".join(f"--{name.replace('_', '-')}" for name in preset)
            raise ValueError(f"--config: the case file sets the case; drop {given}")
        from ..casefile import load_case

        return load_case(args.config)
    return presets.turbofan(**preset)


def _index_table(case: Any, idx: dict[str, dict[str, float]]) -> list[str]:
    """The indices as text lines, in the case's own units; the paper's
    Tables 1-2 in brackets only for the paper's case at SLC."""
    sig = case.outputs
    paper_case = getattr(case, "paper", False) and case.condition == "slc"
    lines = []
    if paper_case:
        lines.append(
            "Our indices (this package's linear plant); the paper's Tables 1-2 (its "
            "nonlinear engine, SLC) in brackets where it gives them (its 'ITAE' column "
            "is this IAE):"
        )
    elif not sig.physical:
        lines.append("Indices in normalised units (the case gives no physical units):")
    lines.append(
        "Errors are scale·(y − r) in each output's unit; percentages are of its reference "
        "value: "
        + ", ".join(
            f"{name} {sig.reference[i]:g} {sig.units[i]}" for i, name in enumerate(sig.names)
        )
        + "."
    )
    lines.append(
        f"{'output':10} {'unit':>10} {'MAE':>16} {'RMSE':>16} {'IAE (·s)':>18} "
        f"{'ITAE (·s²)':>11} {'max dyn err %':>14} {'overshoot %':>12} "
        f"{'steady err % (worst hold)':>13}"
    )
    for i, name in enumerate(sig.names):
        row = idx[name]
        paper = TABLES.get(name, {}).get(case.controller.kind) if paper_case else None

        def cell(key: str, width: int, paper_key: str | None = None) -> str:
            ours = f"{row[key]:.4g}"
            pk = paper_key or key
            if paper and pk in paper:
                ours += f" [{paper[pk]:.2f}]"
            return f"{ours:>{width}}"

        lines.append(
            f"{name:10} {sig.units[i]:>10} {cell('MAE', 16)} {cell('RMSE', 16)} "
            f"{cell('IAE', 18, 'ITAE')} {row['ITAE']:>11.4g} {row['max_dynamic_error_pct']:>14.3f} "
            f"{row['overshoot_pct']:>12.3f} {row['steady_state_error_pct']:>13.4f}"
        )
    return lines


def _write_run(out: Any, case: Any, res: Any, idx: dict[str, dict[str, float]]) -> list[Any]:
    """indices.json, indices.csv and response/actuator figures in ``out``."""
    import json

    from ..files import save_figure, write_text
    from ..plot import actuators, response

    sig = case.outputs
    rows = [dict(output=name, unit=sig.units[i], **idx[name]) for i, name in enumerate(sig.names)]
    doc = dict(
        case=case.name,
        controller=case.controller.kind,
        dt=case.dt,
        t_end=float(res.t[-1]),
        indices=rows,
        limits=limit_indices(res) if res.monitored else None,
    )
    written = [write_text(out / "indices.json", json.dumps(doc, indent=2) + "\n")]
    keys = list(rows[0])
    csv = [",".join(keys)] + [",".join(str(r[k]) for k in keys) for r in rows]
    written.append(write_text(out / "indices.csv", "\n".join(csv) + "\n"))
    written.append(save_figure(response(res, case), out / "response.png"))
    written.append(save_figure(actuators(res, case), out / "actuators.png"))
    return written


def _limit_lines(lim: dict[str, Any]) -> list[str]:
    """Margins and limit activity of a run with monitored outputs, as text."""
    lines = ["Monitored outputs (least / greatest over the run):"]
    for label in lim["min"]:
        lines.append(f"  {label}: {lim['min'][label]:.4g} / {lim['max'][label]:.4g}")
    for label, secs in lim["time_below_margin_s"].items():
        lines.append(f"  {label} below {lim['margin_threshold']:g}: {secs:.2f} s")
    active = [f"{name} {secs:.2f} s" for name, secs in lim["limiter_time_s"].items() if secs > 0]
    if lim["limiter_time_s"]:
        lines.append("Limiters owning an input: " + (", ".join(active) or "none"))
    return lines


def _cmd_run(args: argparse.Namespace) -> int:
    out = None
    if args.out is not None:
        from ..files import output_dir

        out = output_dir(args.out, "--out")
    case = _load_run_case(args)
    res = case.simulate()
    idx = result_indices(res)
    print(
        f"bomac {case.controller.kind}: {case.name}, dt={case.dt} s, {len(res) - 1} steps, "
        f"t_end={res.t[-1]:g} s"
    )
    print("\n".join(_index_table(case, idx)))
    print(_verdict_line(stability(res, plant=case.plant, controller=case.controller)))
    if res.monitored:
        print("\n".join(_limit_lines(limit_indices(res))))
    if out is not None:
        for path in _write_run(out, case, res, idx):
            print(f"  wrote {path}")
    return 0


def _verdict_line(v: Any) -> str:
    """The stability verdict of a run, one line (docs/theory.md, Stability verdict)."""
    rate = "" if math.isnan(v.growth_rate) else f", last-hold growth {v.growth_rate:.3g} 1/s"
    return f"  stability: {v.verdict}{rate}" + (f" ({v.reason})" if v.reason else "")


def _cmd_reproduce(args: argparse.Namespace) -> int:
    import time

    from ..report import claim_checks, reproduce

    t0 = time.perf_counter()
    rows = reproduce(
        args.out,
        conditions=args.conditions,
        scenarios=args.scenarios,
        controllers=args.controllers,
        dt=args.dt,
        t_end=args.t_end,
        progress=not args.no_progress,
        plants=args.plants,
    )
    elapsed = time.perf_counter() - t0
    runs = {(r["plant"], r["condition"], r["scenario"], r["controller"]) for r in rows}
    diverged = sorted(
        {
            (r["plant"], r["condition"], r["scenario"], r["controller"])
            for r in rows
            if r["diverged"]
        }
    )
    print(f"bomac reproduce: {len(runs)} runs, {len(rows)} rows in {elapsed:.1f} s -> {args.out}")
    print(f"  report:  {args.out}/report.md")
    print(
        f"  metrics: {args.out}/metrics.json, {args.out}/metrics.csv; figures: {args.out}/figures/"
    )
    linear = [r for r in rows if r["plant"] == "linear"]
    lin_div = [d[1:] for d in diverged if d[0] == "linear"]
    if lin_div:
        print("  diverged (linear plant): " + ", ".join(" ".join(d) for d in lin_div))
    engine_runs = {k for k in runs if k[0] == "nonlinear"}
    if engine_runs:
        stopped = sorted({d[1:] for d in diverged if d[0] == "nonlinear"})
        print(
            f"  engine (ours): {len(engine_runs) - len(stopped)} of {len(engine_runs)} runs "
            f"flew the whole mission; the others stopped (reasons in report.md)"
        )
    checks = claim_checks(linear, "bomac")
    for scen in dict.fromkeys(c["scenario"] for c in checks):
        sub = [c for c in checks if c["scenario"] == scen]
        print(
            f"  paper's claims for BOMAC holding on our plant ({scen}): "
            f"{sum(c['holds'] for c in sub)} of {len(sub)}"
        )
    slc = [
        r
        for r in linear
        if r["condition"] == "slc" and r["scenario"] == "nominal" and r["controller"] == "bomac"
    ]
    unstable = sorted(
        {
            (r["condition"], r["scenario"], r["controller"])
            for r in linear
            if not r["stable"] and not r["diverged"]
        }
    )
    if unstable:
        print(
            "  unstable (linear plant; docs/theory.md, Stability verdict): "
            + ", ".join(" ".join(u) for u in unstable)
        )
    # The paper's Tables 1–2: MAE, RMSE and (its "ITAE" column) IAE of 100 Hz samples.
    for r in slc:
        paper = TABLES.get(r["output"], {}).get("bomac", {})
        cells = []
        for k, pk in (("MAE", "MAE"), ("RMSE", "RMSE"), ("IAE", "ITAE")):
            v = r[f"{k}_100Hz"]
            ours = "NaN" if math.isnan(v) else f"{v:.2f}"
            cells.append(f"{k} {ours}" + (f" [paper {paper[pk]:.2f}]" if pk in paper else ""))
        print(f"  SLC nominal BOMAC {r['output']} (100 Hz, 30 s): " + ", ".join(cells))
    return 0


def _parse_range(text: str) -> tuple[str, np.ndarray]:
    """``controller.gamma=0.001:0.02:20`` → (name, linspace)."""
    name, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or len(parts) != 3:
        raise argparse.ArgumentTypeError(
            f"expected NAME=START:STOP:NUM (e.g. controller.gamma=0.001:0.02:20), got {text!r}"
        )
    try:
        start, stop, num = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"START, STOP must be numbers and NUM an integer: {text!r}"
        ) from None
    if not (np.isfinite(start) and np.isfinite(stop)):
        raise argparse.ArgumentTypeError(f"START, STOP must be finite: {text!r}")
    if num < 1 or num > MAX_GRID_POINTS:
        raise argparse.ArgumentTypeError(f"NUM must be in 1..{MAX_GRID_POINTS}: {text!r}")
    return name.strip(), np.linspace(start, stop, num)


#: The most points one --grid axis may have, and the most cases a grid may
#: make (checked before anything is allocated: 10⁷ cases of a sweep hold
#: about 2 GB of indices).
MAX_GRID_POINTS = 10**6
MAX_GRID_CASES = 10**7


def _cmd_sweep(args: argparse.Namespace) -> int:

    from .._sweep import sweep
    from ..files import output_dir, save_figure, write_text

    out = output_dir(args.out, "--out")
    case = _load_run_case(args)
    grid = dict(
        args.grid
        or [
            ("controller.gamma", np.linspace(0.0005, 0.02, 20)),
            ("controller.kappa", np.linspace(0.0005, 0.02, 20)),
        ]
    )
    cases = int(np.prod([len(v) for v in grid.values()], dtype=object))
    if cases > MAX_GRID_CASES:
        from ..errors import invalid

        raise invalid("--grid", f"makes {cases} cases, more than {MAX_GRID_CASES}")
    res = sweep(
        case.plant,
        case.controller,
        case.r,
        case.dt,
        grid=grid,
        workers=args.workers,
        progress=not args.no_progress,
        hold=case.hold,
        x0=case.x0,
    )
    names = list(grid)
    outputs = case.output_names
    cols = names + ["diverged", "diverged_t"] + [f"{k}_{o}" for k in res.metrics for o in outputs]
    lines = [",".join(cols)]
    for i in range(len(res)):
        row = [repr(float(res.params[k][i])) for k in names]
        row += [str(bool(res.diverged[i])), repr(float(res.diverged_t[i]))]
        row += [repr(float(res.metrics[k][i, j])) for k in res.metrics for j in range(len(outputs))]
        lines.append(",".join(row))
    csv_path = write_text(out / "sweep.csv", "\n".join(lines) + "\n")
    print(f"{len(res)} cases ({int(res.diverged.sum())} diverged) -> {csv_path}")
    if len(names) == 2:
        from ..plot import sweep_heatmap

        for j, o in enumerate(outputs):
            fig = sweep_heatmap(res, names[0], names[1], index="MAE", output=j)
            print(f"heatmap -> {save_figure(fig, out / f'sweep_MAE_{o}.png')}")
    best = int(np.nanargmin(res.metrics["MAE"].sum(axis=1))) if not res.diverged.all() else None
    if best is not None:
        units = res.output_units
        print(
            "lowest total MAE: "
            + ", ".join(f"{k}={res.params[k][best]:.6g}" for k in names)
            + " -> "
            + ", ".join(
                f"{o} {res.metrics['MAE'][best, j]:.4g} {units[j]}" for j, o in enumerate(outputs)
            )
        )
    return 0


def _cmd_bench(args: argparse.Namespace) -> int:
    from .bench import machine, run_bench

    print(f"timing on {machine()} (medians; the machine may be shared and noisy) ...")
    b = run_bench(sweep_side=args.sweep_side)
    n = int(b["sweep_cases"])
    print(f"simulate, 30 s mission at 1 kHz   {b['simulate_s'] * 1e3:8.2f} ms")
    print(f"ClosedLoop.step                   {b['closed_loop_step_s'] * 1e6:8.2f} us/call")
    print(f"RealTimeController.step           {b['real_time_step_s'] * 1e6:8.2f} us/call")
    print(f"sweep of {n} missions, 1 worker    {b['sweep_1_worker_s']:8.2f} s")
    print(
        f"sweep of {n} missions, 2 workers   {b['sweep_2_workers_s']:8.2f} s  "
        f"(speed-up {b['sweep_1_worker_s'] / b['sweep_2_workers_s']:.2f}x)"
    )
    return 0


def _add_case_flags(parser: argparse.ArgumentParser, verb: str) -> None:
    """--dt, --t-end and --config, which `bomac run` and `bomac sweep` share
    (no defaults: a flag given with --config is refused)."""
    parser.add_argument("--dt", type=float, help="RK4 step, s (default: 0.001)")
    parser.add_argument("--t-end", type=float, help="mission length, s (default: 30)")
    parser.add_argument(
        "--config",
        metavar="CASE.toml",
        help=f"{verb} a case file instead of a preset (not combined with the flags above)",
    )


def _add_run(sub: Any) -> None:
    """``bomac run``: one case, its indices and, with --out, its files."""
    run = sub.add_parser(
        "run",
        help="simulate one case and print its tracking indices",
        description="Simulate the turbofan FTS -> idle -> FTS mission (or a "
        "case file) and print MAE/RMSE/ITAE in each output's own "
        "unit, max dynamic error, overshoot and steady-state error "
        "(%); with --out, also write indices.json, indices.csv and "
        "figures.",
    )
    # No argparse defaults: _cmd_run tells a flag given with --config from one left out.
    run.add_argument(
        "--condition", choices=sorted(presets.CONDITIONS), help="flight condition (default: slc)"
    )
    run.add_argument(
        "--scenario",
        choices=list(dict.fromkeys(presets.SCENARIOS + presets.ENGINE_SCENARIOS)),
        help="true plant relative to the design model (default: nominal; on the engine: "
        "nominal, degraded-engine, degraded-actuator)",
    )
    run.add_argument(
        "--plant",
        choices=presets.PLANTS,
        help="the paper's linear model (47) or our nonlinear engine (default: linear)",
    )
    run.add_argument(
        "--no-protection",
        dest="protection",
        action="store_false",
        default=None,
        help="fly the engine without its default limit protection",
    )
    run.add_argument(
        "--on-limit",
        choices=["stop", "flag"],
        help="on the engine: stop at surge or flame-out (default) or fly on and record it",
    )
    run.add_argument(
        "--controller",
        choices=["bomac", "ocm", "mrac", "fixed"],
        help="controller (default: bomac)",
    )
    _add_case_flags(run, "run")
    run.add_argument(
        "--out",
        metavar="DIR",
        help="also write indices.json, indices.csv, response.png and actuators.png here",
    )
    run.set_defaults(func=_cmd_run)


def _add_reproduce(sub: Any) -> None:
    """``bomac reproduce``: the paper's study into a directory."""
    rep = sub.add_parser(
        "reproduce",
        help="run the paper's study and write metrics, figures and a report",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Run the FTS -> idle -> FTS mission at every flight condition, in every "
        "scenario\n(nominal; uncertain: a matched uncertainty; degraded-actuator: "
        "true actuator\ntwice as slow), with every controller, and write to DIR:\n"
        "  metrics.json, metrics.csv  one row per condition x scenario x "
        "controller x output\n"
        "                             (MAE, RMSE rpm; ITAE rpm*s^2; max dynamic "
        "error,\n"
        "                             overshoot, steady-state error %; diverged)\n"
        "  figures/*.png              equivalents of the paper's Figs 3-19 and a "
        "summary\n"
        "  report.md                  parameters (the paper's and ours), figures, "
        "our indices\n"
        "                             beside the paper's Tables 1-2, its claims "
        "checked\n\n"
        "The plants are the paper's linear model scaled by flight-condition "
        "similarity, and\nour nonlinear engine (not the paper's, which it does "
        "not publish): the numbers\ndiffer from the paper's and are never "
        "adjusted to match. A run that diverges (or\nan engine run that "
        "surges) is marked diverged (NaN indices) and the study goes on.",
        epilog="example: bomac reproduce --out results/  (the full study, 108 runs with the "
        "baselines: measured 202 s on a shared 2-core machine the first time, 167 s "
        "once the μ design is cached)\n"
        "         bomac reproduce --out /tmp/quick --t-end 3.5 --dt 0.002 "
        "--conditions slc",
    )
    rep.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="output directory (created if needed; files in it are overwritten)",
    )
    rep.add_argument(
        "--t-end",
        type=float,
        default=presets.MISSION_T_END,
        metavar="S",
        help="mission length, s; a shorter mission keeps the shape, scaled; the "
        "paper-comparable indices need 30 s (default: 30)",
    )
    rep.add_argument(
        "--dt", type=float, default=1e-3, metavar="S", help="RK4 step, s (default: 0.001)"
    )
    for flag, choices, metavar, what in (
        ("--conditions", presets.CONDITIONS, "COND", "flight conditions"),
        ("--scenarios", presets.SCENARIOS, "SCENARIO", "scenarios"),
    ):
        rep.add_argument(
            flag,
            nargs="+",
            choices=list(choices),
            metavar=metavar,
            help=f"{what}, among: " + ", ".join(choices) + " (default: all)",
        )
    rep.add_argument(
        "--controllers",
        nargs="+",
        metavar="NAME",
        help="controllers, among: bomac, ocm, mrac, fixed, and lmi-ogsc, "
        "mu-synthesis when bomac[baselines] is installed (default: every "
        "available one)",
    )
    rep.add_argument(
        "--plants",
        nargs="+",
        choices=list(presets.PLANTS),
        metavar="PLANT",
        help="true plants: linear (the paper's (47), similarity-scaled) and/or "
        "nonlinear (our component-level engine) (default: both)",
    )
    rep.add_argument("--no-progress", action="store_true", help="no progress bar")
    rep.set_defaults(func=_cmd_reproduce)


def _add_sweep(sub: Any) -> None:
    """``bomac sweep``: a parameter grid in parallel, a CSV and heatmaps."""
    sw = sub.add_parser(
        "sweep",
        help="sweep controller/plant parameters in parallel; CSV and heatmaps",
        description="Run the turbofan mission for every combination of the given parameter "
        "ranges (in parallel, in Rust), write DIR/sweep.csv with every tracking index "
        "per output (MAE, RMSE, IAE, ITAE in its own unit; max dynamic error, overshoot "
        "and steady-state errors in %) and, for two parameters, heatmaps of "
        "MAE. Default: "
        "20 gamma x 20 kappa values in [0.0005, 0.02].",
    )
    sw.add_argument(
        "--grid",
        action="append",
        type=_parse_range,
        metavar="NAME=START:STOP:NUM",
        help="a swept parameter, e.g. controller.gamma=0.001:0.02:50 or "
        "plant.eps=0.05:0.1:6 (repeatable; the cartesian product is run)",
    )
    # No defaults: a flag given with --config is refused, as for `bomac run`.
    sw.add_argument(
        "--condition", choices=sorted(presets.CONDITIONS), help="flight condition (default: slc)"
    )
    sw.add_argument("--scenario", choices=presets.SCENARIOS, help="default: nominal")
    sw.add_argument("--controller", choices=["bomac", "ocm", "mrac"], help="default: bomac")
    _add_case_flags(sw, "sweep")
    sw.add_argument("--workers", type=int, default=None, help="threads (default: all cores)")
    sw.add_argument(
        "--out", default="sweep-out", metavar="DIR", help="output directory (default: sweep-out)"
    )
    sw.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    sw.set_defaults(func=_cmd_sweep)


def _add_bench(sub: Any) -> None:
    """``bomac bench``: quick timings on this machine."""
    be = sub.add_parser(
        "bench",
        help="time simulate, step-by-step calls and sweeps here",
        description="Quick timings on this machine: the 30 s mission, "
        "ClosedLoop.step and RealTimeController.step per call, and "
        "a sweep with 1 and 2 workers. The full comparison against "
        "NumPy and SciPy is benches/compare.py in the repository.",
    )
    be.add_argument(
        "--sweep-side",
        type=int,
        default=10,
        help="the sweep is SIDE x SIDE gamma/kappa cases (default: 10)",
    )
    be.set_defaults(func=_cmd_bench)


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``bomac``."""
    p = argparse.ArgumentParser(
        prog="bomac",
        description="Bi-objective optimal modification adaptive control (BOMAC) of plants with "
        "slow actuators: run the paper's turbofan case, reproduce its study, sweep "
        "designs.",
    )
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_run(sub)
    _add_reproduce(sub)
    _add_sweep(sub)
    _add_bench(sub)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``bomac`` console script: every failure is one
    ``bomac: error:`` line and a non-zero exit, Ctrl-C exits 130."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except KeyboardInterrupt:
        print("bomac: interrupted", file=sys.stderr)
        return 130
    except (ValueError, RuntimeError, OSError, MemoryError, RecursionError, ImportError) as exc:
        message = " ".join(str(exc).split()) or type(exc).__name__
        print(f"bomac: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
