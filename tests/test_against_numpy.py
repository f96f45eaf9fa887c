"""Compare the bomac package against the independent NumPy reference.

The reference (tests/support/reference_numpy.py) is written from the paper's equations
and the documented behaviour of the extensions (limits, projection, noise,
disturbance), never from the package.
Relative error per array: max|a - b| / max(1, max|b|), b = reference.
Run with ``pytest -s`` to see the measured errors.
"""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import bomac  # a missing build is an error here, never a skip
from reference_cases import (
    ARRAYS,
    TOL_SIM,
    paper_case,
    random_case,
    rel_err,
    run_package,
    run_reference,
)
from reference_numpy import ref_design, ref_ideal_gains, ref_simulate

TOL_DESIGN = 1e-12

STATE = ["x", "u", "x_m", "x_hat", "dK_x", "dK_r", "Omega_P", "Lambda_hat"]


RANDOM_SIZES = [(3, 2, 2, 11), (3, 1, 3, 12), (1, 1, 1, 13), (4, 2, 3, 14)]


# ----------------------------------------------------------------------------
# running both sides
# ----------------------------------------------------------------------------


def compare(case, variant, hold, **ext):
    """Package and reference agree to TOL_SIM on every recorded array; returns both."""
    ref = run_reference(case, variant, hold, **ext)
    res = run_package(case, variant, hold, **ext)
    errs = {k: rel_err(getattr(res, k), ref[k]) for k in ARRAYS}
    worst = max(errs, key=errs.get)
    print(
        f"\n[{case['name']} | {variant} | {hold}] worst {worst}={errs[worst]:.2e}  "
        + " ".join(f"{k}={v:.1e}" for k, v in errs.items())
    )
    # informational only: error relative to each array's own scale
    own = {
        k: float(
            np.max(np.abs(np.asarray(getattr(res, k)) - ref[k]))
            / max(1e-300, float(np.max(np.abs(ref[k]))))
        )
        for k in ARRAYS
    }
    print("    own-scale: " + " ".join(f"{k}={v:.1e}" for k, v in own.items()))
    bad = {k: v for k, v in errs.items() if not v <= TOL_SIM}
    assert not bad, f"{case['name']} {variant} {hold}: rel errors above {TOL_SIM}: {bad}"
    # sanity: the run did something
    assert np.max(np.abs(ref["x"])) > 1e-3
    return res, ref


# ----------------------------------------------------------------------------
# reference sanity (no package needed)
# ----------------------------------------------------------------------------

PAPER_PRINTED = dict(
    B_P=(np.array([[4.6485, 6.1684], [3.7333, 0.1384]]), 1e-4),
    K_x=(np.array([[-0.232, -9.464], [-1.685, -0.504]]), 1e-3),
    K_r=(np.array([[0.108, 14.975], [5.020, -3.649]]), 1e-3),
)


def check_paper_design(d):
    np.testing.assert_allclose(d["A_P"], -20.0 * np.eye(2), rtol=0, atol=1e-10)
    for name, (printed, unit) in PAPER_PRINTED.items():
        diff = np.max(np.abs(d[name] - printed))
        assert diff <= unit * (1 + 1e-9), f"{name}: off by {diff} > {unit}\n{d[name]}"
    np.testing.assert_allclose(d["P"], 0.05 * np.eye(2), rtol=0, atol=1e-12)
    np.testing.assert_allclose(d["U"], 9.25 * np.eye(2), rtol=0, atol=1e-10)


def test_reference_design_paper():
    c = paper_case()["ctrl"]
    d = ref_design(c["A"], c["B"], c["M"], c["eps"], c["Am"], c["Bm"], c["Q"], c["W"])
    check_paper_design(d)


def test_reference_matching_small_error():
    """Omega*=0, Lambda_t=I, perfect matching and a fast true actuator: e stays small."""
    case = paper_case()
    case["plant"].update(Omega=None, Lambda=None, M=-2000.0 * np.eye(2))
    ref = run_reference(case, "bomac", "linear")
    assert np.max(np.abs(ref["x"])) > 0.1
    assert np.max(np.abs(ref["e"])) < 0.01


