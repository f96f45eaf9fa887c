"""The parameter bounds hold at every sample (docs/theory.md, "Projection bound
θ_max"): ‖θ‖_F ≤ theta_max for θ in ΔK_x, ΔK_r, Ω_P, Λ̂ − Λ̂(0), and each
diagonal entry of Λ̂, times the sign of Λ̂(0)'s, in ``lambda_bounds``, on an
adversarial loop of the tests' own (tests/support/adversarial_case.py) at several
steps, in ``simulate``, the step-by-step ``ClosedLoop`` and
``RealTimeController``; a run that never reaches them is the run without them
bit for bit; bad bounds are refused naming ``lambda_bounds``."""

import numpy as np
import pytest

import adversarial_case as adv
import bomac
from reference_cases import random_case, run_package, run_reference

pytestmark = pytest.mark.filterwarnings("ignore::bomac.DesignWarning")

THETA_MAX = 0.9
DTS = [1e-4, 1e-3, 5e-3]
#: What rounding may add to a norm put back onto the sphere.
ROUNDING = 1e-12
BOUNDS = (0.25, 1.6)
ARRAYS = ["t", "x", "u", "v", "x_m", "x_hat", "e", "e_P", "dK_x", "dK_r", "Omega_P", "Lambda_hat"]


@pytest.mark.parametrize("dt", DTS)
def test_theta_max_holds_at_every_sample(dt):
    # The continuous projection alone (the rule before the post-step bound)
    # let |Lambda_hat - I| reach 0.947, 1.144, 1.662 here at these three steps
    # (min Lambda_hat_ii 0.080, -0.005, -0.243: a sign change) and every other
    # norm pass 0.9 too.
    res = adv.run(dt, theta_max=THETA_MAX)
    norms = adv.max_norms(res)
    assert np.all(norms <= THETA_MAX * (1 + ROUNDING)), dict(zip(adv.NAMES, norms))
    # The bound acts on dK_r, Omega_P and Lambda_hat - I.
    assert np.all(norms[1:] >= THETA_MAX * (1 - 1e-9)), dict(zip(adv.NAMES, norms))
    # So each Lambda_hat_ii stays in [0.1, 1.9], positive.
    assert adv.lambda_diagonal(res).min() >= (1 - THETA_MAX) - ROUNDING


@pytest.mark.parametrize("dt", DTS)
def test_lambda_bounds_keep_the_sign_and_size_of_lambda_hat(dt):
    # A ball of 3 keeps the run bounded but lets Lambda_hat_ii reach -2: there
    # an entry changes sign (that input's control direction is reversed).
    wide = 3.0
    assert adv.lambda_diagonal(adv.run(dt, theta_max=wide)).min() < 0
    for theta_max in (wide, THETA_MAX):
        res = adv.run(dt, theta_max=theta_max, lambda_bounds=BOUNDS)
        diag = adv.lambda_diagonal(res)
        assert BOUNDS[0] <= diag.min() and diag.max() <= BOUNDS[1]
        assert diag.min() == BOUNDS[0]  # the bound acts
        assert np.all(adv.max_norms(res) <= theta_max * (1 + ROUNDING))


def _same(a, b):
    for name in ARRAYS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name


@pytest.mark.parametrize("dt", [1e-3, 5e-3])
def test_a_run_that_never_reaches_the_bounds_is_the_run_without_them_bit_for_bit(dt):
    free = adv.run(dt)
    assert np.all(adv.max_norms(free) < 1e3)
    _same(adv.run(dt, theta_max=1e3), free)
    # The ball theta_max = 0.05 acts and the bounds (0.01, 10) on Lambda_hat
    # never do: at rates 0.01 times as high no RK4 stage takes Lambda_hat far
    # from I.
    ball = adv.run(dt, t_end=1.0, rate=0.01, theta_max=0.05)
    assert adv.max_norms(ball)[1] >= 0.05 * (1 - 1e-9)
    _same(adv.run(dt, t_end=1.0, rate=0.01, theta_max=0.05, lambda_bounds=(0.01, 10.0)), ball)


def _within(adaptive, bounds, what):
    eye = np.eye(2)
    for name, value in [
        ("dK_x", adaptive["dK_x"]),
        ("dK_r", adaptive["dK_r"]),
        ("Omega_P", adaptive["Omega_P"]),
        ("Lambda_hat - I", adaptive["Lambda_hat"] - eye),
    ]:
        n = np.sqrt((value**2).sum())
        assert n <= THETA_MAX * (1 + ROUNDING), (what, name, n)
    d = np.diag(adaptive["Lambda_hat"])
    assert np.all((bounds[0] <= d) & (d <= bounds[1])), (what, d)


def test_the_step_by_step_closed_loop_and_the_controller_alone_keep_the_bounds():
    dt = 1e-3
    r = adv.command(dt)
    ctrl = adv.controller(theta_max=THETA_MAX, lambda_bounds=BOUNDS)
    loop = bomac.ClosedLoop(adv.plant(), ctrl, dt=dt)
    xs = []
    for k in range(len(r) - 1):
        xs.append(loop.step(r[k]))
        _within(loop.adaptive, BOUNDS, f"ClosedLoop step {k}")
    # The controller alone, on those measurements three times larger.
    rt = bomac.RealTimeController(ctrl, dt=dt)
    for k, x in enumerate(xs):
        rt.step(3.0 * x, r[k])
        _within(rt.adaptive, BOUNDS, f"RealTimeController step {k}")


