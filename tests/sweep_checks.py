"""What the sweep and Monte Carlo tests share: a sweep of a preset case as the
case itself scales and names its indices, and what they compare a study's
indices with: the same indices computed from a separate recorded ``simulate``
run."""

import numpy as np

import bomac
from bomac.metrics import tracking_indices


def sweep_of(case, controller=None, **kw):
    """``bomac.sweep`` on the preset ``case``'s plant, command and dt, with its
    controller (or ``controller``), no progress bar; ``kw``: grid or cases, ..."""
    controller = case.controller if controller is None else controller
    return bomac.sweep(case.plant, controller, case.r, case.dt, progress=False, **kw)


def case_sweep(case, controller=None, **kw):
    """:func:`sweep_of` with the indices scaled by the case's design values and
    named by its outputs."""
    return sweep_of(case, controller, scale=case.design_x, output_names=case.output_names, **kw)


def direct_indices(plant, controller, case):
    """MAE, RMSE, IAE, ITAE, max |e| from a recorded simulate run (metrics module)."""
    res = bomac.simulate(plant, controller, case.r, dt=case.dt)
    idx = tracking_indices(res.t, res.x, res.r, case.design_x, case.output_names)
    e = np.abs(res.x - res.r) * case.design_x
    out = {k: [idx[o][k] for o in case.output_names] for k in ("MAE", "RMSE", "IAE", "ITAE")}
    out["max_abs_error"] = list(e.max(axis=0))
    return out
