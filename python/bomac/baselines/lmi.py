"""LMI-optimised (gain-scheduled) state feedback with integral action — the
paper's "LMI-OGSC" baseline (its ref. [6], Miao et al.).

Design model (the paper's baselines were designed like this): the *nominal*
plant ẋ = A x + B u with a *fast* actuator, u = v (the slow actuator is
ignored).  Every state is a tracked output (q = n); integral action is added
on the tracking error::

    x_c = ∫ (r − x) dt,      z = [x; x_c],
    ż   = A_a z + B_a v + [0; I] r,   A_a = [[A, 0], [−I, 0]],  B_a = [[B], [0]],
    v   = K z = K_x x + K_i x_c.

K is found by an LMI problem (Chilali & Gahinet 1996 D-stability regions plus a
guaranteed-cost H2 objective, Scherer/Gahinet/Chilali 1997 multi-objective
style) in the variables X = Xᵀ ≻ 0, Y = K X, W = Wᵀ, with M = A_a X + B_a Y:

* decay rate α (Re λ ≤ −α):              M + Mᵀ + 2αX ≺ 0
* conic sector, half-angle θ (damping ζ ≥ cos θ):
  [[sin θ (M + Mᵀ), cos θ (M − Mᵀ)], [cos θ (Mᵀ − M), sin θ (M + Mᵀ)]] ≺ 0
* disk of radius ρ centred at 0 (``|λ| ≤ ρ``, bounds the bandwidth and the gains):
  [[−ρX, M], [Mᵀ, −ρX]] ≺ 0
* H2 bound:  M + Mᵀ + B_w B_wᵀ ⪯ 0,  [[W, R^½ Y], [Yᵀ R^½, X]] ⪰ 0

Objective: minimise trace(Q X) + trace(W).  X is then an upper bound on the
closed-loop controllability Gramian from a unit white disturbance B_w w, and
trace(Q X) + trace(W) ≥ trace(Q X) + trace(R K X Kᵀ) bounds the H2 cost
E[zᵀQz + vᵀRv] — a *minimum-trace bound* objective.  We use it rather than
"minimise trace(X⁻¹)" (largest Lyapunov ellipsoid) because the latter has no
control-effort term: it pushes the poles to the edge of the region allowed by
the disk with no regard to gain size, whereas the H2 bound trades tracking
error against control effort through Q and R, and so gives the smallest
gains that put the poles inside the region.  One common X is shared by the
region and H2 constraints (the usual, conservative, multi-objective choice).

Gain scheduling (the "GS" of OGSC): one design per flight condition, gains
interpolated linearly in a scalar scheduling variable (e.g. the
corrected-parameter scale s of the spec).

cvxpy is imported inside the functions (an optional extra).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .._checks import as_matrix, as_positive, as_real
from ..baselines._deps import require
from ..baselines.statespace import LtiController, _check_plant
from ..equality import values_equal
from ..errors import InvalidInputError, invalid

__all__ = ["design_lmi_ogsc", "design_lmi_gain_scheduled", "GainScheduled", "lmi_controller"]

_SOLVERS = ("CLARABEL", "SCS")


def lmi_controller(
    K_x: Any, K_i: Any, name: str = "lmi-ogsc", info: dict | None = None
) -> LtiController:
    """Realise v = K_x x + K_i x_c, ẋ_c = r − x as an :class:`LtiController`.

    A_c = 0 (n×n), B_c = [I, −I], C_c = K_i, D_c = [0, K_x]; input [r; x].

    Parameters
    ----------
    K_x : (m, n) array_like
        State-feedback gain.
    K_i : (m, n) array_like
        Gain on the integral x_c of the tracking error r − x.
    name : str, default "lmi-ogsc"
        Label of the controller.
    info : dict, optional
        Design details to attach (default empty).

    Returns
    -------
    LtiController
        Order n, input [r; x] (2n), output v (m).

    Examples
    --------
    >>> import numpy as np
    >>> from bomac.baselines import lmi_controller
    >>> I = np.eye(2)
    >>> c = lmi_controller(K_x=-2 * I, K_i=4 * I, name="pi")
    >>> c.n_states, c.n_inputs, c.n_outputs, c.name
    (2, 4, 2, 'pi')
    >>> c.is_stable(-I, I), bool(np.allclose(c.dc_gain(-I, I), I))
    (True, True)
    """
    K_x = as_matrix("K_x", K_x)
    m, n = K_x.shape
    K_i = as_matrix("K_i", K_i, (m, n))
    I = np.eye(n)
    return LtiController(
        A_c=np.zeros((n, n)),
        B_c=np.hstack([I, -I]),
        C_c=K_i.copy(),
        D_c=np.hstack([np.zeros((m, n)), K_x]),
        name=name,
        info={} if info is None else info,
    )


def _weight(name: str, value: Any, size: int) -> np.ndarray:
    if np.ndim(value) == 0:
        v = as_positive(name, value)
        return v * np.eye(size)
    W = as_matrix(name, value, (size, size))
    if not np.allclose(W, W.T, atol=1e-12 * max(1.0, np.abs(W).max())):
        raise invalid(name, "must be symmetric")
    if np.linalg.eigvalsh((W + W.T) / 2).min() <= 0:
        raise invalid(name, "must be positive definite")
    return (W + W.T) / 2


def _in_region(poles: np.ndarray, decay: float, theta: float, radius: float, tol: float) -> dict:
    re, im = poles.real, poles.imag
    scale = max(1.0, radius)
    decay_ok = bool(np.all(re <= -decay + tol * scale))
    # |Im| <= tan(theta) * (-Re)  <=>  |Im| cos(theta) + Re sin(theta) <= 0
    sector_ok = bool(np.all(np.abs(im) * np.cos(theta) + re * np.sin(theta) <= tol * scale))
    disk_ok = bool(np.all(np.abs(poles) <= radius + tol * scale))
    return {"decay": decay_ok, "sector": sector_ok, "disk": disk_ok}


def _region_problem(
    cp: Any,
    A_a: np.ndarray,
    B_a: np.ndarray,
    Qz: np.ndarray,
    R_half: np.ndarray,
    Bw: np.ndarray,
    decay: float,
    theta: float,
    radius: float,
    eps: float,
) -> tuple[Any, Any, Any]:
    """The LMI problem in X = Xᵀ ≻ 0 and Y = K X: closed-loop poles of
    (A_a, B_a, K) in the decay half-plane, the conic sector of half-angle θ and
    the disk of the given radius (D-stability), minimising the H2 cost bound
    trace(Q X) + trace(W). Returns (problem, X, Y)."""
    na, m = A_a.shape[0], B_a.shape[1]
    X = cp.Variable((na, na), symmetric=True)
    Y = cp.Variable((m, na))
    W = cp.Variable((m, m), symmetric=True)
    Mx = A_a @ X + B_a @ Y
    He = Mx + Mx.T
    s, c = np.sin(theta), np.cos(theta)

    def sym(expr):
        return (expr + expr.T) / 2

    constraints = [
        X >> eps * np.eye(na),
        He + 2 * decay * X << -eps * np.eye(na),
        sym(cp.bmat([[s * He, c * (Mx - Mx.T)], [c * (Mx.T - Mx), s * He]]))
        << -eps * np.eye(2 * na),
        sym(cp.bmat([[-radius * X, Mx], [Mx.T, -radius * X]])) << -eps * np.eye(2 * na),
        He + Bw @ Bw.T << 0,
        sym(cp.bmat([[W, R_half @ Y], [(R_half @ Y).T, X]])) >> 0,
    ]
    return cp.Problem(cp.Minimize(cp.trace(Qz @ X) + cp.trace(W)), constraints), X, Y


def _solve(cp: Any, problem: Any, X: Any, solver: str | None) -> tuple[str | None, list[str]]:
    """Solves with ``solver``, or each installed one of :data:`_SOLVERS` in turn
    until one succeeds: (the solver used or None, what each said)."""
    solvers = (
        [solver] if solver is not None else [s_ for s_ in _SOLVERS if s_ in cp.installed_solvers()]
    )
    if not solvers:
        raise RuntimeError(
            f"the LMI baseline needs one of the cvxpy solvers {_SOLVERS}; none is installed"
        )
    tried = []
    for sv in solvers:
        try:
            problem.solve(solver=sv)
        except cp.error.SolverError as exc:
            tried.append(f"{sv}: {exc}")
            continue
        tried.append(f"{sv}: {problem.status}")
        if problem.status in ("optimal", "optimal_inaccurate") and X.value is not None:
            return sv, tried
    return None, tried


def design_lmi_ogsc(
    A: Any,
    B: Any,
    *,
    decay: float = 5.0,
    damping_deg: float = 45.0,
    radius: float = 30.0,
    state_weight: Any = 1.0,
    integral_weight: Any = 1.0,
    control_weight: Any = 1.0,
    disturbance: Any = None,
    strictness: float = 1e-6,
    solver: str | None = None,
    name: str = "lmi-ogsc",
) -> LtiController:
    """LMI state feedback with integral action, poles in a D-stability region.

    Parameters
    ----------
    A, B:
        Nominal plant ẋ = A x + B u (fast actuator u = v).  A invertible, B
        n×m with rank n (integral action on every state needs m ≥ n).
    decay:
        α > 0: every closed-loop pole has Re λ ≤ −α (settling ~ 4/α s).
    damping_deg:
        Half-angle θ of the conic sector, in degrees (0 < θ < 90): poles with
        ``|Im λ| ≤ tan θ · |Re λ|``, i.e. damping ζ ≥ cos θ (45° → ζ ≥ 0.707).
    radius:
        ρ > α: every pole has ``|λ| ≤ ρ`` (bounds bandwidth and gain size).
    state_weight, integral_weight, control_weight:
        Q = diag(Q_x, Q_i) on [x; x_c] and R on v in the H2 bound (scalar → s·I).
    disturbance:
        B_w, (2n)×k, where unit white noise enters the augmented state;
        default I (every augmented state).
    strictness:
        Margin ε used for the strict LMIs (≺ −εI).
    solver:
        cvxpy solver name; default CLARABEL, falling back to SCS.

    Returns
    -------
    LtiController
        A_c = 0, B_c = [I, −I], C_c = K_i, D_c = [0, K_x] (input [r; x]).
        ``info`` holds K_x, K_i, the augmented closed-loop poles, the region,
        which region constraints the poles satisfy, the objective (H2 bound²),
        solver and status.

    Raises
    ------
    MissingDependencyError
        cvxpy is not installed.
    InvalidInputError
        A bad argument.
    RuntimeError
        No solver found a feasible solution (region too tight).

    Examples
    --------
    On the paper's nominal turbofan model (the fast-actuator design model):

    >>> import numpy as np
    >>> from bomac.baselines import design_lmi_ogsc
    >>> from bomac.presets import TURBOFAN
    >>> A, B = TURBOFAN["A"], TURBOFAN["B"]
    >>> c = design_lmi_ogsc(A, B, decay=5.0, damping_deg=45.0, radius=30.0)
    >>> c.name, c.n_states, c.info["K_x"].shape
    ('lmi-ogsc', 2, (2, 2))
    >>> c.info["region_ok"]
    {'decay': True, 'sector': True, 'disk': True}
    >>> c.is_stable(A, B), bool(np.allclose(c.dc_gain(A, B), np.eye(2)))
    (True, True)
    >>> bool(np.all(c.poles(A, B).real <= -5.0 + 1e-6))
    True
    """
    cp = require("cvxpy", "the LMI baseline")
    A, B = _check_plant(A, B)
    n, m = B.shape
    na = 2 * n
    decay = as_positive("decay", decay)
    radius = as_positive("radius", radius)
    if radius <= decay:
        raise invalid("radius", f"must exceed decay ({radius} <= {decay})")
    damping_deg = as_real("damping_deg", damping_deg)
    if not (0.0 < damping_deg < 90.0):
        raise invalid("damping_deg", f"must be in (0, 90) degrees, got {damping_deg}")
    strictness = as_positive("strictness", strictness)
    theta = np.deg2rad(damping_deg)
    Qx = _weight("state_weight", state_weight, n)
    Qi = _weight("integral_weight", integral_weight, n)
    R = _weight("control_weight", control_weight, m)
    Bw = np.eye(na) if disturbance is None else as_matrix("disturbance", disturbance, (na, None))

    A_a = np.block([[A, np.zeros((n, n))], [-np.eye(n), np.zeros((n, n))]])
    B_a = np.vstack([B, np.zeros((n, m))])
    Qz = np.block([[Qx, np.zeros((n, n))], [np.zeros((n, n)), Qi]])
    w, V = np.linalg.eigh(R)
    R_half = V @ np.diag(np.sqrt(w)) @ V.T

    problem, X, Y = _region_problem(cp, A_a, B_a, Qz, R_half, Bw, decay, theta, radius, strictness)
    used, tried = _solve(cp, problem, X, solver)
    if used is None:
        raise RuntimeError(
            f"LMI design infeasible or failed (region decay={decay:g}, "
            f"damping_deg={damping_deg:g}, radius={radius:g}); solvers: {'; '.join(tried)}"
        )

    Xv = (X.value + X.value.T) / 2
    K = np.linalg.solve(Xv.T, Y.value.T).T  # Y X^{-1}
    K_x, K_i = K[:, :n], K[:, n:]
    poles = np.linalg.eigvals(A_a + B_a @ K)
    region_ok = _in_region(poles, decay, theta, radius, tol=1e-6)
    info = {
        "method": "lmi-d-stability-h2",
        "K_x": K_x,
        "K_i": K_i,
        "K": K,
        "poles": poles,
        "region": {
            "decay": decay,
            "damping_deg": damping_deg,
            "radius": radius,
            "min_damping": float(np.cos(theta)),
        },
        "region_ok": region_ok,
        "objective": "min trace(Q X) + trace(W) (guaranteed H2 cost bound)",
        "h2_bound_sq": float(problem.value),
        "max_abs_gain": float(np.abs(K).max()),
        "solver": used,
        "status": problem.status,
        "solver_log": tried,
        "X": Xv,
        "weights": {"Q_x": Qx, "Q_i": Qi, "R": R, "B_w": Bw},
        "plant": {"A": A, "B": B},
    }
    if not all(region_ok.values()):
        info["warning"] = "solver accuracy: some poles lie (slightly) outside the requested region"
    return lmi_controller(K_x, K_i, name=name, info=info)


# --------------------------------------------------------------------------
@dataclass
class GainScheduled:
    """Per-condition LMI designs with gains interpolated on a scalar variable.

    ``values`` is sorted increasingly; ``K_x[k]``, ``K_i[k]`` are the gains
    designed at ``values[k]`` (condition ``names[k]``).  Between design points
    the gains are interpolated linearly; outside they are held at the nearest
    end (no extrapolation).  Interpolated gains are not re-checked against the
    LMI region: check ``at(v).poles(A, B)`` if it matters.

    Built by :func:`design_lmi_gain_scheduled`.

    Attributes
    ----------
    names : list of str
        Condition names, in increasing order of ``values``.
    values : (k,) ndarray
        Scheduling values of the design points.
    K_x, K_i : (k, m, n) ndarray
        Gains per design point.
    designs : dict of str to LtiController
        The per-condition designs.
    name : str
        Label of the controllers :meth:`at` returns.

    Examples
    --------
    >>> import numpy as np
    >>> from bomac.baselines import GainScheduled
    >>> I = np.eye(1)
    >>> gs = GainScheduled(names=["low", "high"], values=np.array([0.5, 1.0]),
    ...                    K_x=np.array([-4 * I, -2 * I]), K_i=np.array([8 * I, 4 * I]))
    >>> [k.tolist() for k in gs.gains(0.75)]
    [[[-3.0]], [[6.0]]]
    >>> [k.tolist() for k in gs.gains(2.0)]  # held at the last design point
    [[[-2.0]], [[4.0]]]
    >>> gs.at(0.75).info["interpolated"], gs.at(1.0).info["design_point"]
    (True, 'high')
    """

    names: list
    values: np.ndarray
    K_x: np.ndarray  # (k, m, n)
    K_i: np.ndarray  # (k, m, n)
    designs: dict = field(default_factory=dict)  # name -> LtiController
    name: str = "lmi-ogsc"

    def __eq__(self, other: object) -> bool:
        """Equal when every design point and its gains are (NaN-aware,
        :mod:`bomac.equality`); unhashable, as its fields can be reassigned."""
        if not isinstance(other, GainScheduled):
            return NotImplemented
        return type(self) is type(other) and values_equal(vars(self), vars(other))

    __hash__ = None  # type: ignore[assignment]

    def gains(self, value: float) -> tuple[np.ndarray, np.ndarray]:
        """(K_x, K_i) at the scheduling value (piecewise linear, clamped)."""
        v = as_real("value", value)
        vals = self.values
        if len(vals) == 1 or v <= vals[0]:
            return self.K_x[0].copy(), self.K_i[0].copy()
        if v >= vals[-1]:
            return self.K_x[-1].copy(), self.K_i[-1].copy()
        k = int(np.searchsorted(vals, v, side="right")) - 1
        t = (v - vals[k]) / (vals[k + 1] - vals[k])
        Kx = (1 - t) * self.K_x[k] + t * self.K_x[k + 1]
        Ki = (1 - t) * self.K_i[k] + t * self.K_i[k + 1]
        return Kx, Ki

    def at(self, value: float) -> LtiController:
        """The LTI controller frozen at a scheduling value."""
        Kx, Ki = self.gains(value)
        v = float(value)
        exact = [nm for nm, sv in zip(self.names, self.values) if sv == v]
        info = {
            "method": "lmi-gain-scheduled",
            "schedule_value": v,
            "K_x": Kx,
            "K_i": Ki,
            "design_point": exact[0] if exact else None,
            "interpolated": not exact,
            "design_values": dict(zip(self.names, self.values.tolist())),
        }
        return lmi_controller(Kx, Ki, name=self.name, info=info)


def design_lmi_gain_scheduled(
    conditions: Mapping[str, Sequence[Any]], *, name: str = "lmi-ogsc", **design_kwargs: Any
) -> GainScheduled:
    """One :func:`design_lmi_ogsc` per condition, gains interpolated on the schedule.

    Parameters
    ----------
    conditions:
        ``{name: (A, B, sched_value)}``; the scheduling values must be distinct
        finite scalars (e.g. the flight-condition scale s: SLC 1.0, ...).
    name : str, default "lmi-ogsc"
        Label of the designs and of the scheduled controller.
    **design_kwargs:
        Passed to :func:`design_lmi_ogsc` for every condition (same region).

    Returns
    -------
    GainScheduled
        Design points sorted by scheduling value; ``designs`` holds each
        condition's :class:`LtiController` (``info`` also records
        ``schedule_value`` and ``condition``).

    Raises
    ------
    InvalidInputError
        Empty or malformed ``conditions``, repeated scheduling values, or a
        bad plant (the message names the condition).

    Examples
    --------
    Two design points of a plant whose dynamics scale with s:

    >>> import numpy as np
    >>> from bomac.baselines import design_lmi_gain_scheduled
    >>> I = np.eye(2)
    >>> gs = design_lmi_gain_scheduled({"high": (-I, I, 1.0), "low": (-0.5 * I, 0.5 * I, 0.5)})
    >>> gs.names, gs.values.tolist(), gs.K_x.shape
    (['low', 'high'], [0.5, 1.0], (2, 2, 2))
    >>> c = gs.at(0.75)  # gains interpolated halfway
    >>> bool(np.allclose(c.info["K_x"], gs.K_x.mean(axis=0))), c.is_stable(-0.75 * I, 0.75 * I)
    (True, True)
    """
    if not isinstance(conditions, Mapping) or len(conditions) == 0:
        raise invalid("conditions", "must be a non-empty dict {name: (A, B, sched_value)}")
    rows = []
    for cname, spec in conditions.items():
        try:
            A, B, sv = spec
        except (TypeError, ValueError):
            raise invalid(
                "conditions", f"[{cname!r}] must be a tuple (A, B, sched_value)"
            ) from None
        try:
            sv = float(sv)
        except (TypeError, ValueError):
            raise invalid(
                "conditions", f"[{cname!r}]: sched_value must be a number, got {sv!r}"
            ) from None
        if not np.isfinite(sv):
            raise invalid("conditions", f"[{cname!r}]: sched_value must be finite")
        rows.append((sv, str(cname), A, B))
    rows.sort(key=lambda r: r[0])
    vals = np.array([r[0] for r in rows])
    if np.any(np.diff(vals) == 0):
        raise invalid("conditions", "scheduling values must be distinct")
    designs = {}
    for sv, cname, A, B in rows:
        try:
            designs[cname] = design_lmi_ogsc(A, B, name=name, **design_kwargs)
        except InvalidInputError as exc:
            raise invalid("conditions", f"[{cname!r}]: {exc}") from None
        designs[cname].info["schedule_value"] = sv
        designs[cname].info["condition"] = cname
    names = [r[1] for r in rows]
    K_x = np.stack([designs[nm].info["K_x"] for nm in names])
    K_i = np.stack([designs[nm].info["K_i"] for nm in names])
    return GainScheduled(names=names, values=vals, K_x=K_x, K_i=K_i, designs=designs, name=name)
