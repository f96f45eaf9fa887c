"""Case files: ``bomac.casefile.load_case`` / ``loads_case`` and
``bomac run --config``.

The repository's example, ``examples/turbofan_slc.toml``, must reproduce the
preset ``bomac.presets.turbofan("slc")`` bit for bit. Every kind of error must
be a ``bomac.InvalidInputError`` whose message gives the line and the dotted
key; the small cases below are written out with their line numbers.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import bomac
import bomac.casefile
import bomac.cli
from bomac.casefile import Case, load_case, loads_case
from bomac.results import ARRAY_FIELDS

EXAMPLE = Path(__file__).resolve().parents[1] / "examples" / "turbofan_slc.toml"

# A one-state case; the numbers on the left are its line numbers.
TINY_LINES = [
    "[case]",  # 1
    'name = "tiny"',  # 2
    "dt = 0.01",  # 3
    "t_end = 1.0",  # 4
    "",  # 5
    "[plant]",  # 6
    "A = [[-1.0]]",  # 7
    "B = [[1.0]]",  # 8
    "M = -20.0",  # 9
    "eps = 0.1",  # 10
    "",  # 11
    "[controller]",  # 12
    'kind = "bomac"',  # 13
    "A = [[-1.0]]",  # 14
    "B = [[1.0]]",  # 15
    "M = -20.0",  # 16
    "eps = 0.1",  # 17
    "Am = [[-2.0]]",  # 18
    "Bm = [[2.0]]",  # 19
    "Q = 1.0",  # 20
    "W = 1.0",  # 21
    "Gamma_x = 1.0",  # 22
    "Gamma_r = 1.0",  # 23
    "Gamma_Omega = 1.0",  # 24
    "Gamma_Lambda = 1.0",  # 25
    "gamma = 0.0",  # 26
    "kappa = 0.0",  # 27
    "",  # 28
    "[command]",  # 29
    "t = [0.0, 0.5, 1.0]",  # 30
    "r = [[0.0], [1.0], [1.0]]",  # 31
]


def tiny(replace=None, delete=(), insert=None):
    """The tiny case with line(s) replaced {lineno: text}, deleted, or inserted after."""
    lines = list(TINY_LINES)
    for no, text in (replace or {}).items():
        lines[no - 1] = text
    for no, text in sorted((insert or {}).items(), reverse=True):
        lines.insert(no, text)
    for no in sorted(delete, reverse=True):
        del lines[no - 1]
    return "\n".join(lines) + "\n"


def error_of(text, source="case.toml"):
    """The message of the refusal of ``text``, which must be located: the
    message starts with its ``source`` and ``line`` (None for the whole file),
    and its ``name`` is its dotted ``key`` ("" for the whole file)."""
    with pytest.raises(bomac.InvalidInputError) as info:
        loads_case(text, source=source)
    err, msg = info.value, str(info.value)
    assert err.source == source
    where = f"{source}:" if err.line is None else f"{source}:{err.line}:"
    assert msg.startswith(where), (where, msg)
    assert err.name == (err.key or "")
    return msg


# ------------------------------------------------------------ the example file


@pytest.fixture(scope="module")
def example():
    return load_case(EXAMPLE)


@pytest.fixture(scope="module")
def preset():
    return bomac.presets.turbofan("slc")


def test_example_is_a_generic_case_named_by_its_file(example):
    # A file is a generic case: only the preset is "the paper's case".
    assert isinstance(example, Case) and not isinstance(example, bomac.presets.TurbofanCase)
    assert not example.paper
    assert example.condition == example.name == "turbofan-slc"
    assert example.scenario == "custom"
    assert example.source == str(EXAMPLE)
    assert example.output_names == ("N_f", "N_c") and example.input_names == ("W_f", "A_8")


def test_example_plant_equals_the_preset(example, preset):
    for key, want in preset.plant.params().items():
        got = example.plant.params()[key]
        assert np.array_equal(got, want), key


def test_example_controller_equals_the_preset(example, preset):
    assert type(example.controller) is type(preset.controller) is bomac.Bomac
    for key, want in preset.controller.params().items():
        got = example.controller.params()[key]
        if want is None:
            assert got is None, key
        else:
            assert np.array_equal(np.asarray(got, dtype=float), np.asarray(want)), key
    for key in ("A_P", "B_P", "K_x", "K_r", "P", "U", "Am", "Bm", "Q", "W", "M"):
        assert np.array_equal(
            getattr(example.controller.design, key), getattr(preset.controller.design, key)
        ), key
    for attr in (
        "Gamma_x_",
        "Gamma_r_",
        "Gamma_Omega_",
        "Gamma_Lambda_",
        "gamma_",
        "kappa_",
        "Lambda_hat0_",
    ):
        assert np.array_equal(
            getattr(example.controller, attr), getattr(preset.controller, attr)
        ), attr


def test_example_grid_command_and_scales_equal_the_preset(example, preset):
    assert example.dt == preset.dt
    assert np.array_equal(example.t, preset.t)
    assert np.array_equal(example.r, preset.r)
    assert np.array_equal(example.design_x, preset.design_x)
    assert np.array_equal(example.design_u, preset.design_u)
    assert example.output_names == preset.output_names


def test_example_simulates_bit_for_bit_like_the_preset(example, preset):
    got, want = example.simulate(), preset.simulate()
    assert got.hold == want.hold == "linear"
    for name in ARRAY_FIELDS:
        a, b = getattr(got, name), getattr(want, name)
        assert a.shape == b.shape and a.dtype == b.dtype, name
        assert np.array_equal(a, b), name  # exact, not allclose


def _index_rows(out):
    """{output: [numbers]} from `bomac run` output, the paper's [bracketed] numbers dropped."""
    rows = {}
    for line in out.splitlines():
        words = line.split()
        if words and words[0] in ("N_f", "N_c"):
            rows[words[0]] = [float(w) for w in re.sub(r"\[[^]]*\]", "", line).split()[2:]]
    return rows


