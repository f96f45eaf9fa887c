"""Runs, rows and files of :func:`bomac.report.reproduce` (the package's
docstring says what it writes)."""

from __future__ import annotations

import csv
import json
import math
import time
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

from .. import plot
from .._simulate import RunCount, counting_runs
from ..errors import SimulationDiverged, invalid
from ..metrics import (
    INDEX_NAMES,
    at_rate,
    hold_steady_state_errors,
    limit_indices,
    result_indices,
    tracking_indices,
)
from ..premises import DesignWarning
from ..turbofan import presets
from ..turbofan.paper import TABLE_RATE_HZ, TABLE_RECORD_S
from ..verdicts import stability
from .sections import Run, Study, write_report

__all__ = ["ROW_KEYS", "PAPER_TABLE_KEYS", "STRESS_MISSIONS", "reproduce", "write_rows"]

#: The paper-comparable indices: MAE, RMSE and IAE of the 100 Hz samples of
#: the 30 s record (the paper's Tables 1–2; NaN for another record).
PAPER_TABLE_KEYS: tuple[str, ...] = ("MAE_100Hz", "RMSE_100Hz", "IAE_100Hz")

#: The engine's monitored outputs behind the margin columns of a row.
_MARGIN_COLUMNS = (
    ("min_fan_surge_margin_pct", "min", "fan surge margin (%)"),
    ("min_hpc_surge_margin_pct", "min", "HPC surge margin (%)"),
    ("max_T_4_K", "max", "T_4 (K)"),
    ("min_fuel_air_ratio", "min", "fuel-air ratio (-)"),
)


#: Keys of every row of ``metrics.json`` / ``metrics.csv``, in column order.
ROW_KEYS: tuple[str, ...] = (
    "plant",
    "condition",
    "scenario",
    "controller",
    "output",
    *INDEX_NAMES,
    *PAPER_TABLE_KEYS,
    "steady_state_error_pct_by_hold",
    # The stability verdict (docs/theory.md, "Stability verdict"): "stable"
    # is true for the verdicts "stable" and "recovered".
    "stable",
    "verdict",
    "growth_rate_per_s",
    "spectral_abscissa_per_s",
    "unstable_at",
    "diverged",
    # Margins and limit activity (:func:`bomac.metrics.limit_indices`): NaN
    # and empty where the plant has no monitored outputs (the linear plant).
    *(name for name, _, _ in _MARGIN_COLUMNS),
    "time_below_margin_s",
    "limiter_time_s",
)

#: The paper's figure numbers of each of our per-condition figures.
_PAPER_FIGS: dict[str, dict[str, str]] = {
    "slc": {"N_f": "3", "N_c": "4", "actuators": "5 (W_f), 6 (A_8)", "adaptation": "7"},
    "ma0.5-h5": {"N_f": "8", "N_c": "10", "actuators": "12 (W_f), 14 (A_8)", "adaptation": "16"},
    "ma1.0-h10": {"N_f": "9", "N_c": "11", "actuators": "13 (W_f), 15 (A_8)", "adaptation": "17"},
}


# ----------------------------------------------------------------------------
# argument checking
# ----------------------------------------------------------------------------
def _names(
    arg: str, given: Iterable[str] | str | None, allowed: Sequence[str], hint: str = ""
) -> list[str]:
    if given is None:
        return list(allowed)
    items = [given] if isinstance(given, str) else list(given)
    if not items:
        raise invalid(arg, "must name at least one entry")
    out: list[str] = []
    for item in items:
        if not isinstance(item, str) or item not in allowed:
            raise invalid(arg, f"must be among {list(allowed)}{hint}, got {item!r}")
        if item not in out:
            out.append(item)
    return out


