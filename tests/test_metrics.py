"""Tests of bomac.metrics: on synthetic signals with answers worked out by hand,
at its edges (the ends of holds and windows, thresholds met exactly, the
smallest inputs, input dtypes), and every refusal (the error class, the
argument it names, ``err.name``, and what its message says, so a wrong name or
a lost message is a test failure rather than a silent change).
"""

import math
import types

import numpy as np
import pytest

import bomac
import bomac.metrics as metrics
from builders import TANK_A, TANK_B, tank_plant, tank_reference_model

hold_segments = metrics.hold_segments
ramp_ends = metrics.ramp_ends
tracking_indices = metrics.tracking_indices

NF, NC = 10065.0, 12832.0  # design values, rpm (section IV of the paper)


def mission(dt=1e-3, idle=(-0.30, -0.15)):
    """section IV of the paper mission: hold 0-5, ramp 5-10, hold to 20, ramp 20-25, hold to 35."""
    n = int(round(35.0 / dt))
    t = np.arange(n + 1) / round(1.0 / dt)
    bp = [0.0, 5.0, 10.0, 20.0, 25.0, 35.0]
    r = np.column_stack([np.interp(t, bp, [0.0, 0.0, v, v, 0.0, 0.0]) for v in idle])
    return t, r


# ---------------------------------------------------------------- basics
def test_index_names():
    assert metrics.INDEX_NAMES == (
        "MAE",
        "RMSE",
        "IAE",
        "ITAE",
        "max_dynamic_error_pct",
        "overshoot_pct",
        "steady_state_error_pct",
        "final_steady_state_error_pct",
    )


def test_constant_error():
    T, N = 4.0, 400
    t = np.linspace(0.0, T, N + 1)
    r = np.column_stack([np.full(N + 1, -0.1), np.full(N + 1, 0.2)])
    c = np.array([0.003, -0.0005])
    x = r + c
    ind = tracking_indices(t, x, r, [NF, NC], output_names=["N_f", "N_c"])
    assert list(ind) == ["N_f", "N_c"]
    for i, (name, scale) in enumerate([("N_f", NF), ("N_c", NC)]):
        d = ind[name]
        assert tuple(d) == metrics.INDEX_NAMES
        e = abs(c[i]) * scale
        assert d["MAE"] == pytest.approx(e, rel=1e-12)
        assert d["RMSE"] == pytest.approx(e, rel=1e-12)
        # rectangle sum over all N+1 samples: (N+1)·|e|·T/N
        assert d["IAE"] == pytest.approx(e * (N + 1) * T / N, rel=1e-12)
        # trapezoid is exact for the linear integrand t*|c|*scale
        assert d["ITAE"] == pytest.approx(e * T**2 / 2, rel=1e-12)
        assert d["max_dynamic_error_pct"] == pytest.approx(100 * abs(c[i]), rel=1e-12)
        # r never moves: no overshoot
        assert d["overshoot_pct"] == 0.0
        # one hold (the whole run); error constant in its last second
        assert d["steady_state_error_pct"] == pytest.approx(100 * abs(c[i]), rel=1e-12)
        assert d["final_steady_state_error_pct"] == d["steady_state_error_pct"]
        assert all(isinstance(v, float) for v in d.values())


def test_default_output_names_and_1d_signals():
    t = np.linspace(0.0, 1.0, 11)
    ind = tracking_indices(t, np.full(11, 0.01), np.zeros(11), 50.0)
    assert list(ind) == ["y1"]
    assert ind["y1"]["MAE"] == pytest.approx(0.5)
    ind2 = tracking_indices(t, np.zeros((11, 3)), np.zeros((11, 3)), [1, 2, 3])
    assert list(ind2) == ["y1", "y2", "y3"]


