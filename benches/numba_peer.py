"""A numba peer of bomac's sweep: the paper's 2×2 BOMAC loop by hand, in numba.

Written from the equations of docs/theory.md ("Closed loop", "Adaptive laws",
"Integration") and the plain-NumPy reference ``tests/support/reference_numpy.py``,
never from the Rust core: plant (1), slow actuator (2), reference model (3),
predictor (25)·ε, the command (18)–(20) and the real-time BOMAL law (43), with
every 2×2 product written out in scalars. Classic fixed-step RK4 over the 24
states, the command linear between samples (bomac's default ``hold="linear"``),
one case of a γ × κ grid per thread (``numba.prange``), and the MAE of each
output (mean over the N+1 samples of |y − r|·design value, y = x) as the
sweep's indices define it.

The design matrices (16), (19), (39) come from the NumPy reference's
``ref_design``, not from bomac, so a match with ``bomac.sweep`` checks the
whole chain. ``benches/compare.py --only peer`` times the two;
``tests/test_numba_peer.py`` checks them against each other.

Run ``python benches/numba_peer.py`` for a quick self-check (needs numba, the
``bench`` extra).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests" / "support"))
from reference_numpy import ref_design  # noqa: E402  (independent of bomac)

#: Number of integrated states: x, u, x_m, x̂ (2 each), ΔK_x, ΔK_r, Ω_P, Λ̂ (4 each).
NSTATE = 24

# Offsets of each 2×2 matrix (row-major) in the parameter vector.
_AT, _BT, _EM, _AM, _BM, _APM, _KX, _KR, _BP, _P, _U, _SP, _SU, _GX, _GR, _GO, _GL = (
    4 * i for i in range(17)
)
NPARAM = 4 * 17 + 1  # ... and ε last


def loop_parameters(plant, nominal: dict) -> np.ndarray:
    """The flat parameter vector of the kernel for a true plant and the paper's design.

    ``plant`` is a :class:`bomac.Plant` (its A, B, ε, M, Ω*, Λₜ); ``nominal`` the
    controller's numbers (``bomac.presets.TURBOFAN``). γ and κ are per case.
    """
    d = ref_design(
        nominal["A"],
        nominal["B"],
        nominal["M"],
        nominal["eps"],
        nominal["Am"],
        nominal["Bm"],
        nominal["Q"],
        nominal["W"],
    )
    eps = float(nominal["eps"])
    Am = np.asarray(nominal["Am"], dtype=float)
    AmiT = np.linalg.inv(Am).T
    # The true plant with Λₜ and Ω* folded in: ẋ = (A + BΛΩ*ᵀ) x + BΛ u.
    BL = plant.B @ plant.Lambda
    mats = [
        plant.A + BL @ plant.Omega.T,
        BL,
        plant.eps * plant.M,
        Am,
        np.asarray(nominal["Bm"], dtype=float),
        eps * d["A_P"] - Am,
        d["K_x"],
        d["K_r"],
        d["B_P"],
        d["P"],
        d["U"],
        eps * AmiT @ d["P"],  # s₁'s modification is γ·(ε Aₘ⁻ᵀ P) G v
        eps * AmiT @ d["U"],  # s₂'s is −κ·(ε Aₘ⁻ᵀ U) G w
        nominal["Gamma_x"],
        nominal["Gamma_r"],
        nominal["Gamma_Omega"],
        nominal["Gamma_Lambda"],
    ]
    out = np.concatenate([np.asarray(m, dtype=float).reshape(4) for m in mats] + [[eps]])
    assert out.shape == (NPARAM,)
    return out


@numba.njit(inline="always")
def _mv(c, o, a, b):
    """(c[o:o+4] as a row-major 2×2) @ (a, b)."""
    return c[o] * a + c[o + 1] * b, c[o + 2] * a + c[o + 3] * b


@numba.njit(inline="always")
def _mtv(c, o, a, b):
    """(c[o:o+4] as a row-major 2×2)ᵀ @ (a, b)."""
    return c[o] * a + c[o + 2] * b, c[o + 1] * a + c[o + 3] * b


@numba.njit(fastmath=False)
def deriv(s, r0, r1, c, gamma, kappa, out):
    """The closed loop's derivative at state ``s`` (24) and command (r0, r1) into ``out``."""
    x0, x1, u0, u1 = s[0], s[1], s[2], s[3]
    xm0, xm1, xh0, xh1 = s[4], s[5], s[6], s[7]
    kx00, kx01, kx10, kx11 = s[8], s[9], s[10], s[11]  # ΔK_x, m×n
    kr00, kr01, kr10, kr11 = s[12], s[13], s[14], s[15]  # ΔK_r, m×q
    om00, om01, om10, om11 = s[16], s[17], s[18], s[19]  # Ω_P, n×m
    l00, l01, l10, l11 = s[20], s[21], s[22], s[23]  # Λ̂, m×m
    eps = c[NPARAM - 1]

    # Ω_Pᵀ x, then v = (K_x + ΔK_x) x + (K_r + ΔK_r) r − Ω_Pᵀ x  (18)–(20)
    ox0 = om00 * x0 + om10 * x1
    ox1 = om01 * x0 + om11 * x1
    kx0, kx1 = _mv(c, _KX, x0, x1)
    kr0, kr1 = _mv(c, _KR, r0, r1)
    v0 = kx0 + kx00 * x0 + kx01 * x1 + kr0 + kr00 * r0 + kr01 * r1 - ox0
    v1 = kx1 + kx10 * x0 + kx11 * x1 + kr1 + kr10 * r0 + kr11 * r1 - ox1
    z0, z1 = v0 + ox0, v1 + ox1  # v + Ω_Pᵀ x
    w0, w1 = v0 + 2.0 * ox0, v1 + 2.0 * ox1  # w = v + 2 Ω_Pᵀ x
    e0, e1 = xm0 - x0, xm1 - x1
    ep0, ep1 = xh0 - x0, xh1 - x1

    # G = B_P Λ̂
    b00, b01, b10, b11 = c[_BP], c[_BP + 1], c[_BP + 2], c[_BP + 3]
    g00 = b00 * l00 + b01 * l10
    g01 = b00 * l01 + b01 * l11
    g10 = b10 * l00 + b11 * l10
    g11 = b10 * l01 + b11 * l11

    # s₁ = P e + γ ε Aₘ⁻ᵀ P G v,  s₂ = U e_P − κ ε Aₘ⁻ᵀ U G w  (43)
    gv0, gv1 = g00 * v0 + g01 * v1, g10 * v0 + g11 * v1
    gw0, gw1 = g00 * w0 + g01 * w1, g10 * w0 + g11 * w1
    pe0, pe1 = _mv(c, _P, e0, e1)
    sp0, sp1 = _mv(c, _SP, gv0, gv1)
    s10, s11 = pe0 + gamma * sp0, pe1 + gamma * sp1
    ue0, ue1 = _mv(c, _U, ep0, ep1)
    su0, su1 = _mv(c, _SU, gw0, gw1)
    s20, s21 = ue0 - kappa * su0, ue1 - kappa * su1

    # plant, actuator, reference model, predictor
    ax0, ax1 = _mv(c, _AT, x0, x1)
    bu0, bu1 = _mv(c, _BT, u0, u1)
    out[0], out[1] = ax0 + bu0, ax1 + bu1
    du0, du1 = _mv(c, _EM, u0 - v0, u1 - v1)
    out[2], out[3] = du0, du1
    am0, am1 = _mv(c, _AM, xm0, xm1)
    bm0, bm1 = _mv(c, _BM, r0, r1)
    out[4], out[5] = am0 + bm0, am1 + bm1
    ah0, ah1 = _mv(c, _AM, xh0, xh1)
    ap0, ap1 = _mv(c, _APM, x0, x1)
    gz0, gz1 = g00 * z0 + g01 * z1, g10 * z0 + g11 * z1
    out[6], out[7] = ah0 + ap0 + eps * gz0, ah1 + ap1 + eps * gz1

    # d/dt ΔK_x = ε (Gᵀs₁)(Γ_x x)ᵀ,  d/dt ΔK_r = ε (Gᵀs₁)(Γ_r r)ᵀ
    gs0 = eps * (g00 * s10 + g10 * s11)
    gs1 = eps * (g01 * s10 + g11 * s11)
    gx0, gx1 = _mv(c, _GX, x0, x1)
    gr0, gr1 = _mv(c, _GR, r0, r1)
    out[8], out[9], out[10], out[11] = gs0 * gx0, gs0 * gx1, gs1 * gx0, gs1 * gx1
    out[12], out[13], out[14], out[15] = gs0 * gr0, gs0 * gr1, gs1 * gr0, gs1 * gr1
    # d/dt Ω_P = −ε (Γ_Ω x)(Gᵀ(s₁ + s₂))ᵀ
    t0, t1 = s10 + s20, s11 + s21
    gt0 = g00 * t0 + g10 * t1
    gt1 = g01 * t0 + g11 * t1
    go0, go1 = _mv(c, _GO, x0, x1)
    out[16], out[17] = -eps * go0 * gt0, -eps * go0 * gt1
    out[18], out[19] = -eps * go1 * gt0, -eps * go1 * gt1
    # d/dt Λ̂ = −ε (B_Pᵀ s₂)(Γ_Λ (v + Ω_Pᵀ x))ᵀ
    bs0, bs1 = _mtv(c, _BP, s20, s21)
    gl0, gl1 = _mv(c, _GL, z0, z1)
    out[20], out[21] = -eps * bs0 * gl0, -eps * bs0 * gl1
    out[22], out[23] = -eps * bs1 * gl0, -eps * bs1 * gl1


