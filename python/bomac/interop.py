"""python-control in and out: a ``control.StateSpace`` as a plant or design
model, and a result as a ``control.TimeResponseData``.

python-control is optional (``pip install 'bomac[control]'``); without it
these raise :class:`~bomac.errors.MissingDependencyError`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from .errors import MissingDependencyError, invalid

__all__ = ["statespace_matrices", "require_control"]

INSTALL_HINT = "pip install 'bomac[control]'"


def require_control(what: str) -> Any:
    """The ``control`` module, or :class:`MissingDependencyError` naming the extra."""
    try:
        import control
    except ImportError:
        raise MissingDependencyError(
            f"{what} needs python-control: {INSTALL_HINT}", ("control",)
        ) from None
    return control


def statespace_matrices(
    sys: Any,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[str, ...], tuple[str, ...]]:
    """(A, B, C, output labels, input labels) of a continuous ``control.StateSpace``.

    Raises
    ------
    InvalidInputError
        ``sys`` is not a continuous-time state-space system, or its D is not 0
        (bomac's plants have no direct feedthrough from u to y).
    """
    control = require_control("a control.StateSpace plant")
    if not isinstance(sys, control.StateSpace):
        raise invalid("sys", f"must be a control.StateSpace, got {type(sys).__name__}")
    if sys.dt not in (0, None):
        raise invalid("sys", f"must be continuous-time (dt = 0), got dt = {sys.dt}")
    D = np.asarray(sys.D, dtype=float)
    if np.any(D != 0):
        raise invalid(
            "sys", f"D must be 0 (no feedthrough from u to y), got max |D| = {np.abs(D).max():g}"
        )
    A, B, C = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C))
    return A, B, C, tuple(sys.output_labels), tuple(sys.input_labels)
