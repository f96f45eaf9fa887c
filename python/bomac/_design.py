"""Design quantities computed once from the nominal model ((16), (19), (39))."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from ._checks import (
    LruCache,
    as_matrix,
    as_positive,
    cache_key,
    require_full_column_rank,
    require_hurwitz,
    require_invertible,
    require_spd,
)
from .errors import MatchingWarning, invalid

__all__ = ["Design", "design", "lyapunov", "matching_gains", "ideal_gains", "check_model"]

#: Relative residual of B K_x = Am − A above which matching is reported as inexact.
MATCHING_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Design:
    """The design matrices of docs/theory.md and the model they came from.

    Attributes
    ----------
    A_P, B_P : ndarray
        Reduced-order model (16): A_P = A⁻¹ B M B⁺ A, B_P = A⁻¹ B M.
    K_x, K_r : ndarray
        Model-matching gains (19), least squares when B is not square.
    P, U : ndarray
        Lyapunov solutions (39) with Am/ε.
    B_pinv : ndarray
        B⁺ = (BᵀB)⁻¹Bᵀ.
    matching_residual : tuple of float
        ‖B K_x − (Am − A)‖_F and ‖B K_r − Bm‖_F; zero when matching is exact.
    A, B, M, eps, Am, Bm, Q, W
        The (validated, read-only) inputs of :func:`design`.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> d = bomac.design(A=-np.eye(2), B=np.eye(2), M=-1.0, eps=0.5,
    ...                  Am=-3 * np.eye(2), Bm=3 * np.eye(2), Q=1.0, W=1.0)
    >>> d.K_x.tolist(), d.K_r.tolist()
    ([[-2.0, 0.0], [0.0, -2.0]], [[3.0, 0.0], [0.0, 3.0]])
    >>> d.matching_exact, d.P.shape
    (True, (2, 2))
    """

    A: np.ndarray
    B: np.ndarray
    M: np.ndarray
    eps: float
    Am: np.ndarray
    Bm: np.ndarray
    Q: np.ndarray
    W: np.ndarray
    A_P: np.ndarray
    B_P: np.ndarray
    K_x: np.ndarray
    K_r: np.ndarray
    P: np.ndarray
    U: np.ndarray
    B_pinv: np.ndarray
    matching_residual: tuple[float, float]

    @property
    def matching_exact(self) -> bool:
        """Whether B K_x = Am − A and B K_r = Bm hold to round-off."""
        scale = max(1.0, float(np.max(np.abs(self.Am - self.A))), float(np.max(np.abs(self.Bm))))
        return max(self.matching_residual) <= MATCHING_TOLERANCE * scale


def lyapunov(F: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """The symmetric X with FᵀX + XF = −Q (F Hurwitz, Q SPD).

    Parameters
    ----------
    F : (n, n) ndarray
        Hurwitz matrix.
    Q : (n, n) ndarray
        Symmetric positive-definite right-hand side.

    Returns
    -------
    X : (n, n) ndarray
        The symmetric (positive-definite) solution.

    Examples
    --------
    >>> import numpy as np
    >>> F = np.array([[-1.0, 1.0], [0.0, -2.0]])
    >>> X = lyapunov(F, np.eye(2))
    >>> bool(np.allclose(F.T @ X + X @ F, -np.eye(2))), bool(np.allclose(X, X.T))
    (True, True)
    >>> lyapunov(-np.eye(2), 2 * np.eye(2)).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    # SciPy's linalg on first use: importing it costs a quarter second.
    from scipy.linalg import solve_continuous_lyapunov

    X = solve_continuous_lyapunov(F.T, -Q)
    return 0.5 * (X + X.T)