# ----------------------------------------------------------------------------
# rows
# ----------------------------------------------------------------------------
def _rows_for(case: Any, result: Any, run: Run) -> list[dict[str, Any]]:
    names = case.output_names
    nan_idx = {k: math.nan for k in INDEX_NAMES}
    idx = {name: dict(nan_idx) for name in names}
    paper = {name: {k: math.nan for k in PAPER_TABLE_KEYS} for name in names}
    holds: dict[str, list[float]] = {name: [] for name in names}
    if run.diverged_at is None:
        idx = tracking_indices(result.t, result.y, result.r, case.design_x, names)
        holds = {
            name: [
                float(p[i]) for _, _, p in hold_steady_state_errors(result.t, result.y, result.r)
            ]
            for i, name in enumerate(names)
        }
        paper = _paper_table_indices(case, result)
    rows = []
    for name in names:
        row: dict[str, Any] = dict(
            plant=run.plant,
            condition=run.condition,
            scenario=run.scenario,
            controller=run.controller,
            output=name,
        )
        row.update({k: float(idx[name][k]) for k in INDEX_NAMES})
        row.update(paper[name])
        row["steady_state_error_pct_by_hold"] = holds[name]
        row["stable"] = run.verdict in ("stable", "recovered")
        row["verdict"] = run.verdict
        row["growth_rate_per_s"] = run.growth_rate
        row["spectral_abscissa_per_s"] = run.spectral_abscissa
        row["unstable_at"] = math.nan if run.unstable_at is None else float(run.unstable_at)
        row["diverged"] = run.diverged_at is not None
        row.update(_margin_columns(result))
        rows.append(row)
    return rows


def _margin_columns(result: Any) -> dict[str, Any]:
    """Margins and limit activity (:func:`bomac.metrics.limit_indices`) as
    row columns: NaN and empty where the plant has none (the linear plant).
    A stopped run's are of its samples up to the stop."""
    cols: dict[str, Any] = {name: math.nan for name, _, _ in _MARGIN_COLUMNS}
    cols["time_below_margin_s"] = math.nan
    cols["limiter_time_s"] = {}
    if result is None or not len(result) or not result.monitored:
        return cols
    lim = limit_indices(result)
    for name, side, label in _MARGIN_COLUMNS:
        cols[name] = lim[side].get(label, math.nan)
    below = lim["time_below_margin_s"].values()
    cols["time_below_margin_s"] = max(below) if below else math.nan
    cols["limiter_time_s"] = lim["limiter_time_s"]
    return cols


def _paper_table_indices(case: Any, result: Any) -> dict[str, dict[str, float]]:
    """MAE, RMSE, IAE of the 100 Hz samples of a 30 s record (NaN otherwise)."""
    names = case.output_names
    nan = {name: {k: math.nan for k in PAPER_TABLE_KEYS} for name in names}
    if abs(float(result.t[-1]) - TABLE_RECORD_S) > 1e-9:
        return nan
    try:
        t, y, r = at_rate(result.t, TABLE_RATE_HZ, result.y, result.r)
    except ValueError:  # a step that does not divide 10 ms
        return nan
    idx = tracking_indices(t, y, r, case.design_x, names)
    return {name: {f"{k}_100Hz": idx[name][k] for k in ("MAE", "RMSE", "IAE")} for name in names}