def test_reference_linear_part_vs_solve_ivp():
    """With all adaptation gains 0 the loop is linear: check RK4 against DOP853."""
    case = paper_case()
    c, p = case["ctrl"], case["plant"]
    c.update(Gamma_x=0.0, Gamma_r=0.0, Gamma_Omega=0.0, Gamma_Lambda=0.0)
    dt = case["dt"]
    t = dt * np.arange(501)
    rfun = lambda tt: np.array([-0.3 * tt, 0.1 + 0.2 * tt])  # exact under linear hold
    case["r"] = np.array([rfun(tt) for tt in t])
    ref = run_reference(case, "bomac", "linear")
    d = ref_design(c["A"], c["B"], c["M"], c["eps"], c["Am"], c["Bm"], c["Q"], c["W"])
    Om, Lt = p["Omega"], p["Lambda"]

    def f(tt, z):
        x, u, xm, xh = z[:2], z[2:4], z[4:6], z[6:8]
        rr = rfun(tt)
        v = d["K_x"] @ x + d["K_r"] @ rr
        return np.concatenate(
            [
                p["A"] @ x + p["B"] @ Lt @ (u + Om.T @ x),
                p["eps"] * p["M"] @ (u - v),
                c["Am"] @ xm + c["Bm"] @ rr,
                c["Am"] @ xh + (c["eps"] * d["A_P"] - c["Am"]) @ x + c["eps"] * d["B_P"] @ v,
            ]
        )

    sol = solve_ivp(f, (0, t[-1]), np.zeros(8), t_eval=t, method="DOP853", rtol=1e-12, atol=1e-14)
    for i, k in enumerate(["x", "u", "x_m", "x_hat"]):
        assert rel_err(ref[k], sol.y[2 * i : 2 * i + 2].T) < 1e-10, k


# ----------------------------------------------------------------------------
# design
# ----------------------------------------------------------------------------


def package_design(c):
    return bomac.design(
        A=c["A"], B=c["B"], M=c["M"], eps=c["eps"], Am=c["Am"], Bm=c["Bm"], Q=c["Q"], W=c["W"]
    )


def test_design_paper_numbers():
    d = package_design(paper_case()["ctrl"])
    check_paper_design(
        {k: np.asarray(getattr(d, k)) for k in ["A_P", "B_P", "K_x", "K_r", "P", "U"]}
    )


@pytest.mark.parametrize("which", ["paper"] + [f"{s}" for s in RANDOM_SIZES])
def test_design_matches_reference(which):
    case = paper_case() if which == "paper" else random_case(*eval(which))
    c = case["ctrl"]
    d = package_design(c)
    ref = ref_design(c["A"], c["B"], c["M"], c["eps"], c["Am"], c["Bm"], c["Q"], c["W"])
    errs = {k: rel_err(getattr(d, k), ref[k]) for k in ref}
    print(f"\n[design {case['name']}] " + " ".join(f"{k}={v:.1e}" for k, v in errs.items()))
    bad = {k: v for k, v in errs.items() if not v <= TOL_DESIGN}
    assert not bad, bad


# ----------------------------------------------------------------------------
# closed loop
# ----------------------------------------------------------------------------


@pytest.mark.parametrize("hold", ["linear", "zero"])
@pytest.mark.parametrize("variant", ["bomac", "ocm", "mrac"])
def test_simulate_paper(variant, hold):
    compare(paper_case(), variant, hold)


@pytest.mark.parametrize("hold", ["linear", "zero"])
@pytest.mark.parametrize("variant", ["bomac", "ocm", "mrac"])
@pytest.mark.parametrize("size", RANDOM_SIZES, ids=lambda s: "n{}m{}q{}s{}".format(*s))
def test_simulate_random(size, variant, hold):
    compare(random_case(*size), variant, hold)


