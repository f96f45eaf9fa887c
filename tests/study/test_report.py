"""Tests of ``bomac reproduce``: bomac.report, bomac.plot and the CLI subcommand.

Short missions (t_end = 10 s, dt = 2 ms) keep these fast; the shape of the
mission (hold, ramp, hold, ramp, hold) is the full one, scaled. Every run of the
study flies 10 s; squeezed to 2–7 s BOMAC diverges on (47) at some conditions
(the ramps to the plant's own idle are too fast).
"""

import csv
import json
import math
import re

import numpy as np
import pytest

import bomac
import bomac.plot
import bomac.report
from bomac import presets
from bomac.metrics import INDEX_NAMES, tracking_indices
from bomac.turbofan.paper import CLAIMS, TABLES

DT, T_END = 2e-3, 10.0
CONTROLLERS = ("bomac", "ocm", "mrac", "fixed")
#: The figures of the report's theory sections (Remark 5's grid, Theorem 1).
THEORY_FIGURES = ("remark5_tracking.png", "remark5_predictor.png", "theorem1_slc_nominal.png")
KEYS = {
    "plant",
    "condition",
    "scenario",
    "controller",
    "output",
    # The indices, whose names test_metrics pins.
    *INDEX_NAMES,
    "MAE_100Hz",
    "RMSE_100Hz",
    "IAE_100Hz",
    "steady_state_error_pct_by_hold",
    "stable",
    "verdict",
    "growth_rate_per_s",
    "spectral_abscissa_per_s",
    "unstable_at",
    "diverged",
}
#: The margin columns of every row (returned and written), NaN (null) and
#: empty on the linear plant, which has no margins.
MARGIN_KEYS = {
    "min_fan_surge_margin_pct",
    "min_hpc_surge_margin_pct",
    "max_T_4_K",
    "min_fuel_air_ratio",
    "time_below_margin_s",
    "limiter_time_s",
}


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    out = tmp_path_factory.mktemp("reproduce")
    rows = bomac.report.reproduce(
        out, controllers=CONTROLLERS, dt=DT, t_end=T_END, progress=False, plants=["linear"]
    )
    return out, rows


def _slc_bomac_fixed(out, scenarios, t_end=T_END, linear_only=True):
    """The reproduced study of bomac and fixed at slc on ``scenarios`` at DT, on
    the linear plant only unless not ``linear_only`` (then on every plant)."""
    return bomac.report.reproduce(
        out,
        conditions=["slc"],
        scenarios=scenarios,
        controllers=["bomac", "fixed"],
        dt=DT,
        t_end=t_end,
        progress=False,
        plants=["linear"] if linear_only else None,
    )


def _same(a, b):
    """Equal, with NaN equal to NaN (or to None, JSON's stand-in)."""
    fa = a if a is not None else math.nan
    fb = b if b is not None else math.nan
    if isinstance(fa, float) or isinstance(fb, float):
        return (math.isnan(fa) and math.isnan(fb)) or fa == fb
    return fa == fb


def _md_tables(text, heading):
    """The markdown tables (list of list-of-cells rows, header first) under a heading."""
    start = text.index(heading)
    nxt = text.find("\n## ", start + len(heading))
    section = text[start : nxt if nxt >= 0 else len(text)]
    tables, cur = [], []
    for line in section.splitlines():
        if line.startswith("|"):
            cells = [c.strip() for c in line.strip().strip("|").split("|")]
            if not all(set(c) <= {"-"} for c in cells):
                cur.append(cells)
        elif cur:
            tables.append(cur)
            cur = []
    if cur:
        tables.append(cur)
    return tables


# ---------------------------------------------------------------- files and schema
def test_every_file_is_written(study):
    out, _ = study
    for name in ("metrics.json", "metrics.csv", "report.md", "figures/summary.png"):
        assert (out / name).is_file(), name
    for cond in presets.CONDITIONS:
        for stem in ("response_N_f", "response_N_c", "actuators", "adaptation"):
            assert (out / "figures" / f"{stem}_{cond}.png").is_file()
        for scen in presets.SCENARIOS:
            assert (out / "figures" / f"comparison_{cond}_{scen}.png").is_file()


