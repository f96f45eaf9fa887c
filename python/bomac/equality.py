"""Value equality of bomac's objects: contents compared, NaN equal to NaN.

The plants, controllers, cases and results compare by what they hold, not by
identity: a saved result equals its loaded copy, a controller built twice from
the same arguments equals itself. Two helpers do the comparing for every
class, so they agree on what "equal" means:

* :func:`values_equal` — arrays and numbers by value (NaN equal to NaN at the
  same place, 0.0 equal to −0.0, an int equal to the same float), mappings key
  by key, lists and tuples item by item (a list equals the tuple of the same
  items), dataclasses field by field (same class), callables by identity, and
  anything else by its own ``==``;
* :func:`content_hash` — a hash consistent with it, for the objects that are
  immutable (plants and controllers keep read-only validated copies;
  ``tests/test_immutability.py``). Results and cases can be changed in place,
  so they are unhashable.

Examples
--------
>>> import numpy as np
>>> values_equal({"A": np.array([1.0, np.nan])}, {"A": [1, float("nan")]})
True
>>> values_equal((1.0, 2.0), [1.0, 2.5])
False
>>> content_hash([0.0, np.nan]) == content_hash(np.array([-0.0, np.nan]))
True
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["values_equal", "content_hash"]

#: dtype kinds compared as numbers: bool, signed and unsigned int, float, complex.
_NUMERIC = "biufc"


def _is_dataclass_instance(value: Any) -> bool:
    return dataclasses.is_dataclass(value) and not isinstance(value, type)


def _numeric(value: Any) -> np.ndarray | None:
    """``value`` as a numeric array, or None if it is not one (strings,
    objects, ragged nestings)."""
    if isinstance(value, (str, bytes)) or value is None:
        return None
    try:
        arr = np.asarray(value)
    except (ValueError, TypeError):
        return None
    return arr if arr.dtype.kind in _NUMERIC else None


def values_equal(a: Any, b: Any) -> bool:
    """Whether ``a`` and ``b`` hold the same values (NaN-aware, see the module).

    Examples
    --------
    >>> import numpy as np
    >>> values_equal(np.eye(2), [[1.0, 0.0], [0.0, 1.0]]), values_equal(np.eye(2), 1.0)
    (True, False)
    >>> values_equal(float("nan"), np.float64("nan")), values_equal(print, print)
    (True, True)
    """
    if a is b:
        return True
    if callable(a) or callable(b):
        return False  # functions (a plant's f, h) are equal only as the same object
    if _is_dataclass_instance(a) or _is_dataclass_instance(b):
        if type(a) is not type(b):
            return False
        return all(
            values_equal(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a)
        )
    if isinstance(a, Mapping) or isinstance(b, Mapping):
        if not (isinstance(a, Mapping) and isinstance(b, Mapping)) or set(a) != set(b):
            return False
        return all(values_equal(a[k], b[k]) for k in a)
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray) or _scalar(a) or _scalar(b):
        aa, bb = _numeric(a), _numeric(b)
        if aa is not None and bb is not None:
            return aa.shape == bb.shape and bool(np.array_equal(aa, bb, equal_nan=True))
        oa, ob = np.asarray(a, dtype=object), np.asarray(b, dtype=object)
        if oa.shape != ob.shape or oa.ndim == 0:
            return oa.ndim == 0 and ob.ndim == 0 and _plain_equal(oa.item(), ob.item())
        return all(values_equal(x, y) for x, y in zip(oa.flat, ob.flat))
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(values_equal(x, y) for x, y in zip(a, b))
    return _plain_equal(a, b)


def _scalar(value: Any) -> bool:
    return isinstance(value, (bool, int, float, complex, np.generic))


def _plain_equal(a: Any, b: Any) -> bool:
    """``a == b`` as a bool (False where it cannot be decided)."""
    if _scalar(a) and _scalar(b):
        na, nb = _numeric(a), _numeric(b)
        if na is not None and nb is not None:
            return bool(np.array_equal(na, nb, equal_nan=True))
    try:
        return bool(a == b)
    except (TypeError, ValueError):
        return False


def content_hash(value: Any) -> int:
    """A hash of ``value``'s contents, equal for values :func:`values_equal`
    calls equal.

    Raises
    ------
    TypeError
        ``value`` holds something unhashable that is not an array, mapping,
        sequence or dataclass.
    """
    if callable(value) and not _is_dataclass_instance(value):
        return hash(("callable", id(value)))
    if _is_dataclass_instance(value):
        return hash(
            (
                type(value).__qualname__,
                tuple(content_hash(getattr(value, f.name)) for f in dataclasses.fields(value)),
            )
        )
    if isinstance(value, Mapping):
        return hash(frozenset((k, content_hash(v)) for k, v in value.items()))
    if isinstance(value, (np.ndarray, list, tuple)) or _scalar(value):
        arr = _numeric(value)
        if arr is not None:
            return hash(_canonical(arr))
        if isinstance(value, np.ndarray):
            return hash((value.shape, tuple(content_hash(v) for v in value.flat)))
        if isinstance(value, (list, tuple)):
            return hash(("seq", tuple(content_hash(v) for v in value)))
    return hash(value)


def _canonical(arr: np.ndarray) -> tuple[tuple[int, ...], bytes]:
    """(shape, bytes) of a numeric array with one bit pattern per value:
    float64 (complex128 only for a non-zero imaginary part), −0.0 as 0.0 and
    every NaN the same NaN."""
    if arr.dtype.kind == "c" and not np.any(arr.imag):
        arr = arr.real
    arr = arr.astype(np.complex128 if arr.dtype.kind == "c" else np.float64) + 0.0
    if arr.dtype.kind == "c":
        arr = np.where(np.isnan(arr), complex(np.nan, np.nan), arr)
    else:
        arr = np.where(np.isnan(arr), np.nan, arr)
    return arr.shape, np.ascontiguousarray(arr).tobytes()
