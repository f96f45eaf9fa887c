"""The command line: run, sweep, bench and every --help."""

import csv

import numpy as np
import pytest

import bomac
from bomac.cli import main
from bomac.metrics import tracking_indices


def test_run_prints_the_indices_of_a_direct_simulation(capsys):
    # 10 s: squeezed into 3.5 s, the mission's ramps to (47)'s own idle make
    # BOMAC diverge at Ma 0.5 / 5 km (the 30 s mission flies).
    assert main(["run", "--condition", "ma0.5-h5", "--t-end", "10"]) == 0
    out = capsys.readouterr().out
    case = bomac.presets.turbofan("ma0.5-h5", t_end=10.0)
    res = case.simulate()
    idx = tracking_indices(res.t, res.y, res.r, case.design_x, case.output_names)
    for name in case.output_names:
        words = next(ln for ln in out.splitlines() if ln.startswith(name)).split()
        assert words[1] == "rpm"
        # MAE, RMSE, IAE, ITAE printed to 4 significant digits.
        for k, key in enumerate(("MAE", "RMSE", "IAE", "ITAE")):
            assert float(words[2 + k]) == pytest.approx(idx[name][key], rel=5e-4)


def test_sweep_writes_csv_and_heatmaps(tmp_path, capsys):
    out = tmp_path / "sw"
    assert (
        main(
            [
                "sweep",
                "--grid",
                "controller.gamma=0.001:0.01:3",
                "--grid",
                "controller.kappa=0.001:0.01:2",
                "--t-end",
                "0.5",
                "--out",
                str(out),
                "--no-progress",
            ]
        )
        == 0
    )
    rows = list(csv.DictReader(open(out / "sweep.csv")))
    assert len(rows) == 6
    assert sorted({float(r["controller.gamma"]) for r in rows}) == pytest.approx(
        [0.001, 0.0055, 0.01]
    )
    case = bomac.presets.turbofan("slc", t_end=0.5)
    first = bomac.simulate(
        case.plant, case.controller.replace(gamma=0.001, kappa=0.001), case.r, dt=case.dt
    )
    e = np.abs(first.y - first.r) * case.design_x
    assert float(rows[0]["MAE_N_f"]) == pytest.approx(e[:, 0].mean(), rel=1e-12)
    for o in ("N_f", "N_c"):
        assert (out / f"sweep_MAE_{o}.png").stat().st_size > 10_000


def test_sweep_rejects_a_malformed_range():
    with pytest.raises(SystemExit):
        main(["sweep", "--grid", "controller.gamma=0.001:0.01"])


def test_bench_prints_its_figures(capsys):
    assert main(["bench", "--sweep-side", "2"]) == 0
    out = capsys.readouterr().out
    for key in ("simulate", "ClosedLoop.step", "RealTimeController.step", "2 workers"):
        assert key in out


@pytest.mark.parametrize("cmd", [[], ["run"], ["reproduce"], ["sweep"], ["bench"]])
def test_every_help_explains_itself(cmd, capsys):
    with pytest.raises(SystemExit) as exit_:
        main(cmd + ["--help"])
    assert exit_.value.code == 0
    text = capsys.readouterr().out
    assert text.startswith("usage: bomac") and len(text) > 300


def test_bad_input_is_an_error_message_not_a_traceback(capsys):
    assert main(["run", "--dt", "-1"]) == 2
    assert "error" in capsys.readouterr().err


def test_a_divergence_is_one_error_line_not_a_traceback(capsys):
    assert main(["run", "--dt", "0.5", "--t-end", "35"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("bomac: error: simulation diverged") and "Traceback" not in err
    assert err.count("\n") == 1


# ---------------------------------------------------------------- caps before work
def test_an_endless_case_file_is_refused_after_the_size_cap(capsys):
    # /dev/zero used to be read until memory ran out.
    assert main(["run", "--config", "/dev/zero"]) == 2
    assert "case file is larger than 4 MiB" in capsys.readouterr().err


def test_a_key_of_thousands_of_parts_is_refused_before_parsing(tmp_path, capsys):
    # tomllib's time grows as the square of a key's parts: 20,000 took 22 s.
    path = tmp_path / "deep.toml"
    path.write_text("a" + ".a" * 20000 + " = 1\n")
    assert main(["run", "--config", str(path)]) == 2
    assert "deep.toml:1: a key has 20001 dotted parts, more than 16" in capsys.readouterr().err


def test_a_grid_axis_or_product_too_large_is_refused_before_allocating(capsys):
    with pytest.raises(SystemExit):  # argparse: 10⁹ points used to allocate 7.45 GiB
        main(["sweep", "--grid", "controller.gamma=0:1:1000000000"])
    assert "NUM must be in 1..1000000" in capsys.readouterr().err
    big = ["--grid", "controller.gamma=0:1:10000", "--grid", "controller.kappa=0:1:10000"]
    assert main(["sweep", *big, "--no-progress"]) == 2
    assert "makes 100000000 cases, more than 10000000" in capsys.readouterr().err


def test_a_run_of_too_many_steps_or_an_infinite_grid_is_named(capsys):
    # From an adversarial pass: "Maximum allowed size exceeded", and a NumPy
    # RuntimeWarning then "must be finite, got nan" for a grid written with inf.
    assert main(["run", "--t-end", "1e300"]) == 2
    assert "t_end: is 1e+303 steps of dt = 0.001 s, more than 1e+09" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["sweep", "--grid", "controller.gamma=0.001:inf:3"])
    err = capsys.readouterr().err
    assert "START, STOP must be finite" in err and "RuntimeWarning" not in err
