"""The paper's two baseline controllers, as LTI state-space controllers.

Both are designed on the *nominal* plant ẋ = A x + B u with a *fast* actuator
(u = v, the slow actuator ignored), as the paper's were, and both return an
:class:`LtiController` with input ``[r; x]`` (q + n) and output ``v`` (m):

* :func:`design_lmi_ogsc` / :func:`design_lmi_gain_scheduled` — LMI-optimised
  (gain-scheduled) state feedback with integral action (needs cvxpy);
* :func:`design_mu` — μ-synthesis by D–K iteration (dkpy on python-control,
  slycot and cvxpy), or the H∞ mixed-sensitivity fallback.

The optional packages are imported only inside those functions; a missing one
raises :class:`MissingDependencyError` (an ImportError) saying what to install:
``pip install 'bomac[baselines]'``.  This subpackage depends on numpy (and
scipy for μ) and on ``bomac``'s errors, validation and equality only; the designs on
the paper's turbofan are in :mod:`bomac.turbofan.baselines`, above it.

Examples
--------
>>> import numpy as np
>>> from bomac import baselines
>>> from bomac.turbofan.model import TURBOFAN
>>> A, B = TURBOFAN["A"], TURBOFAN["B"]
>>> c = baselines.design_lmi_ogsc(A, B)
>>> c.n_inputs, c.n_outputs, c.is_stable(A, B)
(4, 2, True)
"""

from ..baselines._deps import INSTALL_HINT, MissingDependencyError, require
from ..baselines.lmi import (
    GainScheduled,
    design_lmi_gain_scheduled,
    design_lmi_ogsc,
    lmi_controller,
)
from ..baselines.mu import design_mu, error_feedback_controller, mu_generalized_plant
from ..baselines.statespace import BaselineInputError, LtiController

__all__ = [
    "INSTALL_HINT",
    "MissingDependencyError",
    "require",
    "BaselineInputError",
    "LtiController",
    "GainScheduled",
    "design_lmi_ogsc",
    "design_lmi_gain_scheduled",
    "lmi_controller",
    "design_mu",
    "error_feedback_controller",
    "mu_generalized_plant",
]