def test_linear_error_itae_closed_form_and_trapezoid_bound():
    a, T, N = 0.002, 3.0, 300
    h = T / N
    t = np.linspace(0.0, T, N + 1)
    r = np.zeros((N + 1, 1))
    x = (a * t)[:, None]
    scale = 1000.0
    d = tracking_indices(t, x, r, [scale])["y1"]
    A = a * scale  # |e| = A t
    exact = A * T**3 / 3  # ∫ t·A t dt
    # trapezoid error for f = A t²: (T h² / 12)·f'' = A T h² / 6, and it
    # over-estimates because f is convex
    bound = A * T * h**2 / 6
    assert d["ITAE"] - exact == pytest.approx(bound, rel=1e-9)
    assert abs(d["ITAE"] - exact) <= bound * (1 + 1e-9)
    assert d["ITAE"] == pytest.approx(exact, rel=1e-4)
    # discrete means on the uniform grid t_k = k h
    assert d["MAE"] == pytest.approx(A * T / 2, rel=1e-12)
    assert d["RMSE"] == pytest.approx(A * h * math.sqrt(N * (2 * N + 1) / 6), rel=1e-12)
    assert d["max_dynamic_error_pct"] == pytest.approx(100 * a * T, rel=1e-12)
    assert d["steady_state_error_pct"] == pytest.approx(100 * a * T, rel=1e-12)


def test_itae_uses_absolute_time_not_start_of_record():
    t = np.linspace(2.0, 4.0, 201)
    r = np.zeros(201)
    d = tracking_indices(t, r + 0.01, r, [100.0])["y1"]
    assert d["ITAE"] == pytest.approx(1.0 * (4.0**2 - 2.0**2) / 2, rel=1e-12)


# ---------------------------------------------------------------- overshoot
def _step_response(rf, a, w, t_step=1.0, T=6.0, dt=1e-4):
    N = int(round(T / dt))
    t = np.arange(N + 1) * dt
    k = int(round(t_step / dt))
    r = np.where(np.arange(N + 1) >= k, rf, 0.0)
    tau = np.clip(t - t[k], 0.0, None)
    x = np.where(np.arange(N + 1) >= k, rf * (1 - np.exp(-a * tau) * np.cos(w * tau)), 0.0)
    return t, x[:, None], r[:, None]


@pytest.mark.parametrize("rf", [0.05, -0.05])
def test_step_overshoot_analytic_peak(rf):
    a, w = 1.5, 6.0
    t, x, r = _step_response(rf, a, w)
    # first peak of 1 - e^{-aτ}cos(wτ): tan(wτ) = -a/w, wτ = π - atan(a/w);
    # there x - rf = rf e^{-aτp} w / sqrt(a² + w²); later peaks are smaller
    tau_p = (math.pi - math.atan(a / w)) / w
    os_expected = 100 * abs(rf) * math.exp(-a * tau_p) * w / math.hypot(a, w)
    d = tracking_indices(t, x, r, [NF])["y1"]
    # sampled with dt = 1e-4 s: the sampled max is within ~1e-8 of the peak
    assert d["overshoot_pct"] == pytest.approx(os_expected, rel=1e-6)
    assert d["overshoot_pct"] > 0.5  # a real overshoot (about 2.35 %)
    assert d["max_dynamic_error_pct"] == pytest.approx(100 * abs(rf), rel=1e-12)


def test_monotone_approach_has_no_overshoot():
    t, _, r = _step_response(0.05, 1.0, 1.0)
    tau = np.clip(t - 1.0, 0.0, None)
    x = (np.where(t >= 1.0 - 1e-12, 0.05 * (1 - np.exp(-3.0 * tau)), 0.0))[:, None]
    d = tracking_indices(t, x, r, [NF])["y1"]
    assert d["overshoot_pct"] == 0.0