@numba.njit(fastmath=False)
def mission_mae(c, gamma, kappa, r, dt, scale, out):
    """One mission by RK4 (command linear inside a step); MAE per output into ``out``."""
    s = np.zeros(NSTATE)
    s[20] = 1.0  # Λ̂(0) = I
    s[23] = 1.0
    k1, k2, k3, k4 = np.empty(NSTATE), np.empty(NSTATE), np.empty(NSTATE), np.empty(NSTATE)
    tmp = np.empty(NSTATE)
    n = r.shape[0] - 1
    half = 0.5 * dt
    sixth = dt / 6.0
    # sample 0: x = 0
    acc0 = abs((s[0] - r[0, 0]) * scale[0])
    acc1 = abs((s[1] - r[0, 1]) * scale[1])
    for k in range(n):
        ra0, ra1, rb0, rb1 = r[k, 0], r[k, 1], r[k + 1, 0], r[k + 1, 1]
        rh0, rh1 = 0.5 * (ra0 + rb0), 0.5 * (ra1 + rb1)
        deriv(s, ra0, ra1, c, gamma, kappa, k1)
        for j in range(NSTATE):
            tmp[j] = s[j] + half * k1[j]
        deriv(tmp, rh0, rh1, c, gamma, kappa, k2)
        for j in range(NSTATE):
            tmp[j] = s[j] + half * k2[j]
        deriv(tmp, rh0, rh1, c, gamma, kappa, k3)
        for j in range(NSTATE):
            tmp[j] = s[j] + dt * k3[j]
        deriv(tmp, rb0, rb1, c, gamma, kappa, k4)
        for j in range(NSTATE):
            s[j] += sixth * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
        acc0 += abs((s[0] - rb0) * scale[0])
        acc1 += abs((s[1] - rb1) * scale[1])
    out[0] = acc0 / (n + 1)
    out[1] = acc1 / (n + 1)


