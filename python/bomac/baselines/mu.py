"""μ-synthesis baseline (the paper's refs. [33], [34]) by D–K iteration with dkpy.

Design model, as the paper's baselines: the *nominal* plant ẋ = A x + B u with
a *fast* actuator (u = v); the measured and tracked outputs are the states
(q = n).  The controller sees the tracking error e = r − x and outputs v.

Generalised plant (weights are ours; the paper does not give its own)::

            w_Δ ──►(+)──► G = (sI − A)⁻¹B ──► x          z_Δ = W_Δ v
                    ▲                          │          z_p = W_p e
     v ─────────────┴──────────────────────────┼──►       z_u = W_u v
     r ───────────────────────────────►(+)◄────┘ −        y   = e = r − x
                                        e

* W_p = diag((s/M_s + ω_b)/(s + ω_b A_ε)): performance, a low-pass on the
  tracking error — |S| ≤ 1/|W_p|: bandwidth ω_b, peak sensitivity M_s, and
  a gain 1/A_ε at low frequency (the integral-like part; A_ε > 0 because the
  Riccati H∞ solvers cannot take a weight pole on the imaginary axis).
* W_u = w_u·I: control effort.
* W_Δ = diag((τ s + r₀)/((τ/r_∞) s + 1)): multiplicative input uncertainty,
  r₀ at low frequency, r_∞ at high frequency, |W_Δ| = 1 near ω ≈ 1/τ —
  unmodelled fast actuator/sensor dynamics and gain errors.
* Structure Δ = diag(δ₁, …, δ_m, Δ_P): one complex scalar per actuator and
  a full complex performance block from [z_p; z_u] to r.

D–K iteration: dkpy's :class:`~dkpy.DkIteration` with dkpy's SSV upper bound
(:class:`~dkpy.SsvLmiBisection`, Clarabel with cvxpy's default tolerances) and
D-scale fit (:class:`~dkpy.DScaleFitSlicot`).  Where the LMI bisection fails
at a frequency (Clarabel can panic on the rank-deficient N(jω) of this
problem; Rust prints the panic on stderr, we recover), the bound there is
computed by direct minimisation of σ̄(D_l N D_r⁻¹) over the D-scales (any D
gives a valid upper bound); ``info["ssv_solver_fallbacks"]`` counts them.
The K-step is our own :class:`dkpy.ControllerSynthesis`: SLICOT SB10FD (the
H∞ controller for a given γ, via slycot) inside a bisection on γ, then the
controller at γ = (1 + gamma_margin)·γ_min (a slightly suboptimal controller
is much better conditioned than the optimal one).  We do not use
``control.hinfsyn`` (SB10AD) because on the plants here it fails with "the
controller is not admissible" for some formulations where SB10FD succeeds.
The iteration keeps the controller with the lowest μ peak.

Exact integral action: the H∞/μ controller has n poles at ≈ −ω_b A_ε (the
W_p poles).  They are separated (ordered real Schur form + Sylvester
block-diagonalisation) and moved to exactly 0, in coordinates where those
states are ∫e dt; so the closed loop tracks constant commands with zero
steady-state error (closed-loop DC gain r → x equal to I).  The rest of the
controller is reduced by balanced singular-perturbation truncation
(``control.balred``, method "matchdc", keeping its DC gain) to the smallest
order that keeps the nominal closed loop stable and the μ peak within
``reduce_mu_tol`` of the full-order value.

Fallback ``method="hinf-mixsyn"``: a single H∞ mixed-sensitivity design on
python-control's mixed-sensitivity plant ``control.augw(G, W_p, W_u, W_Δ)``
(S / KS / T, with W_Δ on the output complementary sensitivity T — for this
square plant a stand-in for the input uncertainty), i.e. the problem
``control.mixsyn`` solves; we solve it with the same γ-suboptimal SB10FD
synthesis rather than ``control.mixsyn`` itself, whose optimal-γ controller has
a pole near −10⁹ rad/s here.  Then the same integrator snapping and reduction;
``info["mu_peak"]`` is still evaluated on the μ problem above, for comparison.

python-control, slycot, cvxpy and dkpy are imported inside the functions.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import numpy as np

from .._checks import as_int, as_nonnegative, as_positive
from ..baselines._deps import require
from ..baselines.statespace import LtiController, _check_plant
from ..errors import invalid

__all__ = ["design_mu", "mu_generalized_plant", "error_feedback_controller"]

_WHAT = "the mu-synthesis baseline"


def error_feedback_controller(
    A_k: Any, B_k: Any, C_k: Any, D_k: Any, name: str = "mu", info: dict | None = None
) -> LtiController:
    """Realise an error-feedback controller v = K(s) e, e = r − x, with input [r; x].

    B_c = [B_k, −B_k], D_c = [D_k, −D_k].

    Parameters
    ----------
    A_k : (k, k) array_like
        State matrix of K(s) (k may be 0).
    B_k : (k, n) array_like
        Input matrix of K(s), input e.
    C_k : (m, k) array_like
        Output matrix of K(s).
    D_k : (m, n) array_like
        Feedthrough of K(s).
    name : str, default "mu"
        Label of the controller.
    info : dict, optional
        Design details to attach (default empty).

    Returns
    -------
    LtiController
        Order k, input [r; x] (2n), output v (m).

    Examples
    --------
    A PI controller v = 3 e + 2 ∫e on ẋ = −x + u:

    >>> from bomac.baselines import error_feedback_controller
    >>> c = error_feedback_controller([[0.0]], [[1.0]], [[2.0]], [[3.0]], name="pi")
    >>> c.B_c.tolist(), c.D_c.tolist()
    ([[1.0, -1.0]], [[3.0, -3.0]])
    >>> c.is_stable([[-1.0]], [[1.0]]), c.dc_gain([[-1.0]], [[1.0]]).tolist()
    (True, [[1.0]])
    """
    A_k = np.array(A_k, dtype=float)
    B_k = np.atleast_2d(np.array(B_k, dtype=float))
    D_k = np.atleast_2d(np.array(D_k, dtype=float))
    C_k = np.array(C_k, dtype=float).reshape(D_k.shape[0], A_k.shape[0] if A_k.size else 0)
    B_k = B_k.reshape(A_k.shape[0] if A_k.size else 0, D_k.shape[1])
    return LtiController(
        A_c=A_k,
        B_c=np.hstack([B_k, -B_k]),
        C_c=C_k,
        D_c=np.hstack([D_k, -D_k]),
        name=name,
        info={} if info is None else info,
    )


def _weights_dict(
    bandwidth,
    peak_sensitivity,
    low_freq_leak,
    effort_weight,
    uncertainty_low,
    uncertainty_high,
    uncertainty_tau,
) -> dict:
    return {
        "bandwidth": as_positive("bandwidth", bandwidth),
        "peak_sensitivity": as_positive("peak_sensitivity", peak_sensitivity),
        "low_freq_leak": as_positive("low_freq_leak", low_freq_leak),
        "effort_weight": as_positive("effort_weight", effort_weight),
        "uncertainty_low": as_positive("uncertainty_low", uncertainty_low),
        "uncertainty_high": as_positive("uncertainty_high", uncertainty_high),
        "uncertainty_tau": as_positive("uncertainty_tau", uncertainty_tau),
    }


def mu_generalized_plant(A: Any, B: Any, weights: dict):
    """Generalised plant P for the μ design, as numpy matrices.

    Inputs ``[w_Δ (m); r (n); v (m)]``, outputs ``[z_Δ (m); z_p (n); z_u (m); e (n)]``,
    states ``[x (n); W_p (n); W_Δ (m)]``.  Returns ``(A_P, B_P, C_P, D_P)``.

    Parameters
    ----------
    A : (n, n) array_like
        Nominal plant matrix (invertible).
    B : (n, m) array_like
        Nominal input matrix (rank n).
    weights : dict
        ``bandwidth``, ``peak_sensitivity``, ``low_freq_leak`` (W_p),
        ``effort_weight`` (W_u) and ``uncertainty_low``, ``uncertainty_high``,
        ``uncertainty_tau`` (W_Δ), as the keywords of :func:`design_mu`.

    Returns
    -------
    A_P : (2n + m, 2n + m) ndarray
    B_P : (2n + m, 2m + n) ndarray
    C_P : (2n + 2m, 2n + m) ndarray
    D_P : (2n + 2m, 2m + n) ndarray

    Examples
    --------
    >>> from bomac.baselines import mu_generalized_plant
    >>> from bomac.presets import TURBOFAN
    >>> w = dict(bandwidth=5.0, peak_sensitivity=2.0, low_freq_leak=1e-4, effort_weight=0.01,
    ...          uncertainty_low=0.1, uncertainty_high=2.0, uncertainty_tau=0.02)
    >>> [M.shape for M in mu_generalized_plant(TURBOFAN["A"], TURBOFAN["B"], w)]
    [(6, 6), (6, 6), (8, 6), (8, 6)]
    """
    A, B = _check_plant(A, B)
    n, m = B.shape
    wb, Ms, leak = weights["bandwidth"], weights["peak_sensitivity"], weights["low_freq_leak"]
    wu = weights["effort_weight"]
    r0, rinf, tau = (
        weights["uncertainty_low"],
        weights["uncertainty_high"],
        weights["uncertainty_tau"],
    )
    In, Im = np.eye(n), np.eye(m)
    Z = np.zeros
    # W_p = 1/Ms + wb (1 - leak/Ms) / (s + wb leak)
    p_pole = wb * leak
    p_out = wb * (1.0 - leak / Ms)
    # W_Δ = rinf + (r0 - rinf) / ((tau/rinf) s + 1)
    d_pole = rinf / tau
    A_P = np.block(
        [
            [A, Z((n, n)), Z((n, m))],
            [-In, -p_pole * In, Z((n, m))],
            [Z((m, n)), Z((m, n)), -d_pole * Im],
        ]
    )
    B_P = np.block(
        [
            [B, Z((n, n)), B],
            [Z((n, m)), In, Z((n, m))],
            [Z((m, m)), Z((m, n)), d_pole * Im],
        ]
    )
    C_P = np.block(
        [
            [Z((m, n)), Z((m, n)), (r0 - rinf) * Im],
            [-In / Ms, p_out * In, Z((n, m))],
            [Z((m, n)), Z((m, n)), Z((m, m))],
            [-In, Z((n, n)), Z((n, m))],
        ]
    )
    D_P = np.block(
        [
            [Z((m, m)), Z((m, n)), rinf * Im],
            [Z((n, m)), In / Ms, Z((n, m))],
            [Z((m, m)), Z((m, n)), wu * Im],
            [Z((n, m)), In, Z((n, m))],
        ]
    )
    return A_P, B_P, C_P, D_P


class _SynthesisFailed(RuntimeError):
    pass


def _is_solver_panic(exc: BaseException) -> bool:
    # Clarabel (Rust, via pyo3) can panic on ill-conditioned cones; pyo3 turns
    # that into pyo3_runtime.PanicException, a BaseException subclass.
    return type(exc).__name__ == "PanicException"


def _ssv_direct(N: np.ndarray, block_sizes: list) -> tuple:
    """μ upper bound min_d σ̄(D_l N D_r⁻¹) by direct minimisation over the D-scales.

    For the block structure used here: complex full blocks, one positive scalar
    d_k per block (the last one fixed to 1, as in dkpy).  ``block_sizes`` is
    ``[(n_in, n_out), ...]``.  Any D gives a valid upper bound; a local
    minimiser (Nelder–Mead on log d) is enough.  Used only where dkpy's LMI
    bisection fails (Clarabel can panic on the rank-deficient N(jω) here).
    """
    from scipy.optimize import minimize

    k = len(block_sizes) - 1
    outs = np.array([b[1] for b in block_sizes])
    ins = np.array([b[0] for b in block_sizes])

    def scales(x):
        d = np.exp(np.append(x, 0.0))
        return np.repeat(d, outs), np.repeat(d, ins)

    def f(x):
        dl, dr = scales(x)
        return np.log(np.linalg.norm((dl[:, None] * N) / dr[None, :], 2))

    if k == 0:
        x = np.zeros(0)
    else:
        best = None
        for x0 in (np.zeros(k),):
            res = minimize(
                f,
                x0,
                method="Nelder-Mead",
                options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 2000 * k},
            )
            if best is None or res.fun < best.fun:
                best = res
        assert best is not None  # the loop above ran at least once
        x = best.x
    dl, dr = scales(x)
    return float(np.exp(f(x))), np.diag(dl).astype(complex), np.diag(dr).astype(complex)


def _make_ssv(dkpy, n_jobs):
    """dkpy's LMI SSV upper bound (Clarabel, cvxpy-default tolerances) with a
    per-frequency fallback to :func:`_ssv_direct` where it fails."""

    class SsvLmiBisectionRobust(dkpy.SsvLmiBisection):
        def __init__(self):
            # dkpy's default Clarabel tolerances (1e-9) panic more often here.
            super().__init__(
                bisection_rtol=1e-3, n_jobs=n_jobs, solver_params={"solver": "CLARABEL"}
            )
            self.fallbacks = 0

        def _one(self, N_omega, block_structure):
            try:
                out = super().compute_ssv(N_omega, block_structure)
            except BaseException as exc:  # noqa: BLE001 - see _is_solver_panic
                if not (_is_solver_panic(exc) or isinstance(exc, Exception)):
                    raise
                return None
            if out[0] is None or any(v is None for v in np.atleast_1d(out[0])):
                return None
            return out

        def compute_ssv(self, N_omega, block_structure=None):
            out = self._one(N_omega, block_structure)
            if out is not None:
                return out
            bs = block_structure
            sizes = [(b.n_exogenous_inputs, b.n_exogenous_outputs) for b in bs]
            if not all(isinstance(b, dkpy.ComplexFullBlock) for b in bs):
                raise RuntimeError("structured singular value computation failed")
            mus, dls, drs = [], [], []
            for i in range(N_omega.shape[2]):
                r = self._one(N_omega[:, :, i : i + 1], bs)
                if r is not None:
                    mus.append(float(np.ravel(r[0])[0]))
                    dls.append(np.asarray(r[1])[:, :, 0])
                    drs.append(np.asarray(r[2])[:, :, 0])
                else:
                    self.fallbacks += 1
                    mu_i, dl, dr = _ssv_direct(N_omega[:, :, i], sizes)
                    mus.append(mu_i)
                    dls.append(dl)
                    drs.append(dr)
            D_l = np.array(dls, dtype=complex).transpose(1, 2, 0)
            D_r = np.array(drs, dtype=complex).transpose(1, 2, 0)
            return np.array(mus), D_l, D_r, {"fallback_frequencies": self.fallbacks}

    return SsvLmiBisectionRobust()


def _make_hinf_synthesis(dkpy, control, slycot, gamma_margin: float, gamma_rtol: float):
    """A dkpy ControllerSynthesis: SB10FD + bisection on γ, suboptimal by gamma_margin."""

    class HinfSynSb10fdBisection(dkpy.ControllerSynthesis):
        def __init__(self):
            self.history: list = []  # gamma actually used, per call

        @staticmethod
        def _try(P, n_y, n_u, gamma):
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    out = slycot.sb10fd(
                        P.nstates, P.ninputs, P.noutputs, n_u, n_y, gamma, P.A, P.B, P.C, P.D
                    )
            except Exception:  # SlycotError / arithmetic errors: γ infeasible
                return None
            Ak, Bk, Ck, Dk = (np.asarray(o) for o in out[:4])
            if not all(np.all(np.isfinite(X)) for X in (Ak, Bk, Ck, Dk)):
                return None
            K = control.ss(Ak, Bk, Ck, Dk)
            N = P.lft(K)
            if N.nstates and np.max(np.linalg.eigvals(N.A).real) >= 0:
                return None
            return K, N

        def synthesize(self, P, n_y, n_u):
            P = control.ss(P)
            if P.dt != 0:
                raise ValueError("Generalized plant must be continuous-time (`P.dt = 0`).")
            hi = 1.0
            while self._try(P, n_y, n_u, hi) is None:
                hi *= 2.0
                if hi > 1e8:
                    raise _SynthesisFailed(
                        "H-infinity synthesis (SB10FD) failed for every gamma <= 1e8"
                    )
            lo = 0.0 if hi == 1.0 else hi / 2.0
            while hi - lo > gamma_rtol * hi:
                mid = 0.5 * (lo + hi)
                if self._try(P, n_y, n_u, mid) is None:
                    lo = mid
                else:
                    hi = mid
            g = hi * (1.0 + gamma_margin)
            res = self._try(P, n_y, n_u, g)
            if res is None:  # non-monotone numerics: use the bisection point
                g = hi
                res = self._try(P, n_y, n_u, g)
            K, N = res
            self.history.append({"gamma": g, "gamma_min": hi})
            return K, N, g, {"gamma_min": hi}

    return HinfSynSb10fdBisection()


def _snap_integrators(K, n: int, slow_bound: float):
    """Split K = (A,B,C,D) into n near-integrator modes + the rest; make them exact.

    Returns (K_I, A_f, B_f, C_f, D, slow_eigs) with v = K_I ∫e + fast part.
    """
    import scipy.linalg as sla

    A, B, C, D = (np.asarray(X, dtype=float) for X in (K.A, K.B, K.C, K.D))
    ev = np.linalg.eigvals(A)
    order = np.argsort(np.abs(ev))
    slow = ev[order[:n]]
    if len(ev) < n or np.max(np.abs(slow)) > slow_bound:
        raise RuntimeError(
            f"expected {n} controller poles near 0 (|λ| <= {slow_bound:g}) from W_p, "
            f"found |λ| = {np.sort(np.abs(ev))[:n]}"
        )
    if len(ev) > n and np.abs(ev[order[n]]) <= 10 * np.max(np.abs(slow)):
        raise RuntimeError("near-integrator poles of the controller are not well separated")
    thr = 0.5 * (np.max(np.abs(slow)) + np.abs(ev[order[n]])) if len(ev) > n else np.inf
    T, Zs, sdim = sla.schur(A, output="real", sort=lambda re, im: np.hypot(re, im) < thr)
    if sdim != n:
        raise RuntimeError(f"Schur reordering selected {sdim} slow modes, expected {n}")
    T11, T12, T22 = T[:n, :n], T[:n, n:], T[n:, n:]
    Bt, Ct = Zs.T @ B, C @ Zs
    if T22.size:
        X = sla.solve_sylvester(T11, -T22, -T12)  # T11 X − X T22 = −T12
    else:
        X = np.zeros((n, 0))
    # x = Zs [I X; 0 I] ξ  ->  block-diagonal
    B_s = Bt[:n] - X @ Bt[n:]
    B_f = Bt[n:]
    C_s = Ct[:, :n]
    C_f = Ct[:, :n] @ X + Ct[:, n:]
    # integrator coordinates: x_s = B_s ξ_I with ξ̇_I = e (exact, slow block set to 0)
    if np.linalg.matrix_rank(B_s) < n:
        raise RuntimeError(
            "near-integrator modes of the controller are not driven by every error channel"
        )
    K_I = C_s @ B_s
    return K_I, T22, B_f, C_f, D, slow


def design_mu(
    A: Any,
    B: Any,
    *,
    method: str = "dk-iteration",
    bandwidth: float = 5.0,
    peak_sensitivity: float = 2.0,
    low_freq_leak: float = 1e-4,
    effort_weight: float = 0.01,
    uncertainty_low: float = 0.1,
    uncertainty_high: float = 2.0,
    uncertainty_tau: float = 0.02,
    omega: Any = None,
    max_iterations: int = 3,
    fit_order: int = 2,
    mu_rtol: float = 0.02,
    gamma_margin: float = 0.05,
    reduce: bool = True,
    reduce_mu_tol: float = 0.05,
    max_order: int | None = None,
    n_jobs: int | None = 1,
    name: str = "mu",
) -> LtiController:
    """μ-synthesis (D–K iteration, dkpy) error-feedback controller with integral action.

    Parameters
    ----------
    A, B:
        Nominal plant ẋ = A x + B u, fast actuator u = v (A invertible, rank B = n).
    method:
        ``"dk-iteration"`` (default) or ``"hinf-mixsyn"`` (the fallback: one
        H∞ mixed-sensitivity design on ``control.augw`` — see the module docstring).
    bandwidth, peak_sensitivity, low_freq_leak:
        ω_b [rad/s], M_s and A_ε of W_p = (s/M_s + ω_b)/(s + ω_b A_ε).
    effort_weight:
        w_u of W_u = w_u I.
    uncertainty_low, uncertainty_high, uncertainty_tau:
        r₀, r_∞, τ of W_Δ = (τ s + r₀)/((τ/r_∞) s + 1).
    omega:
        Frequency grid [rad/s] for μ and the D-scales; default logspace(−2, 3, 31).
    max_iterations, fit_order, mu_rtol:
        At most ``max_iterations`` D-steps with D-scales of order ``fit_order``;
        stops early when the μ peak improves by less than ``mu_rtol`` (relative).
    gamma_margin:
        Each K-step uses γ = (1 + gamma_margin) γ_min.
    reduce, reduce_mu_tol, max_order:
        Balanced reduction of the non-integrator part: smallest order with a
        stable nominal closed loop and μ peak ≤ (1 + reduce_mu_tol)·(full-order
        peak); ``max_order`` (total controller order, integrators included)
        caps it regardless of μ (stability is still required).
    n_jobs:
        Processes for dkpy's frequency-wise SSV computation (joblib; None/1 = serial).

    Returns
    -------
    LtiController
        Input [r; x], output v: B_c = [B_k, −B_k], D_c = [D_k, −D_k]; the first
        n controller states are ∫(r − x) dt.  ``info``: ``method``
        ("dk-iteration" or "hinf-mixsyn"), ``gamma`` (H∞ bound of the chosen
        K-step — on the D-scaled plant for D–K), ``mu_peak`` (SSV upper bound of
        the delivered controller over ``omega``), ``mu_peak_full`` (before
        integrator snapping and reduction), the μ/γ history, orders, Hankel
        singular values, ``K_integral`` (v = K_integral ∫e + …), closed-loop
        poles, weights and timing.

    Raises
    ------
    MissingDependencyError
        python-control, slycot, cvxpy or dkpy is not installed.
    InvalidInputError
        A bad argument.
    RuntimeError
        The synthesis or the order reduction failed.

    Examples
    --------
    The design takes some 10–20 s (either method), so it is not run here. On
    the paper's nominal turbofan model it returns a stable order-3 controller
    (two integrators and one reduced mode, from order 14 before reduction)
    with unit closed-loop DC gain and a μ peak of about 0.79 (< 1: robust
    performance):

    >>> import numpy as np
    >>> from bomac.baselines import design_mu
    >>> from bomac.presets import TURBOFAN
    >>> A, B = TURBOFAN["A"], TURBOFAN["B"]
    >>> c = design_mu(A, B, name="mu-synthesis")  # doctest: +SKIP
    >>> stable = c.is_stable(A, B)  # doctest: +SKIP
    >>> c.n_states, stable, bool(np.allclose(c.dc_gain(A, B), np.eye(2)))  # doctest: +SKIP
    (3, True, True)
    >>> c.info["method"], c.info["robust_performance"]  # doctest: +SKIP
    ('dk-iteration', True)
    """
    t0 = time.perf_counter()
    if method not in ("dk-iteration", "hinf-mixsyn"):
        raise invalid("method", f"must be 'dk-iteration' or 'hinf-mixsyn', got {method!r}")
    # dkpy (and its cvxpy) is needed by both methods: it also evaluates μ.
    control, slycot, _cvxpy, dkpy = require(["control", "slycot", "cvxpy", "dkpy"], _WHAT)
    A, B = _check_plant(A, B)
    n, m = B.shape
    w = _weights_dict(
        bandwidth,
        peak_sensitivity,
        low_freq_leak,
        effort_weight,
        uncertainty_low,
        uncertainty_high,
        uncertainty_tau,
    )
    omega = _check_mu_options(w, omega, max_iterations, fit_order, max_order, n)
    gamma_margin = as_nonnegative("gamma_margin", gamma_margin)
    mu_rtol = as_nonnegative("mu_rtol", mu_rtol)
    reduce_mu_tol = as_nonnegative("reduce_mu_tol", reduce_mu_tol)

    P = control.ss(*mu_generalized_plant(A, B, w))
    blocks = [dkpy.ComplexFullBlock(1, 1) for _ in range(m)] + [dkpy.ComplexFullBlock(n, n + m)]
    ssv = _make_ssv(dkpy, n_jobs)
    mu_of = _mu_evaluator(P, ssv, omega, blocks)
    info: dict = {"method": method, "weights": dict(w), "omega": omega}
    syn = _make_hinf_synthesis(dkpy, control, slycot, gamma_margin, 1e-3)
    if method == "dk-iteration":
        K_full, mu_full = _dk_iteration(
            dkpy, syn, ssv, P, n, m, omega, blocks, max_iterations, fit_order, mu_rtol, info
        )
    else:
        K_full, mu_full = _mixed_sensitivity(control, syn, A, B, w, mu_of, info)
    info["mu_peak_full"] = mu_full
    info["order_full"] = int(K_full.nstates)
    Ak, Bk, Ck, Dk, mu_c, mu_w = _snap_and_reduce(
        control, K_full, mu_full, A, B, w, reduce, reduce_mu_tol, max_order, mu_of, info
    )
    info["mu_peak"] = mu_c
    info["mu_omega"] = mu_w
    info["order"] = int(Ak.shape[0])
    ctrl = error_feedback_controller(Ak, Bk, Ck, Dk, name=name, info=info)
    info["closed_loop_poles"] = ctrl.poles(A, B)
    info["robust_performance"] = bool(mu_c < 1.0)
    info["ssv_solver_fallbacks"] = ssv.fallbacks
    info["elapsed_s"] = time.perf_counter() - t0
    return ctrl


def _check_mu_options(
    w: dict, omega: Any, max_iterations: Any, fit_order: Any, max_order: Any, n: int
) -> np.ndarray:
    """design_mu's option checks; returns the sorted frequency grid."""
    if w["low_freq_leak"] >= 1:
        raise invalid("low_freq_leak", "must be < 1 (it is A_ε, the inverse DC gain of W_p)")
    if omega is None:
        omega = np.logspace(-2, 3, 31)
    omega = np.asarray(omega, dtype=float).ravel()
    if omega.size < 3 or not np.all(np.isfinite(omega)) or np.any(omega <= 0):
        raise invalid("omega", "must hold at least 3 positive finite frequencies")
    as_int("max_iterations", max_iterations, minimum=1)
    as_int("fit_order", fit_order, minimum=0)
    if max_order is not None:
        # at least the n integrators
        as_int("max_order", max_order, minimum=n)
    return np.sort(omega)


