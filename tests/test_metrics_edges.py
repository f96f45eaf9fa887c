"""bomac.metrics at its edges: the ends of holds and windows, thresholds met
exactly, the smallest inputs, and input dtypes.

Signals are built on grids of binary fractions (dt = 1/128 s) and errors of
exactly representable sizes where a test sits on a boundary, so that each
expected answer is exact rather than a matter of rounding.
"""

import types

import numpy as np
import pytest

import bomac.metrics as metrics

DT = 1.0 / 128.0


def grid(t_end, t0=0.0):
    """t0, t0 + 1/128, ..., t_end (all exact in binary)."""
    return t0 + np.arange(int(round((t_end - t0) * 128)) + 1) * DT


# ---------------------------------------------------------------- holds
def test_a_change_of_exactly_tol_is_no_change_and_tol_zero_means_exact_equality():
    t = np.arange(4.0)
    assert metrics.hold_segments(t, [0.0, 0.5, 1.0, 3.0], tol=0.5) == [(0, 2)]
    assert metrics.hold_segments(t, [0.0, 0.0, 1.0, 1.0], tol=0.0) == [(0, 1), (2, 3)]


def test_a_hold_starting_at_sample_1_has_the_direction_of_the_first_change():
    ends = metrics.ramp_ends(np.arange(4.0), [0.0, 1.0, 1.0, 1.0])
    assert [(i, d.tolist()) for i, d in ends] == [(1, [1])]


def test_direction_is_the_last_real_change_of_each_channel_with_tol_zero():
    # channel 0 moves first and then stands still while channel 1 moves
    r = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [1.0, 1.0]])
    ends = metrics.ramp_ends(np.arange(4.0), r, tol=0.0)
    assert [(i, d.tolist()) for i, d in ends] == [(2, [1, 1])]


# ---------------------------------------------------------------- indices
def test_two_samples_are_enough():
    d = metrics.tracking_indices([0.0, 1.0], [0.01, 0.01], [0.0, 0.0], [100.0])["y1"]
    # |e| = 1 at both samples: IAE = 2 samples × 1 × dt, ITAE = ∫₀¹ t dt
    assert d == {
        "MAE": 1.0,
        "RMSE": 1.0,
        "IAE": 2.0,
        "ITAE": 0.5,
        "max_dynamic_error_pct": 1.0,
        "overshoot_pct": 0.0,
        "steady_state_error_pct": 1.0,
        "final_steady_state_error_pct": 1.0,
    }


def test_overshoot_and_steady_state_stop_at_the_last_sample_of_the_hold():
    # holds (1, 3) arrived at moving up and (4, 7) moving down
    t = np.arange(8.0)
    r = np.array([0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0])
    dev = np.zeros(8)
    dev[3] = 0.02  # last sample of the first hold: counts for it
    dev[4] = 0.05  # first sample of the next hold, against its travel
    d = metrics.tracking_indices(t, r + dev, r, [1.0])["y1"]
    assert d["overshoot_pct"] == pytest.approx(2.0, rel=1e-12)
    assert d["steady_state_error_pct"] == pytest.approx(2.0, rel=1e-12)
    holds = metrics.hold_steady_state_errors(t, r + dev, r)
    np.testing.assert_allclose([p[0] for _, _, p in holds], [2.0, 0.0], atol=1e-12)


def test_a_window_shorter_than_a_step_keeps_only_the_last_sample():
    t = np.arange(6.0)
    dev = np.array([0.0, 0.0, 0.0, 0.0, 0.03, 0.01])
    ((_, _, pct),) = metrics.hold_steady_state_errors(t, dev, np.zeros(6), steady_window=0.5)
    assert pct[0] == pytest.approx(1.0, rel=1e-12)