def test_lambda_bounds_follow_the_sign_of_lambda_hat0_like_the_reference():
    """A negative Lambda_hat0_ii is bounded in [-lam_max, -lam_min], derivative
    and post-step, as in the NumPy reference (an independent implementation)."""
    case = random_case(3, 2, 2, 12, N=300)
    # Input 1 acts the other way in the plant, and the law is told so by
    # Lambda_hat0 (its column 1 negated).
    case["plant"]["B"] = case["plant"]["B"] * [1.0, -1.0]
    lh0 = np.asarray(case["ctrl"]["Lambda_hat0"], float)
    case["ctrl"]["Lambda_hat0"] = lh0 * [1.0, -1.0]
    ext = dict(theta_max=0.6, lambda_bounds=(0.5, 1.0))
    ref = run_reference(case, "bomac", "linear", **ext)
    res = run_package(case, "bomac", "linear", **ext)
    for name in ARRAYS[1:]:
        scale = max(1.0, float(np.abs(ref[name]).max()))
        assert np.abs(getattr(res, name) - ref[name]).max() / scale <= 1e-9, name
    d = res.Lambda_hat[:, [0, 1], [0, 1]]
    assert np.all(d[:, 0] > 0) and np.all(d[:, 1] < 0)
    assert np.all((0.5 <= d[:, 0]) & (d[:, 0] <= 1.0))
    assert np.all((-1.0 <= d[:, 1]) & (d[:, 1] <= -0.5))
    assert np.any(d[:, 1] == -0.5)  # the sign-preserving bound acts on the negative entry


@pytest.mark.parametrize(
    "bounds, says",
    [
        ((0.0, 1.0), "0 < lam_min < lam_max"),
        ((-1.0, 1.0), "0 < lam_min < lam_max"),
        ((1.5, 0.5), "0 < lam_min < lam_max"),
        ((0.5, 0.5), "0 < lam_min < lam_max"),
        ((np.nan, 1.0), "0 < lam_min < lam_max"),
        ((0.5, np.inf), "0 < lam_min < lam_max"),
        ((0.5,), "expected 2 values, got 1"),
        ((0.1, 0.5, 2.0), "expected 2 values, got 3"),
        ([[0.5, 2.0]], "a pair (lam_min, lam_max) of numbers"),
        ("ab", "a pair (lam_min, lam_max) of numbers"),
        (0.5, "a pair (lam_min, lam_max) of numbers"),
        ((1.5, 2.0), "Lambda_hat0[0, 0] = 1 is outside"),
    ],
)
def test_bad_lambda_bounds_are_refused_naming_them(bounds, says):
    with pytest.raises(bomac.InvalidInputError) as err:
        adv.controller(lambda_bounds=bounds)
    assert err.value.name == "lambda_bounds"
    assert str(err.value).startswith("lambda_bounds: ") and says in str(err.value)


def test_laws_that_do_not_estimate_lambda_hat_accept_and_ignore_lambda_bounds():
    kw = adv.controller().params()
    r = adv.command(1e-3, 0.5)
    for cls in (bomac.Ocm, bomac.Mrac, bomac.Fixed):
        plain = bomac.simulate(adv.plant(), cls(**kw), r, dt=1e-3)
        # Even bounds Bomac would refuse: they are not looked at.
        given = cls(**{**kw, "lambda_bounds": (2.0, 1.0)})
        given = bomac.simulate(adv.plant(), given, r, dt=1e-3)
        _same(plain, given)


def test_a_case_file_takes_lambda_bounds():
    text = """
[case]
dt = 0.001
t_end = 0.5
[plant]
A = [[0.3, 1.0], [0.2, -1.0]]
B = [[1.0, 0.3], [-0.2, 0.8]]
M = -20.0
eps = 0.1
Lambda = 0.4
[controller]
kind = "bomac"
A = [[0.3, 1.0], [0.2, -1.0]]
B = [[1.0, 0.3], [-0.2, 0.8]]
M = -20.0
eps = 0.1
Am = [[-4.0, 0.0], [0.0, -4.0]]
Bm = [[4.0, 0.0], [0.0, 4.0]]
Q = 10.0
W = 100.0
Gamma_x = 60.0
Gamma_r = 60.0
Gamma_Omega = 150.0
Gamma_Lambda = 150.0
gamma = 0.005
kappa = 0.005
theta_max = 3.0
lambda_bounds = [0.25, 1.6]
[command]
t = [0.0, 0.5]
r = [[1.0, -1.0], [1.0, -1.0]]
"""
    case = bomac.loads_case(text)
    assert case.controller.lambda_bounds_ == (0.25, 1.6)
    d = adv.lambda_diagonal(case.simulate())
    assert d.min() == 0.25
    with pytest.raises(bomac.InvalidInputError) as err:
        bomac.loads_case(text.replace("[0.25, 1.6]", "[1.6, 0.25]"))
    line = text.splitlines().index("lambda_bounds = [0.25, 1.6]") + 1
    assert str(err.value).startswith(f"<string>:{line}: controller.lambda_bounds: must be")


def test_lambda_bounds_of_bools_are_not_numbers():
    # From an adversarial pass: (True, 2) was read as (1, 2).
    params = bomac.presets.turbofan("slc").controller.params()
    with pytest.raises(bomac.InvalidInputError, match="^lambda_bounds: must be a pair"):
        bomac.Bomac(**{**params, "lambda_bounds": (True, 2)})
