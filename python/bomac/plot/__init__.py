"""Figures of a case's runs (the paper's turbofan study or your own plant).

Every function returns a :class:`matplotlib.figure.Figure` built directly
(``matplotlib.figure.Figure``, no pyplot and no global state), so it works the
same in a script, a notebook (the figure displays as the cell's value) or a
headless server; save it with ``fig.savefig("name.png")``.

The figures of runs share one signature, ``f(result, case=None, *, ax=None,
…)``: the result (or, for :func:`comparison` and :func:`monitored`, several),
optionally the :class:`~bomac.Case` it ran (for the title and the
controller's nominal actuator), and keywords. ``ax`` draws on Axes of your own
instead of a new figure.

Signals are drawn with their own names and units (the plant's ``outputs``
and ``inputs``, which every result carries): a signal as trim + scale·y in
its unit (:meth:`bomac.signals.Signals.to_physical`; for a signal without a
trim, such as an angle, scale·y around 0), an error as scale·(y − r); a
signal without units is the deviation y itself; time in s.

========================  =====================================================
function                  the paper's figure
========================  =====================================================
:func:`response`          Figs 3/4 (SLC), 8–11 (altitude): outputs and errors
:func:`actuators`         Figs 5/6, 12–15: actuators commanded (v) and actual (u)
:func:`adaptation`        Figs 7, 16, 17: norms of errors and adaptive parameters
:func:`comparison`        Figs 18/19: outputs and errors for several runs
:func:`summary`           (ours) indices across conditions, scenarios, controllers
========================  =====================================================

A run that stopped (:class:`bomac.SimulationDiverged`: its partial result's
``meta`` has ``"diverged_at"``, ``"diverged_step"`` and ``"diverged_reason"``)
is drawn up to where it stopped, with a vertical line there and the label
"stopped at t = … s: reason".
"""

from ._style import display_name
from .comparison import comparison, summary
from .sweeps import grid_heatmap, sweep_heatmap
from .time_series import actuator_reference, actuators, adaptation, lyapunov, monitored, response

__all__ = [
    "actuator_reference",
    "display_name",
    "response",
    "actuators",
    "adaptation",
    "comparison",
    "summary",
    "sweep_heatmap",
    "grid_heatmap",
    "monitored",
    "lyapunov",
]