@pytest.mark.parametrize(
    "t_end, early, counts",
    [
        # the slack is 1e-9·max(1, |t|) s: 1e-9 s near t = 1, 1e-6 s near t = 1000
        (1.0, 0.5e-9, True),
        (1.0, 1.5e-9, False),
        (1000.0, 0.5e-6, True),
        (1000.0, 1.5e-6, False),
    ],
)
def test_a_sample_just_before_the_window_counts_only_within_the_rounding_slack(
    t_end, early, counts
):
    start = t_end - 0.5  # window 0.5 s
    t = np.array([t_end - 2.0, start - early, start + 0.25, t_end])
    dev = np.array([0.01, 0.02, 0.01, 0.01])
    ((_, _, pct),) = metrics.hold_steady_state_errors(t, dev, np.zeros(4), steady_window=0.5)
    assert pct[0] == pytest.approx(2.0 if counts else 1.0, rel=1e-12)


def test_the_default_window_is_one_second():
    t = np.arange(11) * 0.5  # 0 .. 5 s, one hold
    dev = np.full(11, 0.01)
    dev[7] = 0.03  # t = 3.5: inside the last 2 s, not the last 1 s
    ((_, _, pct),) = metrics.hold_steady_state_errors(t, dev, np.zeros(11))
    assert pct[0] == pytest.approx(1.0, rel=1e-12)


def test_inputs_of_other_dtypes_give_the_float64_answer_of_their_values():
    rng = np.random.default_rng(3)
    # from 0.1 s: t_N − t_0 is not exact in single precision (Sterbenz does not apply)
    t = (np.arange(2001) * 1e-3 + 0.1).astype(np.float32)
    r = np.repeat(np.array([[0.0, 0.1], [0.2, -0.1]]), [1000, 1001], axis=0).astype(np.float32)
    y = (r + 0.01 * rng.standard_normal(r.shape)).astype(np.float32)
    as64 = [np.asarray(a, dtype=np.float64) for a in (t, y, r)]
    dv = np.array([10065.3, 12832.7])
    want = metrics.tracking_indices(*as64, dv)
    # float32 samples: computed on their float64 values, not in single precision
    assert metrics.tracking_indices(t, y, r, dv) == want
    # an extended-precision design value is rounded to float64 first
    assert metrics.tracking_indices(*as64, dv.astype(np.longdouble)) == want


def test_result_indices_passes_its_signals_and_options_on():
    t = np.arange(17) * 0.25  # 0 .. 4 s
    r = np.interp(t, [0.0, 1.0, 2.0, 4.0], [0.0, 0.0, 0.5, 0.5])[:, None]
    dev = np.full((17, 1), 0.01)
    dev[10] = 0.03  # t = 2.5, in the last hold but not its last second
    res = types.SimpleNamespace(
        t=t, y=r + dev, r=r, outputs=types.SimpleNamespace(scale=[50.0], names=("N",))
    )
    default = metrics.result_indices(res)
    assert default == metrics.tracking_indices(t, r + dev, r, [50.0], ["N"], 1.0, 1e-12)
    assert default["N"]["final_steady_state_error_pct"] == pytest.approx(1.0, rel=1e-12)
    assert default["N"]["overshoot_pct"] == pytest.approx(3.0, rel=1e-12)
    other = metrics.result_indices(res, steady_window=2.0, tol=1.0)
    assert other == metrics.tracking_indices(t, r + dev, r, [50.0], ["N"], 2.0, 1.0)
    assert other != default


# ---------------------------------------------------------------- at_rate
def test_at_rate_at_the_sample_rate_itself_returns_every_sample():
    t = np.arange(11) * 1e-3
    ts, ys = metrics.at_rate(t, 1000.0, np.arange(11.0))
    np.testing.assert_array_equal(ts, t)
    np.testing.assert_array_equal(ys, np.arange(11.0))


def test_at_rate_tolerates_a_millionth_of_a_step_and_no_more():
    t = np.arange(1001) * 1e-3
    (ts,) = metrics.at_rate(t, 100.0 * (1 + 5e-7))
    assert ts.shape == (101,)
    with pytest.raises(ValueError, match="^rate_hz: "):
        metrics.at_rate(t, 100.0 * (1 + 2e-6))