def test_cli_run_config_prints_the_preset_indices(capsys):
    assert bomac.cli.main(["run", "--config", str(EXAMPLE)]) == 0
    from_file = capsys.readouterr().out
    assert bomac.cli.main(["run", "--condition", "slc"]) == 0
    from_preset = capsys.readouterr().out
    got, want = _index_rows(from_file), _index_rows(from_preset)
    assert set(got) == {"N_f", "N_c"} and all(len(v) == 7 for v in got.values())
    assert got == want
    assert "bomac bomac: turbofan-slc," in from_file
    assert "30000 steps" in from_file
    # Only the preset is the paper's case: the file's run prints no paper tables.
    assert "[" not in "".join(ln for ln in from_file.splitlines() if ln.startswith("N_"))
    assert "[" in "".join(ln for ln in from_preset.splitlines() if ln.startswith("N_"))


def test_cli_run_config_reports_errors_with_the_line(tmp_path, capsys):
    bad = tmp_path / "bad.toml"
    bad.write_text(tiny(replace={22: "Gamma_x = -1.0"}))
    assert bomac.cli.main(["run", "--config", str(bad)]) == 2
    err = capsys.readouterr().err
    assert f"{bad}:22: controller.Gamma_x: must be positive definite" in err


def test_cli_run_config_refuses_preset_flags_it_would_ignore(capsys):
    assert (
        bomac.cli.main(["run", "--config", str(EXAMPLE), "--controller", "ocm", "--t-end", "1"])
        == 2
    )
    err = capsys.readouterr().err
    assert "--config" in err and "--controller" in err and "--t-end" in err
    assert "--dt" not in err  # only the flags actually given are named


# ------------------------------------------------------------------ features