def test_json_rows_match_schema(study):
    out, rows = study
    data = json.loads((out / "metrics.json").read_text())
    assert isinstance(data, list)
    n_expected = len(presets.CONDITIONS) * len(presets.SCENARIOS) * len(CONTROLLERS) * 2
    assert len(data) == len(rows) == n_expected
    combos = set()
    for row in data:
        assert set(row) == KEYS | MARGIN_KEYS
        assert row["limiter_time_s"] == {} and row["max_T_4_K"] is None
        for k in ("condition", "scenario", "controller", "output"):
            assert isinstance(row[k], str)
        for k in INDEX_NAMES:
            assert row[k] is None or isinstance(row[k], float)
        assert isinstance(row["diverged"], bool) and isinstance(row["stable"], bool)
        # a 10 s record is not the paper's 30 s one: no paper-comparable indices
        assert all(row[k] is None for k in bomac.report.PAPER_TABLE_KEYS)
        holds = row["steady_state_error_pct_by_hold"]
        assert len(holds) == 3 and all(isinstance(v, float) for v in holds)
        assert max(holds) == pytest.approx(row["steady_state_error_pct"], rel=1e-12)
        assert holds[-1] == pytest.approx(row["final_steady_state_error_pct"], rel=1e-12)
        assert row["stable"] == (row["unstable_at"] is None)
        combos.add((row["condition"], row["scenario"], row["controller"], row["output"]))
    assert combos == {
        (c, s, k, o)
        for c in presets.CONDITIONS
        for s in presets.SCENARIOS
        for k in CONTROLLERS
        for o in ("N_f", "N_c")
    }
    # the returned rows are the written ones (NaN written as null), in order
    for ret, written in zip(rows, data):
        assert set(ret) == KEYS | MARGIN_KEYS
        assert ret["limiter_time_s"] == {}
        assert all(math.isnan(ret[k]) for k in MARGIN_KEYS - {"limiter_time_s"})
        assert all(_same(ret[k], written[k]) for k in KEYS)
        assert all(isinstance(ret[k], float) for k in INDEX_NAMES)


def test_csv_has_the_same_rows(study):
    out, _ = study
    data = json.loads((out / "metrics.json").read_text())
    with (out / "metrics.csv").open(newline="") as f:
        reader = csv.DictReader(f)
        assert set(reader.fieldnames) == KEYS | MARGIN_KEYS
        csv_rows = list(reader)
    assert len(csv_rows) == len(data)
    for c, j in zip(csv_rows, data):
        for k in ("condition", "scenario", "controller", "output"):
            assert c[k] == j[k]
        for k in INDEX_NAMES:
            assert _same(float(c[k]), j[k])  # full precision: bit-identical
        assert [float(v) for v in c["steady_state_error_pct_by_hold"].split()] == j[
            "steady_state_error_pct_by_hold"
        ]
        assert c["diverged"] == str(j["diverged"]) and c["stable"] == str(j["stable"])


def test_pngs_open_and_are_not_trivial(study):
    out, _ = study
    from matplotlib.image import imread

    pngs = sorted((out / "figures").glob("*.png"))
    assert len(pngs) == 4 * 3 + 3 * 3 + 1 + len(THEORY_FIGURES)
    for p in pngs:
        img = imread(p)
        assert img.ndim == 3 and img.shape[0] >= 400 and img.shape[1] >= 500, p.name
        rgb = img[..., :3].reshape(-1, 3)
        assert rgb.std() > 0.02, p.name
        packed = (rgb * 255).astype(np.uint32) @ np.array([1 << 16, 1 << 8, 1], np.uint32)
        assert np.unique(packed).size > 20, p.name  # lines, text, not a blank canvas


def test_report_links_every_figure_and_states_the_caveats(study):
    out, _ = study
    text = (out / "report.md").read_text()
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", text)
    assert sorted(links) == sorted(f"figures/{p.name}" for p in (out / "figures").glob("*.png"))
    # The plants are not the paper's engine model, which it does not publish.
    assert any(f"{w} the paper's nonlinear" in text for w in ("not**", "not", "Neither is")), (
        "the report does not say its plants are not the paper's engine"
    )
    assert "never adjusted to match" in text
    assert "∫ t·|e| dt" in text and "30.01" in text  # which "ITAE" is which
    assert "Why this Ω" in text  # the uncertainty is explained