def check_model(A: Any, B: Any, Am: Any, Bm: Any) -> tuple[np.ndarray, ...]:
    """Validates the nominal model and reference model; returns float arrays.

    Parameters
    ----------
    A : (n, n) array_like
        Nominal plant matrix; must be invertible.
    B : (n, m) array_like
        Nominal input matrix; full column rank.
    Am : (n, n) array_like
        Hurwitz reference-model matrix.
    Bm : (n, q) array_like
        Reference-model input matrix.

    Returns
    -------
    A, B, Am, Bm : ndarray
        The inputs as 2-D float arrays.

    Raises
    ------
    InvalidInputError
        A wrong shape, a singular A, a rank-deficient B or a non-Hurwitz Am.

    Examples
    --------
    >>> A, B, Am, Bm = check_model([[-1]], [[1]], [[-2]], [[2]])
    >>> A.dtype.name, Bm.tolist()
    ('float64', [[2.0]])
    >>> try:
    ...     check_model([[-1.0]], [[1.0]], [[2.0]], [[2.0]])
    ... except ValueError:
    ...     print("Am is not Hurwitz")
    Am is not Hurwitz
    """
    A = as_matrix("A", A)
    n = A.shape[0]
    A = as_matrix("A", A, (n, n))
    require_invertible("A", A)
    B = as_matrix("B", B, (n, None))
    require_full_column_rank("B", B)
    Am = as_matrix("Am", Am, (n, n))
    require_hurwitz("Am", Am)
    Bm = as_matrix("Bm", Bm, (n, None))
    return A, B, Am, Bm


def matching_gains(A: np.ndarray, B: np.ndarray, Am: np.ndarray, Bm: np.ndarray):
    """K_x, K_r of (19) by least squares, and the residual norms.

    Parameters
    ----------
    A : (n, n) ndarray
    B : (n, m) ndarray
    Am : (n, n) ndarray
    Bm : (n, q) ndarray
        Validated model and reference model (see :func:`check_model`).

    Returns
    -------
    K_x : (m, n) ndarray
        Least-squares solution of B K_x = Am − A.
    K_r : (m, q) ndarray
        Least-squares solution of B K_r = Bm.
    residual : tuple of float
        ‖B K_x − (Am − A)‖_F and ‖B K_r − Bm‖_F (zero for exact matching).

    Examples
    --------
    >>> import numpy as np
    >>> K_x, K_r, res = matching_gains(-np.eye(2), np.eye(2), -3 * np.eye(2), 3 * np.eye(2))
    >>> K_x.tolist(), K_r.tolist(), res
    ([[-2.0, 0.0], [0.0, -2.0]], [[3.0, 0.0], [0.0, 3.0]], (0.0, 0.0))
    >>> _, _, res = matching_gains(-np.eye(2), np.ones((2, 1)), -3 * np.eye(2), 3 * np.eye(2))
    >>> res[0] > 0  # one input cannot match two states exactly
    True
    """
    K_x, *_ = np.linalg.lstsq(B, Am - A, rcond=None)
    K_r, *_ = np.linalg.lstsq(B, Bm, rcond=None)
    res = (
        float(np.linalg.norm(B @ K_x - (Am - A))),
        float(np.linalg.norm(B @ K_r - Bm)),
    )
    return K_x, K_r, res


#: Recent designs by their exact inputs: sweeps rebuild controllers that share
#: one design (only γ, κ or the Γs change), so they reuse it.
_DESIGN_CACHE = LruCache(64)


def design(A: Any, B: Any, M: Any, eps: Any, Am: Any, Bm: Any, Q: Any, W: Any) -> Design:
    """Design matrices of the BOMAL controller from the nominal model.

    Parameters
    ----------
    A : (n, n) array_like
        Nominal plant matrix; must be invertible.
    B : (n, m) array_like
        Nominal input matrix; full column rank, m ≤ n.
    M : (m, m) array_like or float
        Actuator matrix of u̇ = εM(u − v); Hurwitz. A scalar means scalar·I.
    eps : float
        Actuator time-scale ratio ε > 0.
    Am : (n, n) array_like
        Hurwitz reference-model matrix.
    Bm : (n, q) array_like
        Reference-model input matrix.
    Q, W : (n, n) array_like or float
        Symmetric positive-definite weights of the two Lyapunov equations.

    Returns
    -------
    Design
        A_P, B_P, K_x, K_r, P, U and the model.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> A = [[-6.5499, 5.5686], [0.1298, -3.7204]]
    >>> B = [[0.4829, 1.9816], [0.6643, -0.01428]]
    >>> d = bomac.design(A=A, B=B, M=-20.0, eps=0.1, Am=-10 * np.eye(2),
    ...                  Bm=10 * np.eye(2), Q=10.0, W=1850.0)
    >>> np.round(np.diag(d.P), 4).tolist(), np.round(np.diag(d.U), 4).tolist()
    ([0.05, 0.05], [9.25, 9.25])
    """
    cached = _DESIGN_CACHE.get_or_compute(
        cache_key((A, B, M, eps, Am, Bm, Q, W)), lambda: _compute_design(A, B, M, eps, Am, Bm, Q, W)
    )
    if not cached.matching_exact:
        res = cached.matching_residual
        tol = MATCHING_TOLERANCE * max(
            1.0, float(np.max(np.abs(cached.Am - cached.A))), float(np.max(np.abs(cached.Bm)))
        )
        failing = [
            cond for cond, r in (("B K_x = Am - A", res[0]), ("B K_r = Bm", res[1])) if r > tol
        ]
        warnings.warn(
            f"model matching (19) holds only in least squares: {' and '.join(failing)} "
            f"(residuals {res[0]:.3g}, {res[1]:.3g}); bomac.reference_model(A, B, C) gives "
            f"Am, Bm that match exactly",
            stacklevel=2,
        )
    # Each caller gets its own read-only arrays: the cached ones stay pristine
    # even if a caller forces its copies writable.
    return frozen_copy(cached)