def test_overshoot_only_in_direction_of_travel_and_after_a_change():
    t, r = mission()
    x = r.copy()
    k = lambda s: int(round(s * 1000))  # noqa: E731  sample at time s
    # hold 0-5 (before any change): a large bump is not an overshoot
    x[k(2.0), 0] += 0.05
    # hold 10-20 after the ramp down: N_f dips 0.2 % below idle -> overshoot
    x[k(11.0), 0] -= 0.002
    # ... and N_c rises 0.3 % above idle: against the direction of travel
    x[k(11.5), 1] += 0.003
    # hold 25-35 after the ramp up: N_c 0.1 % past the FTS command
    x[k(26.0), 1] += 0.001
    # during the ramps nothing counts as overshoot
    x[k(7.0), 1] -= 0.004
    ind = tracking_indices(t, x, r, [NF, NC], output_names=["N_f", "N_c"])
    assert ind["N_f"]["overshoot_pct"] == pytest.approx(0.2, rel=1e-9)
    assert ind["N_c"]["overshoot_pct"] == pytest.approx(0.1, rel=1e-9)
    assert ind["N_f"]["max_dynamic_error_pct"] == pytest.approx(5.0, rel=1e-9)
    assert ind["N_c"]["max_dynamic_error_pct"] == pytest.approx(0.4, rel=1e-9)
    # all bumps are more than 1 s before the end of their hold
    assert ind["N_f"]["steady_state_error_pct"] == 0.0
    assert ind["N_c"]["steady_state_error_pct"] == 0.0
    assert ind["N_f"]["MAE"] == pytest.approx((0.05 + 0.002) * NF / len(t), rel=1e-9)


def test_channel_whose_command_does_not_move_has_no_overshoot():
    t = np.linspace(0.0, 4.0, 401)
    r = np.column_stack([np.interp(t, [0, 1, 2, 4], [0, 0, 0.1, 0.1]), np.zeros(401)])
    x = r + np.array([0.0, 0.02])
    d = tracking_indices(t, x, r, [1.0, 1.0])
    assert d["y1"]["overshoot_pct"] == 0.0
    assert d["y2"]["overshoot_pct"] == 0.0
    assert d["y2"]["steady_state_error_pct"] == pytest.approx(2.0)


# ---------------------------------------------------------------- steady state
def test_steady_state_error_last_second_of_each_hold():
    t, r = mission()
    x = r.copy()
    k = lambda s: int(round(s * 1000))  # noqa: E731
    # hold 10-20: error 1 % up to 19 s (before the window), 0.004 % after
    x[k(10.0) : k(19.0), 0] += 0.01
    x[k(19.0) : k(20.0) + 1, 0] += 4e-5
    # hold 25-35: 0.002 % in the last second on N_f; N_c 0.003 % only at
    # t = 34.0 exactly (the first sample of the window)
    x[k(34.5), 0] += 2e-5
    x[k(34.0), 1] -= 3e-5
    x[k(33.999), 1] -= 1.0  # just outside the window
    ind = tracking_indices(t, x, r, [NF, NC], output_names=["N_f", "N_c"])
    assert ind["N_f"]["steady_state_error_pct"] == pytest.approx(0.004, rel=1e-9)
    assert ind["N_c"]["steady_state_error_pct"] == pytest.approx(0.003, rel=1e-9)
    # a longer window reaches back to the 1 % error
    ind2 = tracking_indices(t, x, r, [NF, NC], steady_window=1.5)
    assert ind2["y1"]["steady_state_error_pct"] == pytest.approx(1.0, rel=1e-9)


def test_iae_over_mae_is_the_sample_count_times_the_step():
    # Σ|e_k|·Δt over mean|e_k|: (N+1)·Δt, 30.01 for 3,001 samples at 100 Hz,
    # whatever the error history: the ratio of the paper's Tables 1–2.
    rng = np.random.default_rng(3)
    t = np.arange(3001) * 0.01
    for _ in range(3):
        y = rng.normal(size=3001) * rng.uniform(0.001, 0.1)
        d = tracking_indices(t, y, np.zeros(3001), [10065.0])["y1"]
        assert d["IAE"] / d["MAE"] == pytest.approx(30.01, rel=1e-12)


def test_steady_state_per_hold_and_the_final_hold():
    t, r = mission()
    x = r.copy()
    k = lambda s: int(round(s * 1000))  # noqa: E731
    x[k(4.5) : k(5.0) + 1, 0] += 2e-4  # FTS hold 0-5: 0.02 %
    x[k(19.5) : k(20.0) + 1, 0] += 6e-4  # idle hold 10-20: 0.06 %
    x[k(34.9), 0] += 1e-6  # final hold 25-35: 0.0001 %
    holds = metrics.hold_steady_state_errors(t, x, r)
    assert [(a, b) for a, b, _ in holds] == [(0.0, 5.0), (10.0, 20.0), (25.0, 35.0)]
    np.testing.assert_allclose([p[0] for _, _, p in holds], [0.02, 0.06, 1e-4], rtol=1e-9)
    assert all(p[1] == 0.0 for _, _, p in holds)
    ind = tracking_indices(t, x, r, [NF, NC])["y1"]
    assert ind["steady_state_error_pct"] == pytest.approx(0.06, rel=1e-9)
    assert ind["final_steady_state_error_pct"] == pytest.approx(1e-4, rel=1e-9)