def test_claim_table_is_consistent_with_json(study):
    out, _ = study
    data = json.loads((out / "metrics.json").read_text())
    by = {(r["condition"], r["scenario"], r["controller"], r["output"]): r for r in data}
    text = (out / "report.md").read_text()
    (table,) = _md_tables(text, "## The paper's claims")
    header, body = table[0], table[1:]
    assert header[:4] == ["condition", "output", "claim", "paper"]
    scen_cols = {}
    for i, h in enumerate(header[4:], start=4):
        m = re.fullmatch(r"(.+): ours \(%\)", h)
        if m:
            scen_cols[m.group(1)] = i
            assert header[i + 1] == f"{m.group(1)}: holds"
    assert list(scen_cols) == list(presets.SCENARIOS)
    label_to_index = {v: k for k, v in bomac.report.CLAIM_LABELS.items()}
    seen = set()
    for cells in body:
        cond, out_name, label, paper = cells[:4]
        index = label_to_index[label]
        group = bomac.report.CLAIM_GROUPS[cond]
        ((bound, inclusive),) = [(b, inc) for ix, b, inc in CLAIMS[group][out_name] if ix == index]
        assert paper == f"{'≤' if inclusive else '<'} {bound:g} %"
        for scen, i in scen_cols.items():
            row = by[(cond, scen, "bomac", out_name)]
            value, holds = cells[i], cells[i + 1].strip("*")
            if row["diverged"]:
                assert value == "diverged" and holds == "no"
                continue
            assert float(value) == pytest.approx(row[index], abs=5.1e-5)
            truth = row[index] <= bound if inclusive else row[index] < bound
            assert holds == ("yes" if truth else "no")
            seen.add((cond, out_name, index, scen))
    n_claims = sum(
        len(CLAIMS[bomac.report.CLAIM_GROUPS[c]][o])
        for c in presets.CONDITIONS
        for o in ("N_f", "N_c")
    )
    assert len(seen) == n_claims * len(presets.SCENARIOS)


def test_tables_1_2_show_the_paper_beside_nan_for_a_short_record(study):
    out, _ = study
    text = (out / "report.md").read_text()
    tables = _md_tables(text, "## Tables 1–2")
    assert len(tables) == 2 and "is not the paper's 30 s at 100 Hz" in text
    for out_name, table in zip(("N_f", "N_c"), tables):
        assert table[0] == [
            "controller",
            "MAE ours",
            "MAE paper",
            "RMSE ours",
            "RMSE paper",
            "IAE ours",
            "paper's 'ITAE' (= IAE)",
            "MAE ours / paper",
        ]
        rows = {cells[0]: cells for cells in table[1:]}
        for kind in CONTROLLERS:
            cells = rows[bomac.plot.display_name(kind)]
            assert all(cells[j].split()[0] == "NaN" for j in (1, 3, 5))
            paper = TABLES[out_name].get(kind)
            assert cells[2] == (f"{paper['MAE']:.2f}" if paper else "—")
        for kind in TABLES[out_name]:  # the paper's baselines appear even when not run
            assert bomac.plot.display_name(kind) in rows


@pytest.fixture(scope="module")
def paper_record(tmp_path_factory):
    """BOMAC at SLC, nominal, on the paper's 30 s record (dt 5 ms: every 2nd sample is
    on the 100 Hz grid)."""
    out = tmp_path_factory.mktemp("paper-record")
    rows = bomac.report.reproduce(
        out,
        conditions=["slc"],
        scenarios=["nominal"],
        controllers=["bomac"],
        dt=5e-3,
        progress=False,
        plants=["linear"],
    )
    return out, rows


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_paper_comparable_indices_equal_the_numpy_reference_at_100_hz(paper_record):
    from reference_numpy import ref_simulate

    out, rows = paper_record
    P = presets.TURBOFAN
    t, r = presets.mission(dt=5e-3)
    ref = ref_simulate(
        At=P["A"],
        Bt=P["B"],
        epst=P["eps"],
        Mt=P["M"],
        Omega_star=None,
        Lambda_t=None,
        A=P["A"],
        B=P["B"],
        M=P["M"],
        eps=P["eps"],
        Am=P["Am"],
        Bm=P["Bm"],
        Q=P["Q"],
        W=P["W"],
        Gamma_x=P["Gamma_x"],
        Gamma_r=P["Gamma_r"],
        Gamma_Omega=P["Gamma_Omega"],
        Gamma_Lambda=P["Gamma_Lambda"],
        gamma=P["gamma"],
        kappa=P["kappa"],
        r=r,
        dt=5e-3,
    )
    assert t[-1] == 30.0
    e = (ref["x"] - r)[::2] * np.array([10065.0, 12832.0])  # 3,001 samples, 0-30 s
    assert e.shape == (3001, 2)
    text = (out / "report.md").read_text()
    tables = _md_tables(text, "## Tables 1–2")
    for i, name in enumerate(("N_f", "N_c")):
        (row,) = [w for w in rows if w["output"] == name]
        mae, rmse = np.abs(e[:, i]).mean(), np.sqrt((e[:, i] ** 2).mean())
        iae = np.abs(e[:, i]).sum() * 0.01
        # the package and the reference agree to ~1e-9 relative on x (test_against_numpy)
        assert row["MAE_100Hz"] == pytest.approx(mae, rel=1e-7)
        assert row["RMSE_100Hz"] == pytest.approx(rmse, rel=1e-7)
        assert row["IAE_100Hz"] == pytest.approx(iae, rel=1e-7)
        assert row["IAE_100Hz"] / row["MAE_100Hz"] == pytest.approx(30.01, rel=1e-12)
        cells = {c[0]: c for c in tables[i][1:]}["BOMAC"]
        assert float(cells[1]) == pytest.approx(mae, abs=0.0051)
        assert float(cells[5]) == pytest.approx(iae, abs=0.0051)
        assert float(cells[7]) == pytest.approx(mae / TABLES[name]["bomac"]["MAE"], abs=0.0051)


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_the_design_table_matches_the_printed_digits(paper_record):
    out, _ = paper_record
    (table,) = _md_tables((out / "report.md").read_text(), "## The design matrices")
    assert [c[0] for c in table[1:]] == ["A_P", "B_P", "K_x", "K_r", "P", "U"]
    assert all(c[-1] == "yes" for c in table[1:])


