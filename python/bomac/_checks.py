"""Input checks shared by every public entry point (docs/theory.md, "Conventions").

Each helper converts to a float64 array and raises
:class:`~bomac.errors.InvalidInputError` naming the argument when the value
is unusable.
"""

from __future__ import annotations

import numbers
from typing import Any

import numpy as np

from . import _native
from .errors import invalid

__all__ = [
    "GRID_TOL",
    "HOLDS",
    "as_hold",
    "as_error_signal",
    "whole_number",
    "whole_steps",
    "as_array",
    "as_float64",
    "as_matrix",
    "as_vector",
    "as_real",
    "as_positive",
    "as_int",
    "as_nonnegative",
    "require_hurwitz",
    "require_spd",
    "require_invertible",
    "require_full_column_rank",
    "cache_key",
    "LruCache",
]


#: Relative tolerance of a time on the step grid: t_end within GRID_TOL·max(1, t_end)
#: of k·dt is k steps (floating-point sums of dt are not exact multiples).
GRID_TOL = 1e-9

#: How a command is held inside a step, as the core names them (docs/theory.md,
#: "Integration"): linear between samples, or held at the earlier one.
HOLDS: tuple[str, ...] = _native.HOLDS


def whole_number(x: float) -> int | None:
    """round(x) when x ≥ 1 is within ``GRID_TOL``·max(1, x) of it, else None
    (a ratio of two steps)."""
    k = int(round(x)) if np.isfinite(x) else 0
    return k if k >= 1 and abs(x - k) <= GRID_TOL * max(1.0, abs(x)) else None


def whole_steps(span: float, dt: float) -> int | None:
    """The number k ≥ 1 of steps dt in ``span`` when k·dt is within
    ``GRID_TOL``·max(1, span) s of it, else None (a time on the step grid)."""
    k = int(round(span / dt)) if np.isfinite(span / dt) else 0
    return k if k >= 1 and abs(k * dt - span) <= GRID_TOL * max(1.0, span) else None


def as_hold(hold: Any) -> str:
    """A hold mode, one of :data:`HOLDS`, checked by the core (its rule, its words)."""
    return _native.check_hold(hold)


def as_error_signal(error: Any) -> str:
    """A sweep's error signal, ``"command"`` or ``"reference"``, checked by the core."""
    return _native.check_error_signal(error)