def test_steady_state_window_keeps_its_last_sample_at_a_rounded_hold_end():
    # A hold ending at t = 1.501 on a 1 ms grid: the last 1 s window starts at
    # 0.501, which k·1e-3 rounding can put a hair above; the sample there counts.
    t = np.arange(1502) * 1e-3
    r = np.zeros(1502)
    y = r.copy()
    y[501] = 0.01
    d = tracking_indices(t, y, r, [1.0])["y1"]
    assert d["steady_state_error_pct"] == pytest.approx(1.0, rel=1e-12)


def test_at_rate_takes_every_kth_sample_and_refuses_a_fractional_step():
    t = np.arange(30001) * 1e-3
    ts, ys = metrics.at_rate(t, 100.0, np.arange(30001.0))
    assert ts.shape == (3001,) and ts[-1] == pytest.approx(30.0) and ys[1] == 10.0
    with pytest.raises(ValueError, match=r"^rate_hz: "):
        metrics.at_rate(t, 300.0)


def test_steady_state_short_hold_uses_whole_hold():
    t = np.arange(0, 301) * 0.01  # 0..3 s
    r = np.interp(t, [0.0, 0.5, 2.5, 3.0], [0.0, 0.0, 0.1, 0.1])  # holds 0-0.5, 2.5-3
    x = r.copy()
    x[10] += 0.03  # t = 0.1, inside the 0.5 s hold
    x[255] -= 0.01  # t = 2.55, inside the 0.5 s hold at the end
    x[100] += 0.5  # on the ramp, never a steady-state error
    d = tracking_indices(t, x, r, [1.0])["y1"]
    assert d["steady_state_error_pct"] == pytest.approx(3.0, rel=1e-9)
    assert d["overshoot_pct"] == 0.0  # the dip at 2.55 s is against the travel


def test_no_hold_gives_nan_steady_state_and_zero_overshoot():
    t = np.linspace(0.0, 1.0, 11)
    r = t.copy()
    d = tracking_indices(t, r + 0.01, r, [1.0])["y1"]
    assert math.isnan(d["steady_state_error_pct"])
    assert d["overshoot_pct"] == 0.0


# ---------------------------------------------------------------- holds
def test_hold_segments_on_mission():
    t, r = mission()
    assert r.shape == (35001, 2)
    np.testing.assert_array_equal(r[15000], [-0.30, -0.15])
    segs = hold_segments(t, r)
    assert segs == [(0, 5000), (10000, 20000), (25000, 35000)]
    assert all(isinstance(i, int) for s in segs for i in s)
    np.testing.assert_allclose(t[[i for s in segs for i in s]], [0, 5, 10, 20, 25, 35])


def test_ramp_ends_on_mission_direction():
    t, r = mission()
    ends = ramp_ends(t, r)
    assert [i for i, _ in ends] == [10000, 25000]
    np.testing.assert_array_equal(ends[0][1], [-1, -1])  # ramp down to idle
    np.testing.assert_array_equal(ends[1][1], [1, 1])  # ramp back up to FTS


def test_ramp_ends_mixed_directions_and_staggered_channels():
    t = np.arange(9.0)
    r = np.array(
        [
            [0, 0, 5],
            [0, 0, 5],
            [1, -1, 5],
            [2, -2, 5],
            [3, -2, 5],  # channel 1 has stopped, channel 0 still moving
            [3, -2, 5],
            [3, -2, 5],
            [3, -2, 4],  # single-sample change at the end...
            [3, -2, 4],
        ],
        dtype=float,
    )
    assert hold_segments(t, r) == [(0, 1), (4, 6), (7, 8)]
    ends = ramp_ends(t, r)
    assert [i for i, _ in ends] == [4, 7]
    np.testing.assert_array_equal(ends[0][1], [1, -1, 0])
    np.testing.assert_array_equal(ends[1][1], [0, 0, -1])


