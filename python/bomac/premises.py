"""Does a plant and controller pair meet the premises of its law?

:func:`check_design` states each premise of docs/theory.md, "When BOMAC
applies and how to tune it", that a pair fails or leans on: an open-loop
unstable A, more states than inputs, an actuator not slower than the plant,
a Λ̂ whose sign is not held, adaptation rates out of scale with the
reference model, an unstable LTI loop.
"""

from __future__ import annotations

import math
import warnings
import weakref
from dataclasses import dataclass
from typing import Any

import numpy as np

from .controllers import Controller
from .errors import invalid
from .loop import EIGENVALUE_TOL, closed_loop_matrix, is_lti
from .plant import ActuatedPlant

#: Severities, worst first. "violated": a premise of the law fails outright
#: (simulate warns); "warning": a premise is weak or a setting is out of
#: scale; "note": worth knowing, not a fault.
SEVERITIES = ("violated", "warning", "note")

#: The adaptation-to-reference-model rate ratio outside which the Γ's are out
#: of scale (docs/theory.md): 1e-3 adapts too slowly to matter within a run
#: of a thousand reference time constants, 1e2 is a loop a hundred times
#: faster than the behaviour it adapts to (stiff, and an invitation to
#: oscillate). The paper's turbofan design sits at 0.18, 0.57 and 6.4.
RATE_RATIO_BAND = (1e-3, 1e2)
#: The actuator-to-plant rate ratio above which the slow-actuator premise is
#: weak (a warning; at 1 and above it is violated). The paper's turbofan
#: flies at 0.57.
ACTUATOR_RATIO_WARNING = 0.75
#: The ratio a suggested Γ aims at.
RATE_RATIO_TARGET = 0.3


class DesignWarning(UserWarning):
    """A plant and controller pair violates a premise of its law (:func:`check_design`)."""


@dataclass(frozen=True)
class Finding:
    """One premise checked by :func:`check_design`.

    Attributes
    ----------
    premise : str
        Short name: ``"open_loop_stable"``, ``"actuator_slower"``,
        ``"matching"``, ``"full_row_rank"``, ``"lambda_sign"``,
        ``"gamma_scale"``, ``"closed_loop_stable"``, ``"true_plant"``.
    severity : str
        One of :data:`SEVERITIES`.
    message : str
        What was found, with the numbers, and what to do.
    """

    premise: str
    severity: str
    message: str

    def __str__(self) -> str:
        return f"{self.severity}: {self.premise}: {self.message}"


@dataclass(frozen=True)
class DesignCheck:
    """The findings of :func:`check_design`, worst first.

    Attributes
    ----------
    findings : tuple of Finding
    """

    findings: tuple[Finding, ...]

    @property
    def ok(self) -> bool:
        """No premise violated and no warning."""
        return not any(f.severity in ("violated", "warning") for f in self.findings)

    def of(self, severity: str) -> tuple[Finding, ...]:
        """The findings of one severity."""
        return tuple(f for f in self.findings if f.severity == severity)

    def __str__(self) -> str:
        if not self.findings:
            return "every premise checked holds"
        return "\n".join(str(f) for f in self.findings)


def check_pair(plant: Any, controller: Any) -> tuple[int, int, int]:
    """A bomac plant and controller of the same sizes: their (n, m, q).

    Raises
    ------
    InvalidInputError
        Naming ``plant`` or ``controller``: not a bomac plant or controller,
        or sizes that differ.
    """
    if not isinstance(plant, ActuatedPlant):
        raise invalid(
            "plant",
            f"must be a bomac plant (Plant, FunctionPlant or an engine), "
            f"got {type(plant).__name__}",
        )
    if not isinstance(controller, Controller):
        raise invalid(
            "controller",
            f"must be a bomac controller (Bomac, Ocm, Mrac, Fixed, "
            f"StateSpaceController), got {type(controller).__name__}",
        )
    n, m, q = controller.sizes
    if (plant.n, plant.m) != (n, m):
        raise invalid("plant", f"has n={plant.n}, m={plant.m} but the controller has n={n}, m={m}")
    return n, m, q


