"""Property test: on random valid closed loops the package equals the NumPy reference.

Hypothesis draws the structure of a configuration (sizes n, m, q; controller;
hold; which of Omega*, Lambda_t != I, x0, Lambda_hat(0), actuator position and
rate limits, projection, sensor noise and input disturbance are present; the
number of steps) and a seed from which the matrices are drawn: Hurwitz A, Am,
M with a negative-definite symmetric part; B of full column rank; SPD Q, W and
adaptation rates; a true plant perturbed from the nominal one.  The package
(``bomac.simulate``) and the independent reference (``reference_numpy``) must
agree on every recorded array to the tolerance of ``test_against_numpy``
(``reference_cases.TOL_SIM``).

``BOMAC_PROPERTY_SCALE=20`` multiplies the example count.
"""

from __future__ import annotations

import os
import warnings

import numpy as np
from hypothesis import HealthCheck, assume, given, note, settings
from hypothesis import strategies as st

from reference_cases import (
    ARRAYS,
    TOL_SIM,
    hurwitz,
    random_gains,
    rel_err,
    run_package,
    run_reference,
)

SCALE = float(os.environ.get("BOMAC_PROPERTY_SCALE", "1"))
KINDS = ("bomac", "ocm", "mrac", "fixed", "statespace")


@st.composite
def configurations(draw):
    n = draw(st.integers(1, 4))
    m = draw(st.integers(1, n))
    q = draw(st.integers(1, 3))
    kind = draw(st.sampled_from(KINDS))
    hold = draw(st.sampled_from(["linear", "zero"]))
    flags = {
        f: draw(st.booleans())
        for f in (
            "omega",
            "lambda",
            "x0",
            "lambda_hat0",
            "position",
            "rate",
            "projection",
            "noise",
            "disturbance",
        )
    }
    steps = draw(st.integers(100, 300))
    seed = draw(st.integers(0, 2**32 - 1))
    return make_config(n, m, q, kind, hold, flags, steps, seed)


def make_config(n, m, q, kind, hold, flags, steps, seed):
    """The configuration drawn from ``seed`` for the given structure."""
    rng = np.random.default_rng(seed)

    dt = 1e-3
    A = hurwitz(rng, n, 1.0)
    B = rng.normal(size=(n, m)) + 2.0 * np.eye(n, m)
    M = hurwitz(rng, m, 10.0)
    eps = float(rng.uniform(0.1, 0.5))
    Am = hurwitz(rng, n, 4.0)
    Bm = rng.normal(size=(n, q))
    gain = float(rng.uniform(10.0, 150.0))
    model = dict(A=A, B=B, M=M, eps=eps, Am=Am, Bm=Bm)
    ctrl = dict(
        **model,
        **random_gains(rng, n, m, q, gain, W=100.0, scalar_chance=0.3, symmetrize=True),
        gamma=float(rng.uniform(0, 0.05)),
        kappa=float(rng.uniform(0, 0.05)),
        Lambda_hat0=(np.eye(m) + 0.1 * rng.normal(size=(m, m)) if flags["lambda_hat0"] else None),
    )
    plant = dict(
        A=A * (1 + 0.05 * rng.normal(size=(n, n))),
        B=B * (1 + 0.05 * rng.normal(size=(n, m))),
        M=M * (1 + 0.05 * rng.normal()),
        eps=eps * float(rng.uniform(0.8, 1.2)),
        Omega=0.2 * rng.normal(size=(n, m)) if flags["omega"] else None,
        Lambda=(np.eye(m) + 0.15 * rng.normal(size=(m, m)) if flags["lambda"] else None),
    )
    ext = {}
    if flags["position"]:
        ext["u_min"] = -rng.uniform(0.02, 0.5, size=m)
        ext["u_max"] = rng.uniform(0.02, 0.5, size=m)
    if flags["rate"]:
        ext["u_rate"] = rng.uniform(0.1, 5.0, size=m)
    if flags["noise"]:
        ext["noise_std"] = rng.uniform(0.0, 0.02, size=n)
        ext["noise_seed"] = int(rng.integers(0, 2**63))
    t = dt * np.arange(steps + 1)
    freqs = rng.uniform(1.0, 8.0, size=q)
    r = rng.uniform(0.2, 1.0, size=q) * np.sin(np.outer(t, freqs) + rng.uniform(0, 6, size=q))
    d = 0.2 * rng.normal(size=(steps + 1, m)) if flags["disturbance"] else None
    x0 = 0.1 * rng.normal(size=n) if flags["x0"] else None
    theta_max = float(rng.uniform(0.01, 0.5)) if flags["projection"] else None
    ss = None
    if kind == "statespace":
        k = int(rng.integers(0, 3))
        ss = (
            hurwitz(rng, k, 2.0) if k else np.zeros((0, 0)),
            rng.normal(size=(k, q + n)),
            0.5 * rng.normal(size=(m, k)),
            0.5 * rng.normal(size=(m, q + n)),
        )
    return dict(
        n=n,
        m=m,
        q=q,
        kind=kind,
        hold=hold,
        ctrl=ctrl,
        plant=plant,
        ext=ext,
        r=r,
        d=d,
        x0=x0,
        dt=dt,
        theta_max=theta_max,
        statespace=ss,
        flags=flags,
        seed=seed,
    )