def test_single_sample_is_not_a_hold():
    t = np.arange(7.0)
    r = np.array([0.0, 1.0, 2.0, 3.0, 3.0, 3.0, 4.0])
    assert hold_segments(t, r) == [(3, 5)]
    # strictly monotone command: no hold
    assert hold_segments(t, np.arange(7.0)) == []
    assert ramp_ends(t, np.arange(7.0)) == []
    # up-down-up zigzag without a repeated sample: no hold either
    assert hold_segments(t[:4], np.array([0.0, 1.0, 0.0, 1.0])) == []


def test_hold_tolerance():
    t = np.arange(4.0)
    r = np.array([0.0, 1e-13, 0.0, 1.0])
    assert hold_segments(t, r) == [(0, 2)]
    assert hold_segments(t, r, tol=0.0) == []
    # the hold is joint over channels
    r2 = np.column_stack([np.zeros(4), [0.0, 0.0, 1.0, 1.0]])
    assert hold_segments(t, r2) == [(0, 1), (2, 3)]


# ---------------------------------------------------------------- validation
def _ok():
    t = np.linspace(0.0, 1.0, 11)
    r = np.zeros((11, 2))
    return t, r + 0.01, r, [NF, NC]


@pytest.mark.parametrize(
    "mutate, arg",
    [
        (lambda t, x, r, dv: (t[::-1].copy(), x, r, dv), "t"),
        (lambda t, x, r, dv: (np.r_[t[:5], t[4], t[6:]], x, r, dv), "t"),
        (lambda t, x, r, dv: (np.r_[t[:-1], np.nan], x, r, dv), "t"),
        (lambda t, x, r, dv: (t[:, None], x, r, dv), "t"),
        (lambda t, x, r, dv: (t[:1], x[:1], r[:1], dv), "t"),
        (lambda t, x, r, dv: (t, x, r[:-1], dv), "r"),
        (lambda t, x, r, dv: (t, x, np.where(np.eye(11, 2) > 0, np.inf, r), dv), "r"),
        (lambda t, x, r, dv: (t, x[:, :1], r, dv), "y"),
        (lambda t, x, r, dv: (t, x[:-1], r, dv), "y"),
        (lambda t, x, r, dv: (t, np.full_like(x, np.nan), r, dv), "y"),
        (lambda t, x, r, dv: (t, x, r, [NF]), "design_values"),
        (lambda t, x, r, dv: (t, x, r, [NF, -1.0]), "design_values"),
        (lambda t, x, r, dv: (t, x, r, [NF, np.nan]), "design_values"),
    ],
)
def test_tracking_indices_value_errors_name_the_argument(mutate, arg):
    t, x, r, dv = mutate(*_ok())
    with pytest.raises(bomac.InvalidInputError, match=rf"^{arg}: "):
        tracking_indices(t, x, r, dv)


@pytest.mark.parametrize(
    "kwargs, arg",
    [
        ({"steady_window": 0.0}, "steady_window"),
        ({"steady_window": -1.0}, "steady_window"),
        ({"steady_window": np.inf}, "steady_window"),
        ({"steady_window": "long"}, "steady_window"),
        ({"output_names": ["a"]}, "output_names"),
        ({"output_names": "ab"}, "output_names"),
        ({"output_names": ["a", "a"]}, "output_names"),
        ({"output_names": ["a", 2]}, "output_names"),
        ({"tol": -1e-3}, "tol"),
    ],
)
def test_tracking_indices_option_errors(kwargs, arg):
    t, x, r, dv = _ok()
    with pytest.raises(bomac.InvalidInputError, match=rf"^{arg}: "):
        tracking_indices(t, x, r, dv, **kwargs)