def check_design(plant: Any, controller: Any) -> DesignCheck:
    """Check the premises of a controller's law on a plant.

    Parameters
    ----------
    plant : Plant
        The true plant. A plant without matrices (a ``FunctionPlant``, the
        engine) is checked on the controller's nominal model only.
    controller : Controller

    Returns
    -------
    DesignCheck

    Examples
    --------
    >>> import numpy as np, bomac
    >>> A = [[-2.0, 1.0, 0.0], [0.5, -3.0, 1.0], [0.0, 0.4, -1.5]]
    >>> B = [[1.0, 0.0], [0.2, 0.5], [0.0, 1.0]]
    >>> C = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
    >>> Am, Bm = bomac.reference_model(A, B, C, poles=[-3.0, -4.0, -5.0])
    >>> ctrl = bomac.Bomac(A=A, B=B, M=-20.0, eps=0.1, Am=Am, Bm=Bm, Q=10.0, W=100.0,
    ...                    Gamma_x=50.0, Gamma_r=50.0, Gamma_Omega=50.0,
    ...                    Gamma_Lambda=25.0, gamma=0.01, kappa=0.01)
    >>> check = bomac.check_design(bomac.Plant(A=A, B=B, M=-20.0, eps=0.1, C=C), ctrl)
    >>> [(f.severity, f.premise) for f in check.findings]
    [('violated', 'actuator_slower'), ('warning', 'lambda_sign'), ('note', 'full_row_rank')]
    """
    check_pair(plant, controller)
    found: list[Finding] = []
    design = getattr(controller, "design", None)
    kind = getattr(controller, "kind", "")
    if design is not None:
        if kind in ("bomac", "ocm"):
            found += _reduced_model_premises(design)
        found += _matching(design)
        found += _lambda_sign(plant, controller, design)
        found += _gamma_scale(controller, design, kind)
    if is_lti(plant, controller):
        found += _lti_loop(plant, controller)
    # Only BOMAL and OCM are designed with the actuator's ε (MRAC's design has ε = 1).
    found += _true_plant(plant, design if kind in ("bomac", "ocm") else None)
    order = {s: i for i, s in enumerate(SEVERITIES)}
    return DesignCheck(tuple(sorted(found, key=lambda f: order[f.severity])))


#: The violated premises of recent (plant, controller) pairs, by identity
#: (weak references, so nothing is kept alive): plants and controllers are
#: immutable, and a study simulates one pair many times (a check costs about
#: 0.7 ms, a short run less).
_RECENT: dict[tuple[int, int], tuple[Any, Any, tuple[Finding, ...]]] = {}


def warn_if_violated(plant: Any, controller: Any, stacklevel: int = 3) -> None:
    """Warn (:class:`DesignWarning`) for each premise the pair violates."""
    key = (id(plant), id(controller))
    hit = _RECENT.get(key)
    if hit is not None and hit[0]() is plant and hit[1]() is controller:
        violated = hit[2]
    else:
        violated = _violated(plant, controller)
        if len(_RECENT) >= 64:
            _RECENT.clear()
        try:
            _RECENT[key] = (weakref.ref(plant), weakref.ref(controller), violated)
        except TypeError:  # not weakly referenceable: checked again next time
            pass
    for f in violated:
        warnings.warn(str(f), DesignWarning, stacklevel=stacklevel)


def _violated(plant: Any, controller: Any) -> tuple[Finding, ...]:
    """The violated premises, or none where they cannot be evaluated (a
    degenerate design the run itself will judge: the check only warns)."""
    try:
        return check_design(plant, controller).of("violated")
    except (ArithmeticError, ValueError, np.linalg.LinAlgError):
        return ()


def _eig(a: np.ndarray) -> np.ndarray:
    return np.linalg.eigvals(np.asarray(a, dtype=float))


def _reduced_model_premises(d: Any) -> list[Finding]:
    """BOMAL and OCM adapt on the reduced-order model (16): x settles on the
    slow manifold, which needs A stable and faster than the actuator."""
    out = []
    plant_ev = _eig(d.A)
    worst = float(np.max(plant_ev.real))
    if worst >= 0:
        out.append(
            Finding(
                "open_loop_stable",
                "violated",
                f"the nominal A has an eigenvalue with real part {worst:.4g} ≥ 0: the "
                "reduced-order model (16) assumes x settles on the slow manifold; stabilise "
                "the plant first (an inner loop) and design on the stabilised A",
            )
        )
        return out
    slowest_plant = float(np.min(np.abs(plant_ev.real)))
    actuator = float(d.eps) * float(np.max(np.abs(_eig(d.M))))
    ratio = actuator / slowest_plant
    if ratio >= 1.0:
        sev = "violated"
    elif ratio >= ACTUATOR_RATIO_WARNING:
        sev = "warning"
    else:
        return out
    out.append(
        Finding(
            "actuator_slower",
            sev,
            f"the actuator's fastest mode ε·|λ(M)| = {actuator:.4g} 1/s is {ratio:.3g} × the "
            f"plant's slowest |Re λ(A)| = {slowest_plant:.4g} 1/s: the slow-actuator reduction "
            "(16) wants it well below 1 (the paper's turbofan: 0.57)",
        )
    )
    return out


def _matching(d: Any) -> list[Finding]:
    out = []
    n, m = np.asarray(d.B).shape
    if not d.matching_exact:
        rx, rr = d.matching_residual
        out.append(
            Finding(
                "matching",
                "warning",
                f"B K_x = A_m − A and B K_r = B_m (19) hold only in least squares "
                f"(residuals {rx:.3g}, {rr:.3g}): the reference model cannot be followed "
                "exactly; build it with bomac.reference_model(A, B, C, ...) to match",
            )
        )
    if n > m:
        out.append(
            Finding(
                "full_row_rank",
                "note",
                f"n = {n} states > m = {m} inputs: B_P Λ in (21) has rank {m} < {n}, so the "
                "predictor identifies Ω_P and Λ̂ only along the range of B_P",
            )
        )
    return out


