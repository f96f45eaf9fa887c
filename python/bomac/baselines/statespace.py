"""LTI state-space controllers with input ``[r; x]`` and output ``v``.

Both of the paper's baselines (the LMI gain-scheduled state feedback and the
μ-synthesis controller) end up as one of these::

    ẋ_c = A_c x_c + B_c [r; x]
    v   = C_c x_c + D_c [r; x]

``r`` (q) is the command, ``x`` (n) the measured plant state and ``v`` (m) the
actuator command.  This module depends on numpy and on bomac's errors,
validation and equality only.

Examples
--------
>>> from bomac.baselines import BaselineInputError, lmi_controller
>>> try:
...     lmi_controller([[1.0, 2.0]], [[1.0]])
... except BaselineInputError as exc:
...     print(exc, "|", exc.name, isinstance(exc, ValueError))
K_i: expected shape (1, 2), got (1, 1) | K_i True
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import as_matrix, as_positive
from ..equality import values_equal
from ..errors import InvalidInputError, invalid

__all__ = ["BaselineInputError", "LtiController"]


#: The error of a bad argument to a baseline design function: bomac's own
#: :class:`~bomac.InvalidInputError` (a :class:`ValueError` carrying ``.name``),
#: under the name earlier releases gave it.
BaselineInputError = InvalidInputError


def _check_plant(A: Any, B: Any, *, need_rank_n: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Validate the nominal plant ẋ = A x + B u for integral tracking of every state."""
    A = as_matrix("A", A)
    n = A.shape[0]
    if A.shape != (n, n) or n == 0:
        raise invalid("A", f"must be square and non-empty, got shape {A.shape}")
    B = as_matrix("B", B, (n, None), allow_empty=True)
    m = B.shape[1]
    if m == 0:
        raise invalid("B", "must have at least one column")
    if np.linalg.matrix_rank(B) < m:
        raise invalid("B", f"must have full column rank m = {m}")
    if np.linalg.matrix_rank(A) < n:
        raise invalid("A", "must be invertible")
    if need_rank_n and np.linalg.matrix_rank(B) < n:
        raise invalid(
            "B",
            f"integral action on all n = {n} states needs rank(B) = n, "
            f"but B is {n}x{m} with rank {np.linalg.matrix_rank(B)}",
        )
    return A, B


