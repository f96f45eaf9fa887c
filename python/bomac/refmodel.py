"""A reference model that the plant can match exactly.

The matching conditions (19), B K_x = Aₘ − A and B K_r = Bₘ, hold exactly
only when Aₘ − A and Bₘ lie in the range of B. Choosing Aₘ = A + B K for a
state feedback K (pole placement or LQR) and Bₘ = B K_r makes them hold by
construction; K_r then sets the DC gain from r to y = C xₘ to I.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ._checks import as_matrix, as_vector, require_spd
from .errors import invalid

__all__ = ["reference_model"]


def reference_model(
    A: Any, B: Any, C: Any = None, *, poles: Any = None, Q: Any = None, R: Any = None
) -> tuple[np.ndarray, np.ndarray]:
    """(Aₘ, Bₘ) with exact model matching and unit DC gain from r to C xₘ.

    Aₘ = A + B K, with K by pole placement (``poles``) or LQR (``Q``, ``R``;
    the default, with Q = I and R = I), and Bₘ = B K_r with
    K_r = (C (−Aₘ)⁻¹ B)⁺, so C (−Aₘ)⁻¹ Bₘ = I. Then K_x = K and K_r solve (19)
    exactly, so :func:`bomac.design` matches without a least-squares warning.

    Parameters
    ----------
    A : (n, n) array_like
        Nominal plant matrix.
    B : (n, m) array_like
        Nominal input matrix; (A, B) must be controllable.
    C : (q, n) array_like, optional
        Tracked outputs (default I, which needs m ≥ n); q ≤ m.
    poles : (n,) array_like, optional
        Closed-loop poles of Aₘ (complex ones in conjugate pairs; a pole may
        repeat at most rank(B) times).
    Q, R : array_like or float, optional
        LQR weights (n×n state, m×m input; scalars mean scalar·I). Ignored
        with ``poles``.

    Returns
    -------
    Am : (n, n) ndarray
        Hurwitz reference-model matrix.
    Bm : (n, q) ndarray
        Reference-model input matrix, one column per command.

    Raises
    ------
    InvalidInputError
        (A, B) not controllable, more outputs than inputs, poles not in the
        open left half plane, or C (−Aₘ)⁻¹ B of rank below q (a zero of the
        plant at s = 0: the outputs cannot all be held at a constant command).

    Examples
    --------
    >>> import numpy as np, bomac
    >>> A = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [-1.0, -2.0, -3.0]])
    >>> B = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    >>> C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    >>> Am, Bm = bomac.reference_model(A, B, C, poles=[-2.0, -3.0, -4.0])
    >>> np.round(np.sort(np.linalg.eigvals(Am).real), 6).tolist()
    [-4.0, -3.0, -2.0]
    >>> (np.round(C @ np.linalg.solve(-Am, Bm), 10) + 0.0).tolist()
    [[1.0, 0.0], [0.0, 1.0]]
    """
    A = as_matrix("A", A)
    n = A.shape[0]
    A = as_matrix("A", A, (n, n))
    B = as_matrix("B", B, (n, None))
    m = B.shape[1]
    C = np.eye(n) if C is None else as_matrix("C", C, (None, n))
    q = C.shape[0]
    if q > m:
        raise invalid(
            "C",
            f"has q = {q} outputs but B has only m = {m} inputs: at most m "
            f"outputs can follow independent commands"
            + (" (give C to choose which)" if q == n else ""),
        )
    _require_controllable(A, B)
    K = _feedback(A, B, poles, Q, R)
    Am = A + B @ K
    if np.max(np.linalg.eigvals(Am).real) >= 0:
        raise invalid("poles", "the closed loop A + B K is not Hurwitz")
    G0 = C @ np.linalg.solve(-Am, B)
    if np.linalg.matrix_rank(G0) < q:
        raise invalid(
            "C",
            "C (-Am)^-1 B has rank below q: the plant has a zero at s = 0, "
            "so these outputs cannot all hold a constant command",
        )
    K_r = np.linalg.pinv(G0)
    return Am, B @ K_r


def _require_controllable(A: np.ndarray, B: np.ndarray) -> None:
    n = A.shape[0]
    blocks, AkB = [], B
    for _ in range(n):
        blocks.append(AkB)
        AkB = A @ AkB
    rank = np.linalg.matrix_rank(np.hstack(blocks))
    if rank < n:
        raise invalid(
            "B",
            f"(A, B) is not controllable (controllability matrix rank {rank} "
            f"< n = {n}): no state feedback places every pole",
        )


def _feedback(A: np.ndarray, B: np.ndarray, poles: Any, Q: Any, R: Any) -> np.ndarray:
    """State feedback K (u = K x) by pole placement or LQR."""
    n, m = B.shape
    if poles is not None:
        p = np.atleast_1d(np.asarray(poles))
        if p.shape != (n,) or not np.all(np.isfinite(p)):
            raise invalid("poles", f"expected {n} finite poles, got {p.tolist()}")
        if np.any(p.real >= 0):
            raise invalid("poles", f"must all have negative real parts, got {p.tolist()}")
        p = p if np.iscomplexobj(p) else as_vector("poles", p, n)
        try:
            import scipy.signal  # on first use: it takes half a second to import

            placed = scipy.signal.place_poles(A, B, p)
        except ValueError as exc:
            raise invalid("poles", f"cannot be placed: {exc}") from None
        return -placed.gain_matrix
    Qm = as_matrix("Q", 1.0 if Q is None else Q, (n, n), identity_size=n)
    Rm = as_matrix("R", 1.0 if R is None else R, (m, m), identity_size=m)
    require_spd("Q", Qm)
    require_spd("R", Rm)
    import scipy.linalg

    X = scipy.linalg.solve_continuous_are(A, B, Qm, Rm)
    return -np.linalg.solve(Rm, B.T @ X)