def _mu_evaluator(P: Any, ssv: Any, omega: np.ndarray, blocks: list) -> Any:
    """K ↦ (μ peak over omega, μ per frequency) of the loop P ⋆ K; inf if unstable."""

    def mu_of(K: Any) -> tuple:
        N = P.lft(K)
        if N.nstates and np.max(np.linalg.eigvals(N.A).real) >= 0:
            return np.inf, None
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                mu_w, _, _, _ = ssv.compute_ssv(N(1j * omega), block_structure=blocks)
        except RuntimeError:
            return np.inf, None
        mu_w = np.asarray(mu_w, dtype=float)
        return float(np.max(mu_w)), mu_w

    return mu_of


def _dk_iteration(
    dkpy: Any,
    syn: Any,
    ssv: Any,
    P: Any,
    n: int,
    m: int,
    omega: np.ndarray,
    blocks: list,
    max_iterations: int,
    fit_order: int,
    mu_rtol: float,
    info: dict,
) -> tuple:
    """D–K iteration; the K-step with the smallest μ peak, and that peak."""
    records: list = []

    class _DkIterBest(dkpy.DkIteration):  # type: ignore[name-defined,misc]
        def _get_fit_order(self, iteration, omega_, mu_omega, D_l_omega, D_r_omega, P_, K, bs):
            records.append((float(np.max(mu_omega)), K, iteration))
            if iteration >= max_iterations:
                return None
            if len(records) >= 2 and records[-2][0] - records[-1][0] < mu_rtol * records[-2][0]:
                return None
            return fit_order

    dk = _DkIterBest(syn, ssv, dkpy.DScaleFitSlicot())
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            dk.synthesize(P, n, m, omega, blocks)
    except (_SynthesisFailed, RuntimeError, np.linalg.LinAlgError, ValueError, TypeError) as exc:
        if not records:
            raise RuntimeError(f"D-K iteration failed at the first K-step: {exc}") from exc
        info["dk_warning"] = f"D-K iteration stopped early: {exc}"
    best = int(np.argmin([r[0] for r in records]))
    mu_full, K_full, it_best = records[best]
    info["mu_history"] = [r[0] for r in records]
    info["gamma_history"] = [h["gamma"] for h in syn.history]
    info["gamma"] = float(syn.history[it_best]["gamma"])
    info["gamma_min"] = float(syn.history[it_best]["gamma_min"])
    info["iteration"] = it_best
    return K_full, mu_full