# --------------------------------------------------------------------------
@dataclass
class LtiController:
    """An LTI controller ``ẋ_c = A_c x_c + B_c [r; x]``, ``v = C_c x_c + D_c [r; x]``.

    Attributes
    ----------
    A_c, B_c, C_c, D_c:
        State-space matrices; the input is ``[r; x]`` (q + n columns of B_c and
        D_c, the command first), the output is the actuator command v (m).
    name:
        Short label, e.g. ``"lmi-ogsc"`` or ``"mu"``.
    info:
        Design details (gains, poles, achieved bounds, weights, ...).

    Examples
    --------
    A static state feedback v = −2 x + 3 r on ẋ = −x + u (no controller state):

    >>> import numpy as np
    >>> from bomac.baselines import LtiController
    >>> c = LtiController(A_c=np.zeros((0, 0)), B_c=np.zeros((0, 2)), C_c=np.zeros((1, 0)),
    ...                   D_c=[[3.0, -2.0]], name="static")
    >>> c.n_states, c.n_inputs, c.n_outputs
    (0, 2, 1)
    >>> c.output([], r=[1.0], x=[0.5]).tolist()
    [2.0]
    >>> c.poles([[-1.0]], [[1.0]]).real.tolist(), c.dc_gain([[-1.0]], [[1.0]]).tolist()
    ([-3.0], [[1.0]])
    """

    A_c: np.ndarray
    B_c: np.ndarray
    C_c: np.ndarray
    D_c: np.ndarray
    name: str = "lti"
    info: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.A_c = np.array(self.A_c, dtype=float)
        if self.A_c.size == 0:
            self.A_c = self.A_c.reshape(0, 0)
        nc = self.A_c.shape[0] if self.A_c.ndim == 2 else -1
        if self.A_c.ndim != 2 or self.A_c.shape != (nc, nc):
            raise invalid("A_c", f"must be square, got shape {self.A_c.shape}")
        self.D_c = as_matrix("D_c", self.D_c, allow_empty=True)
        m, ni = self.D_c.shape
        self.B_c = np.array(self.B_c, dtype=float).reshape(nc, ni)
        self.C_c = np.array(self.C_c, dtype=float).reshape(m, nc)
        for nm in ("A_c", "B_c", "C_c"):
            if not np.all(np.isfinite(getattr(self, nm))):
                raise invalid(nm, "must be finite (has NaN or inf)")

    def __eq__(self, other: object) -> bool:
        """Equal when the matrices, name and design details are (NaN-aware,
        :mod:`bomac.equality`); its fields can be reassigned, so it is
        unhashable."""
        if not isinstance(other, LtiController):
            return NotImplemented
        return type(self) is type(other) and values_equal(vars(self), vars(other))

    __hash__ = None  # type: ignore[assignment]

    # ---- sizes ---------------------------------------------------------
    @property
    def n_states(self) -> int:
        """Controller order."""
        return self.A_c.shape[0]

    @property
    def n_inputs(self) -> int:
        """q + n (command and plant state)."""
        return self.B_c.shape[1]

    @property
    def n_outputs(self) -> int:
        """m (actuator commands)."""
        return self.C_c.shape[0]

    def _split(self, n: int):
        q = self.n_inputs - n
        if q < 0:
            raise invalid(
                "A",
                f"the plant has n = {n} states but the controller has only {self.n_inputs} inputs",
            )
        return q, self.B_c[:, :q], self.B_c[:, q:], self.D_c[:, :q], self.D_c[:, q:]

    def _plant(self, A: Any, B: Any):
        A = as_matrix("A", A)
        n = A.shape[0]
        if A.shape != (n, n):
            raise invalid("A", f"must be square, got shape {A.shape}")
        B = as_matrix("B", B, (n, self.n_outputs))
        return A, B

    # ---- simulation helpers -------------------------------------------
    def derivative(self, x_c: Any, r: Any, x: Any) -> np.ndarray:
        """ẋ_c for controller state x_c, command r and plant state x."""
        w = np.concatenate([np.ravel(r), np.ravel(x)])
        return self.A_c @ np.ravel(x_c) + self.B_c @ w

    def output(self, x_c: Any, r: Any, x: Any) -> np.ndarray:
        """Actuator command v for controller state x_c, command r and plant state x."""
        w = np.concatenate([np.ravel(r), np.ravel(x)])
        return self.C_c @ np.ravel(x_c) + self.D_c @ w

    # ---- closed loop ---------------------------------------------------
    def closed_loop_system(self, A: Any, B: Any):
        """Closed loop with a fast actuator (u = v) on ẋ = A x + B u.

        Returns ``(A_cl, B_cl, C_cl, D_cl)`` with state ``[x; x_c]``, input r
        and output x.
        """
        A, B = self._plant(A, B)
        n = A.shape[0]
        q, B_r, B_x, D_r, D_x = self._split(n)
        nc = self.n_states
        A_cl = np.block([[A + B @ D_x, B @ self.C_c], [B_x, self.A_c]])
        B_cl = np.vstack([B @ D_r, B_r])
        C_cl = np.hstack([np.eye(n), np.zeros((n, nc))])
        D_cl = np.zeros((n, q))
        return A_cl, B_cl, C_cl, D_cl

    def closed_loop(self, A: Any, B: Any) -> np.ndarray:
        """Closed-loop state matrix (state ``[x; x_c]``) with a fast actuator u = v."""
        return self.closed_loop_system(A, B)[0]

    def closed_loop_slow_actuator(self, A: Any, B: Any, eps: float, M: Any):
        """Closed loop with the slow actuator u̇ = ε M (u − v) of the paper (2).

        Returns ``(A_cl, B_cl, C_cl, D_cl)`` with state ``[x; u; x_c]``, input r
        and output x.  The baselines were designed ignoring this actuator.
        """
        A, B = self._plant(A, B)
        n, m = B.shape
        eps = as_positive("eps", eps)
        M = as_matrix("M", M, (m, m))
        q, B_r, B_x, D_r, D_x = self._split(n)
        nc = self.n_states
        E = eps * M
        A_cl = np.block(
            [
                [A, B, np.zeros((n, nc))],
                [-E @ D_x, E, -E @ self.C_c],
                [B_x, np.zeros((nc, m)), self.A_c],
            ]
        )
        B_cl = np.vstack([np.zeros((n, q)), -E @ D_r, B_r])
        C_cl = np.hstack([np.eye(n), np.zeros((n, m + nc))])
        return A_cl, B_cl, C_cl, np.zeros((n, q))

    def poles(self, A: Any, B: Any) -> np.ndarray:
        """Closed-loop poles with a fast actuator."""
        return np.linalg.eigvals(self.closed_loop(A, B))

    def is_stable(self, A: Any, B: Any) -> bool:
        """True when every closed-loop pole (fast actuator) has negative real part."""
        return bool(np.all(self.poles(A, B).real < 0))

    def dc_gain(self, A: Any, B: Any) -> np.ndarray:
        """Closed-loop DC gain from r to x with a fast actuator: −C_cl A_cl⁻¹ B_cl.

        Equal to I for a controller with integral action on every state (and a
        stable closed loop).
        """
        A_cl, B_cl, C_cl, D_cl = self.closed_loop_system(A, B)
        return D_cl - C_cl @ np.linalg.solve(A_cl, B_cl)

    def controller_dc_gain(self) -> np.ndarray:
        """DC gain of the controller itself (inf entries where it integrates)."""
        if self.n_states == 0:
            return self.D_c.copy()
        try:
            return self.D_c - self.C_c @ np.linalg.solve(self.A_c, self.B_c)
        except np.linalg.LinAlgError:
            return np.full(self.D_c.shape, np.inf)