def test_ocm_with_a_negative_input_sign_follows_24():
    """OCM (24) with sgnΛ = diag(1, −1) on a plant whose second input acts
    reversed: the package and the reference agree, and the sign matters (the
    same run with sgnΛ = I adapts differently)."""
    case = paper_case()
    case["plant"]["Lambda"] = np.diag([0.8, -1.1])
    c = case["ctrl"]
    ctrl = bomac.Ocm(
        **{k: c[k] for k in ("A", "B", "M", "eps", "Am", "Bm", "Q", "Gamma_x", "Gamma_r", "gamma")},
        sign_Lambda=[1.0, -1.0],
    )
    p = case["plant"]
    plant = bomac.Plant(
        A=p["A"], B=p["B"], M=p["M"], eps=p["eps"], Omega=p["Omega"], Lambda=p["Lambda"]
    )
    res = bomac.simulate(plant, ctrl, case["r"], dt=case["dt"])
    ref = ref_simulate(
        At=p["A"],
        Bt=p["B"],
        epst=p["eps"],
        Mt=p["M"],
        Omega_star=p["Omega"],
        Lambda_t=p["Lambda"],
        A=c["A"],
        B=c["B"],
        M=c["M"],
        eps=c["eps"],
        Am=c["Am"],
        Bm=c["Bm"],
        Q=c["Q"],
        Gamma_x=c["Gamma_x"],
        Gamma_r=c["Gamma_r"],
        Gamma_Omega=c["Gamma_Omega"],
        r=case["r"],
        dt=case["dt"],
        gamma=c["gamma"],
        variant="ocm",
        sign_Lambda=[1.0, -1.0],
    )
    for k in ARRAYS:
        assert rel_err(getattr(res, k), ref[k]) <= TOL_SIM, k
    np.testing.assert_array_equal(res.Lambda_hat[-1], np.diag([1.0, -1.0]))
    assert not np.any(res.Omega_P)
    plus = bomac.simulate(plant, ctrl.replace(sign_Lambda=None), case["r"], dt=case["dt"])
    assert rel_err(plus.dK_x, res.dK_x) > 1e-3


def test_simulate_default_x0_and_shapes():
    case = random_case(3, 2, 2, 21, N=50)
    case["x0"] = None
    res = run_package(case, "bomac", "linear")
    ref = run_reference(case, "bomac", "linear")
    N1 = case["r"].shape[0]
    shapes = dict(
        t=(N1,),
        x=(N1, 3),
        u=(N1, 2),
        v=(N1, 2),
        x_m=(N1, 3),
        x_hat=(N1, 3),
        e=(N1, 3),
        e_P=(N1, 3),
        dK_x=(N1, 2, 3),
        dK_r=(N1, 2, 2),
        Omega_P=(N1, 3, 2),
        Lambda_hat=(N1, 2, 2),
    )
    for k, s in shapes.items():
        assert np.shape(getattr(res, k)) == s, (k, np.shape(getattr(res, k)), s)
        assert rel_err(getattr(res, k), ref[k]) <= TOL_SIM, k


# ----------------------------------------------------------------------------
# RK4 order
# ----------------------------------------------------------------------------


def convergence_case(scale):
    """Paper case; command = piecewise-linear interpolant of a sine on a coarse
    grid (kinks on every grid), so linear hold reproduces the same input at every
    dt and the only error left is RK4's.  (Sampling a true sine at each dt would
    add the O(dt^2) linear-interpolation error and give a ratio of ~4.)"""
    case = paper_case()
    c = case["ctrl"]
    for k in ["Gamma_x", "Gamma_r", "Gamma_Omega", "Gamma_Lambda"]:
        g = np.asarray(c[k], dtype=float) * scale
        c[k] = float(g) if g.ndim == 0 else g
    case["x0"] = np.array([0.05, -0.02])
    return case


def command(t, T, hc):
    tc = hc * np.arange(int(round(T / hc)) + 1)
    return np.column_stack(
        [np.interp(t, tc, -0.3 * np.sin(3 * tc)), np.interp(t, tc, 0.2 * np.sin(2 * tc + 0.3))]
    )


def convergence_ratio(runner, T, h):
    def final(hh):
        N = int(round(T / hh))
        t = hh * np.arange(N + 1)
        return runner(command(t, T, h), hh)

    fine = final(h / 16)
    e1 = np.linalg.norm(final(h) - fine)
    e2 = np.linalg.norm(final(h / 2) - fine)
    return e1, e2, e1 / e2


def test_rk4_order_package():
    case = convergence_case(1.0)  # the paper's gains

    def runner(r, hh):
        res = run_package(case, "bomac", "linear", dt=hh, r=r)
        return np.concatenate([np.asarray(getattr(res, k))[-1].ravel() for k in STATE])

    e1, e2, ratio = convergence_ratio(runner, T=1.0, h=1.25e-3)
    print(f"\n[RK4 package] err(dt)={e1:.3e} err(dt/2)={e2:.3e} ratio={ratio:.2f}")
    assert 12.0 < ratio < 20.0


def test_rk4_order_reference():
    case = convergence_case(0.1)  # smaller gains: asymptotic at a coarser dt

    def runner(r, hh):
        case["r"], case["dt"] = r, hh
        ref = run_reference(case, "bomac", "linear")
        return np.concatenate([ref[k][-1].ravel() for k in STATE])

    e1, e2, ratio = convergence_ratio(runner, T=1.0, h=5e-3)
    print(f"\n[RK4 reference] err(dt)={e1:.3e} err(dt/2)={e2:.3e} ratio={ratio:.2f}")
    assert 12.0 < ratio < 20.0