def test_hold_functions_validate():
    t = np.arange(5.0)
    r = np.zeros((5, 2))
    for fn in (hold_segments, ramp_ends):
        with pytest.raises(ValueError, match=r"^t: must be strictly increasing"):
            fn(np.array([0.0, 1.0, 1.0, 2.0, 3.0]), r)
        with pytest.raises(ValueError, match=r"^r: must have 5 rows"):
            fn(t, r[:4])
        with pytest.raises(ValueError, match=r"^r: must contain only finite"):
            fn(t, np.full((5, 2), np.nan))
        with pytest.raises(ValueError, match=r"^tol\b"):
            fn(t, r, tol=np.nan)


def test_docstring_examples():
    import doctest

    res = doctest.testmod(metrics, verbose=False)
    assert res.attempted >= 3
    assert res.failed == 0


def test_indices_and_resampling_of_a_run_that_does_not_start_at_zero():
    # A record may start at any time (a window cut from a longer run): every
    # index but ITAE (which weights by absolute time) depends on t only
    # through differences, and at_rate through the step.
    t = np.arange(0, 3001) * 1e-3  # 0..3 s
    r = np.interp(t, [0.0, 1.0, 1.5, 3.0], [0.0, 0.0, 0.1, 0.1])
    y = r + 0.02 * np.sin(7.0 * t) * np.exp(-t)
    d0 = tracking_indices(t, y, r, [NF])["y1"]
    d1 = tracking_indices(t + 100.0, y, r, [NF])["y1"]
    assert d0["IAE"] > 0.0
    for k in d0:
        if k != "ITAE":
            # t + 100 rounds each sample by ≤ 1.4e-14 s: far below 1e-9 relative
            assert d1[k] == pytest.approx(d0[k], rel=1e-9), k
    ts, ys = metrics.at_rate(t + 100.0, 100.0, y)
    assert ts.shape == (301,) and ts[0] == 100.0 and ys[1] == y[10]


# --------------------------------------------------------- result-taking forms
def _tank_run(reference=None, Lambda=None, t_end=4.0):
    """A run of the tests' tank under fixed gains, in units of its own."""
    Am, Bm = tank_reference_model()
    plant = tank_plant(eps=0.2, Lambda=Lambda,
                       output_names=["level", "temperature"], output_units=["mm", "degC"],
                       output_scale=[50.0, 20.0], output_reference=reference)  # fmt: skip
    _, r = bomac.commands.profile(
        [(0.0, [0.0, 0.0]), (0.5, [0.0, 0.0]), (1.0, [0.1, -0.05]), (2.5, [0.1, -0.05]),
         (3.0, [0.05, 0.0])], 1e-3, t_end,
    )  # fmt: skip
    return bomac.simulate(plant, bomac.Fixed(A=TANK_A, B=TANK_B, Am=Am, Bm=Bm), r, dt=1e-3)


def test_every_array_taking_function_has_a_result_taking_form():
    import inspect

    for name in metrics.__all__:
        f = getattr(metrics, name)
        if callable(f) and next(iter(inspect.signature(f).parameters)) == "t":
            form = "result_indices" if name == "tracking_indices" else f"result_{name}"
            assert form in metrics.__all__, name


def test_result_holds_and_ramp_ends_are_those_of_the_command():
    res = _tank_run()
    assert metrics.result_hold_segments(res) == metrics.hold_segments(res.t, res.r)
    got, want = metrics.result_ramp_ends(res), metrics.ramp_ends(res.t, res.r)
    assert [(i, d.tolist()) for i, d in got] == [(i, d.tolist()) for i, d in want]
    assert len(got) == 2


@pytest.mark.parametrize("reference", [None, [100.0, 40.0]])
def test_result_hold_errors_are_in_percent_of_the_reference_as_the_indices(reference):
    res = _tank_run(reference)
    holds = metrics.result_hold_steady_state_errors(res, steady_window=0.5)
    raw = metrics.hold_steady_state_errors(res.t, res.y, res.r, steady_window=0.5)
    ratio = np.array([50.0, 20.0]) / (np.array(reference) if reference else [50.0, 20.0])
    assert [(a, b) for a, b, _ in holds] == [(a, b) for a, b, _ in raw]
    for (_, _, p), (_, _, q) in zip(holds, raw):
        np.testing.assert_allclose(p, q * ratio, rtol=1e-14)
    idx = metrics.result_indices(res, steady_window=0.5)
    for j, name in enumerate(("level", "temperature")):
        worst = max(p[j] for _, _, p in holds)
        assert idx[name]["steady_state_error_pct"] == pytest.approx(worst, rel=1e-12)
        assert idx[name]["final_steady_state_error_pct"] == pytest.approx(holds[-1][2][j])


