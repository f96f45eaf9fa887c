"""The rules the core owns and Python asks about (bomac._checks): one check,
in the core's words, wherever the value is given."""

import numpy as np
import pytest

import bomac
from bomac import _checks, _native, _sweep


def test_the_hold_modes_are_the_cores():
    assert _checks.HOLDS == _native.HOLDS == ("linear", "zero")
    assert [_checks.as_hold(h) for h in _checks.HOLDS] == ["linear", "zero"]


@pytest.mark.parametrize(
    ("value", "kind", "got"), [("cubic", "choice", '"cubic"'), (1, "type", "int")]
)
def test_a_bad_hold_is_refused_alike_by_every_entry_point(value, kind, got):
    case = bomac.presets.turbofan("slc", t_end=0.01)
    calls = [
        lambda: _checks.as_hold(value),
        lambda: bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, hold=value),
        lambda: bomac.commands.profile([(0, 0.0), (1, 1.0)], dt=0.5, hold=value),
    ]
    messages = set()
    for call in calls:
        with pytest.raises(bomac.InvalidInputError) as e:
            call()
        assert (e.value.name, e.value.kind) == ("hold", kind)
        messages.add(str(e.value))
    assert messages == {f"hold: must be 'linear' or 'zero', got {got}"}


def test_the_error_signal_is_the_cores():
    assert _native.ERROR_SIGNALS == ("command", "reference")
    with pytest.raises(
        bomac.InvalidInputError, match="^error: must be 'command' or 'reference'"
    ) as e:
        _checks.as_error_signal("Command")
    assert e.value.kind == "choice"


def test_index_defaults_come_from_the_core():
    t = np.linspace(0.0, 2.0, 201)
    r = np.where(t < 1.0, 0.0, 1e-13)[:, None]  # a change below the core's tolerance
    assert _native.HOLD_TOL == 1e-12
    default = bomac.metrics.hold_segments(t, r)
    assert default == bomac.metrics.hold_segments(t, r, tol=_native.HOLD_TOL)
    assert len(default) == 1  # one hold: 1e-13 is no move


def test_the_lane_width_is_exported(monkeypatch):
    assert _native.MAX_LANE_WIDTH == 8
    assert _sweep.SWEEP_LANES == _native.MAX_LANE_WIDTH
    monkeypatch.setenv("BOMAC_SIMD", "baseline")
    assert _native.lane_width() == 4
    monkeypatch.delenv("BOMAC_SIMD")
    assert _native.lane_width() == (8 if _native.simd_kernel() == "avx512" else 4)
    monkeypatch.setenv("BOMAC_SIMD", "sse9")
    with pytest.raises(bomac.InvalidInputError, match="^BOMAC_SIMD: must be 'auto'"):
        _native.lane_width()


def test_the_sweep_kernel_build_is_the_one_a_sweep_would_pick(monkeypatch):
    monkeypatch.setenv("BOMAC_SIMD", "baseline")
    assert _native.simd_kernel() == "baseline"
    monkeypatch.delenv("BOMAC_SIMD")
    assert _native.simd_kernel() in ("baseline", "avx2", "avx512")  # this CPU's best
    monkeypatch.setenv("BOMAC_SIMD", "sse9")
    with pytest.raises(bomac.InvalidInputError, match="^BOMAC_SIMD: must be 'auto'") as e:
        _native.simd_kernel()
    assert e.value.kind == "choice"
    from bomac.cli.bench import machine

    monkeypatch.setenv("BOMAC_SIMD", "baseline")
    assert machine().endswith("sweep kernel baseline")
