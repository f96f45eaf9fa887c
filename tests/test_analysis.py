"""bomac.analysis: Theorem 1 along a run (docs/theory.md, "Theorem 1 along a run").

The scalar plant has every quantity in closed form; the paper's turbofan checks
the bound (57) and the set (62) on a real run.
"""

import warnings

import numpy as np
import pytest

import bomac
from bomac.analysis import ideal_parameters, lyapunov
from builders import m_below_n_case

# ----------------------------------------------------------------------------
# scalar plant, n = m = q = 1
# ----------------------------------------------------------------------------

S = dict(
    a=-2.0,
    b=1.0,
    M=-1.0,
    eps=0.5,
    Am=-4.0,
    Bm=4.0,
    Q=2.0,
    W=3.0,
    Gx=20.0,
    Gr=30.0,
    GO=50.0,
    GL=70.0,
)


def scalar_case(omega=0.0, lam=1.0, gamma=0.0, kappa=0.0, Lambda_hat0=1.0, T=3.0, dt=1e-3):
    s = S
    ctrl = bomac.Bomac(
        A=[[s["a"]]],
        B=[[s["b"]]],
        M=s["M"],
        eps=s["eps"],
        Am=[[s["Am"]]],
        Bm=[[s["Bm"]]],
        Q=s["Q"],
        W=s["W"],
        Gamma_x=s["Gx"],
        Gamma_r=s["Gr"],
        Gamma_Omega=s["GO"],
        Gamma_Lambda=s["GL"],
        gamma=gamma,
        kappa=kappa,
        Lambda_hat0=Lambda_hat0,
    )
    plant = bomac.Plant(
        A=[[s["a"]]], B=[[s["b"]]], M=s["M"], eps=s["eps"], Omega=[[omega]], Lambda=[[lam]]
    )
    # a constant command from t = 0: smooth after the start, so central
    # differences keep their O(dt²) accuracy everywhere
    r = np.full((int(round(T / dt)) + 1, 1), 0.5)
    res = bomac.simulate(plant, ctrl, r, dt=dt, x0=[0.1])
    return ctrl, plant, res


def scalar_closed_form(omega, lam):
    """Ideal values of the scalar plant, by hand from (16), (19), (21), (39).

    B_P = bM/a, A_P = a⁻¹bMb⁻¹a = M; the reduced input gain is
    B_PΛ = bλM/(a + bλω), so Λ = aλ/(a + bλω) and A_P + B_PΛΩ_P* = M gives
    Ω_P* = 0: in one dimension the matched uncertainty only rescales the input.
    """
    s = S
    B_P, A_P = s["b"] * s["M"] / s["a"], s["M"]
    G = s["b"] * lam * s["M"] / (s["a"] + s["b"] * lam * omega)
    K_x, K_r = (s["Am"] - s["a"]) / s["b"], s["Bm"] / s["b"]
    return dict(
        B_P=B_P,
        A_P=A_P,
        Lambda=G / B_P,
        Omega_P=0.0,
        dK_x=(s["Am"] / s["eps"] - A_P) / G - K_x,
        dK_r=s["Bm"] / s["eps"] / G - K_r,
        K_x=K_x,
        K_r=K_r,
        P=-s["eps"] * s["Q"] / (2 * s["Am"]),
        U=-s["eps"] * s["W"] / (2 * s["Am"]),
    )


def scalar_V(res, cf):
    """(51) for scalars, written out."""
    s = S
    e, eP = res.e[:, 0], res.e_P[:, 0]
    return (
        cf["P"] * e**2
        + cf["U"] * eP**2
        + (res.dK_x[:, 0, 0] - cf["dK_x"]) ** 2 / s["Gx"]
        + (res.dK_r[:, 0, 0] - cf["dK_r"]) ** 2 / s["Gr"]
        + (res.Omega_P[:, 0, 0] - cf["Omega_P"]) ** 2 / s["GO"]
        + (res.Lambda_hat[:, 0, 0] - cf["Lambda"]) ** 2 / s["GL"]
    )


def test_scalar_ideal_values_and_V0_in_closed_form():
    omega, lam, L0 = 0.5, 1.2, 0.8
    ctrl, plant, res = scalar_case(omega, lam, gamma=0.1, kappa=0.2, Lambda_hat0=L0, T=0.01)
    cf = scalar_closed_form(omega, lam)
    ip = ideal_parameters(ctrl.design, plant)
    for key in ("Lambda", "Omega_P", "dK_x", "dK_r"):
        assert getattr(ip, key)[0, 0] == pytest.approx(cf[key], rel=1e-12, abs=1e-12), key
    # e(0) = e_P(0) = 0 and ΔK_x = ΔK_r = Ω_P = 0 at the start: only the ideal values remain
    V0 = (
        cf["dK_x"] ** 2 / S["Gx"]
        + cf["dK_r"] ** 2 / S["Gr"]
        + (L0 - lam * S["a"] / (S["a"] + S["b"] * lam * omega)) ** 2 / S["GL"]
    )
    lya = lyapunov(res, ctrl, plant)
    assert lya.V[0] == pytest.approx(V0, rel=1e-12)
    assert V0 > 1  # not trivially zero: ΔK_x* = 2.47, ΔK_r* = 7.35 here