# ----------------------------------------------------------------------------
# the extensions: actuator limits, projection, noise, disturbance, LTI laws
# ----------------------------------------------------------------------------


def _disturbance(case, seed=3, scale=0.2):
    rng = np.random.default_rng(seed)
    m = np.asarray(case["plant"]["B"]).shape[1]
    return scale * rng.normal(size=(case["r"].shape[0], m))


@pytest.mark.parametrize("hold", ["linear", "zero"])
@pytest.mark.parametrize("variant", ["bomac", "ocm", "mrac", "fixed"])
def test_position_limits_stop_the_actuator_like_the_reference(variant, hold):
    """|u| <= 0.05 is reached within a few ms on the paper's case; the
    actuator then rests on the bound (u' = 0 there) while v keeps pushing."""
    lim = dict(u_min=-0.05, u_max=np.array([0.05, 0.03]), u_rate=np.inf)
    res, ref = compare(paper_case(), variant, hold, **lim)
    assert res.u_at_limit.any(), "the limits were never active: the test checks nothing"
    lo, hi = np.full(2, -0.05), lim["u_max"]
    resting = (ref["u"] <= lo) | (ref["u"] >= hi)
    pushing = resting & ((ref["v"] < lo) | (ref["v"] > hi))
    assert pushing.sum() > 20, "v never pushed past a bound the actuator rests on"


@pytest.mark.parametrize("variant", ["bomac", "mrac"])
def test_rate_limit_like_the_reference(variant):
    res, ref = compare(paper_case(), variant, "linear", u_rate=np.array([0.3, 0.2]))
    assert res.u_rate_limited.any()
    du = np.diff(ref["u"], axis=0) / paper_case()["dt"]
    # the rate bound holds for the integrated u (to RK4's averaging, exactly)
    assert np.all(np.abs(du) <= np.array([0.3, 0.2]) * (1 + 1e-12))


def test_position_and_rate_limits_with_noise_and_disturbance_like_the_reference():
    case = paper_case()
    compare(
        case,
        "bomac",
        "zero",
        u_min=np.array([-0.05, -1.0]),
        u_max=np.array([0.02, 1.0]),
        u_rate=np.array([0.5, 0.2]),
        noise_std=np.array([0.01, 0.02]),
        noise_seed=11,
        d=_disturbance(case),
    )


@pytest.mark.parametrize("seed", [0, 7, 2**64 - 1])
def test_seeded_sensor_noise_gives_the_references_draws(seed):
    """The controller sees the same noise sequence as the reference's
    reimplementation of the generator; a different seed gives another run."""
    case = random_case(3, 2, 2, 31, N=200)
    res, ref = compare(
        case, "bomac", "linear", noise_std=np.array([0.01, 0.0, 0.02]), noise_seed=seed
    )
    other = run_reference(
        case, "bomac", "linear", noise_std=np.array([0.01, 0.0, 0.02]), noise_seed=seed ^ 1
    )
    assert rel_err(res.v, other["v"]) > 1e-4


@pytest.mark.parametrize("hold", ["linear", "zero"])
def test_input_disturbance_like_the_reference(hold):
    case = random_case(3, 2, 2, 32, N=200)
    res, ref = compare(case, "bomac", hold, d=_disturbance(case))
    plain = run_reference(case, "bomac", hold)
    assert rel_err(res.x, plain["x"]) > 1e-5  # the disturbance did act


def test_projection_holds_parameters_on_the_bound_like_the_reference():
    """theta_max = 0.03 on the paper's case: Omega_P and Lambda_hat - I reach
    the ball and move along it (outward component removed)."""
    case = paper_case()
    res, ref = compare(case, "bomac", "linear", theta_max=0.03)
    norm = np.sqrt((ref["Omega_P"] ** 2).sum(axis=(1, 2)))
    assert np.sum(norm >= 0.03) > 100
    free = run_reference(case, "bomac", "linear")
    assert np.sqrt((free["Omega_P"] ** 2).sum(axis=(1, 2))).max() > 0.1  # free: 3x further


