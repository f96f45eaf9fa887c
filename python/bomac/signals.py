"""Names, units, trims and scales of a plant's outputs and inputs.

bomac integrates normalised deviations from trim. A signal's *trim* (its
physical value at the trim, default 0) and *scale* (the physical value of one
normalised unit, default 1) turn one into physical units: value = trim +
scale·y for a plotted or tabulated signal, error = scale·(y − r) for an index
(the trim cancels). Percentages are of the signal's *reference* value
(default the scale): 100·scale·|y − r|/reference. Without names, units, trims
and scales a plant's signals are ``y1…yq`` and ``u1…um`` in normalised units,
and every label says so.

The paper's turbofan (its (47)) is normalised by its full-thrust design
values with the trim at full thrust, so there trim = scale = the design
value and value = design·(1 + y).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ._checks import as_vector
from .errors import invalid

__all__ = ["Signals", "NORMALISED"]

#: The unit label of a signal that has no physical unit.
NORMALISED = "normalised"


@dataclass(frozen=True)
class Signals:
    """Names, units, trims and scales of one group of signals (outputs or inputs).

    A normalised value y of signal i is ``trim[i] + scale[i]·y`` in its
    physical unit; a percentage of it is of ``reference[i]``.

    Attributes
    ----------
    names : tuple of str
        One distinct name per signal.
    units : tuple of str
        Physical unit per signal (``"normalised"`` when none was given).
    scale : tuple of float
        Physical value of one normalised unit per signal, > 0 (1 when none
        was given).
    trim : tuple of float
        Physical value at the trim (y = 0) per signal (0 when none was given).
    reference : tuple of float
        The value percentages are of, > 0 (the scale when none was given).

    Examples
    --------
    >>> s = Signals.make("output", 2)
    >>> s.names, s.units, s.physical, s.trim, s.reference
    (('y1', 'y2'), ('normalised', 'normalised'), False, (0.0, 0.0), (1.0, 1.0))
    >>> s.label(0)
    'y1 (normalised)'
    >>> nf = Signals.make("output", 1, names=["N_f"], units=["rpm"], scale=[10065.0],
    ...                   trim=[10065.0])
    >>> nf.label(0), nf.to_physical([0.0, -0.3]).tolist()
    ('N_f (rpm)', [10065.0, 7045.5])
    >>> roll = Signals.make("output", 1, names=["phi"], units=["deg"], scale=[57.29578])
    >>> roll.to_physical([0.0]).tolist(), roll.to_normalised([57.29578]).tolist()
    ([0.0], [1.0])
    """

    names: tuple[str, ...]
    units: tuple[str, ...]
    scale: tuple[float, ...]
    trim: tuple[float, ...] = ()
    reference: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        # A Signals saved before trims and references existed has neither.
        if not self.trim:
            object.__setattr__(self, "trim", (0.0,) * len(self.names))
        if not self.reference:
            object.__setattr__(self, "reference", tuple(self.scale))

    @classmethod
    def make(
        cls,
        kind: str,
        count: int,
        names: Sequence[str] | None = None,
        units: Sequence[str] | None = None,
        scale: Any = None,
        trim: Any = None,
        reference: Any = None,
    ) -> Signals:
        """Validated signals; ``kind`` ("output" or "input") names the arguments.

        Default names are ``y1…`` for outputs and ``u1…`` for inputs; default
        units are normalised, default scale 1, default trim 0, default
        reference the scale.
        """
        prefix = "y" if kind == "output" else "u"
        name_arg, unit_arg, scale_arg = f"{kind}_names", f"{kind}_units", f"{kind}_scale"
        trim_arg, ref_arg = f"{kind}_trim", f"{kind}_reference"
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
        if trim is None:
            trim_t = (0.0,) * count
        else:
            trim_t = tuple(float(v) for v in as_vector(trim_arg, trim, count))
        if reference is None:
            ref_t = scale_t
        else:
            arr = as_vector(ref_arg, reference, count)
            if np.any(arr <= 0):
                raise invalid(ref_arg, f"must all be > 0, got {arr.tolist()}")
            ref_t = tuple(float(v) for v in arr)
        return cls(names_t, units_t, scale_t, trim_t, ref_t)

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

    @property
    def trim_array(self) -> np.ndarray:
        """The trims as a float array."""
        return np.array(self.trim, dtype=float)

    @property
    def reference_array(self) -> np.ndarray:
        """The reference values (what percentages are of) as a float array."""
        return np.array(self.reference, dtype=float)

    @property
    def reference_is_scale(self) -> bool:
        """Whether every percentage is of the signal's scale (the default)."""
        return self.reference == self.scale

    def to_physical(self, y: Any, i: int | None = None) -> np.ndarray:
        """Normalised values in physical units, trim + scale·y.

        ``y`` has one column per signal (its last axis), or, with ``i``, is
        signal i alone (any shape).
        """
        arr = np.asarray(y, dtype=float)
        if i is not None:
            return self.trim[i] + self.scale[i] * arr
        return self.trim_array + self.scale_array * arr

    def to_normalised(self, value: Any, i: int | None = None) -> np.ndarray:
        """Physical values as normalised ones, (value − trim)/scale (the
        inverse of :meth:`to_physical`)."""
        arr = np.asarray(value, dtype=float)
        if i is not None:
            return (arr - self.trim[i]) / self.scale[i]
        return (arr - self.trim_array) / self.scale_array

    def percent_of(self, i: int) -> str:
        """What signal i's percentages are of, for tables: e.g.
        ``"% of 10065 rpm"``."""
        return f"% of {self.reference[i]:g} {self.units[i]}"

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