# ---------------------------------------------------------------- same numbers as direct use
def test_slc_nominal_indices_equal_a_direct_run(study):
    _, rows = study
    for kind in CONTROLLERS:
        case = presets.turbofan(
            condition="slc", scenario="nominal", controller=kind, dt=DT, t_end=T_END
        )
        res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt)
        direct = tracking_indices(res.t, res.x, res.r, case.design_x, case.output_names)
        for out_name in ("N_f", "N_c"):
            (row,) = [
                r
                for r in rows
                if (r["condition"], r["scenario"], r["controller"], r["output"])
                == ("slc", "nominal", kind, out_name)
            ]
            assert row["diverged"] is False
            for k in INDEX_NAMES:
                assert row[k] == pytest.approx(direct[out_name][k], rel=1e-12, abs=1e-12)


# ---------------------------------------------------------------- divergence
def _exploding(monkeypatch):
    """Make the fixed-gain controller diverge in the uncertain scenario."""
    return _unstable_fixed(monkeypatch, 60.0)


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_a_diverging_run_is_marked_and_the_report_goes_on(tmp_path, monkeypatch):
    patched = _exploding(monkeypatch)
    case = patched(scenario="uncertain", controller="fixed", dt=DT, t_end=T_END)
    with pytest.raises(bomac.SimulationDiverged) as info:
        case.simulate()
    t_div = info.value.t

    rows = _slc_bomac_fixed(tmp_path, ["nominal", "uncertain"])
    assert len(rows) == 8
    for r in rows:
        bad = r["controller"] == "fixed" and r["scenario"] == "uncertain"
        assert r["diverged"] is bad
        vals = [r[k] for k in INDEX_NAMES]
        assert all(math.isnan(v) for v in vals) if bad else all(math.isfinite(v) for v in vals)
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert [r["diverged"] for r in data] == [r["diverged"] for r in rows]
    assert all(r["MAE"] is None for r in data if r["diverged"])
    assert all(
        r["stable"] is not (r["controller"] == "fixed" and r["scenario"] == "uncertain")
        for r in rows
    )
    assert all(r["unstable_at"] == pytest.approx(t_div) for r in rows if not r["stable"])
    text = (tmp_path / "report.md").read_text()
    (div_table,) = _md_tables(text, "## Stability of every run")
    assert div_table[1][:4] == ["slc", "uncertain", "fixed gain", "**diverged**"]
    assert div_table[1][6] == f"{t_div:.4g}"
    assert f"diverged at {t_div:.4g} s" in text
    # the rest of the report and the figures are still there
    assert "## The paper's claims" in text and "## All indices" in text
    for name in (
        "comparison_slc_uncertain",
        "comparison_slc_nominal",
        "response_N_f_slc",
        "summary",
    ):
        assert (tmp_path / "figures" / f"{name}.png").is_file()