def write_rows(rows: Sequence[Mapping[str, Any]], out_dir: str | Path) -> tuple[Path, Path]:
    """Write rows to ``metrics.json`` and ``metrics.csv`` in ``out_dir``.

    JSON has no NaN, so a NaN index (a diverged run) is written as ``null``
    in ``metrics.json`` and as ``nan`` in ``metrics.csv``. Floats are written
    with full precision (they read back bit-identical).

    Parameters
    ----------
    rows : sequence of dict
        Rows with the keys of :data:`ROW_KEYS` (the margin columns may be
        left out: they are then NaN and empty, as for the linear plant).
    out_dir : str or Path
        Existing directory.

    Returns
    -------
    (Path, Path)
        The JSON and CSV paths.

    Examples
    --------
    >>> import tempfile, json, bomac.report
    >>> row = {k: 0.5 for k in bomac.report.ROW_KEYS}
    >>> row.update(plant="linear", condition="slc", scenario="nominal", controller="bomac",
    ...            output="N_f", overshoot_pct=float("nan"),
    ...            steady_state_error_pct_by_hold=[0.02, 0.0], stable=True, diverged=False)
    >>> d = tempfile.mkdtemp()
    >>> js, cs = bomac.report.write_rows([row], d)
    >>> back = json.loads(js.read_text())[0]
    >>> back["overshoot_pct"] is None, back["steady_state_error_pct_by_hold"]
    (True, [0.02, 0.0])
    """
    out = Path(out_dir)
    clean = []
    rows = [{**_margin_columns(None), **row} for row in rows]  # margins optional
    for row in rows:
        missing = set(ROW_KEYS) - set(row)
        if missing:
            raise invalid("rows", f"a row lacks the key(s) {sorted(missing)}")
        clean.append({k: _json_value(row[k]) for k in ROW_KEYS})
    from ..files import write_atomic, write_text

    js = write_text(out / "metrics.json", json.dumps(clean, indent=2, allow_nan=False) + "\n")

    def write_csv(f: Any) -> None:
        w = csv.DictWriter(f, fieldnames=list(ROW_KEYS), lineterminator="\r\n")
        w.writeheader()
        for row in rows:
            w.writerow({k: _csv_value(row[k]) for k in ROW_KEYS})

    cs = write_atomic(out / "metrics.csv", write_csv)
    return js, cs


def _json_value(v: Any) -> Any:
    """NaN as null (JSON has no NaN), in lists too."""
    if isinstance(v, float) and math.isnan(v):
        return None
    if isinstance(v, (list, tuple)):
        return [_json_value(x) for x in v]
    return v


def _csv_value(v: Any) -> Any:
    """Floats at full precision; a list as its values separated by spaces; a
    dict (limiter times) as JSON."""
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, dict):
        return json.dumps(v, sort_keys=True)
    if isinstance(v, (list, tuple)):
        return " ".join(repr(float(x)) for x in v)
    return v


#: The sample rate the report's figures are drawn at (Hz): the runs are
#: recorded at 1/dt, but a 30 s panel ~700 px wide shows no more than 100 Hz
#: of a loop whose fastest time constant is 0.1 s, and drawing every 1 ms
#: sample made matplotlib's legend placement three quarters of the report's
#: time.
DISPLAY_RATE_HZ = 100.0


def _for_display(result: Any) -> Any:
    """The result thinned to :data:`DISPLAY_RATE_HZ` for its figures (its
    indices are computed from the full record before)."""
    from dataclasses import replace

    import numpy as np

    from ..results import ARRAY_FIELDS

    if len(result) < 2:
        return result
    step = float(result.t[1] - result.t[0])
    every = max(1, int(round(1.0 / (DISPLAY_RATE_HZ * step))))
    if every == 1:
        return result
    keep = np.arange(0, len(result), every)
    if keep[-1] != len(result) - 1:
        keep = np.append(keep, len(result) - 1)  # the last sample: where a run stopped
    return replace(result, **{f: getattr(result, f)[keep] for f in ARRAY_FIELDS})


def _save(fig: Any, path: Path) -> None:
    from ..files import save_figure

    save_figure(fig, path, dpi=110)
    fig.clear()


def _run_one(
    condition: str, scenario: str, controller: str, dt: float, t_end: float, plant: str = "linear"
) -> tuple[Any, Any, Run]:
    """One run, with its stability verdict (a divergence is unstable from then on)."""
    case = presets.turbofan(
        condition=condition,
        scenario=scenario,
        controller=controller,
        dt=dt,
        t_end=t_end,
        plant=plant,
    )
    run = Run(condition, scenario, controller, plant=plant)
    try:
        # The report states each run's verdict (its eigenvalues included), so
        # simulate's premise warning would only repeat it between progress lines.
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DesignWarning)
            result = case.simulate()
    except SimulationDiverged as err:
        result = err.result
        run.diverged_at = run.unstable_at = float(err.t)
        run.step = int(err.step)
        run.message = run.unstable_reason = str(err)
        run.verdict = "diverged"
        if result is not None:
            result.meta.setdefault("diverged_at", run.diverged_at)
        return case, result, run
    verdict = stability(result, plant=case.plant, controller=case.controller)
    run.verdict = verdict.verdict
    run.growth_rate, run.spectral_abscissa = verdict.growth_rate, verdict.spectral_abscissa
    if verdict.verdict != "stable":
        run.unstable_reason = verdict.reason
    if not verdict.stable:
        run.unstable_at = verdict.t_unstable
        result.meta["unstable_at"] = verdict.t_unstable
    return case, result, run


