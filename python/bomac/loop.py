"""The linear closed loop: its state matrix, whether a loop is LTI, and the
largest step RK4 can take on it.

Plant, actuator and controller at r = 0, state [x; u; x_c] (docs/theory.md,
"Stability verdict"): what the stability verdict, the premise checks and the
hint of a diverging run read.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from .errors import invalid
from .nonlinear import linearize

#: A real part above this (1/s) is an unstable closed-loop eigenvalue.
EIGENVALUE_TOL = 1e-9
#: Where classic RK4's stability region meets the negative real axis: a mode
#: ẏ = λy decays in the steps only while the modulus of λ·dt stays below about this.
RK4_STABILITY_LIMIT = 2.785293563405282


def closed_loop_matrix(plant: Any, controller: Any, result: Any = None, sample: int = -1):
    """The state matrix of plant, actuator and controller in closed loop, r = 0.

    State ``[x; u; x_c]``: ẋ = A x + BΛ(u + Ωᵀx), u̇ = εM(u − v) and the
    controller's v = C_c x_c + D_x x, ẋ_c = A_c x_c + B_x x (the x columns of
    a :class:`~bomac.StateSpaceController`). An adaptive controller is
    frozen at sample ``sample`` of ``result``: v = (K_x + ΔK_x − Ω_Pᵀ) x
    (its predictor does not feed back into v).

    Parameters
    ----------
    plant : Plant
        A linear plant (its true A, B, Λ, Ω, ε, M).
    controller : Controller
    result : SimulationResult, optional
        Needed for an adaptive controller: the gains it is frozen at.
    sample : int
        Which recorded sample of ``result``; default the last.

    Returns
    -------
    ndarray, shape (n + m + k, n + m + k)

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=[[-1.0]], eps=10.0)
    >>> ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    >>> closed_loop_matrix(plant, ctrl).tolist()
    [[-1.0, 1.0], [-10.0, -10.0]]
    """
    A, B, M = (np.asarray(getattr(plant, k), dtype=float) for k in ("A", "B", "M"))
    if A.ndim != 2:
        raise invalid("plant", "must be a linear Plant (with A, B) to have a closed-loop matrix")
    n, m = B.shape
    BL = B @ np.asarray(plant.Lambda, dtype=float)
    a_x = A + BL @ np.asarray(plant.Omega, dtype=float).T
    feedback = _controller_feedback(controller, n, m, result, sample)
    return _assemble(a_x, BL, float(plant.eps) * M, *feedback)


def _assemble(a_x, b_u, eps_m, A_c, B_x, C_c, D_x):
    """The state matrix of [x; u; x_c]: ẋ = a_x x + b_u u, u̇ = εM(u − v) with
    v = C_c x_c + D_x x, ẋ_c = A_c x_c + B_x x."""
    n, m, k = a_x.shape[0], b_u.shape[1], A_c.shape[0]
    out = np.zeros((n + m + k, n + m + k))
    out[:n, :n], out[:n, n : n + m] = a_x, b_u
    out[n : n + m, :n] = -eps_m @ D_x
    out[n : n + m, n : n + m] = eps_m
    out[n : n + m, n + m :] = -eps_m @ C_c
    out[n + m :, :n], out[n + m :, n + m :] = B_x, A_c
    return out


def _controller_feedback(controller, n, m, result, sample):
    """(A_c, B_x, C_c, D_x): the controller's dynamics from x to v."""
    if hasattr(controller, "A_c_"):
        q = controller.D_c_.shape[1] - n
        return controller.A_c_, controller.B_c_[:, q:], controller.C_c_, controller.D_c_[:, q:]
    design = getattr(controller, "design", None)
    if design is None:
        raise invalid("controller", f"{type(controller).__name__} has no linear feedback to freeze")
    if result is None:
        raise invalid("result", "is needed to freeze an adaptive controller's gains")
    d_kx = np.asarray(result.dK_x[sample], dtype=float)
    omega = np.asarray(result.Omega_P[sample], dtype=float)
    D_x = np.asarray(design.K_x, dtype=float) + d_kx - omega.T
    return np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), D_x


def is_lti(plant: Any, controller: Any) -> bool:
    """Whether the loop is LTI: a linear plant without actuator limits or
    limit protection, under a state-space controller (fixed gains, the
    baselines), so its closed-loop eigenvalues decide its stability.

    Examples
    --------
    >>> import bomac
    >>> plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=[[-1.0]], eps=10.0)
    >>> is_lti(plant, bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]]))
    True
    """
    return (
        hasattr(plant, "A")
        and not plant.has_limits
        and getattr(plant, "protection", None) is None
        and hasattr(controller, "A_c_")
    )


def rk4_step_bound(plant: Any, controller: Any) -> tuple[float, float]:
    """The step above which RK4 cannot follow the loop's fastest linear mode:
    (RK4_STABILITY_LIMIT / ρ, ρ), ρ the largest modulus of an eigenvalue
    (1/s) of the closed loop linearised at the start of a run.

    Cheap (eigenvalues of small matrices), unlike :func:`suggest_dt`, which
    runs the mission several times for an accuracy: the loop is the plant
    linearised at x = 0, u = 0 (:func:`bomac.linearize`, exact for a
    :class:`~bomac.Plant`), its actuator εM and the controller's feedback at
    its initial gains (K_x for the adaptive laws, whose adaptation starts at
    0; the state-space controller's own dynamics), with the reference model
    Aₘ beside it. A step above the bound makes that mode grow in the steps
    whatever the true solution does; below it the run can still be
    inaccurate (or diverge where the loop is nonlinear or adapts fast).

    Returns
    -------
    (float, float)
        The step bound, s (inf when the loop has no mode), and ρ, 1/s.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> plant = bomac.Plant(A=[[-200.0, 0.0], [0.0, -1.0]], B=[[1.0], [1.0]], M=-1.0, eps=1.0)
    >>> ctrl = bomac.Fixed(A=plant.A, B=plant.B, Am=[[-200.0, 0], [0, -2.0]], Bm=[[0.0], [1.0]])
    >>> bound, rate = rk4_step_bound(plant, ctrl)
    >>> round(rate, 3), round(bound, 5)
    (200.0, 0.01393)
    """
    lin = linearize(plant)
    A, B = np.asarray(lin.A, float), np.asarray(lin.B, float)
    n, m = B.shape
    E = plant.eps * np.asarray(plant.M, float)
    none = (np.zeros((0, 0)), np.zeros((0, n)), np.zeros((m, 0)), np.zeros((m, n)))
    design = getattr(controller, "design", None)
    if design is not None:  # the adaptive laws at their initial gains
        feedback = (*none[:3], np.asarray(design.K_x, float))
        blocks = [_assemble(A, B, E, *feedback), np.asarray(design.Am, float)]
    elif hasattr(controller, "D_c_"):
        feedback = _controller_feedback(controller, n, m, None, -1)
        blocks = [_assemble(A, B, E, *feedback), np.asarray(controller.Am_, float)]
    else:
        blocks = [_assemble(A, B, E, *none)]
    rho = max((float(np.max(np.abs(np.linalg.eigvals(M)))) for M in blocks if M.size), default=0.0)
    return (RK4_STABILITY_LIMIT / rho if rho > 0 else math.inf), rho
