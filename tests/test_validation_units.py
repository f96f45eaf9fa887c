"""The checks of bomac._checks and the design helpers called directly,
outside the design cache: thresholds met exactly and the refusals' names and
messages."""

import numpy as np
import pytest

import bomac
from bomac import _checks as validation
from bomac._design import lyapunov, matching_gains


def refusal(call, *args):
    with pytest.raises(bomac.InvalidInputError) as info:
        call(*args)
    return info.value.name, str(info.value)


def test_require_spd_refuses_a_non_square_matrix_by_name():
    assert refusal(validation.require_spd, "Q", np.ones((2, 3))) == (
        "Q",
        "Q: must be square, got shape (2, 3)",
    )


@pytest.mark.parametrize(
    "entries, symmetric",
    [
        # asymmetry allowed: 1e-10 · max(1, max |W|)
        ((1.0, 0.5e-10), True),
        ((1.0, 1e-10), True),  # exactly the allowance
        ((1.0, 1.5e-10), False),
        ((100.0, 0.5e-8), True),  # the allowance grows with the entries
        ((100.0, 1.5e-8), False),
    ],
)
def test_require_spd_allows_an_asymmetry_of_1e_10_relative(entries, symmetric):
    diag, off = entries
    W = np.array([[diag, off], [0.0, diag]])
    if symmetric:
        validation.require_spd("W", W)
    else:
        assert refusal(validation.require_spd, "W", W) == ("W", "W: must be symmetric")


def test_as_nonnegative_and_as_vector_refusals():
    assert refusal(validation.as_nonnegative, "gamma", -1) == (
        "gamma",
        "gamma: must be >= 0, got -1.0",
    )
    assert refusal(validation.as_vector, "x0", [1.0, 2.0], 3) == (
        "x0",
        "x0: expected 3 values, got 2",
    )


def test_lyapunov_solves_its_equation():
    F = np.array([[-2.0, 1.0, 0.0], [0.0, -3.0, 0.5], [0.2, 0.0, -1.0]])
    Q = np.array([[2.0, 0.1, 0.0], [0.1, 1.0, 0.0], [0.0, 0.0, 3.0]])
    X = lyapunov(F, Q)
    np.testing.assert_allclose(F.T @ X + X @ F, -Q, atol=1e-12)
    np.testing.assert_array_equal(X, X.T)
    assert np.all(np.linalg.eigvalsh(X) > 0)


def test_matching_gains_are_the_least_squares_solutions_with_their_residuals():
    rng = np.random.default_rng(5)
    A = -2.0 * np.eye(3) + 0.3 * rng.normal(size=(3, 3))
    B = rng.normal(size=(3, 2))
    Am, Bm = -4.0 * np.eye(3), rng.normal(size=(3, 2))
    K_x, K_r, res = matching_gains(A, B, Am, Bm)
    pinv = np.linalg.pinv(B)
    np.testing.assert_allclose(K_x, pinv @ (Am - A), atol=1e-12)
    np.testing.assert_allclose(K_r, pinv @ Bm, atol=1e-12)
    # residual: the part of Am − A and Bm outside the range of B
    P = np.eye(3) - B @ pinv
    np.testing.assert_allclose(
        res, (np.linalg.norm(P @ (Am - A)), np.linalg.norm(P @ Bm)), rtol=1e-9
    )
    assert min(res) > 0.1


def test_as_matrix_refuses_a_scalar_without_a_size_in_these_words():
    with pytest.raises(bomac.InvalidInputError) as err:
        validation.as_matrix("X", 3.0)
    assert str(err.value) == "X: must be a 2-D matrix, got a scalar" and err.value.name == "X"


def test_a_scalar_times_identity_is_read_only():
    G = validation.as_matrix("G", 2.0, (2, 2), identity_size=2)
    np.testing.assert_array_equal(G, 2.0 * np.eye(2))
    assert not G.flags.writeable


@pytest.mark.parametrize("shape", [(0, 2), (2, 0)])
def test_as_matrix_refuses_an_empty_matrix_unless_allowed(shape):
    with pytest.raises(bomac.InvalidInputError) as err:
        validation.as_matrix("X", np.zeros(shape))
    assert str(err.value) == f"X: must not be empty, got shape {shape}"
    assert validation.as_matrix("X", np.zeros(shape), allow_empty=True).shape == shape


def test_as_real_passes_a_number_through_and_names_what_it_refuses():
    assert validation.as_real("k", 2) == 2.0 and isinstance(validation.as_real("k", 2), float)
    assert validation.as_real("k", np.array(-1.5)) == -1.5
    with pytest.raises(bomac.InvalidInputError) as err:
        validation.as_real("k", True)
    assert err.value.name == "k"


def test_cache_key_is_the_exact_input_and_none_for_objects_and_bools():
    key = validation.cache_key((np.eye(2), 3.0))
    assert key == (("<f8", (2, 2), np.eye(2).tobytes()), ("<f8", (), np.float64(3.0).tobytes()))
    assert validation.cache_key((np.eye(2), True)) is None
    assert validation.cache_key((np.array([1, "a"], dtype=object),)) is None
