"""Theorem 1 along a run: the Lyapunov function (51), its derivative, the bound
(57) and the ultimate bounds (61)–(62), in real time (docs/theory.md, "Theorem 1
along a run").

The paper proves Theorem 1 on the reduced-order model (16) in slow time
τ = εt (4). Here everything is evaluated on the recorded samples of a
:func:`bomac.simulate` run, in real time (d/dt = ε d/dτ), with the true Ω*
and Λ that only a simulation knows.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._design import Design, gains_for, warn_if_unmatched
from .controllers import Bomac
from .errors import invalid
from .plant import Plant
from .results import SimulationResult

__all__ = ["IdealParameters", "LyapunovAnalysis", "ideal_parameters", "lyapunov"]

#: Relative round-off allowance of the consistency checks (V̇ against (57)).
ROUNDOFF = 1e-9


@dataclass(frozen=True)
class IdealParameters:
    """The true reduced model (16) and the ideal parameters of Remark 3.

    Attributes
    ----------
    Lambda : (m, m) ndarray
        Λ of (16): B_P Λ is the true reduced model's input matrix. It is not
        the plant's Λₜ: with Ω* ≠ 0, B_P Λ = (A + BΛₜΩ*ᵀ)⁻¹ BΛₜ M ((13)–(16)).
    Omega_P : (n, m) ndarray
        Ω_P* of (16): A_P + B_PΛ Ω_P*ᵀ is the true reduced state matrix.
    dK_x, dK_r : ndarray
        ΔK_x*, ΔK_r* of (21) (Remark 3), least squares when m < n.
    Theta : (n + q, m) ndarray
        Θ* of (56), Θ*ᵀ = [K_x + ΔK_x* − Ω_P*ᵀ, K_r + ΔK_r*]: v* = Θ*ᵀΦ.
    """

    Lambda: np.ndarray
    Omega_P: np.ndarray
    dK_x: np.ndarray
    dK_r: np.ndarray
    Theta: np.ndarray


def ideal_parameters(design: Design, plant: Plant) -> IdealParameters:
    """Λ, Ω_P* of (16) and ΔK_x*, ΔK_r* of (21) for a true linear plant.

    On the slow manifold of (6), Aₑx + BₜΛₜu = 0 with Aₑ = Aₜ + BₜΛₜΩ*ᵀ, so
    in real time ẋ = ε (G* (BₜΛₜ)⁺Aₑ x + G* v) with
    G* = (εₜ/ε) Aₑ⁻¹ BₜΛₜ Mₜ. Matching this with (16), ε(A_P x + B_PΛ(v +
    Ω_P*ᵀx)), gives Λ = B_P⁺G*, Ω_P*ᵀ = (B_PΛ)⁺(G*(BₜΛₜ)⁺Aₑ − A_P). For the
    nominal plant this is (15)–(16): B_PΛΩ_P*ᵀ = (A⁻¹ − Ψ*ᵀ)BMΩ*ᵀ −
    Ψ*ᵀBMB⁺A, and B_PΛ = (A⁻¹ − Ψ*ᵀ)BM.

    Parameters
    ----------
    design : Design
        The controller's design (nominal A, B, M, ε).
    plant : Plant
        The true linear plant (Aₜ, Bₜ, Mₜ, εₜ, Ω*, Λₜ).

    Returns
    -------
    IdealParameters

    Warns
    -----
    MatchingWarning
        Remark 3's rank condition fails (m < n) and (21) has a residual.

    Examples
    --------
    The "uncertain" turbofan has A + BΩ*ᵀ = 0.6 A: in (16) that is Λ = I/0.6
    and Ω_P* = 0, a pure change of input effectiveness:

    >>> import numpy as np, bomac
    >>> case = bomac.presets.turbofan("slc", scenario="uncertain")
    >>> ip = ideal_parameters(case.controller.design, case.plant)
    >>> np.round(np.diag(ip.Lambda), 4).tolist(), float(np.abs(ip.Omega_P).max()) < 1e-12
    ([1.6667, 1.6667], True)
    """
    d = design
    BL = plant.B @ plant.Lambda
    Ae = plant.A + BL @ plant.Omega.T
    if np.linalg.matrix_rank(BL) < BL.shape[1] or np.linalg.cond(Ae) > 1e12:
        raise invalid(
            "plant",
            "has no reduced model (16): Bₜ Λₜ must have full column rank "
            "and Aₜ + BₜΛₜΩ*ᵀ must be invertible",
        )
    G_star = (plant.eps / d.eps) * np.linalg.solve(Ae, BL @ plant.M)
    F_star = G_star @ np.linalg.pinv(BL) @ Ae
    Lam = np.linalg.lstsq(d.B_P, G_star, rcond=None)[0]
    G = d.B_P @ Lam
    dKx, dKr = gains_for(d, G)
    warn_if_unmatched(d, G, dKx, dKr, stacklevel=3)
    Om = (np.linalg.pinv(G) @ (F_star - d.A_P)).T
    Theta = np.vstack([(d.K_x + dKx - Om.T).T, (d.K_r + dKr).T])
    return IdealParameters(Lambda=Lam, Omega_P=Om, dK_x=dKx, dK_r=dKr, Theta=Theta)


@dataclass(frozen=True)
class LyapunovAnalysis:
    """V(t) of (51) along a run, its derivative, the bound (57) and the set (62).

    All rates are per second (real time): d/dt = ε d/dτ.

    Attributes
    ----------
    t : (N,) ndarray
        Sample times of the run, s.
    V : (N,) ndarray
        The Lyapunov function (51).
    V_dot : (N,) ndarray
        dV/dt along the run, exactly (chain rule on the recorded state, with
        the true plant's ẋ and the law (43)); not a finite difference.
    V_dot_reduced : (N,) ndarray
        ε × (53): the same derivative had x followed the reduced model (16)
        exactly, which is what the paper's proof differentiates.
    bound : (N,) ndarray
        ε × the right-hand side of (57) (as read in docs/theory.md); V_dot_reduced
        ≤ bound holds by construction.
    coords : (N, 4) ndarray
        The four coordinates of (61)–(62): ‖e‖, ‖e_P‖, ‖Λ̂Θ̃ᵀΦ‖, ‖[I I]Ξ̃ᵀθ‖.
    ultimate : (N, 4) ndarray
        Their bounds ζ, β, ξ, χ of (61) at each sample (they depend on Φ, θ
        and Λ̂, as z5–z8 of (58) do; inf when γ or κ is 0).
    outside : (N,) bool ndarray
        Whether the sample is outside Υ of (62) (some coordinate above its
        bound), where (57) makes V_dot_reduced < 0.
    sigma_0, sigma_P0 : float
        sup ‖σ‖, sup ‖σ_P‖ of (26)–(27), taken over this run (not known a priori).
    Theta_0, Xi_0 : float
        ‖Θ*‖ of (57), and sup ‖Ξ*‖ over the run (Ξ* holds Λ̂, see docs/theory.md).
    ideal : IdealParameters
        Λ, Ω_P*, ΔK_x*, ΔK_r*, Θ* used for the estimation errors.
    """

    t: np.ndarray
    V: np.ndarray
    V_dot: np.ndarray
    V_dot_reduced: np.ndarray
    bound: np.ndarray
    coords: np.ndarray
    ultimate: np.ndarray
    outside: np.ndarray
    sigma_0: float
    sigma_P0: float
    Theta_0: float
    Xi_0: float
    ideal: IdealParameters

    @property
    def boundary_layer(self) -> np.ndarray:
        """V_dot − V_dot_reduced: what the reduced model (16) leaves out (the inner
        solution of (7)–(8), and any residual of (21)), −2eᵀPδ₁ − 2e_PᵀUδ₂."""
        return self.V_dot - self.V_dot_reduced

    def _tol(self) -> np.ndarray:
        scale = np.abs(self.V_dot) + np.abs(self.V_dot_reduced) + np.abs(self.bound)
        return ROUNDOFF * (scale + float(np.max(scale, initial=0.0)))

    @property
    def bound_holds(self) -> bool:
        """V_dot_reduced ≤ bound (57) at every sample (to round-off)."""
        return bool(np.all(self.V_dot_reduced <= self.bound + self._tol()))

    @property
    def decreasing_outside(self) -> bool:
        """V_dot ≤ 0 (to round-off) wherever the run is outside Υ (62): Theorem 1's
        claim, checked on the true closed loop, boundary layer included."""
        return bool(np.all(self.V_dot[self.outside] <= self._tol()[self.outside]))

    @property
    def consistent(self) -> bool:
        """Whether the run agrees with Theorem 1: V ≥ 0 and finite, (57) holds, V
        decreases wherever the run is outside Υ, and the run ends inside Υ or
        with V decreasing."""
        ends = (not self.outside[-1]) or self.V_dot[-1] <= 0
        return bool(
            np.all(np.isfinite(self.V))
            and np.all(self.V >= 0)
            and self.bound_holds
            and self.decreasing_outside
            and ends
        )

    def summary(self) -> str:
        """One paragraph: V at the start and end, time outside Υ, the checks."""
        out = self.outside
        worst = float(np.max(self.V_dot[out])) if out.any() else float("nan")
        return (
            f"V: {self.V[0]:.4g} -> {self.V[-1]:.4g} (max {self.V.max():.4g}); outside "
            f"the set (62) at {int(out.sum())} of {out.size} samples (max dV/dt there "
            f"{worst:.3g}/s); (57) holds: {self.bound_holds}; V decreasing outside: "
            f"{self.decreasing_outside}; ends inside: {not out[-1]}; max |boundary-layer "
            f"term| {float(np.max(np.abs(self.boundary_layer))):.3g}/s; consistent with "
            f"Theorem 1: {self.consistent}"
        )


def _check(result: Any, controller: Any, plant: Any) -> None:
    if not isinstance(controller, Bomac):
        raise invalid(
            "controller",
            f"must be a bomac.Bomac (Theorem 1 is about the law (43)), "
            f"got {type(controller).__name__}",
        )
    if controller.theta_max_ is not None:
        raise invalid(
            "controller", "has a projection bound theta_max, which is not the law (43) of Theorem 1"
        )
    if controller.lambda_bounds_ is not None:
        raise invalid(
            "controller", "has lambda_bounds on Λ̂, which is not the law (43) of Theorem 1"
        )
    if not isinstance(plant, Plant):
        raise invalid("plant", f"must be a linear bomac.Plant (1), got {type(plant).__name__}")
    if np.any(plant.noise_std > 0):
        raise invalid("plant", "has sensor noise: the law saw other x than the recorded one")
    if not isinstance(result, SimulationResult):
        raise invalid("result", f"must be a bomac.SimulationResult, got {type(result).__name__}")
    n, m = controller.design.B.shape
    q = controller.design.Bm.shape[1]
    if (plant.n, plant.m) != (n, m):
        raise invalid("plant", f"has n, m = {plant.n}, {plant.m}; the controller has {n}, {m}")
    if result.x.shape[1:] != (n,) or result.u.shape[1:] != (m,) or result.r.shape[1:] != (q,):
        raise invalid(
            "result",
            f"sizes x {result.x.shape[1:]}, u {result.u.shape[1:]}, r "
            f"{result.r.shape[1:]} do not match the controller's "
            f"(n, m, q) = {(n, m, q)}",
        )
    if result.controller != controller.kind:
        raise invalid("result", f"comes from a {result.controller!r} run, not {controller.kind!r}")


def _mv(M: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Per-sample matrix–vector product: M (k, a, b) or (a, b), v (k, b)."""
    return np.einsum("kab,kb->ka" if M.ndim == 3 else "ab,kb->ka", M, v)


def _norm(v: np.ndarray) -> np.ndarray:
    return np.linalg.norm(v, axis=-1)


def _dot(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.einsum("ka,ka->k", a, b)


@dataclass(frozen=True)
class _Run:
    """The recorded signals of a run and the estimation errors, time first."""

    x: np.ndarray
    r: np.ndarray
    u: np.ndarray
    e: np.ndarray
    e_P: np.ndarray
    x_m: np.ndarray
    x_hat: np.ndarray
    Om: np.ndarray  # Ω_P (k, n, m)
    Lh: np.ndarray  # Λ̂ (k, m, m)
    dKx_t: np.ndarray  # ΔK̃_x (k, m, n)
    dKr_t: np.ndarray  # ΔK̃_r (k, m, q)
    Om_t: np.ndarray  # Ω̃_P (k, n, m)
    Lh_t: np.ndarray  # Λ̃ (k, m, m)
    v: np.ndarray  # (20)
    v_t: np.ndarray  # ṽ = ΔK̃_x x + ΔK̃_r r − Ω̃_Pᵀx, (54)
    phi: np.ndarray  # Φ = [x; r]
    theta: np.ndarray  # θ = [x; v + Ω_Pᵀx], (54)


def _run(res: SimulationResult, d: Design, ip: IdealParameters) -> _Run:
    x, r = res.x, res.r
    Om = res.Omega_P
    dKx_t, dKr_t = res.dK_x - ip.dK_x, res.dK_r - ip.dK_r
    Om_t, Lh_t = Om - ip.Omega_P, res.Lambda_hat - ip.Lambda
    OmT_x = np.einsum("knm,kn->km", Om, x)
    # v from the state (20), as the law computed it at t_k (res.v is the same).
    v = x @ d.K_x.T + _mv(res.dK_x, x) + r @ d.K_r.T + _mv(res.dK_r, r) - OmT_x
    v_t = _mv(dKx_t, x) + _mv(dKr_t, r) - np.einsum("knm,kn->km", Om_t, x)
    return _Run(
        x=x,
        r=r,
        u=res.u,
        e=res.e,
        e_P=res.e_P,
        x_m=res.x_m,
        x_hat=res.x_hat,
        Om=Om,
        Lh=res.Lambda_hat,
        dKx_t=dKx_t,
        dKr_t=dKr_t,
        Om_t=Om_t,
        Lh_t=Lh_t,
        v=v,
        v_t=v_t,
        phi=np.hstack([x, r]),
        theta=np.hstack([x, v + OmT_x]),
    )


def _V(s: _Run, ctrl: Bomac) -> np.ndarray:
    """(51): eᵀPe + e_PᵀUe_P + tr(ΔK̃_xΓ_x⁻¹ΔK̃_xᵀ) + tr(ΔK̃_rΓ_r⁻¹ΔK̃_rᵀ)
    + tr(Ω̃_PᵀΓ_Ω⁻¹Ω̃_P) + tr(Λ̃Γ_Λ⁻¹Λ̃ᵀ)."""
    d = ctrl.design
    inv = np.linalg.inv
    return (
        _dot(s.e, s.e @ d.P)
        + _dot(s.e_P, s.e_P @ d.U)
        + np.einsum("kij,jl,kil->k", s.dKx_t, inv(ctrl.Gamma_x_), s.dKx_t)
        + np.einsum("kij,jl,kil->k", s.dKr_t, inv(ctrl.Gamma_r_), s.dKr_t)
        + np.einsum("kji,jl,kli->k", s.Om_t, inv(ctrl.Gamma_Omega_), s.Om_t)
        + np.einsum("kij,jl,kil->k", s.Lh_t, inv(ctrl.Gamma_Lambda_), s.Lh_t)
    )


def _law(s: _Run, ctrl: Bomac) -> tuple[np.ndarray, ...]:
    """The adjoints s₁ = η, s₂ = μ of (41) and the parameter rates of (43), real time."""
    d = ctrl.design
    eps, g, k = d.eps, ctrl.gamma_, ctrl.kappa_
    G = np.einsum("ij,kjl->kil", d.B_P, s.Lh)
    AmiT = np.linalg.inv(d.Am).T
    w = s.v + 2 * np.einsum("knm,kn->km", s.Om, s.x)
    s1 = s.e @ d.P + g * eps * _mv(AmiT @ d.P, _mv(G, s.v))
    s2 = s.e_P @ d.U - k * eps * _mv(AmiT @ d.U, _mv(G, w))
    Gs1 = np.einsum("kji,kj->ki", G, s1)
    dKx = eps * np.einsum("ki,kj->kij", Gs1, s.x @ ctrl.Gamma_x_)
    dKr = eps * np.einsum("ki,kj->kij", Gs1, s.r @ ctrl.Gamma_r_)
    dOm = -eps * np.einsum(
        "ki,kj->kij", s.x @ ctrl.Gamma_Omega_, np.einsum("kji,kj->ki", G, s1 + s2)
    )
    vo = s.theta[:, d.B.shape[0] :]
    dLh = -eps * np.einsum("ki,kj->kij", s2 @ d.B_P, vo @ ctrl.Gamma_Lambda_)
    return dKx, dKr, dOm, dLh, G, w


def _V_dot(s: _Run, ctrl: Bomac, plant: Plant) -> np.ndarray:
    """dV/dt along the run by the chain rule: the true plant (1) for ẋ, (3), (25)
    and (43) for the rest."""
    d = ctrl.design
    eps = d.eps
    dKx, dKr, dOm, dLh, G, _ = _law(s, ctrl)
    BL = plant.B @ plant.Lambda
    xdot = s.x @ plant.A.T + (s.u + s.x @ plant.Omega) @ BL.T
    xm_dot = s.x_m @ d.Am.T + s.r @ d.Bm.T
    vo = s.theta[:, d.B.shape[0] :]
    xh_dot = s.x_hat @ d.Am.T + s.x @ (eps * d.A_P - d.Am).T + eps * _mv(G, vo)
    inv = np.linalg.inv
    return (
        2 * _dot(s.e @ d.P, xm_dot - xdot)
        + 2 * _dot(s.e_P @ d.U, xh_dot - xdot)
        + 2 * np.einsum("kij,jl,kil->k", s.dKx_t, inv(ctrl.Gamma_x_), dKx)
        + 2 * np.einsum("kij,jl,kil->k", s.dKr_t, inv(ctrl.Gamma_r_), dKr)
        + 2 * np.einsum("kji,jl,kli->k", s.Om_t, inv(ctrl.Gamma_Omega_), dOm)
        + 2 * np.einsum("kij,jl,kil->k", s.Lh_t, inv(ctrl.Gamma_Lambda_), dLh)
    )


def _channels(s: _Run, d: Design, ip: IdealParameters) -> tuple[np.ndarray, ...]:
    """σ, σ_P of (26)–(27); a = Λ̂ṽ (the γ channel, ṽ = Θ̃ᵀΦ); b = [I I]Ξ̃ᵀθ and
    c = [I I]Ξ*ᵀθ (the κ channel, b + c = Λ̂w), as read in docs/theory.md."""
    n = d.B.shape[0]
    sigma = _mv(s.Lh_t, s.v_t)
    sigma_P = -_mv(s.Lh_t, np.einsum("knm,kn->km", s.Om_t, s.x))
    a = _mv(s.Lh, s.v_t)
    vo = s.theta[:, n:]
    b = _mv(s.Lh, np.einsum("knm,kn->km", s.Om_t, s.x)) + _mv(s.Lh_t, vo)
    c = _mv(s.Lh, s.x @ ip.Omega_P) + vo @ ip.Lambda.T
    return sigma, sigma_P, a, b, c


def _V_dot_reduced(s: _Run, ctrl: Bomac, ip: IdealParameters) -> np.ndarray:
    """ε × (53): −eᵀQe + 2eᵀPB_Pσ − e_PᵀWe_P + 2e_PᵀUB_Pσ_P + 2γε(Λ̂v)ᵀB_PᵀPAm⁻¹B_P(Λ̂ṽ)
    + 2κε(Λ̂w)ᵀB_PᵀUAm⁻¹B_P [I I]Ξ̃ᵀθ."""
    d = ctrl.design
    eps = d.eps
    sigma, sigma_P, a, b, _ = _channels(s, d, ip)
    _, _, _, _, _, w = _law(s, ctrl)
    Ami = np.linalg.inv(d.Am)
    N_P, N_U = d.B_P.T @ d.P @ Ami @ d.B_P, d.B_P.T @ d.U @ Ami @ d.B_P
    slow = (
        -_dot(s.e, s.e @ d.Q)
        + 2 * _dot(s.e @ d.P @ d.B_P, sigma)
        - _dot(s.e_P, s.e_P @ d.W)
        + 2 * _dot(s.e_P @ d.U @ d.B_P, sigma_P)
        + 2 * ctrl.gamma_ * eps * _dot(_mv(s.Lh, s.v) @ N_P, a)
        + 2 * ctrl.kappa_ * eps * _dot(_mv(s.Lh, w) @ N_U, b)
    )
    return eps * slow


def _spec(X: np.ndarray) -> float:
    return float(np.linalg.norm(X, 2))


def _lmin(X: np.ndarray) -> float:
    return float(np.min(np.linalg.eigvalsh(0.5 * (X + X.T))))


def _bound(s: _Run, ctrl: Bomac, ip: IdealParameters) -> dict[str, Any]:
    """ε × (57) per sample, the ultimate bounds (61) and the set (62).

    (57) with two readings (docs/theory.md): the negative γ and κ terms use
    ‖Λ̂Θ̃ᵀΦ‖² and ‖[I I]Ξ̃ᵀθ‖², since ‖Φ‖²‖Λ̂‖²‖Θ̃‖² is an upper, not a lower,
    bound; and λ_min is taken of B_Pᵀ(·)B_P, since λ_min(B̄_Pᵀ(·)B̄_P) = 0 for
    B̄_P = [B_P B_P]. Completing the squares as in (58)–(59) gives (61).
    """
    d = ctrl.design
    eps, g, k = d.eps, ctrl.gamma_, ctrl.kappa_
    sigma, sigma_P, a, b, _ = _channels(s, d, ip)
    Ami = np.linalg.inv(d.Am)
    R_Q = d.B_P.T @ Ami.T @ d.Q @ Ami @ d.B_P
    R_W = d.B_P.T @ Ami.T @ d.W @ Ami @ d.B_P
    N_P = d.B_P.T @ d.P @ Ami @ d.B_P
    NU_bar = np.vstack([d.B_P.T, d.B_P.T]) @ d.U @ Ami @ d.B_P  # B̄_PᵀUAm⁻¹B_P
    sigma_0, sigma_P0 = float(np.max(_norm(sigma))), float(np.max(_norm(sigma_P)))
    Theta_0 = _spec(ip.Theta)
    # Ξ* = blockdiag(Ω_P*Λ̂ᵀ, Λᵀ) carries Λ̂, so its sup is over the run.
    Xi_0 = max(max(_spec(L @ ip.Omega_P.T) for L in s.Lh), _spec(ip.Lambda))
    Lh_norm = np.array([_spec(L) for L in s.Lh])
    # Coefficients c_i and offsets z_i of −c_i(y_i − z_i)² + c_i z_i², (58)–(59).
    c = np.array([_lmin(d.Q), _lmin(d.W), g * eps**2 * _lmin(R_Q), k * eps**2 * _lmin(R_W)])
    y = np.stack([_norm(s.e), _norm(s.e_P), _norm(a), _norm(b)], axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.stack(
            [
                np.full(len(y), _spec(d.P @ d.B_P) * sigma_0 / c[0]),
                np.full(len(y), _spec(d.U @ d.B_P) * sigma_P0 / c[1]),
                _spec(N_P) * Lh_norm * _norm(s.phi) * Theta_0 / (eps * _lmin(R_Q)),
                _spec(NU_bar) * Xi_0 * _norm(s.theta) / (eps * _lmin(R_W)),
            ],
            axis=1,
        )
    z = np.where(c > 0, z, 0.0)  # γ = 0 or κ = 0: that channel is absent
    C = np.sum(c * z**2, axis=1)
    slow = np.sum(-c * (y - z) ** 2, axis=1) + C
    with np.errstate(divide="ignore"):
        ultimate = np.where(c > 0, z + np.sqrt(C[:, None] / np.where(c > 0, c, 1.0)), np.inf)
    return dict(
        bound=eps * slow,
        coords=y,
        ultimate=ultimate,
        outside=np.any(y > ultimate, axis=1),
        sigma_0=sigma_0,
        sigma_P0=sigma_P0,
        Theta_0=Theta_0,
        Xi_0=Xi_0,
    )


def lyapunov(result: SimulationResult, controller: Bomac, plant: Plant) -> LyapunovAnalysis:
    """Theorem 1 along a run: V of (51), dV/dt, the bound (57), the set (62).

    The estimation errors are ΔK̃_x = ΔK_x − ΔK_x*, ΔK̃_r = ΔK_r − ΔK_r*,
    Ω̃_P = Ω_P − Ω_P*, Λ̃ = Λ̂ − Λ, with the ideal values of
    :func:`ideal_parameters` ((16), (21), Remark 3) for the true plant. V is
    the same function in slow and real time; its rate is ε d/dτ.

    The bound (57) needs sup ‖σ‖ = σ₀, sup ‖σ_P‖ = σ_P0 (26)–(27) and
    Ξ₀ = sup ‖Ξ*‖ (57), which are not known a priori: they are taken as the
    maxima over this run, so the bound describes this run only. Θ₀ = ‖Θ*‖ is
    a constant. The ultimate bounds ζ, β, ξ, χ of (61) move with Φ, θ and Λ̂
    (z5–z8 of (58)), so they are given per sample.

    The paper's proof treats x as following the reduced model (16) exactly
    (the inner solution of (7)–(8) neglected); ``V_dot_reduced`` is that
    derivative, and ``V_dot − V_dot_reduced`` is what the boundary layer of
    the real plant and actuator adds. An input disturbance ``d`` given to
    :func:`bomac.simulate` is not recorded: analyse runs without one.

    Parameters
    ----------
    result : SimulationResult
        A run of ``controller`` on ``plant`` (any ``record_every``).
    controller : Bomac
        The BOMAL controller (43) of the run, without a projection bound.
    plant : Plant
        The true linear plant of the run (its Ω* and Λₜ), without sensor noise.

    Returns
    -------
    LyapunovAnalysis

    Raises
    ------
    InvalidInputError
        ``controller`` is not a :class:`~bomac.Bomac` (or has ``theta_max``);
        ``plant`` is not a noiseless linear :class:`~bomac.Plant` of the same
        sizes; ``result`` is not a run of this size and kind.

    Warns
    -----
    MatchingWarning
        Remark 3's rank condition fails (m < n): (21) holds in least squares only.

    Examples
    --------
    The paper's turbofan at sea level with the "uncertain" plant, its mission
    compressed to 3 s. V starts at the ideal-parameter errors alone (e = e_P
    = 0) and rises while the run stays inside the set (62), which the
    theorem allows:

    >>> import numpy as np, bomac
    >>> case = bomac.presets.turbofan("slc", scenario="uncertain", t_end=3.0)
    >>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt,
    ...                      record_every=10)
    >>> lya = bomac.analysis.lyapunov(res, case.controller, case.plant)
    >>> round(float(lya.V[0]), 4), round(float(lya.V[-1]), 4), int(lya.outside.sum())
    (2.7024, 2.8298, 0)
    >>> lya.bound_holds, lya.consistent, lya.ultimate.shape
    (True, True, (301, 4))
    """
    _check(result, controller, plant)
    d = controller.design
    ip = ideal_parameters(d, plant)
    s = _run(result, d, ip)
    parts = _bound(s, controller, ip)
    return LyapunovAnalysis(
        t=result.t,
        V=_V(s, controller),
        V_dot=_V_dot(s, controller, plant),
        V_dot_reduced=_V_dot_reduced(s, controller, ip),
        ideal=ip,
        **parts,
    )