def _mixed_sensitivity(
    control: Any, syn: Any, A: np.ndarray, B: np.ndarray, w: dict, mu_of: Any, info: dict
) -> tuple:
    """The fallback: one H∞ mixed-sensitivity design; the controller and its μ peak."""
    n, m = B.shape
    s_ = control.tf("s")
    G = control.ss(A, B, np.eye(n), np.zeros((n, m)))
    wb, Ms, leak = w["bandwidth"], w["peak_sensitivity"], w["low_freq_leak"]
    Wp = (s_ / Ms + wb) / (s_ + wb * leak)
    Wd = (w["uncertainty_tau"] * s_ + w["uncertainty_low"]) / (
        (w["uncertainty_tau"] / w["uncertainty_high"]) * s_ + 1
    )
    W1 = control.ss(control.append(*([Wp] * n)))
    W3 = control.ss(control.append(*([Wd] * n)))
    W2 = control.ss([], [], [], w["effort_weight"] * np.eye(m))
    # control.mixsyn(G, W1, W2, W3) = hinfsyn(augw(G, W1, W2, W3)) at the optimal γ,
    # whose controller has a pole near -1e9 here; we solve the same augw
    # problem with the γ-suboptimal SB10FD synthesis used by the D-K steps.
    Paug = control.augw(G, W1, W2, W3)
    try:
        K_full, _, gam, sinfo = syn.synthesize(Paug, n, m)
    except _SynthesisFailed as exc:
        raise RuntimeError(f"H-infinity mixed-sensitivity synthesis failed: {exc}") from exc
    info["gamma"] = float(gam)
    info["gamma_min"] = float(sinfo["gamma_min"])
    info["weights"]["W3_on"] = "output complementary sensitivity T (augw/mixsyn)"
    info["synthesis"] = "control.augw(G, W_p, W_u, W_Δ) + SLICOT SB10FD, γ = (1+gamma_margin)·γ_min"
    mu_full, _ = mu_of(K_full)
    info["mu_history"] = [mu_full]
    return K_full, mu_full