def test_tiny_case_interpolates_knots_on_the_grid():
    case = loads_case(tiny())
    assert case.condition == "tiny" and case.r.shape == (101, 1)
    np.testing.assert_array_equal(case.t, np.arange(101) * 0.01)
    np.testing.assert_allclose(
        case.r[:, 0], np.interp(case.t, [0, 0.5, 1], [0, 1, 1]), rtol=0, atol=0
    )
    assert case.output_names == ("y1",) and case.design_x.tolist() == [1.0]
    assert case.input_names == ("u1",) and case.design_u.tolist() == [1.0]
    res = case.simulate()
    assert res.x.shape == (101, 1) and np.all(np.isfinite(res.x))


def test_default_name_is_the_file_stem(tmp_path):
    path = tmp_path / "my_engine.toml"
    path.write_text(tiny(delete=[2]))
    assert load_case(path).condition == "my_engine"
    assert loads_case(tiny(delete=[2])).condition == "case"


def test_scalars_and_matrices_give_the_same_controller():
    scalar = loads_case(tiny())
    matrix = loads_case(
        tiny(replace={9: "M = [[-20.0]]", 20: "Q = [[1.0]]", 22: "Gamma_x = [[1]]"})
    )
    np.testing.assert_array_equal(scalar.controller.design.P, matrix.controller.design.P)
    np.testing.assert_array_equal(scalar.controller.Gamma_x_, matrix.controller.Gamma_x_)
    np.testing.assert_array_equal(scalar.plant.M, matrix.plant.M)


def test_hold_and_x0_reach_simulate():
    case = loads_case(tiny(insert={4: 'hold = "zero"\nx0 = [0.25]'}))
    assert case.hold == "zero" and case.x0.tolist() == [0.25]
    res = case.simulate()
    assert res.hold == "zero" and res.x[0, 0] == 0.25
    same = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, hold="zero", x0=[0.25])
    np.testing.assert_array_equal(res.x, same.x)


@pytest.mark.parametrize(
    "kind, keep",
    [
        ("ocm", {"A", "B", "M", "eps", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "gamma"}),
        ("mrac", {"A", "B", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "Gamma_Omega"}),
        ("fixed", {"A", "B", "Am", "Bm"}),
    ],
)
def test_other_controller_kinds(kind, keep):
    lines = [f'kind = "{kind}"'] + [l for l in TINY_LINES[13:27] if l.split(" =")[0] in keep]
    text = "\n".join(TINY_LINES[:12] + lines + TINY_LINES[27:]) + "\n"
    case = loads_case(text)
    assert case.controller.kind == kind
    assert np.all(np.isfinite(case.simulate().x))


def test_static_statespace_controller_without_blocks():
    ctrl = [
        'kind = "statespace"',
        "D_c = [[2.0, -1.0]]",
        "Am = [[-2.0]]",
        "Bm = [[2.0]]",
        'name = "static"',
    ]
    text = "\n".join(TINY_LINES[:12] + ctrl + TINY_LINES[27:]) + "\n"
    case = loads_case(text)
    assert isinstance(case.controller, bomac.StateSpaceController)
    assert case.controller.sizes == (1, 1, 1) and case.controller.label == "static"
    fixed = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    res = case.simulate()
    np.testing.assert_array_equal(res.x, bomac.simulate(case.plant, fixed, case.r, dt=0.01).x)


def test_explicit_knots_match_the_mission_shape(example):
    text = EXAMPLE.read_text()
    knots = (
        "t = [0.0, 5.0, 10.0, 20.0, 25.0, 30.0]\n"
        "r = [[0.0, 0.0], [0.0, 0.0], [-0.30, -0.15], [-0.30, -0.15], [0.0, 0.0], "
        "[0.0, 0.0]]\n"
    )
    text = re.sub(r'mission = "turbofan"\nidle = .*\nbreakpoints = .*\n', knots, text)
    case = loads_case(text)
    np.testing.assert_allclose(case.r, example.r, rtol=0, atol=1e-15)


