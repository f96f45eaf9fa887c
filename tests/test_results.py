"""Results you can keep: pandas, python-control in and out, .npz round trips."""

import numpy as np
import pytest

import bomac


@pytest.fixture(scope="module")
def run():
    case = bomac.presets.turbofan("slc", t_end=0.5)
    return case, case.simulate(record_every=10)


def test_save_and_load_round_trip_bit_for_bit(run, tmp_path):
    _, res = run
    res.meta["note"] = "kept"
    path = res.save(tmp_path / "run")
    assert path.name == "run.npz" and not list(tmp_path.glob(".*tmp"))
    back = bomac.load_result(path)
    for name in bomac.results.ARRAY_FIELDS:
        a, b = getattr(res, name), getattr(back, name)
        assert a.dtype == b.dtype and np.array_equal(a, b), name
    assert back.outputs == res.outputs and back.inputs == res.inputs
    assert (back.dt, back.hold, back.controller) == (res.dt, res.hold, res.controller)
    assert back.meta == {"note": "kept"}


def test_load_refuses_what_it_did_not_write(tmp_path):
    np.savez(tmp_path / "other.npz", x=np.zeros(3))
    with pytest.raises(bomac.InvalidInputError, match=r"^path: cannot read"):
        bomac.load_result(tmp_path / "other.npz")
    with pytest.raises(bomac.InvalidInputError, match=r"^path: "):
        bomac.load_result(tmp_path / "missing.npz")


def _rewrite(src, dst, **changes):
    """A copy of the saved file ``src`` with arrays or header entries changed."""
    import json

    with np.load(src, allow_pickle=False) as data:
        arrays = {k: data[k] for k in data.files}
    header = json.loads(str(arrays.pop("header")))
    for key, value in changes.items():
        if key in header:
            header[key] = value
        elif value is None:
            arrays.pop(key)
        else:
            arrays[key] = value
    np.savez(dst, header=np.array(json.dumps(header)), **arrays)
    return dst


@pytest.mark.parametrize(
    "change, message",
    [
        (dict(x=np.zeros((3, 7))), "x has shape (3, 7)"),
        (dict(dK_x=np.zeros((51, 2, 3))), "dK_x has shape (51, 2, 3), expected (51, 2, 2)"),
        (dict(dt="fast"), "dt must be a number > 0, got 'fast'"),
        (dict(dt=float("nan")), "dt must be a number > 0"),
        (dict(t=np.zeros(0)), "t must be a non-empty float vector"),
        (dict(hold="cubic"), "hold must be 'linear' or 'zero'"),
        (dict(u=np.array(["a"] * 51)), "u must be 2-D"),
        (dict(Lambda_hat=None), "lacks the array(s) ['Lambda_hat']"),
    ],
)
def test_load_checks_the_schema_and_names_what_is_wrong(run, tmp_path, change, message):
    _, res = run
    src = res.save(tmp_path / "good")
    assert len(bomac.load_result(src)) == len(res) == 51  # the file itself loads
    bad = _rewrite(src, tmp_path / "bad.npz", **change)
    with pytest.raises(bomac.InvalidInputError) as err:
        bomac.load_result(bad)
    assert err.value.name == "path" and message in str(err.value), str(err.value)