def _snap_and_reduce(
    control: Any,
    K_full: Any,
    mu_full: float,
    A: np.ndarray,
    B: np.ndarray,
    w: dict,
    reduce: bool,
    reduce_mu_tol: float,
    max_order: Any,
    mu_of: Any,
    info: dict,
) -> tuple:
    """Exact integrators, then the smallest balanced reduction with a stable nominal loop
    and a μ peak within (1 + reduce_mu_tol) of the full order's: (A_k, B_k, C_k, D_k, μ, μ(ω))."""
    n = A.shape[0]
    slow_bound = 20.0 * w["bandwidth"] * w["low_freq_leak"]
    K_I, A_f, B_f, C_f, D_f, slow = _snap_integrators(K_full, n, slow_bound)
    info["snapped_poles"] = slow
    info["K_integral"] = K_I
    info["hsv"] = None
    candidates = _reduction_candidates(control, A_f, B_f, C_f, D_f, n, reduce, max_order, info)

    def assemble(Af: np.ndarray, Bf: np.ndarray, Cf: np.ndarray, Df: np.ndarray) -> tuple:
        r_ = Af.shape[0]
        A_k = np.block([[np.zeros((n, n)), np.zeros((n, r_))], [np.zeros((r_, n)), Af]])
        B_k = np.vstack([np.eye(n), Bf])
        C_k = np.hstack([K_I, Cf])
        return A_k, B_k, C_k, Df

    chosen = None
    mu_tol_abs = (1.0 + reduce_mu_tol) * mu_full if np.isfinite(mu_full) else np.inf
    last_stable = None
    for Af, Bf, Cf, Df in candidates:
        Ak, Bk, Ck, Dk = assemble(Af, Bf, Cf, Df)
        if not error_feedback_controller(Ak, Bk, Ck, Dk).is_stable(A, B):
            continue
        mu_c, mu_w = mu_of(control.ss(Ak, Bk, Ck, Dk))
        last_stable = (Ak, Bk, Ck, Dk, mu_c, mu_w)
        if mu_c <= mu_tol_abs or (max_order is not None and Af.shape[0] + n == max_order):
            chosen = last_stable
            break
    if chosen is None:
        chosen = last_stable
    if chosen is None:
        raise RuntimeError("no stable controller after integrator snapping / order reduction")
    return chosen


def _reduction_candidates(
    control: Any,
    A_f: np.ndarray,
    B_f: np.ndarray,
    C_f: np.ndarray,
    D_f: np.ndarray,
    n: int,
    reduce: bool,
    max_order: Any,
    info: dict,
) -> list:
    """Balanced reductions of the non-integrator part, smallest first, then the full part."""
    nf = A_f.shape[0]
    candidates = []
    if reduce and nf > 0:
        F = control.ss(A_f, B_f, C_f, D_f)
        if np.all(np.linalg.eigvals(A_f).real < 0):
            info["hsv"] = np.asarray(control.hankel_singular_values(F), dtype=float)
        orders = list(range(1, nf))
        if max_order is not None:
            orders = [r for r in orders if r + n <= max_order]
        for r in orders:
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    Fr = control.balred(F, r, method="matchdc")
            except Exception:
                continue
            candidates.append(
                (np.asarray(Fr.A), np.asarray(Fr.B), np.asarray(Fr.C), np.asarray(Fr.D))
            )
    if max_order is None or nf + n <= max_order:
        candidates.append((A_f, B_f, C_f, D_f))  # no reduction (last resort)
    return candidates