def test_uncertain_plant_from_file_matches_the_uncertain_preset():
    want = bomac.presets.turbofan("slc", scenario="uncertain", t_end=2.0)
    omega = want.plant.Omega
    text = (
        EXAMPLE.read_text()
        .replace("t_end = 30.0", "t_end = 2.0")
        .replace(
            "# Omega = [[0.0, 0.0], [0.0, 0.0]]",
            f"Omega = {[[float(v) for v in row] for row in omega]!r}",
        )
        .replace("breakpoints = [5.0, 10.0, 20.0, 25.0]", "")
    )
    case = loads_case(text)
    np.testing.assert_array_equal(case.plant.Omega, omega)
    np.testing.assert_array_equal(case.r, want.r)
    np.testing.assert_array_equal(case.simulate().x, want.simulate().x)


# -------------------------------------------------------------------- errors


def test_syntax_error_gives_tomllib_line_and_column():
    msg = error_of(tiny(replace={9: "M = -20.0,"}))
    assert msg.startswith("case.toml:9:")
    assert "TOML syntax error" in msg and "line 9" in msg and "column" in msg


def test_unknown_key_is_named_with_its_line_and_the_allowed_keys():
    msg = error_of(tiny(insert={27: "Gamma_z = 1.0"}))  # becomes line 28
    assert msg.startswith("case.toml:28: controller.Gamma_z: unknown key")
    assert 'kind = "bomac"' in msg
    for allowed in ("Gamma_x", "Gamma_Lambda", "Lambda_hat0", "kappa"):
        assert allowed in msg


def test_unknown_key_in_plant_and_unknown_table():
    msg = error_of(tiny(insert={10: "Sigma = 1.0"}))
    assert msg.startswith("case.toml:11: plant.Sigma: unknown key")
    assert "Omega" in msg and "Lambda" in msg
    msg = error_of(tiny(insert={31: "[extras]\nfoo = 1"}))
    assert msg.startswith("case.toml:32: extras: unknown table")
    assert "controller" in msg and "output" in msg


def test_missing_key_is_named_at_the_table_line():
    msg = error_of(tiny(delete=[10]))  # plant.eps
    assert msg.startswith("case.toml:6: plant: missing required key plant.eps")
    msg = error_of(tiny(delete=[22, 25]))  # Gamma_x, Gamma_Lambda
    assert msg.startswith("case.toml:12: controller: missing required keys")
    assert "controller.Gamma_x" in msg and "controller.Gamma_Lambda" in msg
    msg = error_of(tiny(delete=[13]))
    assert msg.startswith("case.toml:12: controller: missing required key controller.kind")
    msg = error_of(tiny(delete=[3]))
    assert msg.startswith("case.toml:1: case: missing required key case.dt")


def test_missing_table_is_named():
    msg = error_of(tiny(delete=range(29, 32)))
    assert msg.startswith("case.toml: missing required table [command]")


def test_non_spd_gamma_names_the_key_and_line():
    msg = error_of(tiny(replace={22: "Gamma_x = [[-1.0]]"}))
    assert msg.startswith("case.toml:22: controller.Gamma_x: must be positive definite")


def test_non_spd_gamma_after_multiline_arrays_in_the_example():
    text = EXAMPLE.read_text()
    old = "Gamma_Lambda = [[45.0,   0.0],\n                [ 0.0, 673.0]]"
    assert old in text
    text = text.replace(old, "Gamma_Lambda = [[45.0,  60.0],\n                [60.0, 45.0]]")
    line = 1 + text.splitlines().index("Gamma_Lambda = [[45.0,  60.0],")
    msg = error_of(text, source="turbofan_slc.toml")
    assert msg.startswith(
        f"turbofan_slc.toml:{line}: controller.Gamma_Lambda: must be positive definite"
    )


def test_wrong_shape_names_the_key_and_line():
    msg = error_of(tiny(replace={8: "B = [[1.0], [2.0]]"}))
    assert msg.startswith("case.toml:8: plant.B: expected shape (1, any), got (2, 1)")
    msg = error_of(tiny(replace={31: "r = [[0.0, 0.0], [1.0, 0.0], [1.0, 0.0]]"}))
    assert msg.startswith("case.toml:31: command.r: expected shape (3, 1)")
    msg = error_of(tiny(replace={19: "Bm = [[2.0, 0.0]]"}))  # q = 2 now: r has 1 column
    assert msg.startswith("case.toml:31: command.r: expected shape (3, 2)")