def test_damaged_files_are_one_named_error(run, tmp_path):
    _, res = run
    good = res.save(tmp_path / "good").read_bytes()
    cases = {
        "random.npz": np.random.default_rng(0).bytes(4096),
        "truncated.npz": good[: len(good) // 2],
        "empty.npz": b"",
    }
    for name, data in cases.items():
        (tmp_path / name).write_bytes(data)
        with pytest.raises(bomac.InvalidInputError) as err:
            bomac.load_result(tmp_path / name)
        assert err.value.name == "path" and name in str(err.value)
        assert "allow_pickle" not in str(err.value)


def test_an_archive_declaring_more_than_it_holds_is_refused_before_expanding(tmp_path):
    # 20 MB of zeros deflate to a few kB: save() never compresses, so the
    # declared size gives the bomb away before anything is read.
    np.savez_compressed(tmp_path / "bomb.npz", x=np.zeros(2_500_000))
    assert (tmp_path / "bomb.npz").stat().st_size < 100_000
    with pytest.raises(bomac.InvalidInputError, match="declare"):
        bomac.load_result(tmp_path / "bomb.npz")


def test_a_result_saved_before_limit_protection_loads_with_its_defaults(run, tmp_path):
    # Files without v_applied and limiter: the command was applied as given.
    _, res = run
    old = _rewrite(res.save(tmp_path / "new"), tmp_path / "old.npz", v_applied=None, limiter=None)
    back = bomac.load_result(old)
    np.testing.assert_array_equal(back.v_applied, res.v)
    assert back.limiter.shape == res.u.shape and (back.limiter == -1).all()


@pytest.mark.requires("pandas")
def test_to_pandas_has_one_named_column_per_signal(run):
    _, res = run
    df = res.to_pandas(units="normalised")
    assert df.index.name == "t (s)" and len(df) == len(res)
    for col in ("N_f", "r_N_f", "N_f_m", "N_c", "x1", "x2", "W_f", "v_W_f", "A_8"):
        assert f"{col} (normalised)" in df.columns, col
    np.testing.assert_array_equal(df["N_c (normalised)"].to_numpy(), res.y[:, 1])
    np.testing.assert_array_equal(df["v_A_8 (normalised)"].to_numpy(), res.v[:, 1])
    # Physical (the default): the same columns named with their units, design·(1 + y)
    # on the linear turbofan, whose trim is the design point.
    phys = res.to_pandas()
    assert list(phys.columns) == [
        c.replace("(normalised)", f"({u})")
        for c, u in zip(df.columns, ["rpm"] * 6 + ["normalised"] * 2 + ["kg/s"] * 2 + ["m²"] * 2)
    ]
    np.testing.assert_allclose(phys["r_N_c (rpm)"], 12832.0 * (1 + res.r[:, 1]), rtol=1e-15)
    np.testing.assert_allclose(phys["W_f (kg/s)"], 1.144 * (1 + res.u[:, 0]), rtol=0, atol=1e-15)


def test_reprs_are_short_and_say_the_shapes(run):
    case, res = run
    for obj in (res, case.plant, case, case.controller):
        text = repr(obj)
        assert len(text) < 300 and "\n" not in text, text
    assert "51 samples" in repr(res) and "N_f" in repr(res)


@pytest.mark.requires("control")
def test_from_statespace_and_to_timeresponse_round_trip():
    import control

    A = np.array([[-2.0, 1.0, 0.0], [0.5, -3.0, 1.0], [0.0, 0.4, -1.5]])
    B = np.array([[1.0, 0.0], [0.2, 0.5], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    sys = control.ss(A, B, C, 0, outputs=["level", "temp"], inputs=["valve", "heater"])
    plant = bomac.Plant.from_statespace(sys, M=-20.0, eps=0.1)
    assert np.array_equal(plant.A, A) and np.array_equal(plant.C, C)
    assert plant.output_names == ("level", "temp") and plant.inputs.names == ("valve", "heater")
    Am, Bm = bomac.reference_model(A, B, C, poles=[-3.0, -4.0, -5.0])
    ctrl = bomac.Fixed(A=A, B=B, Am=Am, Bm=Bm)
    t, r = bomac.commands.step(dt=1e-3, t_end=1.0, t_step=0.1, amplitude=[0.1, 0.0])
    res = bomac.simulate(plant, ctrl, r, dt=1e-3)
    tr = res.to_timeresponse()
    assert isinstance(tr, control.TimeResponseData)
    np.testing.assert_array_equal(tr.time, res.t)
    np.testing.assert_array_equal(tr.outputs, res.y.T)
    np.testing.assert_array_equal(tr.states, res.x.T)
    np.testing.assert_array_equal(tr.inputs, res.u.T)
    assert list(tr.output_labels) == ["level", "temp"]
    assert list(tr.input_labels) == ["valve", "heater"]


@pytest.mark.requires("control")
def test_from_statespace_refuses_feedthrough_and_discrete_time():
    import control

    with pytest.raises(bomac.InvalidInputError, match=r"^sys: D must be 0"):
        bomac.Plant.from_statespace(control.ss(-1.0, 1.0, 1.0, 0.5), M=-1.0, eps=0.1)
    with pytest.raises(bomac.InvalidInputError, match=r"^sys: must be continuous-time"):
        bomac.Plant.from_statespace(control.ss(0.5, 1.0, 1.0, 0.0, dt=0.1), M=-1.0, eps=0.1)
    with pytest.raises(bomac.InvalidInputError, match=r"^sys: must be a control.StateSpace"):
        bomac.Plant.from_statespace("plant", M=-1.0, eps=0.1)


def test_without_python_control_the_error_names_the_extra(monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_control(name, *args, **kwargs):
        if name == "control" or name.startswith("control."):
            raise ImportError("no control here")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_control)
    with pytest.raises(bomac.MissingDependencyError, match=r"bomac\[control\]"):
        bomac.Plant.from_statespace(object(), M=-1.0, eps=0.1)


def test_monte_carlo_summary_gives_percentiles():
    case = bomac.presets.turbofan("slc", t_end=0.5)
    mc = bomac.monte_carlo(case, n=6, seed=3, progress=False)
    s = mc.summary(percentiles=(0, 50, 100))
    mae = mc.metrics["MAE"][:, 0]
    assert s["MAE"]["N_f"]["p0"] == mae.min() and s["MAE"]["N_f"]["p100"] == mae.max()
    assert s["MAE"]["N_f"]["p50"] == pytest.approx(np.median(mae), rel=1e-12)
    assert s["cases"] == 6


def test_a_failed_save_names_the_target_not_its_temporary_file(tmp_path):
    res = bomac.presets.turbofan("slc", t_end=0.01).simulate()
    target = tmp_path / "missing-dir" / "run.npz"
    with pytest.raises(FileNotFoundError) as info:
        res.save(target)
    assert info.value.filename == str(target) and f"cannot save {target}" in str(info.value)
    assert ".tmp" not in str(info.value)


def test_a_device_or_directory_is_not_read_as_a_result(tmp_path):
    # Found by an adversarial pass: load_result("/dev/zero") read until memory ran out.
    for path in ("/dev/zero", tmp_path):
        with pytest.raises(bomac.InvalidInputError, match="is not a regular file"):
            bomac.load_result(path)