def frozen_copy(d: Design) -> Design:
    """``d`` with read-only copies of its arrays: a holder that forces its
    copies writable cannot change anyone else's."""
    arrays = {}
    for f in fields(d):
        value = getattr(d, f.name)
        if isinstance(value, np.ndarray):
            value = value.copy()
            value.setflags(write=False)
        arrays[f.name] = value
    return Design(**arrays)


def _compute_design(A: Any, B: Any, M: Any, eps: Any, Am: Any, Bm: Any, Q: Any, W: Any) -> Design:
    A, B, Am, Bm = check_model(A, B, Am, Bm)
    n, m = B.shape
    M = as_matrix("M", M, (m, m), identity_size=m)
    require_hurwitz("M", M)
    eps = as_positive("eps", eps)
    Q = as_matrix("Q", Q, (n, n), identity_size=n)
    require_spd("Q", Q)
    W = as_matrix("W", W, (n, n), identity_size=n)
    require_spd("W", W)

    try:
        B_pinv = np.linalg.solve(B.T @ B, B.T)
    except np.linalg.LinAlgError:
        raise invalid(
            "B", "BᵀB is numerically singular (B too small or nearly rank deficient)"
        ) from None
    A_inv_B_M = np.linalg.solve(A, B @ M)
    A_P = A_inv_B_M @ B_pinv @ A
    B_P = A_inv_B_M
    K_x, K_r, residual = matching_gains(A, B, Am, Bm)
    with np.errstate(over="ignore"):
        F = Am / eps
    if not np.all(np.isfinite(F)) or not np.all(np.isfinite(B_pinv)):
        raise invalid(
            "eps",
            f"Am/eps overflows (eps = {eps:g}, max |Am| = "
            f"{float(np.max(np.abs(Am))):g}): rescale the model",
        )
    P = lyapunov(F, Q)
    U = lyapunov(F, W)
    # A Design is shared (cached): own copies of the inputs, all read-only.
    A, B, M, Am, Bm, Q, W = (np.array(a) for a in (A, B, M, Am, Bm, Q, W))
    for arr in (A, B, M, Am, Bm, Q, W, A_P, B_P, K_x, K_r, P, U, B_pinv):
        arr.setflags(write=False)
    return Design(
        A=A,
        B=B,
        M=M,
        eps=eps,
        Am=Am,
        Bm=Bm,
        Q=Q,
        W=W,
        A_P=A_P,
        B_P=B_P,
        K_x=K_x,
        K_r=K_r,
        P=P,
        U=U,
        B_pinv=B_pinv,
        matching_residual=residual,
    )