def _lambda_sign(plant: Any, controller: Any, d: Any) -> list[Finding]:
    out = []
    lam0 = getattr(controller, "Lambda_hat0_", None)
    if lam0 is None:
        lam0 = np.eye(np.asarray(d.B).shape[1])
    sign0 = np.sign(np.diag(np.asarray(lam0, dtype=float)))
    true_lam = getattr(plant, "Lambda", None)
    if true_lam is not None:
        true_sign = np.sign(np.diag(np.asarray(true_lam, dtype=float)))
        if np.any(true_sign != sign0):
            out.append(
                Finding(
                    "lambda_sign",
                    "violated",
                    f"the true input effectiveness Λ has diagonal signs {true_sign.tolist()} "
                    f"against Λ̂(0)'s {sign0.tolist()}: the law needs the sign of Λ known",
                )
            )
    estimates = getattr(controller, "kind", "") == "bomac"
    if estimates and getattr(controller, "lambda_bounds_", None) is None:
        out.append(
            Finding(
                "lambda_sign",
                "warning",
                "Λ̂ is estimated and its sign is not held: a Λ̂ that crosses zero flips the "
                "control direction; pass lambda_bounds=(λ_min, λ_max) with λ_min > 0",
            )
        )
    return out


def _lam_max(a: Any) -> float:
    a = np.asarray(a, dtype=float)
    return float(np.max(np.linalg.eigvalsh(0.5 * (a + a.T))))


def _gamma_scale(controller: Any, d: Any, kind: str) -> list[Finding]:
    """The adaptation loop's rate for unit signals, ε·√(λmax(Γ)·λmax(B_cᵀ W B_c)),
    against the reference model's slowest rate."""
    eps, b_c = (1.0, np.asarray(d.B)) if kind == "mrac" else (float(d.eps), np.asarray(d.B_P))
    ref = float(np.min(np.abs(_eig(d.Am).real)))
    rates = [("Gamma_x", "Gamma_x_", d.P), ("Gamma_Omega", "Gamma_Omega_", d.P)]
    if kind == "bomac":
        rates.append(("Gamma_Lambda", "Gamma_Lambda_", d.U))
    out = []
    lo, hi = RATE_RATIO_BAND
    for name, attr, weight in rates:
        gam = getattr(controller, attr, None)
        if gam is None:
            continue
        coupling = _lam_max(b_c.T @ np.asarray(weight) @ b_c)
        rate = _lam_max(gam) * coupling
        if not (coupling > 0 and ref > 0 and math.isfinite(rate)):
            continue  # no coupling (or no rate to compare with): nothing to scale
        ratio = eps * math.sqrt(rate) / ref
        if lo <= ratio <= hi:
            continue
        suggest = (RATE_RATIO_TARGET * ref / eps) ** 2 / coupling
        out.append(
            Finding(
                "gamma_scale",
                "warning",
                f"{name}'s adaptation rate is {ratio:.3g} × the reference model's slowest "
                f"rate {ref:.4g} 1/s (in scale: {lo:g}–{hi:g}); {name} ≈ {suggest:.3g} gives "
                f"{RATE_RATIO_TARGET:g} (docs/theory.md, When BOMAC applies and how to tune it)",
            )
        )
    return out


def _lti_loop(plant: Any, controller: Any) -> list[Finding]:
    a = float(np.max(_eig(closed_loop_matrix(plant, controller)).real))
    if a <= EIGENVALUE_TOL:
        return []
    return [
        Finding(
            "closed_loop_stable",
            "violated",
            f"the closed loop of plant, actuator and controller has an eigenvalue with real "
            f"part {a:.4g} 1/s",
        )
    ]


def _true_plant(plant: Any, d: Any) -> list[Finding]:
    if not hasattr(plant, "A"):
        return [
            Finding(
                "true_plant",
                "note",
                f"{type(plant).__name__} has no matrices: only the controller's nominal model "
                "was checked (linearise the plant with bomac.linearize to check it)",
            )
        ]
    out = []
    a_t = (
        np.asarray(plant.A)
        + np.asarray(plant.B) @ np.asarray(plant.Lambda) @ np.asarray(plant.Omega).T
    )
    worst = float(np.max(_eig(a_t).real))
    if worst >= 0:
        out.append(
            Finding(
                "true_plant",
                "note",
                f"the true plant with its uncertainty, A + BΛΩ*ᵀ, is open-loop unstable "
                f"(real part {worst:.4g} 1/s): only the adaptation keeps the loop",
            )
        )
    nominal = None if d is None else float(d.eps)
    if nominal is not None and not math.isclose(float(plant.eps), nominal, rel_tol=0.5):
        out.append(
            Finding(
                "true_plant",
                "note",
                f"the true actuator's ε = {float(plant.eps):.4g} is far from the design's "
                f"{nominal:.4g}",
            )
        )
    return out
