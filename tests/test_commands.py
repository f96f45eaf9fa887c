"""bomac.commands: breakpoint profiles, steps and ramps on the sample grid."""

import numpy as np
import pytest

import bomac
from bomac import commands


def test_profile_without_jumps_is_numpys_interp_bit_for_bit():
    pts = [(0.0, 0.0), (0.7, 0.0), (1.9, 1.0), (2.5, 1.0), (3.1, -0.4)]
    t, r = commands.profile(pts, dt=1e-3, t_end=4.0)
    want = np.interp(t, [p[0] for p in pts], [p[1] for p in pts])
    assert np.array_equal(r[:, 0], want)


def test_a_repeated_time_is_a_jump_in_both_modes():
    for hold in ("linear", "step"):
        t, r = commands.profile(
            [(0, [0.0, 1.0]), (0.5, [0.0, 1.0]), (0.5, [2.0, -1.0])], dt=0.1, t_end=1.0, hold=hold
        )
        assert np.all(r[t < 0.5 - 1e-9] == [0.0, 1.0])
        assert np.all(r[t >= 0.5 - 1e-9] == [2.0, -1.0])


@pytest.mark.parametrize("hold", ["zero", "step"])  # simulate's name, and its former one here
def test_zero_hold_keeps_the_earlier_value(hold):
    t, r = commands.profile([(0, 0.0), (1, 1.0), (2, 3.0)], dt=0.5, t_end=3.0, hold=hold)
    assert r[:, 0].tolist() == [0.0, 0.0, 1.0, 1.0, 3.0, 3.0, 3.0]


def test_an_unknown_hold_is_refused_in_simulates_words():
    with pytest.raises(bomac.InvalidInputError, match=r"^hold: must be 'linear' or 'zero'"):
        commands.profile([(0, 0.0), (1, 1.0)], dt=0.5, hold="cubic")


def test_step_and_ramp_closed_form():
    t, r = commands.step(dt=0.01, t_end=1.0, t_step=0.3, amplitude=[0.2, -0.1], initial=0.05)
    assert r.shape == (101, 2)
    np.testing.assert_array_equal(r[t < 0.3 - 1e-9], np.full((30, 2), 0.05))
    np.testing.assert_allclose(r[t >= 0.3 - 1e-9], np.tile([0.25, -0.05], (71, 1)))
    t, r = commands.ramp(dt=0.01, t_end=1.0, t_start=0.2, t_stop=0.6, target=1.0)
    inside = (t > 0.2) & (t < 0.6)
    np.testing.assert_allclose(r[inside, 0], (t[inside] - 0.2) / 0.4, rtol=1e-12)
    assert r[-1, 0] == 1.0 and r[0, 0] == 0.0


@pytest.mark.parametrize(
    "call, match",
    [
        (lambda: commands.profile([], 0.1), r"^points: needs at least one"),
        (lambda: commands.profile([(0.5, 0.0), (1, 1.0)], 0.1), r"^points: the first breakpoint"),
        (lambda: commands.profile([(0, 0.0), (1, 1.0), (0.5, 0.0)], 0.1), r"^points: .*decrease"),
        (lambda: commands.profile([(0, [0.0]), (1, [1.0, 2.0])], 0.1), r"^points: every r"),
        (lambda: commands.profile([(0, 0.0), (2, 1.0)], 0.1, t_end=1.0), r"^t_end: must not end"),
        (lambda: commands.profile([(0, 0.0), (1, 1.0)], 0.3), r"^t_end: must be a whole number"),
        (lambda: commands.profile([(0, 0.0), (1, 1.0)], -0.1), r"^dt: "),
        (lambda: commands.profile([(0, 0.0), (1, 1.0)], 0.1, hold="cubic"), r"^hold: "),
        (
            lambda: commands.step(0.1, 1.0, 0.5, [1.0, 2.0], initial=[0.0, 0.0, 0.0]),
            r"^amplitude: ",
        ),
        (lambda: commands.ramp(0.1, 1.0, 0.6, 0.4, 1.0), r"^t_stop: must be after"),
    ],
)
def test_bad_input_names_the_argument(call, match):
    with pytest.raises(bomac.InvalidInputError, match=match):
        call()