@numba.njit(parallel=True, fastmath=False)
def mae_cases(c, gammas, kappas, r, dt, scale):
    """MAE (cases, 2) of one mission per (γ, κ) pair, one case per thread."""
    cases = gammas.shape[0]
    out = np.empty((cases, 2))
    for i in numba.prange(cases):
        mission_mae(c, gammas[i], kappas[i], r, dt, scale, out[i])
    return out


def compile_kernel(c: np.ndarray, r: np.ndarray, dt: float, scale: np.ndarray) -> float:
    """Compiles the kernel (the first call, on a 2-step mission), returns the seconds."""
    t0 = time.perf_counter()
    mae_cases(c, np.zeros(2), np.zeros(2), np.ascontiguousarray(r[:3]), dt, scale)
    return time.perf_counter() - t0


def main() -> None:
    from bench_cases import sweep_case

    import bomac

    case = bomac.presets.turbofan("slc")
    c = loop_parameters(case.plant, bomac.presets.TURBOFAN)
    scale = case.design_x
    print(f"numba {numba.__version__}; compile {compile_kernel(c, case.r, case.dt, scale):.2f} s")
    g = np.linspace(0.0005, 0.02, 4)
    gg, kk = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    t0 = time.perf_counter()
    mae = mae_cases(c, gg, kk, case.r, case.dt, scale)
    t1 = time.perf_counter()
    cases = [{"controller.gamma": a, "controller.kappa": b} for a, b in zip(gg, kk)]
    sw = sweep_case(case, cases=cases)
    rel = np.max(np.abs(mae / sw.metrics["MAE"] - 1.0))
    print(f"{len(gg)} cases in {t1 - t0:.3f} s; max relative MAE difference to bomac {rel:.1e}")


if __name__ == "__main__":
    main()