@pytest.mark.filterwarnings("ignore:violated")  # the reversed input diverges on purpose
def test_a_stopped_runs_hold_errors_are_nan_as_its_indices():
    with pytest.raises(bomac.SimulationDiverged) as info:
        _tank_run(Lambda=-3.0, t_end=20.0)
    part = info.value.result
    holds = metrics.result_hold_steady_state_errors(part)
    assert holds and all(np.isnan(p).all() for _, _, p in holds)
    assert metrics.result_hold_segments(part) == metrics.hold_segments(part.t, part.r)


def test_result_at_rate_thins_every_array_and_gives_the_tables_indices():
    res = _tank_run()
    thin = metrics.result_at_rate(res, 100.0)
    assert len(thin) == 401 and thin.dt == res.dt and thin.outputs == res.outputs
    for name in ("x", "u", "y", "r", "dK_x", "Lambda_hat", "limiter", "u_at_limit"):
        np.testing.assert_array_equal(getattr(thin, name), getattr(res, name)[::10])
    want = metrics.tracking_indices(
        *metrics.at_rate(res.t, 100.0, res.y, res.r), [50.0, 20.0], ["level", "temperature"]
    )
    assert metrics.result_indices(thin) == want
    assert len(res) == 4001  # the original is untouched
    with pytest.raises(ValueError, match="rate_hz"):
        metrics.result_at_rate(res, 300.0)


# --------------------------------------------------------------------------------------
# bomac.metrics at its edges: the ends of holds and windows, thresholds met
# exactly, the smallest inputs, and input dtypes.
#
# Signals are built on grids of binary fractions (dt = 1/128 s) and errors of
# exactly representable sizes where a test sits on a boundary, so that each
# expected answer is exact rather than a matter of rounding.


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


# --------------------------------------------------------------------------------------
# Every refusal of bomac.metrics: the error class, the argument it names
# (``err.name``) and what its message says, so a wrong name or a lost message
# is a test failure rather than a silent change.


T = np.linspace(0.0, 1.0, 11)
R = np.zeros((11, 2))
Y = R + 0.01
DV = [10065.0, 12832.0]


def _indices(**kw):
    args = dict(t=T, y=Y, r=R, design_values=DV)
    args.update(kw)
    return lambda: metrics.tracking_indices(**args)