def test_scalar_V_along_a_run_matches_the_formula():
    omega, lam = 0.5, 1.2
    ctrl, plant, res = scalar_case(omega, lam, gamma=0.1, kappa=0.2, Lambda_hat0=0.8)
    lya = lyapunov(res, ctrl, plant)
    V = scalar_V(res, scalar_closed_form(omega, lam))
    assert np.ptp(V) > 1e-2 * V[0]  # V changes: the comparison is along a moving run
    np.testing.assert_allclose(lya.V, V, rtol=1e-12)


def central_difference(V, dt, r):
    """dV/dt at the interior samples, where that is accurate, and its
    truncation error estimate h²/6·max|V‴|.

    The recorded states are the RK4 solution; (V_{k+1} − V_{k−1})/2h differs from
    dV/dt at sample k by h²/6·V‴ (the central difference) plus the RK4 local
    error O(h⁵)/h, far below it at h = 1 ms. V‴ comes from the data itself.
    At a corner of the piecewise-linear command V̈ jumps and the error there is
    O(h·jump) instead, so the samples next to a corner are left out.
    """
    fd = (V[2:] - V[:-2]) / (2 * dt)
    third = (V[4:] - 2 * V[3:-1] + 2 * V[1:-3] - V[:-4]) / (2 * dt**3)
    corner = np.zeros(len(V), bool)
    corner[1:-1] = np.abs(np.diff(r, 2, axis=0)).max(axis=1) > 1e-12
    near = corner[1:-1] | corner[:-2] | corner[2:]
    smooth = ~near
    near3 = near[1:-1] | near[:-2] | near[2:]
    trunc = dt**2 / 6 * np.max(np.abs(third[~near3]))
    return fd, smooth, trunc


def test_scalar_derivative_without_modification_or_uncertainty():
    """γ = κ = 0, Ω* = 0, Λₜ = 1: (53) reduces to −Qe² + 2PB_Pσe − We_P² + 2UB_Pσ_Pe_P,
    and the real plant adds the boundary-layer term −2(Pe + Ue_P)δ, δ = ẋ − ẋ of (16)."""
    ctrl, plant, res = scalar_case(gamma=0.0, kappa=0.0)
    cf = scalar_closed_form(0.0, 1.0)
    s, eps = S, S["eps"]
    x, u, r, e, eP = res.x[:, 0], res.u[:, 0], res.r[:, 0], res.e[:, 0], res.e_P[:, 0]
    dKx_t, dKr_t = res.dK_x[:, 0, 0] - cf["dK_x"], res.dK_r[:, 0, 0] - cf["dK_r"]
    Om, Lh_t = res.Omega_P[:, 0, 0], res.Lambda_hat[:, 0, 0] - cf["Lambda"]
    v_t = dKx_t * x + dKr_t * r - Om * x
    v = (cf["K_x"] + res.dK_x[:, 0, 0]) * x + (cf["K_r"] + res.dK_r[:, 0, 0]) * r - Om * x
    sigma, sigma_P = Lh_t * v_t, -Lh_t * Om * x
    xdot = s["a"] * x + s["b"] * u  # the true plant (1)
    delta = xdot - eps * (cf["A_P"] * x + cf["B_P"] * cf["Lambda"] * v)
    closed = (
        eps
        * (
            -s["Q"] * e**2
            + 2 * cf["P"] * cf["B_P"] * sigma * e
            - s["W"] * eP**2
            + 2 * cf["U"] * cf["B_P"] * sigma_P * eP
        )
        - 2 * (cf["P"] * e + cf["U"] * eP) * delta
    )
    fd, ok, trunc = central_difference(scalar_V(res, cf), res.dt, res.r)
    scale = np.max(np.abs(closed))
    assert scale > 1e-3 and trunc < 1e-4 * scale  # a moving V, a small truncation error
    assert ok.all()  # a constant command has no corner
    assert np.max(np.abs(fd - closed[1:-1])) <= 2 * trunc + 1e-12 * scale
    lya = lyapunov(res, ctrl, plant)
    np.testing.assert_allclose(lya.V_dot, closed, rtol=0, atol=1e-10 * scale)
    np.testing.assert_allclose(
        lya.boundary_layer, -2 * (cf["P"] * e + cf["U"] * eP) * delta, rtol=0, atol=1e-10 * scale
    )


