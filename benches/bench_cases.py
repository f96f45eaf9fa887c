"""What the benchmark scripts share: one ``bomac.sweep`` call on a preset case."""

from __future__ import annotations

import bomac


def sweep_case(case, **kw) -> bomac.SweepResult:
    """``bomac.sweep`` of ``case``'s plant, controller, command and dt (a preset's
    case, e.g. ``bomac.presets.turbofan("slc")``) without the progress bar;
    ``kw`` are the sweep's other arguments (grid or cases, workers, scale, ...)."""
    return bomac.sweep(case.plant, case.controller, case.r, case.dt, progress=False, **kw)
