"""The ideal gains of Remark 3 (bomac.ideal_gains) when B_P Λ is rank
deficient: when the MatchingWarning is issued, what it says, the tolerance
it uses, and the argument checks.

Rank-short cases with a known residual are built by hand: n = m = 2 with a
dead second actuator (Λ = diag(1, 0)), so B_P Λ = [v 0] has rank 1. With
M = −20·I, A_P = A⁻¹BMB⁻¹A = −20·I, and Am = ε(A_P + B_PΛ K) puts Am/ε − A_P
in the range of B_P Λ (eigenvalues −20 and −20 + k·v: Hurwitz for k·v < 20).
Bm = ε(B_PΛ L + δw) with w a unit vector orthogonal to v leaves exactly δ
of (21)'s second residual; the first is zero.
"""

import warnings

import numpy as np
import pytest

import bomac
from bomac._checks import LruCache
from bomac._design import MATCHING_TOLERANCE, matching21_residual
from reference_numpy import ref_ideal_gains

A = np.array([[-2.0, 1.0], [0.5, -3.0]])
B = np.array([[1.0, 0.2], [0.3, 1.0]])
EPS = 0.1
OMEGA = 0.1 * np.array([[1.0, 2.0], [-1.0, 0.5]])
DEAD = np.diag([1.0, 0.0])  # the second actuator has no effect


def reduced_input(Lam=DEAD, Om=OMEGA):
    """B_P Λ = (A + BΛΩ*ᵀ)⁻¹ BΛ M (Lemma 1 on (14)), M = −20·I."""
    return np.linalg.solve(A + B @ Lam @ Om.T, -20.0 * B @ Lam)


def points_at_the_caller(warning):
    """The warning names the line that called ideal_gains. Under mutmut a
    trampoline frame sits in between, so there it names that instead."""
    return warning.filename == __file__ or "mutmut" in warning.filename


def m_below_n_case():
    """A random design of n = 3 states, m = 2 inputs (M = −20, ε = 0.1) and an Ω*:
    (A, B, Am, Bm, design, Ω*)."""
    rng = np.random.default_rng(3)
    A3 = -3 * np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    B3 = rng.normal(size=(3, 2))
    Am, Bm = bomac.reference_model(A3, B3, np.eye(2, 3), poles=[-4, -5, -6])
    d = bomac.design(A=A3, B=B3, M=-20.0, eps=0.1, Am=Am, Bm=Bm, Q=1.0, W=1.0)
    Om = 0.1 * rng.normal(size=(3, 2))
    return A3, B3, Am, Bm, d, Om


def rank_short_case(am_gain, ell, delta):
    """Design with Am/ε − A_P = am_gain·v vᵀ/|v|² and Bm/ε = ℓ·v + δ·w."""
    X = reduced_input()
    v = X[:, 0]
    w = np.array([v[1], -v[0]]) / np.linalg.norm(v)
    K = np.vstack([am_gain * v / (v @ v), np.zeros(2)])
    Am = EPS * (-20.0 * np.eye(2) + X @ K)
    Bm = EPS * (ell * v + delta * w)[:, None]
    d = bomac.design(A=A, B=B, M=-20.0, eps=EPS, Am=Am, Bm=Bm, Q=1.0, W=1.0)
    # (21)'s scale: max(1, max|Am/ε − A_P|, max|Bm|/ε), from the construction
    scale = max(1.0, np.abs(X @ K).max(), np.abs(ell * v + delta * w).max())
    return d, X, scale


def test_rank_short_but_matching_gains_are_exact_and_silent():
    d, X, _ = rank_short_case(-200.0, 0.5, 0.0)
    assert np.linalg.matrix_rank(X) == 1
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        dKx, dKr = bomac.ideal_gains(d, OMEGA, DEAD)
    res = matching21_residual(d, X, dKx, dKr)
    assert max(res) < 1e-12


