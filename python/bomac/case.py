"""A ready-to-run case: plant, controller, command and step, for any plant.

The names, units and physical scales of the outputs and inputs belong to the
plant (:class:`bomac.signals.Signals`); a case only reads them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from .controllers import Controller
from .equality import values_equal
from .plant import ActuatedPlant
from .signals import Signals

__all__ = ["Case"]


@dataclass(kw_only=True)
class Case:
    """A plant, a controller and a command on one time grid.

    Attributes
    ----------
    plant : Plant, FunctionPlant or engine plant
        The true plant; its ``outputs`` and ``inputs`` give names and units.
    controller : Controller
        The controller flying it.
    dt : float
        Integration step, s.
    t, r : ndarray
        Time grid (N+1,) and command (N+1, q) sampled on it.
    name : str
        What the case is called in tables and figure titles.
    hold : str
        Command hold used by :meth:`simulate` ("linear" or "zero").
    x0 : ndarray or None
        Initial state used by :meth:`simulate` (None = 0).
    condition, scenario : str
        Labels for reports (default: ``name`` and "custom").
    scale : float
        A flight-condition scale factor, 1 unless a preset sets it.
    source : str
        Where the case came from (a file name, or "<api>").
    paper : bool
        Whether this is the paper's turbofan case (only then do reports
        compare with the paper's tables).

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=-np.eye(1), B=np.eye(1), M=-20.0, eps=0.1)
    >>> ctrl = bomac.Fixed(A=-np.eye(1), B=np.eye(1), Am=-2 * np.eye(1), Bm=2 * np.eye(1))
    >>> t, r = bomac.commands.step(dt=0.01, t_end=1.0, t_step=0.1, amplitude=1.0)
    >>> case = bomac.Case(plant=plant, controller=ctrl, dt=0.01, t=t, r=r, name="lag")
    >>> case.output_names, case.condition, case.simulate().y.shape
    (('y1',), 'lag', (101, 1))
    """

    plant: ActuatedPlant
    controller: Controller
    dt: float
    t: np.ndarray
    r: np.ndarray
    name: str = "case"
    hold: str = "linear"
    x0: np.ndarray | None = None
    condition: str = ""
    scenario: str = "custom"
    scale: float = 1.0
    source: str = "<api>"
    paper: bool = False

    def __post_init__(self) -> None:
        if not self.condition:
            self.condition = self.name

    def __eq__(self, other: object) -> bool:
        """Equal when of the same class with equal fields: plant and
        controller by their contents, t, r and x0 by value (NaN-aware;
        :mod:`bomac.equality`). A case's fields can be reassigned, so cases
        are unhashable."""
        if not isinstance(other, Case):
            return NotImplemented
        return values_equal(self, other)  # field by field, same class only

    __hash__ = None  # type: ignore[assignment]

    @property
    def outputs(self) -> Signals:
        """Names, units and scales of the tracked outputs."""
        return self.plant.outputs

    @property
    def inputs(self) -> Signals:
        """Names, units and scales of the actuator inputs."""
        return self.plant.inputs

    @property
    def output_names(self) -> tuple[str, ...]:
        return self.plant.outputs.names

    @property
    def input_names(self) -> tuple[str, ...]:
        return self.plant.inputs.names

    @property
    def design_x(self) -> np.ndarray:
        """Physical scale (design value) of each tracked output."""
        return self.plant.outputs.scale_array

    @property
    def design_u(self) -> np.ndarray:
        """Physical scale (design value) of each actuator input."""
        return self.plant.inputs.scale_array

    def simulate(self, **kwargs: Any):
        """:func:`bomac.simulate` of this case, with its ``hold`` and ``x0``.

        Keyword arguments override them (and pass others through).
        """
        from ._simulate import simulate

        kwargs.setdefault("hold", self.hold)
        kwargs.setdefault("x0", self.x0)
        return simulate(self.plant, self.controller, self.r, dt=self.dt, **kwargs)

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}({self.name!r}, {self.controller.kind}, "
            f"{self.plant!r}, dt={self.dt:g}, t_end={self.t[-1]:g} s)"
        )
