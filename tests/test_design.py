"""bomac._design: the model-matching check (19) and the model checks before it,
and the ideal gains of Remark 3 (bomac.ideal_gains) when B_P Λ is rank
deficient: when the MatchingWarning is issued, what it says, the tolerance it
uses, and the argument checks.
"""

import importlib
import warnings

import numpy as np
import pytest

import bomac
from bomac._checks import LruCache, require_invertible
from bomac._design import MATCHING_TOLERANCE, check_model, matching21_residual
from builders import m_below_n_case
from reference_numpy import ref_ideal_gains

# --------------------------------------------------------------------------------------
# The model-matching check (19) and the model checks before it.
#
# Cases with a known matching residual are built by hand: n = 2 states, one
# input B = e₁, so B K_x can only reach the first row. Am = −4·I and
# A = Am − D with D = [[d, 0], [δ_x, 0]] leave exactly δ_x of ‖B K_x − (Am − A)‖;
# Bm = [[b], [δ_r]] leaves δ_r of ‖B K_r − Bm‖. The warning's tolerance is
# MATCHING_TOLERANCE · max(1, max|Am − A|, max|Bm|), and d or b sets that scale.


AM = -4.0 * np.eye(2)
B1 = np.array([[1.0], [0.0]])


def design_with(d, b, dx, dr):
    """The design of the hand-built case and the warnings it issued."""
    A = AM - np.array([[d, 0.0], [dx, 0.0]])
    Bm = np.array([[b], [dr]])
    with warnings.catch_warnings(record=True) as rec:
        warnings.simplefilter("always")
        des = bomac.design(A=A, B=B1, M=-20.0, eps=0.1, Am=AM, Bm=Bm, Q=1.0, W=1.0)  # CALL
    return des, rec


#: The line of design_with's call to bomac.design, where the warning must point.
CALL_LINE = next(
    i for i, line in enumerate(open(__file__, encoding="utf-8"), 1) if line.endswith("# CALL\n")
)


def points_at_the_design_call(warning):
    """The warning names the line that called design (stacklevel 2: not a line
    of design, not the test that called design_with). Under mutmut a
    trampoline frame sits in between, so there it names that instead."""
    if "mutmut" in warning.filename:
        return True
    return warning.filename == __file__ and warning.lineno == CALL_LINE


@pytest.mark.parametrize(
    "d, b, scale",
    [(0.5, 0.5, 1.0), (50.0, 0.5, 50.0), (0.5, 30.0, 30.0)],
    ids=["one", "Am-A", "Bm"],
)
@pytest.mark.parametrize("factor", [0.9, 1.1])
@pytest.mark.parametrize("which", ["K_x", "K_r"])
def test_the_matching_warning_starts_above_the_tolerance_times_the_scale(
    d, b, scale, factor, which
):
    delta = factor * MATCHING_TOLERANCE * scale
    dx, dr = (delta, 0.0) if which == "K_x" else (0.0, delta)
    des, rec = design_with(d, b, dx, dr)
    np.testing.assert_allclose(des.matching_residual, (dx, dr), rtol=1e-6, atol=1e-15)
    assert des.matching_exact == (factor < 1)
    assert len(rec) == (1 if factor > 1 else 0)
    if rec:
        cond = "B K_x = Am - A" if which == "K_x" else "B K_r = Bm"
        assert issubclass(rec[0].category, UserWarning)
        assert str(rec[0].message) == (
            f"model matching (19) holds only in least squares: {cond} "
            f"(residuals {dx:.3g}, {dr:.3g}); bomac.reference_model(A, B, C) gives "
            f"Am, Bm that match exactly"
        )
        assert points_at_the_design_call(rec[0])


def test_the_warning_names_both_conditions_when_both_fail():
    _, rec = design_with(0.5, 0.5, 2e-3, 3e-3)
    assert len(rec) == 1
    assert str(rec[0].message).startswith(
        "model matching (19) holds only in least squares: B K_x = Am - A and B K_r = Bm "
        "(residuals 0.002, 0.003)"
    )


def test_an_exact_match_designs_silently():
    _, rec = design_with(0.5, 0.5, 0.0, 0.0)
    assert rec == []


@pytest.mark.parametrize(
    "A, B, name, text",
    [
        (np.ones((2, 3)), B1, "A", "expected shape (2, 2), got (2, 3)"),
        (AM, np.ones((3, 1)), "B", "expected shape (2, any), got (3, 1)"),
    ],
    ids=["A-not-square", "B-rows"],
)
def test_check_model_names_the_wrong_shape(A, B, name, text):
    with pytest.raises(bomac.InvalidInputError) as err:
        check_model(A, B, AM, np.eye(2))
    assert err.value.name == name and text in str(err.value)


def test_require_invertible_refuses_a_non_square_matrix_by_name():
    with pytest.raises(bomac.InvalidInputError) as err:
        require_invertible("X", np.ones((2, 3)))
    assert err.value.name == "X" and "must be square, got shape (2, 3)" in str(err.value)


