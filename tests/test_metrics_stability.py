"""bomac.metrics.stability at its thresholds and window edges.

Times are binary fractions (dt = 1/128 s) and errors exactly representable
percentages where a case sits on a boundary, so each verdict is exact.
"""

import numpy as np
import pytest

import bomac.metrics as metrics

DT = 1.0 / 128.0


def grid(t_end):
    return np.arange(int(round(t_end * 128)) + 1) * DT


def verdict(t, dev, r=None, **kw):
    """stability of y = r + dev (r = 0 by default)."""
    r = np.zeros_like(dev) if r is None else r
    return metrics.stability(t, r + dev, r, **kw)


def step_error(t, t_step, before, after):
    return np.where(t >= t_step, after, before)


# ---------------------------------------------------------------- envelope
def test_an_error_of_exactly_the_envelope_is_inside_it_and_the_reason_names_the_channel():
    t = grid(2.0)
    dev = np.column_stack([np.full(t.shape, 0.25), step_error(t, 1.0, 0.0, 0.3)])
    assert verdict(t, dev, envelope_pct=25.0) == (
        False,
        1.0,
        "y2 left the ±25 % envelope: 30 % at t = 1 s",
    )


# ---------------------------------------------------------------- which hold
def test_growth_is_tested_on_a_last_hold_of_exactly_two_windows():
    t = grid(1.0)
    v = verdict(t, step_error(t, 0.5, 0.01, 0.02), window=0.5)
    assert (v.stable, v.t_unstable) == (False, 0.5)
    # two windows less the 1e-9 s allowed for rounding of t still count
    t = np.linspace(0.0, 2.0 - 1e-9, 257)
    assert not verdict(t, step_error(t, 1.5, 0.01, 0.02)).stable


def test_a_last_hold_shorter_than_two_windows_is_not_tested_for_growth():
    t = grid(6.5)
    r = np.interp(t, [0.0, 5.0, 6.5], [0.0, 0.5, 0.5])  # hold 5 .. 6.5 s
    assert verdict(t, step_error(t, 5.5, 0.01, 0.03), r).stable


def test_growth_is_judged_on_the_last_hold_not_on_a_ramp_after_it():
    t = grid(10.0)
    r = np.interp(t, [0.0, 7.0, 10.0], [0.0, 0.0, 0.1])  # hold 0 .. 7 s, then a ramp
    dev = 0.01 + 0.03 * np.maximum(t - 8.0, 0.0)  # grows to 7 % on the ramp
    assert verdict(t, dev, r).stable


def test_a_command_without_a_hold_has_no_growth_test():
    t = grid(4.0)
    assert verdict(t, np.full(t.shape, 0.01), 0.01 * t).stable


# ---------------------------------------------------------------- window edges
@pytest.mark.parametrize(
    "where",
    [
        3.0,  # t_end − window belongs to the last window, not the one before
        4.0,  # so does the hold's last sample
    ],
)
def test_the_last_window_includes_both_its_ends(where):
    t = grid(4.0)
    dev = np.where(t == where, 0.02, 0.01)
    v = verdict(t, dev)
    assert (v.stable, v.t_unstable) == (False, 3.0)


def test_the_window_before_includes_its_start():
    t = grid(4.0)
    dev = np.where(t == 2.0, 0.02, step_error(t, 3.0, 0.01, 0.025))
    assert verdict(t, dev).stable  # 2.5 % is not 1.5 × 2 %


def test_the_window_before_is_one_window_long():
    # window 0.5 s: the one before is 3 .. 3.5 s; a 5 % error at 2.75 s is
    # outside it and cannot hide the growth from 1 % to 2 %
    t = grid(4.0)
    dev = np.where(t == 2.75, 0.05, step_error(t, 3.5, 0.01, 0.02))
    v = verdict(t, dev, window=0.5)
    assert (v.stable, v.t_unstable) == (False, 3.5)


# ---------------------------------------------------------------- thresholds
def test_a_constant_error_above_the_floor_is_not_growth():
    t = grid(4.0)
    assert verdict(t, np.full(t.shape, 0.02)).stable
    assert verdict(t, np.full(t.shape, 0.01), growth=1.0).stable  # growth 1 is allowed


def test_growth_by_exactly_the_factor_or_to_exactly_the_floor_is_not_growth():
    t = grid(4.0)
    # 0.78125 % → 1.171875 %: exactly 1.5 times
    assert verdict(t, step_error(t, 3.0, 0.0078125, 0.01171875)).stable
    # 0.390625 % → 0.78125 %, the floor
    dev = step_error(t, 3.0, 0.00390625, 0.0078125)
    assert verdict(t, dev, floor_pct=0.78125).stable
    assert not verdict(t, dev, floor_pct=0.78).stable


def test_growth_names_the_channel_that_grows():
    t = grid(4.0)
    dev = np.column_stack([np.full(t.shape, 0.01), step_error(t, 3.0, 0.01, 0.02)])
    assert verdict(t, dev) == (
        False,
        3.0,
        "y2's error grows over the last hold: 1 % then 2 % in the last 1 s",
    )