def reproduce(
    out_dir: str | Path,
    conditions: Iterable[str] | None = None,
    scenarios: Iterable[str] | None = None,
    controllers: Iterable[str] | None = None,
    dt: float = 1e-3,
    t_end: float = presets.MISSION_T_END,
    progress: bool = True,
    plants: Iterable[str] | None = None,
) -> list[dict[str, Any]]:
    """Run the paper's turbofan study and write metrics, figures and a report.

    For every flight condition × scenario × controller, the FTS → idle → FTS
    mission of :func:`bomac.presets.mission` is simulated on
    :func:`bomac.presets.turbofan`; the tracking indices of
    :func:`bomac.metrics.tracking_indices` are computed per output. Written to
    ``out_dir`` (created if needed):

    * ``metrics.json``, ``metrics.csv`` — the rows (see Returns);
    * ``figures/response_<output>_<condition>.png`` (the paper's Figs 3/4,
      8–11), ``figures/actuators_<condition>.png`` (Figs 5/6, 12–15),
      ``figures/adaptation_<condition>.png`` (Figs 7, 16, 17) — for BOMAC in
      the nominal scenario (or the first controller/scenario run, if those are
      not); ``figures/comparison_<condition>_<scenario>.png`` (Figs 18/19) and
      ``figures/summary.png``;
    * ``report.md`` — parameters (the paper's and ours), figures, our indices
      beside the paper's Tables 1–2 and the paper's claims checked;
    * ``manifest.json`` — what this run wrote, written last (a directory
      without it holds an unfinished run).

    Every file is written to a temporary name and renamed into place, and the
    run holds ``out_dir/.bomac.lock``: a second run into the same directory
    fails at once instead of mixing its files with this one's.

    Parameters
    ----------
    out_dir : str or Path
        Output directory.
    conditions : iterable of str, optional
        Among ``bomac.presets.CONDITIONS``; default all three.
    scenarios : iterable of str, optional
        Among ``bomac.presets.SCENARIOS``; default all three.
    controllers : iterable of str, optional
        Among :func:`bomac.presets.available_controllers` (the LMI and μ
        baselines join when ``bomac[baselines]`` is installed); default all.
    dt : float, default 1e-3
        RK4 step, s.
    t_end : float, default 30.0
        Mission length, s (a shorter mission keeps the shape, scaled). The
        paper-comparable indices (``*_100Hz``) need the 30 s record.
    progress : bool, default True
        Show a tqdm progress bar of the runs.
    plants : iterable of str, optional
        Among ``"linear"`` (the paper's (47), scaled by flight-condition
        similarity) and ``"nonlinear"`` (our component-level engine, with
        "degraded-engine" in place of "uncertain"); default both. The engine
        runs add ``figures/comparison_engine_<condition>_<scenario>.png``,
        ``figures/engine_limits_<condition>_<scenario>.png`` (T₄, thrust and
        surge margins) and a report section beside the linear study.

    Returns
    -------
    list of dict
        One row per plant × condition × scenario × controller × output, in
        that order, with the keys :data:`ROW_KEYS`: ``plant``, ``condition``, ``scenario``,
        ``controller``, ``output`` (str), ``MAE``, ``RMSE`` (rpm), ``ITAE``
        (rpm·s²), ``max_dynamic_error_pct``, ``overshoot_pct``,
        ``steady_state_error_pct`` (%, float; NaN for a diverged run) and
        ``diverged`` (bool).

    Raises
    ------
    InvalidInputError
        Unknown condition, scenario or controller name, or bad dt/t_end.

    Examples
    --------
    >>> import tempfile, bomac.report
    >>> rows = bomac.report.reproduce(tempfile.mkdtemp(), conditions=["slc"],
    ...                               scenarios=["nominal"], controllers=["bomac"],
    ...                               dt=2e-3, t_end=3.5, progress=False,
    ...                               plants=["linear"])
    >>> [(r["plant"], r["output"], r["diverged"]) for r in rows]
    [('linear', 'N_f', False), ('linear', 'N_c', False)]
    """
    t_start = time.perf_counter()
    conds = _names("conditions", conditions, list(presets.CONDITIONS))
    scens = _names("scenarios", scenarios, list(presets.SCENARIOS))
    ctrls = _names(
        "controllers",
        controllers,
        list(presets.available_controllers()),
        " (the LMI and μ baselines need `pip install 'bomac[baselines]'`)",
    )
    kinds = _names("plants", plants, list(presets.PLANTS))
    presets.mission(dt=dt, t_end=t_end)  # checks dt and t_end before any run
    from ..files import exclusive, output_dir

    out = output_dir(out_dir, "out_dir")  # checked before any work is done
    output_dir(out / "figures", "out_dir")
    with exclusive(out, "out_dir"), counting_runs() as made:
        return _reproduce_into(out, conds, scens, ctrls, kinds, dt, t_end, progress, t_start, made)