def _extensions(cfg):
    """The configuration's extensions, as reference_cases' runs take them."""
    return dict(theta_max=cfg["theta_max"], statespace=cfg["statespace"], d=cfg["d"], **cfg["ext"])


def _package(cfg):
    return run_package(cfg, cfg["kind"], cfg["hold"], **_extensions(cfg))


def _reference(cfg):
    return run_reference(cfg, cfg["kind"], cfg["hold"], **_extensions(cfg))


@settings(
    max_examples=max(1, int(40 * SCALE)),
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)
@given(cfg=configurations())
def test_package_equals_reference_on_random_valid_configurations(cfg):
    args = (
        cfg["n"],
        cfg["m"],
        cfg["q"],
        cfg["kind"],
        cfg["hold"],
        cfg["flags"],
        cfg["r"].shape[0] - 1,
        cfg["seed"],
    )
    note(f"make_config{args}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # least-squares matching warnings
        with np.errstate(all="ignore"):
            ref = _reference(cfg)
    # A violent run (Lambda_hat driven to ~10, states at ~10 design values)
    # amplifies round-off beyond any fixed tolerance (measured: 1e-9 after
    # 300 steps): compare only runs whose signals stay in a meaningful range.
    assume(all(np.all(np.isfinite(ref[k])) and np.max(np.abs(ref[k])) < 3.0 for k in ARRAYS))
    # An ill-conditioned run (e.g. one riding the θ_max sphere with an
    # adaptation too fast for RK4 at this dt, where the projection's on/off
    # switch turns round-off into a difference that grows ×3 a step) differs
    # from itself under a 2⁻⁵⁰ change of its command: no two implementations
    # can agree there to a fixed tolerance. Compare only runs that agree with
    # themselves to 1 % of it.
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with np.errstate(all="ignore"):
            nudged = _reference({**cfg, "r": cfg["r"] * (1.0 + 2.0**-50)})
    assume(all(rel_err(nudged[k], ref[k]) <= 0.01 * TOL_SIM for k in ARRAYS))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = _package(cfg)
    errs = {k: rel_err(getattr(res, k), ref[k]) for k in ARRAYS}
    bad = {k: v for k, v in errs.items() if not v <= TOL_SIM}
    assert not bad, f"package and reference differ: {bad}"
    if "u_min" in cfg["ext"]:
        assert np.all(res.u >= cfg["ext"]["u_min"]) and np.all(res.u <= cfg["ext"]["u_max"])


def test_a_run_riding_the_bound_too_fast_for_its_step_is_ill_conditioned():
    # Found by the property above: Λ̂ − Λ̂₀, Ω_P and ΔK_r all on the θ_max
    # sphere for 20 steps, where round-off grows ×3 a step; package and
    # reference then differ by 1.5e-8, and so does the reference from itself
    # under a 2⁻⁵⁰ nudge of r, which the property's filter excludes.
    flags = dict.fromkeys(
        ("omega", "lambda", "lambda_hat0", "position", "rate", "noise", "C"), False
    )
    cfg = make_config(4, 4, 1, "bomac", "linear", {**flags, "x0": True, "projection": True,
                                                    "disturbance": True}, 100, 642)  # fmt: skip
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ref = _reference(cfg)
        nudged = _reference({**cfg, "r": cfg["r"] * (1.0 + 2.0**-50)})
    assert rel_err(nudged["Lambda_hat"], ref["Lambda_hat"]) > 0.01 * TOL_SIM