def test_require_invertible_accepts_condition_1e12_and_refuses_just_above():
    # cond(diag(1, s)) = 1/s exactly: 1e12 is the last accepted value.
    require_invertible("X", np.diag([1.0, 1e-12]))
    assert np.linalg.cond(np.diag([1.0, 1e-12])) == 1e12
    above = np.diag([1.0, 1.0 / (1e12 + 0.5)])
    assert 1e12 < np.linalg.cond(above) <= 1e12 + 1
    with pytest.raises(bomac.InvalidInputError, match="must be invertible; condition number"):
        require_invertible("X", above)


@pytest.mark.parametrize(
    "d, b, scale",
    [(0.5, 0.5, 1.0), (50.0, 0.5, 50.0), (0.5, 30.0, 30.0)],
    ids=["one", "Am-A", "Bm"],
)
@pytest.mark.parametrize("which", ["K_x", "K_r"])
def test_the_warning_lists_only_the_condition_past_the_scaled_tolerance(d, b, scale, which):
    # One residual at 1.1x the scaled tolerance, the other at 0.7x: only the
    # first is named (each term of the scale matters, and the 1 in it).
    over, under = 1.1 * MATCHING_TOLERANCE * scale, 0.7 * MATCHING_TOLERANCE * scale
    dx, dr = (over, under) if which == "K_x" else (under, over)
    _, rec = design_with(d, b, dx, dr)
    cond = "B K_x = Am - A" if which == "K_x" else "B K_r = Bm"
    assert len(rec) == 1
    assert str(rec[0].message).startswith(
        f"model matching (19) holds only in least squares: {cond} (residuals"
    )


def test_the_design_keeps_its_weights_and_the_pseudo_inverse():
    des, _ = design_with(0.5, 0.5, 0.0, 0.0)
    np.testing.assert_array_equal(des.Q, np.eye(2))
    np.testing.assert_array_equal(des.W, np.eye(2))
    np.testing.assert_allclose(des.B_pinv, np.linalg.pinv(B1), rtol=1e-15)


def test_equal_inputs_design_once(monkeypatch):
    module = importlib.import_module("bomac._design")
    calls = []
    compute = module._compute_design

    def counted(*args):
        calls.append(1)
        return compute(*args)

    monkeypatch.setattr(module, "_compute_design", counted)
    args = dict(A=AM - np.diag([0.123, 0.0]), B=B1, M=-20.0, eps=0.1, Am=AM, Bm=B1, Q=1.0, W=1.0)
    first = bomac.design(**args)
    second = bomac.design(**{k: np.copy(v) for k, v in args.items()})
    assert len(calls) == 1
    np.testing.assert_array_equal(first.P, second.P)


def test_a_vanishing_b_is_refused_by_name():
    with pytest.raises(bomac.InvalidInputError) as err:
        bomac.design(A=AM, B=[[1e-200], [0.0]], M=-20.0, eps=0.1, Am=AM, Bm=B1, Q=1.0, W=1.0)
    assert str(err.value) == (
        "B: BᵀB is numerically singular (B too small or nearly rank deficient)"
    )


def test_an_overflowing_am_over_eps_is_refused_without_a_numpy_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(bomac.InvalidInputError) as err:
            bomac.design(A=AM, B=B1, M=-20.0, eps=1e-310, Am=AM, Bm=B1, Q=1.0, W=1.0)
    assert err.value.name == "eps"
    assert str(err.value) == (
        "eps: Am/eps overflows (eps = 1e-310, max |Am| = 4): rescale the model"
    )


# --------------------------------------------------------------------------------------
# The ideal gains of Remark 3 (bomac.ideal_gains) when B_P Λ is rank
# deficient: when the MatchingWarning is issued, what it says, the tolerance
# it uses, and the argument checks.
#
# Rank-short cases with a known residual are built by hand: n = m = 2 with a
# dead second actuator (Λ = diag(1, 0)), so B_P Λ = [v 0] has rank 1. With
# M = −20·I, A_P = A⁻¹BMB⁻¹A = −20·I, and Am = ε(A_P + B_PΛ K) puts Am/ε − A_P
# in the range of B_P Λ (eigenvalues −20 and −20 + k·v: Hurwitz for k·v < 20).
# Bm = ε(B_PΛ L + δw) with w a unit vector orthogonal to v leaves exactly δ
# of (21)'s second residual; the first is zero.


A = np.array([[-2.0, 1.0], [0.5, -3.0]])
B = np.array([[1.0, 0.2], [0.3, 1.0]])
EPS = 0.1
OMEGA = 0.1 * np.array([[1.0, 2.0], [-1.0, 0.5]])
DEAD = np.diag([1.0, 0.0])  # the second actuator has no effect


def reduced_input(Lam=DEAD, Om=OMEGA):
    """B_P Λ = (A + BΛΩ*ᵀ)⁻¹ BΛ M (Lemma 1 on (14)), M = −20·I."""
    return np.linalg.solve(A + B @ Lam @ Om.T, -20.0 * B @ Lam)


def points_at_the_ideal_gains_call(warning):
    """The warning names the line that called ideal_gains. Under mutmut a
    trampoline frame sits in between, so there it names that instead."""
    return warning.filename == __file__ or "mutmut" in warning.filename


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
        assert points_at_the_ideal_gains_call(caught[0])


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
    assert points_at_the_ideal_gains_call(rec[0])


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