# ----------------------------------------------------------------------------
# the paper's case
# ----------------------------------------------------------------------------


def turbofan_run(scenario="nominal", t_end=12.0, plant_scale=1.0, record_every=1):
    """The SLC mission compressed to 12 s (ramps 1.71–3.43 s and 6.86–8.57 s)."""
    case = bomac.presets.turbofan("slc", scenario=scenario, t_end=t_end)
    plant = case.plant.replace(A=plant_scale * case.plant.A, B=plant_scale * case.plant.B)
    res = bomac.simulate(plant, case.controller, case.r, dt=case.dt, record_every=record_every)
    return case.controller, plant, res


def boundary_terms(res, ctrl, plant, ip):
    """−2eᵀPδ₁ − 2e_PᵀUδ₂ with δ₁ = ẋ − (Am x + Bm r + εB_PΛṽ) (22) and
    δ₂ = ẋ − ε(A_P x + B_PΛ(v + Ω_P*ᵀx)) (16), from the true plant's ẋ."""
    d = ctrl.design
    x, r = res.x, res.r
    xdot = x @ plant.A.T + (res.u + x @ plant.Omega) @ (plant.B @ plant.Lambda).T
    v = (
        np.einsum("kij,kj->ki", d.K_x + res.dK_x, x)
        + np.einsum("kij,kj->ki", d.K_r + res.dK_r, r)
        - np.einsum("kji,kj->ki", res.Omega_P, x)
    )
    v_t = (
        np.einsum("kij,kj->ki", res.dK_x - ip.dK_x, x)
        + np.einsum("kij,kj->ki", res.dK_r - ip.dK_r, r)
        - np.einsum("kji,kj->ki", res.Omega_P - ip.Omega_P, x)
    )
    BPL = d.B_P @ ip.Lambda
    d1 = xdot - (x @ d.Am.T + r @ d.Bm.T + d.eps * v_t @ BPL.T)
    d2 = xdot - d.eps * (x @ d.A_P.T + (v + x @ ip.Omega_P) @ BPL.T)
    return -2 * np.sum((res.e @ d.P) * d1, axis=1) - 2 * np.sum((res.e_P @ d.U) * d2, axis=1)


@pytest.fixture(scope="module")
def slc():
    ctrl, plant, res = turbofan_run()
    return ctrl, plant, res, lyapunov(res, ctrl, plant)


def test_turbofan_V_finite_nonnegative_and_derivative_exact(slc):
    ctrl, plant, res, lya = slc
    assert np.all(np.isfinite(lya.V)) and np.all(lya.V >= 0)
    # The ideal gains of (21) are far from 0 (K_x of (19) ignores the actuator),
    # so V(0) is large; the adaptation barely moves it in 12 s.
    assert 11 < lya.V[0] < 13
    fd, ok, trunc = central_difference(lya.V, res.dt, res.r)
    scale = np.max(np.abs(lya.V_dot))
    assert ok.mean() > 0.99  # only the four ramp corners are left out
    assert np.max(np.abs(fd - lya.V_dot[1:-1])[ok]) <= 2 * trunc + 1e-9 * scale
    assert trunc < 1e-3 * scale


def test_turbofan_consistent_with_57_outside_the_set(slc):
    ctrl, plant, res, lya = slc
    out = lya.outside
    assert 10 < out.sum() < out.size / 2  # the ramp leaves the set (62), then returns
    assert not out[-1]
    assert lya.bound_holds and np.all(lya.bound[out] < 0) and np.all(lya.V_dot_reduced[out] < 0)
    # (53) checked against an independent computation of what the reduced
    # model leaves out; to round-off of the largest term.
    bl = boundary_terms(res, ctrl, plant, lya.ideal)
    np.testing.assert_allclose(
        lya.boundary_layer, bl, rtol=0, atol=1e-9 * np.max(np.abs(lya.V_dot))
    )
    # The numerical dV/dt minus that term obeys (57) outside the set, to the
    # finite-difference error.
    fd, ok, trunc = central_difference(lya.V, res.dt, res.r)
    inner = out[1:-1] & ok
    assert np.all((fd - bl[1:-1])[inner] <= lya.bound[1:-1][inner] + 2 * trunc)