CASES = [
    # (call, argument named, how the message goes on after "name: ")
    (_indices(t=T[:, None]), "t", "must be 1-D with shape (N+1,), got shape (11, 1)"),
    (
        _indices(t=T[:1], y=Y[:1], r=R[:1]),
        "t",
        "must have at least 2 samples, got 1",
    ),
    (_indices(t=np.r_[T[:-1], np.inf]), "t", "must contain only finite values"),
    (_indices(t=T[::-1].copy()), "t", "must be strictly increasing"),
    (
        _indices(r=np.zeros((11, 2, 1))),
        "r",
        "must have shape (N+1, q) or (N+1,), got shape (11, 2, 1)",
    ),
    (_indices(r=R[:-1]), "r", "must have 11 rows (one per sample of t), got shape (10, 2)"),
    (
        _indices(y=np.zeros((11, 0)), r=np.zeros((11, 0)), design_values=[]),
        "r",
        "must have at least one channel, got shape (11, 0)",
    ),
    (_indices(y=np.full((11, 2), np.nan)), "y", "must contain only finite values"),
    (
        _indices(y=Y[:, :1]),
        "y",
        "must have the same shape as r (11, 2) (one tracked output per command: "
        "pass res.y, not res.x), got shape (11, 1)",
    ),
    (
        _indices(design_values=[1.0]),
        "design_values",
        "must have shape (2,) (one per output), got shape (1,)",
    ),
    (
        _indices(design_values=[1.0, 0.0]),
        "design_values",
        "must be finite and > 0, got [1.0, 0.0]",
    ),
    (_indices(tol="close"), "tol", "must be a real number, got 'close'"),
    (_indices(tol=-1.0), "tol", "must be finite and >= 0, got -1.0"),
    (_indices(steady_window=[1.0, 2.0]), "steady_window", "must be a real number, got [1.0, 2.0]"),
    (_indices(steady_window=0.0), "steady_window", "must be finite and > 0, got 0.0"),
    (_indices(output_names="ab"), "output_names", "must be a sequence of strings, not a str"),
    (_indices(output_names=["a"]), "output_names", "must have 2 entries (one per output), got 1"),
    (_indices(output_names=["a", 2]), "output_names", "must contain only strings"),
    (_indices(output_names=["a", "a"]), "output_names", "must be unique"),
    (lambda: metrics.at_rate(T, 0.0), "rate_hz", "must be finite and > 0, got 0.0"),
    (
        lambda: metrics.at_rate(T, 3.0),
        "rate_hz",
        "must divide the sample rate 10 Hz into whole steps, got 3 Hz",
    ),
    (
        lambda: metrics.at_rate(T, 5.0, np.zeros(11), np.zeros(10)),
        "signals[1]",
        "must have 11 samples, got shape (10,)",
    ),
    (lambda: metrics.hold_segments(T, R, tol=np.nan), "tol", "must be finite and >= 0, got nan"),
    (lambda: metrics.ramp_ends(T, np.zeros((11, 1, 1))), "r", "must have shape (N+1, q)"),
    (
        lambda: metrics.hold_steady_state_errors(T, Y, R, steady_window=np.inf),
        "steady_window",
        "must be finite and > 0, got inf",
    ),
]


@pytest.mark.parametrize(
    "call, name, text", CASES, ids=[f"{c[1]}-{i}" for i, c in enumerate(CASES)]
)
def test_each_refusal_names_its_argument_and_says_why(call, name, text):
    with pytest.raises(bomac.InvalidInputError) as info:
        call()
    assert info.value.name == name
    assert str(info.value).startswith(f"{name}: {text}")


def test_a_window_given_as_text_is_refused_as_in_sweeps():
    # From an adversarial pass: result_indices(steady_window="1") was accepted.
    t = np.linspace(0.0, 2.0, 21)
    with pytest.raises(bomac.InvalidInputError, match="^steady_window: must be a real number"):
        metrics.tracking_indices(t, np.zeros(21), np.zeros(21), [1.0], steady_window="1")


# --------------------------------------------------------------------------------------
# The steady-state window's first and last samples under rounding in t, which
# once went unchecked: each value worked out by hand.


def _hold_with_one_error(at):
    """A 1.501 s hold of r = 0 on a 1 ms grid (t = k * 1e-3) with a 1 %
    error at sample ``at`` and none elsewhere."""
    t = 1e-3 * np.arange(1502)
    r = np.zeros((t.size, 1))
    x = r.copy()
    x[at] = 0.01
    return t, x, r


def test_steady_state_window_includes_its_first_sample_despite_rounding_in_t():
    # The 1 s window of a hold ending at t = 1.501 starts at 0.501 = t[501].
    # In float64, t[1501] - 1.0 = 0.5010000000000001 > t[501], so without a
    # rounding slack the window would lose its first sample and report 0 %.
    t, x, r = _hold_with_one_error(501)
    assert t[1501] - 1.0 > t[501]  # the rounding this is about
    ind = tracking_indices(t, x, r, [1.0])["y1"]
    assert ind["steady_state_error_pct"] == pytest.approx(1.0, rel=1e-12)


def test_steady_state_window_excludes_the_sample_before_it():
    t, x, r = _hold_with_one_error(500)  # t = 0.500 is outside [0.501, 1.501]
    ind = tracking_indices(t, x, r, [1.0])["y1"]
    assert ind["steady_state_error_pct"] == 0.0
    assert ind["max_dynamic_error_pct"] == pytest.approx(1.0, rel=1e-12)
