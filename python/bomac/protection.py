"""Limit protection between the controller and the actuator, as an engine's
FADEC does it (docs/theory.md, "Limit protection"): limit regulators and
schedules on a plant's monitored outputs z, combined by min–max selection,
and pseudo-control hedging so the adaptive law does not wind up against them.

Any plant with monitored outputs can carry a :class:`Protection`
(:meth:`bomac.Plant.with_protection`); the engine's documented default is
:func:`bomac.engine.default_protection`. The limiters run in the Rust core,
once per integration step (one control frame), and a run records which
limiter owns each input (``SimulationResult.limiter``).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .errors import invalid

__all__ = ["Regulator", "Schedule", "Protection"]

_SIDES = ("upper", "lower")
_KINDS = ("max", "min")


@dataclass(frozen=True)
class Regulator:
    """A limit regulator: keeps monitored output ``output`` at or below
    (``kind="max"``) or at or above (``kind="min"``) ``limit`` by bounding
    input ``input`` from one ``side``.

    Its candidate command is u ± gain·margin, with margin = limit − z (max)
    or z − limit (min), + for an upper bound and − for a lower one: an
    integrating regulator through the slow actuator (2) that holds the limit
    exactly in steady state and takes over without a bump.

    Parameters
    ----------
    name : str
    input : str or int
        The input it bounds (a name of the plant's inputs, or an index).
    output : str or int
        The monitored output it watches (a label of the plant's
        ``monitored_labels`` or its name before " (", or an index).
    limit : float
        In the monitored output's units.
    kind : {"max", "min"}
    gain : float
        Normalised input per unit of margin, > 0.
    side : {"upper", "lower"}
        Which bound of the input it sets: an upper bound where raising the
        input pushes z toward its limit (fuel against T₄), a lower one where
        lowering it does (nozzle area against fan surge margin).

    Examples
    --------
    >>> Regulator("T_4 max", input="W_f", output="T_4", limit=1750.0, kind="max",
    ...           gain=1e-3, side="upper").kind
    'max'
    """

    name: str
    input: str | int
    output: str | int
    limit: float
    kind: str
    gain: float
    side: str

    def __post_init__(self) -> None:
        _check_name(self.name)
        if self.kind not in _KINDS:
            raise invalid(
                "protection", f"{self.name}: kind must be 'max' or 'min', got {self.kind!r}"
            )
        _check_side(self.name, self.side)
        if not np.isfinite(self.limit):
            raise invalid("protection", f"{self.name}: limit must be finite, got {self.limit}")
        if not (np.isfinite(self.gain) and self.gain > 0):
            raise invalid(
                "protection", f"{self.name}: gain must be finite and > 0, got {self.gain}"
            )


@dataclass(frozen=True)
class Schedule:
    """A schedule: input ``input`` bounded, in physical units, by
    table(z[x_output]) · z[p_output] (or by table(z[x_output]) alone).

    The bound is converted to the normalised input with the plant's input
    trim and scale (physical = trim + scale·u). The engine's acceleration
    and deceleration schedules are of this kind: fuel flow ≤ (W_f/P₃)_max ·
    P₃ as a function of corrected core speed.

    Parameters
    ----------
    name : str
    input : str or int
    x_output : str or int
        The monitored output the table is read at.
    x, y : sequence of float
        The table: increasing breakpoints and their values (linear between,
        held beyond).
    side : {"upper", "lower"}
    p_output : str or int, optional
        A monitored output the table's value is multiplied by.

    Examples
    --------
    >>> s = Schedule("accel", input="W_f", x_output="corrected N_c", x=[60.0, 100.0],
    ...              y=[4e-3, 5e-3], side="upper", p_output="P_3")
    >>> s.x, s.side
    ((60.0, 100.0), 'upper')
    """

    name: str
    input: str | int
    x_output: str | int
    x: Sequence[float]
    y: Sequence[float]
    side: str
    p_output: str | int | None = None

    def __post_init__(self) -> None:
        _check_name(self.name)
        _check_side(self.name, self.side)
        xs = np.asarray(self.x, dtype=float).ravel()
        ys = np.asarray(self.y, dtype=float).ravel()
        if xs.size == 0 or xs.size != ys.size:
            raise invalid(
                "protection",
                f"{self.name}: x and y need the same number of points, at least one "
                f"(got {xs.size} and {ys.size})",
            )
        if not (np.all(np.isfinite(xs)) and np.all(np.isfinite(ys)) and np.all(np.diff(xs) > 0)):
            raise invalid("protection", f"{self.name}: x must increase and x, y be finite")
        object.__setattr__(self, "x", tuple(float(v) for v in xs))
        object.__setattr__(self, "y", tuple(float(v) for v in ys))


@dataclass(frozen=True)
class Protection:
    """The limiters of one plant, and whether the adaptive law is hedged.

    Parameters
    ----------
    regulators : sequence of Regulator
    schedules : sequence of Schedule
    hedge : bool, default True
        Pseudo-control hedging (docs/theory.md): the reference model moves
        by the law's own estimate of the effect of what the limits took,
        and the law adapts on the command the actuator achieved.

    Examples
    --------
    >>> p = Protection([Regulator("z max", 0, 0, 1.0, "max", 0.5, "upper")])
    >>> p.names, p.hedge
    (('z max',), True)
    """

    regulators: Sequence[Regulator] = ()
    schedules: Sequence[Schedule] = ()
    hedge: bool = True
    _names: tuple[str, ...] = field(init=False, repr=False)

    def __post_init__(self) -> None:
        regs, scheds = tuple(self.regulators), tuple(self.schedules)
        for r in regs:
            if not isinstance(r, Regulator):
                raise invalid("protection", f"regulators must be Regulator, got {type(r).__name__}")
        for s in scheds:
            if not isinstance(s, Schedule):
                raise invalid("protection", f"schedules must be Schedule, got {type(s).__name__}")
        names = tuple(r.name for r in regs) + tuple(s.name for s in scheds)
        if len(set(names)) != len(names):
            raise invalid("protection", f"limiter names must be distinct, got {list(names)}")
        object.__setattr__(self, "regulators", regs)
        object.__setattr__(self, "schedules", scheds)
        object.__setattr__(self, "hedge", bool(self.hedge))
        object.__setattr__(self, "_names", names)

    @property
    def names(self) -> tuple[str, ...]:
        """Limiter names in the order of ``SimulationResult.limiter``."""
        return self._names

    def apply_to(self, plant: Any, core: Any) -> Any:
        """The plant's core with these limiters (names resolved on ``plant``)."""
        labels = tuple(getattr(plant, "monitored_labels", ()))
        inputs = plant.inputs
        regs = [
            (
                r.name,
                _index(r.name, "input", r.input, inputs.names),
                _index(r.name, "output", r.output, labels),
                float(r.limit),
                r.kind == "max",
                float(r.gain),
                r.side,
            )
            for r in self.regulators
        ]
        scheds = []
        for s in self.schedules:
            j = _index(s.name, "input", s.input, inputs.names)
            p = None if s.p_output is None else _index(s.name, "p_output", s.p_output, labels)
            trim = float(getattr(inputs, "trim", (0.0,) * len(inputs))[j])
            scale = float(inputs.scale[j])
            x_out = _index(s.name, "x_output", s.x_output, labels)
            scheds.append((s.name, j, x_out, p, list(s.x), list(s.y), trim, scale, s.side))
        return core.with_protection(regs, scheds, self.hedge)


def _check_name(name: Any) -> None:
    if not isinstance(name, str) or not name:
        raise invalid("protection", f"a limiter needs a non-empty name, got {name!r}")


def _check_side(name: str, side: Any) -> None:
    if side not in _SIDES:
        raise invalid("protection", f"{name}: side must be 'upper' or 'lower', got {side!r}")


def _index(name: str, what: str, key: str | int, labels: Sequence[str]) -> int:
    """Index of ``key`` among ``labels`` ("T_4" matches "T_4 (K)")."""
    if isinstance(key, (int, np.integer)) and not isinstance(key, bool):
        if not 0 <= int(key) < len(labels):
            raise invalid("protection", f"{name}: {what} {key} out of range (0…{len(labels) - 1})")
        return int(key)
    for i, label in enumerate(labels):
        if key == label or label.split(" (")[0] == key:
            return i
    raise invalid("protection", f"{name}: {what} {key!r} is not one of {list(labels)}")
