"""Exception classes of bomac.

``InvalidInputError`` (a ``ValueError``) is raised for any bad argument, with
a message that starts with the argument's name. ``SimulationDiverged`` (a
``RuntimeError``) is raised when a run's state becomes non-finite or leaves
the divergence bound; it carries ``t`` (s), ``step`` and ``result`` (the
partial :class:`~bomac.SimulationResult` up to the last good sample, from
:func:`~bomac.simulate`; None from the step-by-step objects, which undo the
failed step and keep their last good state).
"""

from ._core import InvalidInputError, SimulationDiverged

__all__ = ["InvalidInputError", "SimulationDiverged", "invalid"]


def invalid(name: str, message: str) -> InvalidInputError:
    """An :class:`InvalidInputError` whose message names ``name``."""
    return InvalidInputError(f"{name}: {message}")