def _as_float_array(
    name: str, value: Any, allow_inf: bool = False, check_values: bool = True
) -> np.ndarray:
    if value is None:
        raise invalid(name, "is required, got None")
    if isinstance(value, (bool, np.bool_)):
        raise invalid(name, "must be numeric, got a bool")
    try:
        arr = np.asarray(value)
    except Exception as exc:  # ragged lists and the like
        raise invalid(name, f"cannot be read as a numeric array ({exc})") from None
    if arr.dtype == object or not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
        raise invalid(name, f"must be numeric, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        if np.any(np.imag(arr) != 0):
            raise invalid(name, "must be real, got complex values")
        arr = np.real(arr)
    # A private, read-only copy (0-d scalars stay 0-d): the caller's array can
    # change later without silently changing, or bypassing the checks of, a
    # plant or controller that was validated and built from it.
    arr = np.array(arr, dtype=np.float64, order="C", copy=True)
    arr.setflags(write=False)
    if not check_values:
        return arr
    if arr.size and np.any(np.isnan(arr)):
        raise invalid(name, "contains NaN or infinite values" if not allow_inf else "contains NaN")
    if arr.size and not allow_inf and not np.all(np.isfinite(arr)):
        raise invalid(name, "contains NaN or infinite values")
    return arr


def as_array(name: str, value: Any, allow_inf: bool = False) -> np.ndarray:
    """A finite (or, with ``allow_inf``, non-NaN) real float64 array of any shape."""
    return _as_float_array(name, value, allow_inf)


def as_float64(name: str, value: Any) -> np.ndarray:
    """A real float64 array of any shape, its values unchecked: for the core,
    which checks them (the actuator's, ``bomac.Actuator``)."""
    return _as_float_array(name, value, check_values=False)


def as_matrix(
    name: str,
    value: Any,
    shape: tuple[int | None, int | None] | None = None,
    *,
    identity_size: int | None = None,
    allow_empty: bool = False,
) -> np.ndarray:
    """A finite float64 matrix of the given shape (``None`` = any size).

    With ``identity_size``, a scalar means scalar·I of that size (the
    python-control convention for weights). ``allow_empty`` accepts a zero
    dimension (a controller without states), still of the exact shape.
    """
    arr = _as_float_array(name, value)
    if arr.ndim == 0:
        if identity_size is None:
            raise invalid(name, "must be a 2-D matrix, got a scalar")
        arr = float(arr) * np.eye(identity_size)
        arr.setflags(write=False)
    if arr.ndim != 2:
        raise invalid(name, f"must be a 2-D matrix, got {arr.ndim}-D with shape {arr.shape}")
    if shape is not None:
        rows, cols = shape
        if (rows is not None and arr.shape[0] != rows) or (
            cols is not None and arr.shape[1] != cols
        ):
            want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
            raise invalid(name, f"expected shape {want}, got {arr.shape}")
    if (arr.shape[0] == 0 or arr.shape[1] == 0) and not allow_empty:
        raise invalid(name, f"must not be empty, got shape {arr.shape}")
    return arr


def as_vector(name: str, value: Any, length: int | None = None) -> np.ndarray:
    """A finite float64 1-D array of the given length."""
    arr = _as_float_array(name, value)
    if arr.ndim != 1:
        raise invalid(name, f"must be a 1-D array, got shape {arr.shape}")
    if length is not None and arr.shape[0] != length:
        raise invalid(name, f"expected {length} values, got {arr.shape[0]}")
    return arr


def _as_scalar(name: str, value: Any) -> float:
    if isinstance(value, (bool, np.bool_)) or not isinstance(
        value, (numbers.Real, np.floating, np.integer)
    ):
        arr = np.asarray(value) if value is not None else None
        if arr is None or arr.ndim != 0 or arr.dtype.kind not in "iuf":
            raise invalid(name, f"must be a real number, got {value!r}")
        value = arr.item()
    out = float(value)
    if not np.isfinite(out):
        raise invalid(name, f"must be finite, got {out}")
    return out


def as_real(name: str, value: Any) -> float:
    """A finite float (ints and 0-d arrays accepted, bools refused)."""
    return _as_scalar(name, value)


def as_int(name: str, value: Any, minimum: int = 0, maximum: int | None = None) -> int:
    """An integer in [minimum, maximum] (a bool or a float, even 2.0, is refused).

    Examples
    --------
    >>> as_int("workers", 2, minimum=1, maximum=1024)
    2
    >>> as_int("seed", -1)
    Traceback (most recent call last):
    ...
    bomac._core.InvalidInputError: seed: must be an integer >= 0, got -1
    """
    ok = not isinstance(value, (bool, np.bool_)) and isinstance(value, (int, np.integer))
    if ok and value >= minimum and (maximum is None or value <= maximum):
        return int(value)
    want = f"in [{minimum}, {maximum}]" if maximum is not None else f">= {minimum}"
    raise invalid(name, f"must be an integer {want}, got {value!r}")


def as_positive(name: str, value: Any) -> float:
    """A finite float > 0."""
    out = _as_scalar(name, value)
    if out <= 0:
        raise invalid(name, f"must be > 0, got {out}")
    return out


def as_nonnegative(name: str, value: Any) -> float:
    """A finite float ≥ 0."""
    out = _as_scalar(name, value)
    if out < 0:
        raise invalid(name, f"must be >= 0, got {out}")
    return out


def require_hurwitz(name: str, mat: np.ndarray) -> None:
    """All eigenvalues strictly in the left half-plane."""
    worst = float(np.max(np.linalg.eigvals(mat).real))
    if not worst < 0:
        raise invalid(
            name,
            f"must be Hurwitz (all eigenvalues with negative real part); "
            f"largest real part is {worst:.6g}",
        )


def require_spd(name: str, mat: np.ndarray) -> None:
    """Symmetric (to 1e-10 relative) and positive definite."""
    if mat.shape[0] != mat.shape[1]:
        raise invalid(name, f"must be square, got shape {mat.shape}")
    scale = max(1.0, float(np.max(np.abs(mat))))
    if np.max(np.abs(mat - mat.T)) > 1e-10 * scale:
        raise invalid(name, "must be symmetric")
    smallest = float(np.min(np.linalg.eigvalsh(mat)))
    if not smallest > 0:
        raise invalid(name, f"must be positive definite; smallest eigenvalue is {smallest:.6g}")


def require_invertible(name: str, mat: np.ndarray) -> None:
    """Square and well conditioned enough to invert (cond < 1e12)."""
    if mat.shape[0] != mat.shape[1]:
        raise invalid(name, f"must be square, got shape {mat.shape}")
    cond = np.linalg.cond(mat)
    if not np.isfinite(cond) or cond > 1e12:
        raise invalid(name, f"must be invertible; condition number is {cond:.3g}")


def require_full_column_rank(name: str, mat: np.ndarray) -> None:
    """rank = number of columns ≤ number of rows."""
    rows, cols = mat.shape
    if cols > rows:
        raise invalid(
            name, f"must have at most as many columns as rows (m <= n), got shape {mat.shape}"
        )
    rank = np.linalg.matrix_rank(mat)
    if rank < cols:
        raise invalid(name, f"must have full column rank {cols}, got rank {rank}")


def cache_key(values: tuple[Any, ...]) -> tuple | None:
    """Exact-input key of a validation cache, or None for an input not to cache.

    The key holds each input's dtype, shape and bytes, so equal keys mean
    equal inputs. Bools are never cached: validation refuses ``True`` but
    accepts a 0-d bool array, and both would share one key.
    """
    parts = []
    for value in values:
        if isinstance(value, (bool, np.bool_)):
            return None
        try:
            arr = np.asarray(value)
        except Exception:  # noqa: BLE001 - uncachable input: validation will report it
            return None
        if arr.dtype == object:
            return None
        parts.append((arr.dtype.str, arr.shape, arr.tobytes()))
    return tuple(parts)


class LruCache:
    """A small thread-safe least-recently-used cache of validated values.

    Sweeps rebuild thousands of controllers from the same inputs; validating
    them again (symmetry, eigenvalues, Lyapunov solves) was most of the cost.
    Keys come from :func:`cache_key`; a ``None`` key is never cached.

    Examples
    --------
    >>> c = LruCache(2)
    >>> c.get_or_compute(("a",), lambda: 1), c.get_or_compute(("a",), lambda: 2)
    (1, 1)
    """

    def __init__(self, size: int) -> None:
        import threading
        from collections import OrderedDict

        self._size = size
        self._items: OrderedDict[tuple, Any] = OrderedDict()
        self._lock = threading.Lock()

    def get_or_compute(self, key: tuple | None, compute: Any) -> Any:
        """The cached value for ``key``, or ``compute()`` (cached under it)."""
        if key is None:
            return compute()
        with self._lock:
            if key in self._items:
                self._items.move_to_end(key)  # least recently used goes first
                return self._items[key]
        value = compute()  # outside the lock: a slow validation blocks no one
        with self._lock:
            self._items[key] = value
            while len(self._items) > self._size:
                self._items.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every cached value (benchmarks time the uncached work)."""
        with self._lock:
            self._items.clear()