def _unstable_fixed(monkeypatch, shift):
    """Make the fixed-gain loop unstable in the uncertain scenario: A + BΩᵀ = A + shift·I
    (7 leaves the envelope within 10 s without reaching the divergence bound, 60 diverges)."""
    real = presets.turbofan

    def patched(
        condition="slc", scenario="nominal", controller="bomac", dt=1e-3, t_end=30.0, plant="linear"
    ):
        case = real(
            condition=condition,
            scenario=scenario,
            controller=controller,
            dt=dt,
            t_end=t_end,
            plant=plant,
        )
        if controller == "fixed" and scenario == "uncertain":
            omega = (np.linalg.pinv(case.plant.B) @ (shift * np.eye(2))).T
            case.plant = case.plant.replace(Omega=omega)
        return case

    monkeypatch.setattr(presets, "turbofan", patched)
    return patched


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_an_unstable_lti_run_is_never_labelled_stable(tmp_path, monkeypatch):
    patched = _unstable_fixed(monkeypatch, 7.0)
    case = patched(scenario="uncertain", controller="fixed", dt=DT, t_end=T_END)
    res = case.simulate()
    assert np.isfinite(res.x).all()  # unstable, not diverged
    worst = float(np.max(np.linalg.eigvals(case.plant.A + 7.0 * np.eye(2)).real))
    rows = _slc_bomac_fixed(tmp_path, ["uncertain"])
    for r in rows:
        bad = r["controller"] == "fixed"
        assert r["diverged"] is False and r["stable"] is not bad
        if bad:
            # The closed loop is LTI: its eigenvalues decide, from the start.
            assert r["verdict"] == "unstable" and r["unstable_at"] == 0.0
            assert r["spectral_abscissa_per_s"] > 0 and worst > 0
    text = (tmp_path / "report.md").read_text()
    (table,) = _md_tables(text, "## Stability of every run")
    assert table[1][:4] == ["slc", "uncertain", "fixed gain", "**unstable**"]
    assert "closed-loop eigenvalue with real part" in table[1][-1]


