"""reference_model: exact model matching (19) and unit DC gain for any
controllable plant with at least as many inputs as outputs."""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import bomac


def random_plant(seed, n, m, q):
    rng = np.random.default_rng(seed)
    A = rng.normal(size=(n, n))  # need not be stable: K stabilises it
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(q, n))
    return A, B, C


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 5), data=st.data())
def test_random_controllable_plants_match_exactly(seed, n, data):
    m = data.draw(st.integers(1, n))
    q = data.draw(st.integers(1, m))
    A, B, C = random_plant(seed, n, m, q)
    use_poles = data.draw(st.booleans())
    poles = -np.linspace(1.0, 3.0, n) if use_poles else None
    Am, Bm = bomac.reference_model(A, B, C, poles=poles)
    assert np.max(np.linalg.eigvals(Am).real) < 0
    if use_poles:
        np.testing.assert_allclose(
            np.sort(np.linalg.eigvals(Am).real), np.sort(poles), rtol=1e-6, atol=1e-8
        )
    # Unit DC gain from r to y_m = C x_m.
    dc = C @ np.linalg.solve(-Am, Bm)
    np.testing.assert_allclose(dc, np.eye(q), atol=1e-8)
    # (19) holds exactly: the least-squares gains leave no residual.
    Bp = np.linalg.pinv(B)
    K_x, K_r = Bp @ (Am - A), Bp @ Bm
    scale = max(1.0, np.abs(Am - A).max(), np.abs(Bm).max())
    assert np.abs(B @ K_x - (Am - A)).max() < 1e-10 * scale
    assert np.abs(B @ K_r - Bm).max() < 1e-10 * scale


def test_design_with_it_gives_no_matching_warning_but_a_bad_model_warns_once():
    A = np.array([[-2.0, 1.0, 0.0], [0.5, -3.0, 1.0], [0.0, 0.4, -1.5]])
    B = np.array([[1.0, 0.0], [0.2, 0.5], [0.0, 1.0]])
    C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    Am, Bm = bomac.reference_model(A, B, C, Q=5.0, R=0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = bomac.design(A=A, B=B, M=-20.0, eps=0.1, Am=Am, Bm=Bm, Q=10.0, W=100.0)
    assert d.matching_exact
    with pytest.warns(UserWarning) as rec:
        bomac.design(
            A=A, B=B, M=-20.0, eps=0.1, Am=-5 * np.eye(3), Bm=5 * np.eye(3)[:, :2], Q=10.0, W=100.0
        )
    assert len(rec) == 1
    msg = str(rec[0].message)
    assert "B K_x = Am - A" in msg and "bomac.reference_model" in msg


def test_lqr_is_the_default_and_matches_scipy():
    import scipy.linalg

    A = np.array([[0.0, 1.0], [2.0, -1.0]])
    B = np.array([[0.0], [1.0]])
    C = np.array([[1.0, 0.0]])
    Am, _ = bomac.reference_model(A, B, C)
    X = scipy.linalg.solve_continuous_are(A, B, np.eye(2), np.eye(1))
    np.testing.assert_allclose(Am, A - B @ B.T @ X, atol=1e-12)


@pytest.mark.parametrize(
    "A, B, C, kw, match",
    [
        (np.diag([-1.0, -2.0]), np.array([[1.0], [0.0]]), None, {}, r"^C: has q = 2 outputs"),
        (
            np.diag([-1.0, -2.0]),
            np.array([[1.0], [0.0]]),
            np.array([[1.0, 1.0]]),
            {},
            r"^B: \(A, B\) is not controllable",
        ),
        (
            np.array([[0.0, 1.0], [0.0, 0.0]]),
            np.array([[0.0], [1.0]]),
            np.array([[1.0, 0.0]]),
            dict(poles=[-1.0, 1.0]),
            r"^poles: must all have negative real parts",
        ),
        (
            np.array([[0.0, 1.0], [0.0, 0.0]]),
            np.array([[0.0], [1.0]]),
            np.array([[1.0, 0.0]]),
            dict(poles=[-1.0]),
            r"^poles: expected 2",
        ),
        (
            np.array([[0.0, 1.0], [0.0, 0.0]]),
            np.array([[0.0], [1.0]]),
            np.array([[0.0, 1.0]]),
            {},
            r"^C: C \(-Am\)\^-1 B has rank below q",
        ),
        (
            np.array([[0.0, 1.0], [0.0, 0.0]]),
            np.array([[0.0], [1.0]]),
            np.array([[1.0, 0.0]]),
            dict(Q=-1.0),
            r"^Q: must be positive definite",
        ),
    ],
)
def test_impossible_requests_are_clear_errors(A, B, C, kw, match):
    with pytest.raises(bomac.InvalidInputError, match=match):
        bomac.reference_model(A, B, C, **kw)