def test_plant_and_controller_of_different_sizes():
    msg = error_of(tiny(replace={7: "A = [[-1.0, 0.0], [0.0, -1.0]]", 8: "B = [[1.0], [1.0]]"}))
    assert msg.startswith("case.toml:6: plant: has n=2 states")


def test_knots_not_starting_at_zero():
    msg = error_of(tiny(replace={30: "t = [0.5, 0.75, 1.0]"}))
    assert msg.startswith("case.toml:30: command.t: must start at 0")


def test_other_knot_errors():
    assert error_of(tiny(replace={30: "t = [0.0, 0.5, 0.9]"})).startswith(
        "case.toml:30: command.t: must end at case.t_end = 1"
    )
    assert error_of(tiny(replace={30: "t = [0.0, 0.5, 0.5]"})).startswith(
        "case.toml:30: command.t: must be strictly increasing"
    )
    assert error_of(tiny(insert={31: "idle = [0.1]"})).startswith(
        'case.toml:32: command.idle: only allowed with mission = "turbofan"'
    )
    assert error_of(tiny(delete=[31])).startswith(
        "case.toml:29: command: missing required key command.r"
    )


def test_mission_errors():
    base = tiny(replace={30: 'mission = "turbofan"', 31: "idle = [-0.3]"})
    assert loads_case(base).r.shape == (101, 1)
    # Without idle, the mission flies the plant's own: its steady state with
    # the first output at -0.30 (one command here, as the plant has one output).
    own = loads_case(tiny(replace={30: 'mission = "turbofan"', 31: ""}))
    assert own.r.shape == (101, 1) and own.r.min() == pytest.approx(-0.30, abs=1e-15)
    msg = error_of(tiny(replace={30: 'mission = "rocket"', 31: ""}))
    assert msg.startswith("case.toml:30: command.mission: must be one of 'turbofan'")
    msg = error_of(
        base.replace("idle = [-0.3]", "idle = [-0.3]\nbreakpoints = [0.5, 0.2, 0.3, 0.4]")
    )
    assert msg.startswith("case.toml:32: command.breakpoints: must increase")
    msg = error_of(base.replace("idle = [-0.3]", "idle = [-0.3]\nt = [0.0, 1.0]"))
    assert msg.startswith("case.toml:32: command.t: not allowed with mission")


def test_case_table_errors():
    assert error_of(tiny(replace={3: "dt = -0.01"})).startswith("case.toml:3: case.dt: must be > 0")
    assert error_of(tiny(replace={4: "t_end = 1.005"})).startswith(
        "case.toml:4: case.t_end: must be a whole number of steps"
    )
    assert error_of(tiny(insert={4: 'hold = "cubic"'})).startswith(
        "case.toml:5: case.hold: must be 'linear' or 'zero'"
    )
    assert error_of(tiny(insert={4: "x0 = [0.0, 1.0]"})).startswith(
        "case.toml:5: case.x0: expected 1 values, got 2"
    )


def test_bad_values_from_the_constructors():
    assert error_of(tiny(replace={10: 'eps = "slow"'})).startswith(
        "case.toml:10: plant.eps: must be a real number"
    )
    assert error_of(tiny(replace={9: "M = 20.0"})).startswith(
        "case.toml:9: plant.M: must be Hurwitz"
    )
    assert error_of(tiny(replace={14: "A = [[0.0]]"})).startswith(
        "case.toml:14: controller.A: must be invertible"
    )
    assert error_of(tiny(replace={26: "gamma = -0.1"})).startswith(
        "case.toml:26: controller.gamma: must be >= 0"
    )
    assert error_of(tiny(replace={7: "A = [[-1.0, 2.0], [3.0]]"})).startswith(
        "case.toml:7: plant.A: cannot be read as a numeric array"
    )
    assert error_of(tiny(replace={7: "A = [[true]]"})).startswith(
        "case.toml:7: plant.A: must be numeric, got a boolean"
    )
    assert error_of(tiny(replace={31: "r = [[0.0], [true], [1.0]]"})).startswith(
        "case.toml:31: command.r: must be numeric, got a boolean"
    )
    assert error_of(tiny(replace={13: 'kind = "pid"'})).startswith(
        "case.toml:13: controller.kind: must be one of 'bomac', 'ocm', 'mrac', 'fixed', "
        "'statespace'"
    )
    assert error_of(tiny(replace={13: "kind = ['bomac']"})).startswith(
        "case.toml:13: controller.kind: must be one of"
    )