def test_turbofan_boundary_layer_is_what_breaks_the_theorem(slc):
    """The real plant is not on the slow manifold: at SLC V rises at some samples
    outside (62). With A, B twenty times faster (same reduced model (16), same
    ideal gains) the boundary-layer term shrinks and V decreases outside (62)."""
    ctrl, plant, res, lya = slc
    rising = lya.outside & (lya.V_dot > 0)
    assert rising.any() and not lya.consistent
    assert np.all(lya.V_dot_reduced[rising] < 0)  # the rise is all boundary layer
    # To the plant's own idle (N_c ≈ 76 %) ten times faster still leaves
    # the boundary layer above the reduced model's decrease where the run
    # re-enters (62) (one sample at 10.14 s); twenty times faster it does not.
    scale = 20.0
    ctrl, fast, res_fast = turbofan_run(plant_scale=scale, record_every=10)
    fast_lya = lyapunov(res_fast, ctrl, fast)
    np.testing.assert_allclose(fast_lya.ideal.dK_x, lya.ideal.dK_x, rtol=1e-9)
    # The term shrinks at least in proportion to the plant's speed.
    bl_fast = np.max(np.abs(fast_lya.boundary_layer))
    assert bl_fast < np.max(np.abs(lya.boundary_layer)) / scale
    assert fast_lya.outside.any() and fast_lya.consistent, fast_lya.summary()


def test_turbofan_uncertain_ideal_values_follow_15_16():
    """Ω* ≠ 0: Λ and Ω_P* from (15)–(16) with Ψ*ᵀ = A⁻¹B(I + Ω*ᵀA⁻¹B)⁻¹Ω*ᵀA⁻¹."""
    ctrl, plant, res = turbofan_run("uncertain", t_end=6.0, record_every=10)
    d, Om = ctrl.design, plant.Omega
    assert np.abs(Om).max() > 0.1
    Ai = np.linalg.inv(d.A)
    Psi_T = Ai @ d.B @ np.linalg.inv(np.eye(2) + Om.T @ Ai @ d.B) @ Om.T @ Ai
    BPL = (Ai - Psi_T) @ d.B @ d.M
    BPL_OmT = (Ai - Psi_T) @ d.B @ d.M @ Om.T - Psi_T @ d.B @ d.M @ d.B_pinv @ d.A
    lya = lyapunov(res, ctrl, plant)
    ip = lya.ideal
    np.testing.assert_allclose(d.B_P @ ip.Lambda, BPL, atol=1e-12)
    np.testing.assert_allclose(d.B_P @ ip.Lambda @ ip.Omega_P.T, BPL_OmT, atol=1e-10)
    dKx, dKr = bomac.ideal_gains(d, Om)
    np.testing.assert_allclose(ip.dK_x, dKx, atol=1e-10)
    np.testing.assert_allclose(ip.dK_r, dKr, atol=1e-10)
    assert np.all(np.isfinite(lya.V)) and np.all(lya.V >= 0) and lya.bound_holds


# ----------------------------------------------------------------------------
# Remark 3's rank condition
# ----------------------------------------------------------------------------


def test_ideal_gains_warn_when_m_below_n():
    *_, d, Om = m_below_n_case()
    with pytest.warns(bomac.MatchingWarning, match=r"rank 2 < n = 3") as rec:
        dKx, dKr = bomac.ideal_gains(d, Om)
    X = np.linalg.solve(d.A + d.B @ Om.T, d.B @ d.M)
    res = np.linalg.norm(X @ (d.K_x + dKx) - (d.Am / d.eps - d.A_P))
    assert res > 1e-3 and f"{res:.3g}" in str(rec[0].message)
    assert dKx.shape == (2, 3) and dKr.shape == (2, 2)  # still returned, as before


def test_ideal_gains_silent_for_the_paper_case():
    d = bomac.presets.turbofan("slc").controller.design
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        bomac.ideal_gains(d, np.zeros((2, 2)))
        bomac.ideal_gains(d, bomac.presets.uncertainty_omega(d.A, d.B))


# ----------------------------------------------------------------------------
# bad input
# ----------------------------------------------------------------------------


def test_bad_input_names_the_argument():
    case = bomac.presets.turbofan("slc", t_end=0.02)
    res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt)
    ocm = bomac.presets.turbofan("slc", controller="ocm", t_end=0.02).controller
    with pytest.raises(bomac.InvalidInputError, match="^controller") as err:
        lyapunov(res, ocm, case.plant)
    assert err.value.name == "controller"
    ctrl1, plant1, res1 = scalar_case(T=0.01)
    with pytest.raises(bomac.InvalidInputError, match="^result") as err:
        lyapunov(res1, case.controller, case.plant)
    with pytest.raises(bomac.InvalidInputError, match="^plant") as err:
        lyapunov(res, case.controller, plant1)
    with pytest.raises(bomac.InvalidInputError, match="^controller"):
        lyapunov(res, case.controller.replace(theta_max=10.0), case.plant)
    with pytest.raises(bomac.InvalidInputError, match="lambda_bounds"):
        lyapunov(res, case.controller.replace(lambda_bounds=(0.1, 10.0)), case.plant)
    with pytest.raises(bomac.InvalidInputError, match="^plant"):
        lyapunov(res, case.controller, case.plant.replace(noise_std=1e-3))