@pytest.mark.parametrize(
    "am_gain, ell",
    [
        (0.0, 0.02),  # every term below 1: the scale is 1
        (-200.0, 0.2),  # max|Am/ε − A_P| = 180 sets it
        (0.0, 4.0),  # max|Bm|/ε = 50 sets it
    ],
    ids=["one", "Am", "Bm"],
)
@pytest.mark.parametrize("factor", [0.9, 1.1])
def test_the_warning_starts_above_the_tolerance_times_the_scale(am_gain, ell, factor):
    delta = factor * MATCHING_TOLERANCE * max(1.0, 180.0 if am_gain else 12.5 * ell)
    d, X, scale = rank_short_case(am_gain, ell, delta)
    assert delta == pytest.approx(factor * MATCHING_TOLERANCE * scale, rel=1e-6)
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        dKx, dKr = bomac.ideal_gains(d, OMEGA, DEAD)
    res = matching21_residual(d, X, dKx, dKr)
    assert res[0] < 1e-12 and res[1] == pytest.approx(delta, rel=1e-5)
    caught = [w for w in rec if issubclass(w.category, bomac.MatchingWarning)]
    assert len(caught) == (1 if factor > 1 else 0)
    if caught:
        text = str(caught[0].message)
        assert text.startswith("Remark 3: B_P Λ has rank 1 < n = 2 (not of full row rank)")
        assert text.endswith(f"‖B_PΛ(K_r + ΔK_r*) − Bm/ε‖ = {delta:.3g}")
        assert points_at_the_caller(caught[0])


def test_m_below_n_warns_with_the_residuals_of_the_reference_gains():
    A3, B3, Am, Bm, d, Om = m_below_n_case()
    with pytest.warns(bomac.MatchingWarning) as rec:
        dKx, dKr = bomac.ideal_gains(d, Om)
    rx, rr, X = ref_ideal_gains(A3, B3, -20.0, 0.1, Am, Bm, Om)
    np.testing.assert_allclose(dKx, rx, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(dKr, rr, rtol=1e-9, atol=1e-12)
    res_x = np.linalg.norm(X @ (d.K_x + rx) - (Am / 0.1 - d.A_P))
    res_r = np.linalg.norm(X @ (d.K_r + rr) - Bm / 0.1)
    np.testing.assert_allclose(matching21_residual(d, X, dKx, dKr), (res_x, res_r), rtol=1e-9)
    text = str(rec[0].message)
    assert "rank 2 < n = 3" in text
    assert f"(Am/ε − A_P)‖ = {res_x:.3g}, " in text and text.endswith(f"= {res_r:.3g}")
    assert points_at_the_caller(rec[0])


def test_a_scalar_lambda_means_scalar_times_identity():
    d, _, _ = rank_short_case(-200.0, 0.5, 0.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bomac.MatchingWarning)
        got = bomac.ideal_gains(d, OMEGA, 0.5)
        want = bomac.ideal_gains(d, OMEGA, 0.5 * np.eye(2))
    for g, w in zip(got, want):
        np.testing.assert_array_equal(g, w)


@pytest.mark.parametrize(
    "args, name, text",
    [
        ((np.zeros((2, 1)),), "Omega", "expected shape (2, 2), got (2, 1)"),
        ((OMEGA, np.eye(3)), "Lambda", "expected shape (2, 2), got (3, 3)"),
        (
            (np.zeros((2, 2)), np.zeros(2)),
            "Lambda",
            "must be a 2-D matrix, got 1-D with shape (2,)",
        ),
        (
            (np.linalg.solve(B, -A).T,),  # A + BΩ*ᵀ = 0
            "Omega",
            "A + BΛΩ*ᵀ is singular: the reduced model (16) does not exist for this uncertainty",
        ),
    ],
)
def test_ideal_gains_refusals_name_the_argument(args, name, text):
    d, _, _ = rank_short_case(-200.0, 0.5, 0.0)
    with pytest.raises(bomac.InvalidInputError) as info:
        bomac.ideal_gains(d, *args)
    assert info.value.name == name
    assert str(info.value) == f"{name}: {text}"


def test_lru_cache_keeps_the_most_recently_used_entries():
    cache = LruCache(2)
    calls = []

    def value(v):
        return lambda: calls.append(v) or v

    assert cache.get_or_compute(("a",), value(1)) == 1
    assert cache.get_or_compute(("b",), value(2)) == 2
    assert cache.get_or_compute(("a",), value(9)) == 1  # cached; "a" is now the newest
    assert cache.get_or_compute(("c",), value(3)) == 3  # evicts "b", the least recent
    assert cache.get_or_compute(("a",), value(9)) == 1
    assert cache.get_or_compute(("b",), value(4)) == 4  # computed again
    assert cache.get_or_compute(None, value(5)) == 5  # a None key is never cached
    assert cache.get_or_compute(None, value(6)) == 6
    assert calls == [1, 2, 3, 4, 5, 6]
