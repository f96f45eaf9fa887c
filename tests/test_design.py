"""bomac._design's model-matching check (19) and the model checks before it.

Cases with a known matching residual are built by hand: n = 2 states, one
input B = e₁, so B K_x can only reach the first row. Am = −4·I and
A = Am − D with D = [[d, 0], [δ_x, 0]] leave exactly δ_x of ‖B K_x − (Am − A)‖;
Bm = [[b], [δ_r]] leaves δ_r of ‖B K_r − Bm‖. The warning's tolerance is
MATCHING_TOLERANCE · max(1, max|Am − A|, max|Bm|), and d or b sets that scale.
"""

import importlib
import warnings

import numpy as np
import pytest

import bomac
from bomac._checks import require_invertible
from bomac._design import MATCHING_TOLERANCE, check_model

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


def points_at_the_caller(warning):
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
        assert points_at_the_caller(rec[0])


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
