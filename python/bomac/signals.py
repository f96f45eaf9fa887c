"""Names, units and physical scales of a plant's outputs and inputs.

bomac integrates normalised deviations from trim. A signal's *scale* (its
design value) turns one into physical units: value = scale·(1 + x) for a
plotted signal and error = scale·(y − r) for an index. Without names, units
and scales a plant's signals are ``y1…yq`` and ``u1…um`` in normalised units,
and every label says so.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import invalid
from .validation import as_vector

__all__ = ["Signals", "NORMALISED"]

#: The unit label of a signal that has no physical unit.
NORMALISED = "normalised"


@dataclass(frozen=True)
class Signals:
    """Names, units and scales of one group of signals (outputs or inputs).

    Attributes
    ----------
    names : tuple of str
        One distinct name per signal.
    units : tuple of str
        Physical unit per signal (``"normalised"`` when none was given).
    scale : tuple of float
        Design value per signal, > 0 (1 when none was given).

    Examples
    --------
    >>> s = Signals.make("output", 2)
    >>> s.names, s.units, s.physical
    (('y1', 'y2'), ('normalised', 'normalised'), False)
    >>> s.label(0)
    'y1 (normalised)'
    >>> Signals.make("output", 1, names=["N_f"], units=["rpm"], scale=[10065.0]).label(0)
    'N_f (rpm)'
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    scale: tuple[float, ...]

    @classmethod
    def make(
        cls,
        kind: str,
        count: int,
        names: Sequence[str] | None = None,
        units: Sequence[str] | None = None,
        scale: Any = None,
    ) -> Signals:
        """Validated signals; ``kind`` ("output" or "input") names the arguments.

        Default names are ``y1…`` for outputs and ``u1…`` for inputs; default
        units are normalised, default scale 1.
        """
        prefix = "y" if kind == "output" else "u"
        name_arg, unit_arg, scale_arg = f"{kind}_names", f"{kind}_units", f"{kind}_scale"
        names_t = (
            tuple(f"{prefix}{i + 1}" for i in range(count))
            if names is None
            else _strings(name_arg, names, count)
        )
        if len(set(names_t)) != len(names_t):
            raise invalid(name_arg, f"names must be distinct, got {list(names_t)}")
        units_t = (NORMALISED,) * count if units is None else _strings(unit_arg, units, count)
        if scale is None:
            scale_t = (1.0,) * count
        else:
            arr = as_vector(scale_arg, scale, count)
            if np.any(arr <= 0):
                raise invalid(scale_arg, f"must all be > 0, got {arr.tolist()}")
            scale_t = tuple(float(v) for v in arr)
        return cls(names_t, units_t, scale_t)

    def __len__(self) -> int:
        return len(self.names)

    @property
    def physical(self) -> bool:
        """Whether any signal has a physical unit."""
        return any(u != NORMALISED for u in self.units)

    @property
    def scale_array(self) -> np.ndarray:
        """The scales as a float array."""
        return np.array(self.scale, dtype=float)

    def label(self, i: int) -> str:
        """``"name (unit)"`` of signal i, for axes and tables."""
        return f"{self.names[i]} ({self.units[i]})"

    def unit(self, i: int, times_s: int = 0) -> str:
        """Signal i's unit, times s^times_s (for IAE, ITAE)."""
        base = self.units[i]
        if times_s == 0:
            return base
        return f"{base}·s" if times_s == 1 else f"{base}·s^{times_s}"


def _strings(name: str, value: Any, count: int) -> tuple[str, ...]:
    if isinstance(value, (str, bytes)):
        raise invalid(name, f"must be a sequence of {count} strings, not one string")
    try:
        items = tuple(value)
    except TypeError:
        raise invalid(
            name, f"must be a sequence of {count} strings, got {type(value).__name__}"
        ) from None
    if not all(isinstance(s, str) and s for s in items):
        raise invalid(name, f"must be non-empty strings, got {list(items)!r}")
    if len(items) != count:
        raise invalid(name, f"expected {count} entries, got {len(items)}")
    return items