def _linear_group(
    cond: str,
    scen: str,
    ctrls: list[str],
    dt: float,
    t_end: float,
    bar: Any,
    rows: list[dict[str, Any]],
    runs: list[Run],
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Every controller at one condition and scenario of the linear study:
    rows and runs appended, and the results (and cases) worth plotting."""
    results: dict[str, Any] = {}
    cases: dict[str, Any] = {}
    for ctrl in ctrls:
        bar.set_postfix_str(f"{cond} {scen} {ctrl}")
        case, result, run = _run_one(cond, scen, ctrl, dt, t_end)
        rows += _rows_for(case, result, run)
        runs.append(run)
        if result is not None and len(result) >= 2:
            results[ctrl] = _for_display(result)
            cases[ctrl] = case
        bar.update(1)
        if run.diverged_at is not None:
            bar.write(
                f"bomac reproduce: {cond} {scen} {ctrl} diverged at t = {run.diverged_at:.4g} s"
            )
    return results, cases


def _main_figures(
    out: Path, cond: str, scen: str, ctrl: str, res: Any, case: Any
) -> list[tuple[str, str, str]]:
    """The main controller's response, actuator and adaptation figures at one
    condition, as (path, caption, kind)."""
    pf = _PAPER_FIGS.get(cond, {})
    name = plot.display_name(ctrl)
    figures = []
    for out_name in case.output_names:
        rel = f"figures/response_{out_name}_{cond}.png"
        _save(plot.response(res, case, output=out_name), out / rel)
        caption = (
            f"{name} {out_name} and Δ{out_name} (paper's "
            f"Fig. {pf.get(out_name, '—')}): {cond}, {scen}"
        )
        figures.append((rel, caption, "response"))
    rel = f"figures/actuators_{cond}.png"
    _save(plot.actuators(res, case), out / rel)
    caption = (
        f"{name} actuators W_f, A_8, commanded and actual "
        f"(paper's Figs {pf.get('actuators', '—')}): {cond}, {scen}"
    )
    figures.append((rel, caption, "actuators"))
    rel = f"figures/adaptation_{cond}.png"
    _save(plot.adaptation(res, case=case), out / rel)
    caption = (
        f"{name} error and adaptive-parameter norms "
        f"(paper's Fig. {pf.get('adaptation', '—')}): {cond}, {scen}"
    )
    figures.append((rel, caption, "adaptation"))
    return figures


def _reproduce_into(
    out: Path,
    conds: list[str],
    scens: list[str],
    ctrls: list[str],
    kinds: list[str],
    dt: float,
    t_end: float,
    progress: bool,
    t_start: float,
    made: RunCount,
) -> list[dict[str, Any]]:
    """The study, written into ``out`` (which this run holds exclusively);
    ``made`` counts the runs as they are made (for the report's header)."""
    from tqdm.auto import tqdm

    from ..files import write_manifest

    (out / "manifest.json").unlink(missing_ok=True)  # written last: absent = unfinished
    wall_start = time.time()

    main_ctrl = "bomac" if "bomac" in ctrls else ctrls[0]
    main_scen = "nominal" if "nominal" in scens else scens[0]
    rows: list[dict[str, Any]] = []
    runs: list[Run] = []
    figures: list[tuple[str, str, str]] = []
    comparison_figs: list[tuple[str, str, str]] = []
    total = len(conds) * len(scens) * len(ctrls) * len(kinds)
    bar = tqdm(total=total, desc="bomac reproduce", unit="run", disable=not progress)
    counts: dict[str, int] = {}  # the runs made, per part of the study
    try:
        for cond in conds if "linear" in kinds else []:
            for scen in scens:
                results, cases = _linear_group(cond, scen, ctrls, dt, t_end, bar, rows, runs)
                if not results:
                    continue
                ref_case = cases.get(main_ctrl) or next(iter(cases.values()))
                rel = f"figures/comparison_{cond}_{scen}.png"
                _save(plot.comparison(results, ref_case), out / rel)
                caption = (
                    "Controller comparison, N and ΔN (paper's Figs 18/19 equivalent): "
                    f"{cond}, {scen}"
                )
                comparison_figs.append((rel, caption, "comparison"))
                if scen == main_scen and main_ctrl in results:
                    figures += _main_figures(
                        out, cond, scen, main_ctrl, results[main_ctrl], cases[main_ctrl]
                    )
                del results, cases
        counts["linear"] = made.runs
        engine_rows, extra = (
            ([], [])
            if "nonlinear" not in kinds
            else _engine_study(out, conds, scens, ctrls, dt, t_end, bar, rows, made, counts)
        )
    finally:
        bar.close()

    if rows:
        figures = figures + comparison_figs + [_summary_figure(out, rows)]
    written = list(write_rows(rows + engine_rows, out))
    study = Study(
        rows=rows,
        runs=runs,
        figures=figures,
        conditions=conds,
        scenarios=scens,
        controllers=ctrls,
        dt=dt,
        t_end=t_end,
        elapsed=0.0,
        extra=extra,
        engine_rows=engine_rows,
    )
    before = made.runs
    _add_theory(study, out)
    counts["theory"] = made.runs - before
    study.run_counts = counts
    study.elapsed = time.perf_counter() - t_start
    written.append(write_report(out / "report.md", study))
    # This run's figures (an earlier run's, e.g. of other conditions, stay out of it).
    written += sorted(
        p for p in (out / "figures").glob("*.png") if p.stat().st_mtime >= wall_start - 1.0
    )
    write_manifest(
        out,
        written,
        conditions=conds,
        scenarios=scens,
        controllers=ctrls,
        plants=kinds,
        dt=dt,
        t_end=t_end,
    )
    return rows + engine_rows


def _summary_figure(out: Path, rows: list[dict[str, Any]]) -> tuple[str, str, str]:
    rel = "figures/summary.png"
    _save(plot.summary(rows), out / rel)
    caption = "Summary: MAE and max dynamic error per condition, scenario and controller (ours)"
    return rel, caption, "summary"


def _add_theory(study: Study, out: Path) -> None:
    """The report's theory sections: what drives each claim, Theorem 1, Remark 5."""
    from .theory import claim_causes, remark5_section, theorem_section

    conds, ctrls, dt, t_end = study.conditions, study.controllers, study.dt, study.t_end
    study.causes = claim_causes(study.rows, dt, t_end)
    study.theorem = theorem_section(out, conds, ctrls, dt, t_end)
    study.remark5 = remark5_section(out, conds, ctrls, dt, t_end)


def _engine_study(
    out: Path,
    conds: list[str],
    scens: list[str],
    ctrls: list[str],
    dt: float,
    t_end: float,
    bar: Any,
    linear_rows: Sequence[Mapping[str, Any]],
    made: RunCount,
    counts: dict[str, int],
) -> tuple[list[dict[str, Any]], list[str]]:
    """The engine's runs: rows, and the report section (figures written), with
    the linear study's rows beside them; the runs ``made`` for it go into
    ``counts`` ("engine", "stress")."""
    from .engine import engine_scenario, engine_section

    before = made.runs
    rows: list[dict[str, Any]] = []
    failures: list[tuple[str, str]] = []
    figures: list[tuple[str, str]] = []
    for cond in conds:
        for scen in [engine_scenario(s) for s in scens]:
            results: dict[str, Any] = {}
            case = None
            for ctrl in ctrls:
                bar.set_postfix_str(f"engine {cond} {scen} {ctrl}")
                case, result, run = _run_one(cond, scen, ctrl, dt, t_end, plant="nonlinear")
                rows += _rows_for(case, result, run)
                if run.diverged_at is not None:
                    failures.append((f"{cond} {scen} {plot.display_name(ctrl)}", run.message))
                if result is not None and len(result) >= 2:
                    results[ctrl] = _for_display(result)
                bar.update(1)
            if results and case is not None:
                for kind, make, what in (
                    ("comparison_engine", plot.comparison, "N and ΔN"),
                    ("engine_limits", plot.monitored, "T₄, thrust and surge margins"),
                ):
                    rel = f"figures/{kind}_{cond}_{scen}.png"
                    _save(make(results, case), out / rel)
                    figures.append((rel, f"Engine (ours), {what}: {cond}, {scen}"))
    counts["engine"] = made.runs - before
    from ..turbofan.figures import reachable_region

    rel = "figures/reachable_region.png"
    _save(reachable_region(conds), out / rel)
    figures.insert(
        0,
        (rel, "Engine (ours): the steady states it can hold, surge-margin contours, idle"),
    )
    section = engine_section(rows + list(linear_rows), failures, figures, conds)
    if "bomac" in ctrls:
        before = made.runs
        section += _stress_section(conds, [engine_scenario(sc) for sc in scens], dt)
        counts["stress"] = made.runs - before
    return rows, section


#: Stress missions on the engine (ours): name → (breakpoints, length s).
STRESS_MISSIONS: dict[str, tuple[tuple[float, float, float, float], float]] = {
    "long idle hold (60 s)": ((5.0, 10.0, 70.0, 75.0), 80.0),
    "fast ramps (1 s)": ((5.0, 6.0, 16.0, 17.0), 22.0),
}


def _stress_section(conds: Sequence[str], scens: Sequence[str], dt: float) -> list[str]:
    """BOMAC on the protected engine over the stress missions."""
    lines = [
        "**Stress missions (ours):** BOMAC on the protected engine with the idle held 60 s "
        "instead of 10 s, and with 1 s ramps instead of 5 s. The final-hold error is over the "
        "last second of the final 5 s hold: after a 1 s ramp command the acceleration "
        "schedule and the T₄ limit keep the engine from being back at full thrust by then, "
        "which is what they are for.",
        "",
        "| mission | condition | scenario | flew | min fan SM (%) | min HPC SM (%) | "
        "max T₄ (K) | final-hold error N_f / N_c (%) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for name, (bp, t_end) in STRESS_MISSIONS.items():
        for cond, scen in ((c, sc) for c in conds for sc in scens):
            case = presets.turbofan(
                cond, scen, plant="nonlinear", dt=dt, t_end=t_end, breakpoints=bp
            )

            try:
                res = case.simulate(record_every=max(1, round(0.01 / dt)))
                flew, why = "yes", ""
            except SimulationDiverged as err:
                res, flew, why = err.result, f"stopped at {err.t:.2f} s", str(err)
            cols = _margin_columns(res)
            err_cells = "—"
            if not why:
                idx = result_indices(res)
                err_cells = " / ".join(
                    f"{idx[o]['final_steady_state_error_pct']:.4f}" for o in case.output_names
                )
            lines.append(
                f"| {name} | {cond} | {scen} | {flew} | {cols['min_fan_surge_margin_pct']:.1f} | "
                f"{cols['min_hpc_surge_margin_pct']:.1f} | {cols['max_T_4_K']:.0f} | {err_cells} |"
            )
    return lines + [""]