def ideal_gains(d: Design, Omega: Any, Lambda: Any = None) -> tuple[np.ndarray, np.ndarray]:
    """The ideal gains ΔK_x*, ΔK_r* of Remark 3 for a true uncertainty Ω*.

    With the true input effectiveness Λₜ, the reduced model's input matrix is
    B_P Λ = (A + BΛₜΩ*ᵀ)⁻¹ BΛₜ M (Lemma 1 applied to (14)); the gains are
    ΔK_x* = (B_PΛ)⁺(Am/ε − A_P) − K_x and ΔK_r* = (B_PΛ)⁺ Bm/ε − K_r.

    Remark 3's existence condition is that B_P Λ (n×m) has full row rank n,
    which needs m ≥ n; with m < n it cannot hold, and (21) is then met in
    least squares only. When the rank is short *and* the residual of (21)
    with these gains is above round-off, a :class:`~bomac.MatchingWarning`
    gives the rank and the residuals (the gains are still returned).

    Parameters
    ----------
    d : Design
    Omega : (n, m) array_like
        The true matched uncertainty Ω*.
    Lambda : (m, m) array_like, optional
        The true input effectiveness Λₜ (default I).

    Returns
    -------
    dK_x_star, dK_r_star : ndarray

    Warns
    -----
    MatchingWarning
        B_P Λ is rank deficient (always when m < n) and (21) has a residual.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> d = bomac.design(A=-np.eye(2), B=np.eye(2), M=-1.0, eps=0.5,
    ...                  Am=-2 * np.eye(2), Bm=2 * np.eye(2), Q=1.0, W=1.0)
    >>> dKx, dKr = bomac.ideal_gains(d, np.zeros((2, 2)))
    >>> bool(np.allclose(d.B_P @ (d.K_x + dKx), d.Am / d.eps - d.A_P))
    True
    """
    n, m = d.B.shape
    Omega = as_matrix("Omega", Omega, (n, m))
    Lam = np.eye(m) if Lambda is None else as_matrix("Lambda", Lambda, (m, m), identity_size=m)
    BL = d.B @ Lam
    try:
        BPL = np.linalg.solve(d.A + BL @ Omega.T, BL @ d.M)
    except np.linalg.LinAlgError:
        raise invalid(
            "Omega",
            "A + BΛΩ*ᵀ is singular: the reduced model (16) does not exist for this uncertainty",
        ) from None
    dKx, dKr = gains_for(d, BPL)
    warn_if_unmatched(d, BPL, dKx, dKr, stacklevel=3)
    return dKx, dKr


def gains_for(d: Design, BPL: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """ΔK_x*, ΔK_r* of Remark 3 for a given reduced input matrix B_P Λ (n×m),
    in least squares: (B_PΛ)⁺(Am/ε − A_P) − K_x and (B_PΛ)⁺ Bm/ε − K_r.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> d = bomac.design(A=-np.eye(1), B=np.eye(1), M=-1.0, eps=0.5,
    ...                  Am=-2 * np.eye(1), Bm=2 * np.eye(1), Q=1.0, W=1.0)
    >>> # B_P = 1, A_P = −1, K_x = −1, K_r = 2: ΔK_x* = (−4 + 1) + 1, ΔK_r* = 4 − 2
    >>> [g.tolist() for g in gains_for(d, d.B_P)]
    [[[-2.0]], [[2.0]]]
    """
    pinv = np.linalg.pinv(BPL)
    return pinv @ (d.Am / d.eps - d.A_P) - d.K_x, pinv @ d.Bm / d.eps - d.K_r


def matching21_residual(
    d: Design, BPL: np.ndarray, dKx: np.ndarray, dKr: np.ndarray
) -> tuple[float, float]:
    """‖B_PΛ(K_x + ΔK_x*) − (Am/ε − A_P)‖_F and ‖B_PΛ(K_r + ΔK_r*) − Bm/ε‖_F, (21)."""
    return (
        float(np.linalg.norm(BPL @ (d.K_x + dKx) - (d.Am / d.eps - d.A_P))),
        float(np.linalg.norm(BPL @ (d.K_r + dKr) - d.Bm / d.eps)),
    )


def warn_if_unmatched(
    d: Design, BPL: np.ndarray, dKx: np.ndarray, dKr: np.ndarray, stacklevel: int = 2
) -> None:
    """Warns (:class:`~bomac.MatchingWarning`) when Remark 3's rank condition fails
    and (21) keeps a residual above round-off."""
    n = BPL.shape[0]
    rank = int(np.linalg.matrix_rank(BPL))
    if rank == n:
        return
    res = matching21_residual(d, BPL, dKx, dKr)
    scale = max(
        1.0, float(np.max(np.abs(d.Am / d.eps - d.A_P))), float(np.max(np.abs(d.Bm))) / d.eps
    )
    if max(res) <= MATCHING_TOLERANCE * scale:
        return  # rank short, but (21) happens to hold: the gains are exact
    warnings.warn(
        f"Remark 3: B_P Λ has rank {rank} < n = {n} (not of full row rank), so the ideal "
        f"gains satisfy (21) only in least squares: residuals "
        f"‖B_PΛ(K_x + ΔK_x*) − (Am/ε − A_P)‖ = {res[0]:.3g}, "
        f"‖B_PΛ(K_r + ΔK_r*) − Bm/ε‖ = {res[1]:.3g}",
        MatchingWarning,
        stacklevel=stacklevel,
    )