def test_projection_lets_parameters_move_back_inside_like_the_reference():
    """A parameter on the bound whose derivative points inward keeps it:
    on this case Lambda_hat - Lambda_hat(0) reaches |.| = 1.0 and then falls to
    about half of it, in package and reference alike."""
    case = random_case(3, 2, 2, 12, N=300)
    res, ref = compare(case, "bomac", "linear", theta_max=1.0)
    dev = ref["Lambda_hat"] - case["ctrl"]["Lambda_hat0"]
    norm = np.sqrt((dev**2).sum(axis=(1, 2)))
    hit = int(np.argmax(norm >= 1.0))
    assert norm[hit] >= 1.0 and norm[hit:].min() < 0.7, (hit, norm[hit:].min())
    pkg = np.sqrt(((res.Lambda_hat - case["ctrl"]["Lambda_hat0"]) ** 2).sum(axis=(1, 2)))
    assert pkg[-1] < 0.7


@pytest.mark.parametrize("variant", ["ocm", "mrac"])
def test_projection_of_ocm_and_mrac_like_the_reference(variant):
    compare(paper_case(), variant, "zero", theta_max=0.01)


@pytest.mark.parametrize("size", RANDOM_SIZES, ids=lambda s: "n{}m{}q{}s{}".format(*s))
def test_fixed_gain_controller_like_the_reference(size):
    case = random_case(*size)
    res, ref = compare(case, "fixed", "linear")
    assert np.all(res.dK_x == 0) and np.all(res.Lambda_hat == np.eye(size[1]))


def test_state_space_controller_like_the_reference():
    case = random_case(3, 2, 2, 33, N=200)
    rng = np.random.default_rng(5)
    k, n, m, q = 2, 3, 2, 2
    ss = (
        -2.0 * np.eye(k) + 0.3 * rng.normal(size=(k, k)),
        rng.normal(size=(k, q + n)),
        0.5 * rng.normal(size=(m, k)),
        0.5 * rng.normal(size=(m, q + n)),
    )
    for hold in ("linear", "zero"):
        res, ref = compare(case, "statespace", hold, statespace=ss)
        assert np.array_equal(res.x_hat, res.x)


# ----------------------------------------------------------------------------
# ideal gains of Remark 3
# ----------------------------------------------------------------------------


@pytest.mark.parametrize("which", ["paper", "zero_omega", "random"])
def test_ideal_gains_match_the_reference_with_omega_and_lambda(which):
    case = paper_case() if which != "random" else random_case(3, 3, 2, 41)
    c, p = case["ctrl"], case["plant"]
    Om = np.zeros_like(p["Omega"]) if which == "zero_omega" else p["Omega"]
    Lam = p["Lambda"]
    assert not np.allclose(Lam, np.eye(Lam.shape[0]))
    d = bomac.design(
        A=c["A"], B=c["B"], M=c["M"], eps=c["eps"], Am=c["Am"], Bm=c["Bm"], Q=1.0, W=1.0
    )
    dKx, dKr = bomac.ideal_gains(d, Om, Lam)
    rx, rr, X = ref_ideal_gains(c["A"], c["B"], c["M"], c["eps"], c["Am"], c["Bm"], Om, Lam)
    # Both solve the same small linear systems; 1e-10 allows their conditioning.
    assert rel_err(dKx, rx) < 1e-10 and rel_err(dKr, rr) < 1e-10
    # and (21) holds exactly for square B_P Lambda
    np.testing.assert_allclose(
        X @ (d.K_x + dKx),
        np.asarray(c["Am"]) / c["eps"] - d.A_P,
        atol=1e-9 * max(1.0, np.abs(d.A_P).max()),
    )
    np.testing.assert_allclose(X @ (d.K_r + dKr), np.asarray(c["Bm"]) / c["eps"], atol=1e-9)
    # Lambda matters: with Lambda = I the gains differ
    dKx_I, _ = bomac.ideal_gains(d, Om, None)
    assert rel_err(dKx_I, dKx) > 1e-3


@pytest.mark.parametrize("hold", ["linear", "zero"])
def test_position_limits_of_a_coupled_actuator_like_the_reference(hold):
    """M not diagonal: a channel resting on its bound has u' = 0 in every RK4
    stage, or the coupling would carry its overshoot into the other channel."""
    case = random_case(3, 2, 2, 32, N=300)
    assert abs(case["plant"]["M"][0, 1]) > 0.1 and abs(case["plant"]["M"][1, 0]) > 0.1
    res, ref = compare(case, "bomac", hold, u_min=-0.08, u_max=0.08, u_rate=np.array([2.0, np.inf]))
    assert res.u_at_limit.sum() > 50