def test_output_errors():
    assert error_of(tiny(insert={31: "[output]\nnames = ['a', 'b']"})).startswith(
        "case.toml:33: output.names: expected 1 names, got 2"
    )
    assert error_of(tiny(insert={31: "[output]\ndesign_values = [0.0]"})).startswith(
        "case.toml:33: output.design_values: must all be > 0"
    )


def test_dotted_and_inline_keys_get_their_lines():
    # [plant] written as top-level dotted keys (they must come before the first table).
    dotted = [
        "plant.A = [[-1.0]]",
        "plant.B = [[1.0]]",
        "plant.M = -20.0",
        "plant.eps = -0.1",
    ]  # line 4
    text = "\n".join(dotted + TINY_LINES[:5] + TINY_LINES[11:]) + "\n"
    assert error_of(text).startswith("case.toml:4: plant.eps: must be a finite number > 0")
    # [controller] as an inline table on line 2 (top level, before the first table).
    inline = (
        'controller = { kind = "fixed", A = [[-1.0]], B = [[1.0]], Am = [[2.0]], Bm = [[2.0]] }'
    )
    text = "\n".join(["# inline"] + [inline] + TINY_LINES[:11] + TINY_LINES[27:]) + "\n"
    assert error_of(text).startswith("case.toml:2: controller.Am: must be Hurwitz")


def test_unreadable_file(tmp_path):
    with pytest.raises(bomac.InvalidInputError, match="cannot read case file"):
        load_case(tmp_path / "missing.toml")


def test_errors_carry_source_line_and_key():
    with pytest.raises(bomac.InvalidInputError) as info:
        loads_case(tiny(replace={22: "Gamma_x = [[-1.0]]"}), source="case.toml")
    err = info.value
    assert (err.source, err.line, err.key) == ("case.toml", 22, "controller.Gamma_x")
    with pytest.raises(bomac.InvalidInputError) as info:
        loads_case(tiny(replace={9: "M = = 1"}), source="case.toml")
    assert (info.value.line, info.value.key) == (9, None)


def test_extension_keywords_of_the_constructors_are_keys():
    text = tiny(insert={10: "u_min = [-inf]\nu_max = [0.5]", 27: "theta_max = 10.0"})
    case = loads_case(text)
    assert case.plant.u_max.tolist() == [0.5] and case.plant.u_min.tolist() == [-np.inf]
    assert case.controller.theta_max == 10.0
    want = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-20.0, eps=0.1, u_min=[-np.inf], u_max=[0.5])
    ctrl = case.controller.replace()
    np.testing.assert_array_equal(
        case.simulate().x, bomac.simulate(want, ctrl, case.r, dt=case.dt).x
    )
    msg = error_of(tiny(insert={27: "theta_max = -1.0"}))
    assert msg.startswith("case.toml:28: controller.theta_max: must be > 0")
    assert "theta_max" in error_of(tiny(insert={27: "bogus = 1"}))  # listed as allowed


def test_the_module_docstring_example_is_the_paper_case(example):
    doc = bomac.casefile.__doc__
    block = doc[doc.index("of the repository)::") + len("of the repository)::") :]
    block = block[: block.index("\n\n``tomllib``")]
    text = "\n".join(line[4:] for line in block.splitlines())
    case = loads_case(text)
    np.testing.assert_array_equal(case.simulate().x, example.simulate().x)
