"""Exception classes of bomac.

``InvalidInputError`` (a ``ValueError``) is raised for any bad argument, with
a message that starts with the argument's name; it also carries ``name``,
``kind`` (what is wrong: ``"shape"``, ``"not_finite"``, ``"out_of_range"``, …
for the core's checks, ``"custom"`` for a check stated only in words) and
``facts`` (a dict of the kind's fields). ``SimulationDiverged`` (a
``RuntimeError``) is raised when a run's state becomes non-finite or leaves
the divergence bound; it carries ``t`` (s), ``step`` and ``result`` (the
partial :class:`~bomac.SimulationResult` up to the last good sample, from
:func:`~bomac.simulate`; None from the step-by-step objects, which undo the
failed step and keep their last good state).

A run can be stopped from another thread with a :class:`CancelToken`
(``cancel=`` of :func:`~bomac.simulate`, :func:`~bomac.sweep` and
:func:`~bomac.monte_carlo`): it then raises ``Cancelled``, with ``t`` and
``step``. Ctrl-C stops a run in the main thread with ``KeyboardInterrupt``; an
exception raised by a :class:`~bomac.FunctionPlant`'s ``f`` or ``h`` stops the
run and surfaces as itself, with a note of the time (and of the case, in a
sweep).
"""

from collections.abc import Mapping
from typing import Any

from ._native import Cancelled, CancelToken, InvalidInputError, SimulationDiverged

__all__ = [
    "InvalidInputError",
    "SimulationDiverged",
    "Cancelled",
    "CancelToken",
    "MissingDependencyError",
    "MatchingWarning",
    "invalid",
]


def invalid(
    name: str,
    message: str,
    *,
    kind: str = "custom",
    facts: Mapping[str, Any] | None = None,
) -> InvalidInputError:
    """An :class:`InvalidInputError` whose message starts with ``name``, which
    it also carries as ``.name``, with ``kind`` and ``facts``.

    Examples
    --------
    >>> err = invalid("dt", "must be > 0")
    >>> str(err), err.name, err.kind, err.facts
    ('dt: must be > 0', 'dt', 'custom', {})
    """
    return InvalidInputError(f"{name}: {message}", name=name, kind=kind, facts=facts)


class MissingDependencyError(ImportError):
    """An optional package is not installed; the message says what to install.

    An :class:`ImportError`.

    Parameters
    ----------
    message : str
        The error message.
    missing : tuple of str, optional
        The importable names that failed (also the ``missing`` attribute).

    Examples
    --------
    >>> err = MissingDependencyError("needs control: pip install 'bomac[control]'", ("control",))
    >>> err.missing, isinstance(err, ImportError)
    (('control',), True)
    """

    def __init__(self, message: str, missing: tuple[str, ...] = ()):
        super().__init__(message)
        self.missing = tuple(missing)


class MatchingWarning(UserWarning):
    """The ideal gains of Remark 3 do not exist exactly.

    Issued by :func:`bomac.ideal_gains` (and :func:`bomac.analysis.lyapunov`)
    when B_P Λ is not of full row rank n, so the matching conditions (21)
    hold only in least squares; the message gives the rank and the residuals.

    Examples
    --------
    >>> issubclass(MatchingWarning, UserWarning)
    True
    """