def test_comparison_axes_come_from_the_stable_runs():
    case = presets.turbofan("slc", "uncertain", t_end=T_END, dt=DT)
    good = case.simulate()
    bad = case.simulate()
    bad.y = bad.y.copy()
    bad.y[len(bad.t) // 2 :] += 10.0  # 1,000 % of design: far off any stable axis
    bad.meta["unstable_at"] = float(bad.t[len(bad.t) // 2])
    fig = bomac.plot.comparison({"bomac": good, "fixed": bad}, case)
    top, bot = fig.axes[0], fig.axes[2]  # N_f response and its error
    y_good = good.y[:, 0] * 10065.0 + 10065.0
    lo, hi = top.get_ylim()
    assert lo <= y_good.min() and hi >= y_good.max()
    assert hi - lo < 0.5 * 10065.0  # not stretched to the unstable run's 110,000 rpm
    e_good = 10065.0 * (good.y[:, 0] - good.r[:, 0])
    assert bot.get_ylim()[1] < 10 * max(abs(e_good).max(), 1.0)
    labels = [t.get_text() for t in top.get_legend().get_texts()]
    assert any("unstable from" in s and "clipped" in s for s in labels)


# ---------------------------------------------------------------- arguments
@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_default_controllers_are_the_available_ones(tmp_path, monkeypatch):
    monkeypatch.setattr(presets, "available_controllers", lambda: ("fixed", "bomac"))
    rows = bomac.report.reproduce(
        tmp_path,
        conditions="slc",
        scenarios=["nominal"],
        dt=DT,
        t_end=T_END,
        progress=False,
        plants="linear",
    )
    assert [(r["controller"], r["output"]) for r in rows] == [
        ("fixed", "N_f"),
        ("fixed", "N_c"),
        ("bomac", "N_f"),
        ("bomac", "N_c"),
    ]


@pytest.mark.parametrize(
    "kwargs, name",
    [
        (dict(conditions=["mars"]), "conditions"),
        (dict(scenarios=["broken"]), "scenarios"),
        (dict(controllers=["pid"]), "controllers"),
        (dict(controllers=[]), "controllers"),
        (dict(dt=-1.0), "dt"),
    ],
)
def test_bad_arguments_name_themselves(tmp_path, kwargs, name):
    with pytest.raises(ValueError, match=name):
        bomac.report.reproduce(tmp_path, progress=False, t_end=T_END, **kwargs)
    assert not (tmp_path / "metrics.json").exists()


# ---------------------------------------------------------------- plotting API
def test_plot_functions_return_figures_and_accept_axes():
    from matplotlib.figure import Figure

    case = presets.turbofan("ma0.5-h5", t_end=T_END, dt=DT)
    res = case.simulate()
    assert len(bomac.plot.response(res, case).axes) == 4
    fig = Figure()
    axes = fig.subplots(2, 1)
    assert bomac.plot.response(res, case, ax=axes, output="N_c") is fig
    assert axes[0].get_ylabel() == "$N_c$ (rpm)"
    assert isinstance(bomac.plot.actuators(res, case), Figure)
    assert len(bomac.plot.adaptation(res).axes) == 6
    fixed = presets.turbofan("ma0.5-h5", controller="fixed", t_end=T_END, dt=DT).simulate()
    assert len(bomac.plot.comparison({"bomac": res, "fixed": fixed}, case).axes) == 4
    with pytest.raises(ValueError, match="output"):
        bomac.plot.response(res, case, output="N_x")
    with pytest.raises(ValueError, match="ax"):
        bomac.plot.adaptation(res, ax=axes)


def test_summary_reads_json_rows(study):
    out, _ = study
    data = json.loads((out / "metrics.json").read_text())
    data[0]["MAE"] = None  # as a diverged row comes back from JSON
    fig = bomac.plot.summary(data, indices=("MAE", "ITAE"))
    assert len(fig.axes) == 4


def test_actuator_reference_is_exact_for_a_ramp():
    # y' = -2 (y - r), r = a t from y(0) = 0: y = a (t - (1 - exp(-2 t)) / 2)
    t = np.linspace(0.0, 3.0, 301)
    a = 0.7
    y = bomac.plot.actuator_reference(t, a * t[:, None], eps=0.1, M=-20.0)
    assert np.allclose(y[:, 0], a * (t - (1.0 - np.exp(-2.0 * t)) / 2.0), atol=1e-12)


# ---------------------------------------------------------------- CLI
@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_cli_reproduce(tmp_path, capsys):
    from bomac.cli import main

    code = main(
        [
            "reproduce",
            "--out",
            str(tmp_path),
            "--t-end",
            "3.5",
            "--dt",
            "0.002",
            "--conditions",
            "slc",
            "--scenarios",
            "nominal",
            "degraded-actuator",
            "--controllers",
            "bomac",
            "fixed",
            "--no-progress",
            "--plants",
            "linear",
        ]
    )
    assert code == 0
    data = json.loads((tmp_path / "metrics.json").read_text())
    assert len(data) == 1 * 2 * 2 * 2
    printed = capsys.readouterr().out
    assert "report.md" in printed and "SLC nominal BOMAC N_f" in printed
    assert (
        main(["reproduce", "--out", str(tmp_path / "x"), "--controllers", "pid", "--no-progress"])
        == 2
    )
    assert "controllers" in capsys.readouterr().err


def test_cli_help_mentions_reproduce(capsys):
    from bomac.cli import build_parser

    with pytest.raises(SystemExit):
        build_parser().parse_args(["reproduce", "--help"])
    text = capsys.readouterr().out
    for word in ("--out", "--t-end", "--dt", "--conditions", "--scenarios", "--controllers"):
        assert word in text


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_the_engine_study_sits_beside_the_linear_one(tmp_path):
    # The engine at the full mission's ramp rates.
    rows = _slc_bomac_fixed(tmp_path, ["nominal", "uncertain"], t_end=35.0, linear_only=False)
    engine = [r for r in rows if r["plant"] == "nonlinear"]
    assert {r["scenario"] for r in engine} == {"nominal", "degraded-engine"}
    # Engine rows are the engine's own indices, computed from a direct run.
    # BOMAC: on the mission to the engine's own idle the fixed gains surge the
    # HPC on re-acceleration at SLC; BOMAC flies it.
    case = presets.turbofan("slc", "nominal", "bomac", dt=DT, t_end=35.0, plant="nonlinear")
    res = case.simulate()
    idx = tracking_indices(res.t, res.y, res.r, case.design_x, case.output_names)
    row = next(
        r
        for r in engine
        if r["controller"] == "bomac" and r["output"] == "N_f" and r["scenario"] == "nominal"
    )
    assert row["MAE"] == pytest.approx(idx["N_f"]["MAE"], rel=1e-12)
    # Its margin columns are the direct run's, computed here from z itself,
    # and reach metrics.json.
    labels = list(res.monitored)
    fan = res.z[:, labels.index("fan surge margin (%)")]
    assert row["min_fan_surge_margin_pct"] == pytest.approx(fan.min(), rel=1e-12)
    assert row["max_T_4_K"] == pytest.approx(res.z[:, labels.index("T_4 (K)")].max(), rel=1e-12)
    k_acc = res.limiters.index("acceleration schedule")
    owned = (res.limiter == k_acc).any(axis=1).sum() * DT
    assert row["limiter_time_s"]["acceleration schedule"] == pytest.approx(owned)
    written = json.loads((tmp_path / "metrics.json").read_text())
    w = next(
        r
        for r in written
        if all(r[k] == row[k] for k in ("plant", "scenario", "controller", "output"))
    )
    assert w["min_fan_surge_margin_pct"] == row["min_fan_surge_margin_pct"]
    assert w["limiter_time_s"] == row["limiter_time_s"]
    text = (tmp_path / "report.md").read_text()
    table = _md_tables(text, "## On the nonlinear engine")[0]
    A, B = bomac.engine.EnginePlant().linearization()
    got = {r[0]: float(r[1]) for r in table[1:] if r[0][0] in "AB"}
    assert got["A11"] == pytest.approx(A[0, 0], abs=1e-4)
    assert got["B22"] == pytest.approx(B[1, 1], abs=1e-4)
    for name in (
        "comparison_engine_slc_nominal.png",
        "engine_limits_slc_degraded-engine.png",
        "reachable_region.png",
    ):
        assert (tmp_path / "figures" / name).stat().st_size > 10_000


def test_output_directory_is_checked_first_and_locked(tmp_path, capsys):
    from bomac.cli import main

    afile = tmp_path / "file"
    afile.write_text("x")
    assert main(["reproduce", "--out", str(afile), "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bomac: error: out_dir:") and "not a directory" in err
    assert main(["reproduce", "--out", "", "--no-progress"]) == 2
    # A second run into a directory another run holds fails at once.
    from bomac.files import exclusive

    busy = tmp_path / "busy"
    busy.mkdir()
    with exclusive(busy):
        with pytest.raises(bomac.InvalidInputError, match="another bomac run"):
            bomac.report.reproduce(
                busy,
                conditions=["slc"],
                scenarios=["nominal"],
                controllers=["fixed"],
                dt=DT,
                t_end=T_END,
                progress=False,
                plants=["linear"],
            )
    assert not (busy / "metrics.json").exists()


def test_a_run_writes_its_manifest_last(study):
    out, _ = study
    manifest = json.loads((out / "manifest.json").read_text())
    listed = {f["path"] for f in manifest["files"]}
    assert {"metrics.json", "metrics.csv", "report.md"} <= listed
    assert {f"figures/{p.name}" for p in (out / "figures").glob("*.png")} == {
        p for p in listed if p.startswith("figures/")
    }
    for f in manifest["files"]:
        assert (out / f["path"]).stat().st_size == f["bytes"]
    assert not list(out.rglob("*.tmp"))


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_the_idle_residual_note_states_the_share_it_measured(paper_record):
    out, rows = paper_record
    text = (out / "report.md").read_text()
    notes = re.findall(
        r"- slc (N_f|N_c), worst hold \(not a claim of the paper\): the idle hold "
        r"keeps a residual \(([\d.]+) %\).*?γ = κ = 0 gives ([\d.]+) %, so they "
        r"account for (\d+)% of it",
        text,
    )
    assert {n[0] for n in notes} == {"N_f", "N_c"}
    for name, with_mod, without, share in notes:
        (row,) = [r for r in rows if r["output"] == name]
        assert float(with_mod) == pytest.approx(row["steady_state_error_pct"], abs=5e-5)
        # the printed values have 4 decimals: the share agrees to a percentage point
        assert abs(int(share) - 100 * (1 - float(without) / float(with_mod))) <= 1.0


# ---------------------------------------------------------------- the stability table
def _lti_abscissa(case):
    """The closed loop's spectral abscissa, assembled here from the plant and
    the state-space controller's [r; x] → v matrices (state [x; u; x_c])."""
    p, k = case.plant, case.controller
    n, m = p.B.shape
    q = k.D_c_.shape[1] - n
    BL = p.B @ p.Lambda
    epsM = p.eps * p.M
    nc = k.A_c_.shape[0]
    big = np.block(
        [
            [p.A + BL @ p.Omega.T, BL, np.zeros((n, nc))],
            [-epsM @ k.D_c_[:, q:], epsM, -epsM @ k.C_c_],
            [k.B_c_[:, q:], np.zeros((nc, m)), k.A_c_],
        ]
    )
    return float(np.max(np.linalg.eigvals(big).real))


def _last_hold_growth(case):
    """The growth rate of |y − y_m| (% of design) over the second half of the
    mission's last hold, fitted here to the peaks of 0.5 s windows."""
    res = case.simulate()
    e = 100 * np.abs(res.y - res.y_m).max(axis=1)
    t0 = 0.5 * (presets.MISSION_BREAKPOINTS[-1] / presets.MISSION_T_END * res.t[-1] + res.t[-1])
    edges = np.arange(t0, res.t[-1] + 1e-9, 0.5)
    peaks = [e[(res.t >= a) & (res.t <= b)].max() for a, b in zip(edges[:-1], edges[1:])]
    slope = np.polyfit(0.5 * (edges[:-1] + edges[1:]), np.log(peaks), 1)[0]
    return slope, e[-1]


@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_the_stability_table_agrees_with_eigenvalues_and_fitted_growth(tmp_path):
    from bomac import verdicts

    controllers = ["bomac", "mrac", "fixed"] + [
        c for c in presets.available_controllers() if c == "lmi-ogsc"
    ]
    conditions = ["ma0.5-h5", "ma1.0-h10"]
    rows = bomac.report.reproduce(
        tmp_path,
        conditions=conditions,
        scenarios=["uncertain"],
        controllers=controllers,
        dt=5e-3,
        progress=False,
        plants=["linear"],
    )
    text = (tmp_path / "report.md").read_text()
    (table,) = _md_tables(text, "## Stability of every run")
    listed = {(c[0], c[2]): c[3].strip("*") for c in table[1:]}
    for row in rows[::2]:  # one row per output: the verdict is the run's
        case = presets.turbofan(
            row["condition"], scenario="uncertain", controller=row["controller"], dt=5e-3
        )
        shown = listed.get((row["condition"], bomac.plot.display_name(row["controller"])))
        assert shown == (None if row["verdict"] == "stable" else row["verdict"])
        if row["controller"] in ("fixed", "lmi-ogsc"):
            a = _lti_abscissa(case)
            assert row["spectral_abscissa_per_s"] == pytest.approx(a, rel=1e-9, abs=1e-12)
            assert (row["verdict"] == "unstable") is bool(a > 0), row
        else:
            slope, final = _last_hold_growth(case)
            grows = bool(slope > verdicts.GROWTH_RATE_PER_S and final > verdicts.FLOOR_PCT)
            assert (row["verdict"] == "unstable") is grows, (row, slope)
            assert math.isnan(row["spectral_abscissa_per_s"])
    if "lmi-ogsc" in controllers:  # the loop with eigenvalues +0.102 ± 4.39j at Ma 0.5
        assert listed[("ma0.5-h5", bomac.plot.display_name("lmi-ogsc"))] == "unstable"


# ---------------------------------------------------------------- run counts
@pytest.mark.slow  # a study of its own (10–25 s on 2 cores)
def test_the_header_counts_every_run_made(tmp_path, monkeypatch):
    import bomac._native as core  # the one door to the compiled core

    made = []
    real = core.simulate

    def counted(*args, **kwargs):
        made.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(core, "simulate", counted)
    bomac.report.reproduce(
        tmp_path,
        conditions=["slc"],
        scenarios=["nominal"],
        controllers=["bomac", "fixed"],
        dt=DT,
        t_end=T_END,
        progress=False,
    )
    text = (tmp_path / "report.md").read_text()
    line = next(ln for ln in text.splitlines() if ln.startswith("Generated by `bomac reproduce`"))
    total = int(re.search(r"\): (\d+) runs: ", line).group(1))
    assert total == len(made)
    parts = {
        what: int(re.search(rf"(\d+) {re.escape(what)}", line).group(1))
        for what in (
            "missions on the linear plant",
            "on the engine",
            "stress missions on the engine",
            "for the theory sections",
        )
    }
    assert parts["missions on the linear plant"] == 2 and parts["on the engine"] == 2
    assert parts["stress missions on the engine"] == len(bomac.report.STRESS_MISSIONS)
    assert sum(parts.values()) == total
