"""Write the reference trajectories that `cargo test --test reference` compares with.

Every fixture is produced by the independent NumPy reference
(``tests/support/reference_numpy.py``), never by the package, so a change to the law
in the Rust core fails the Rust suite on its own. Run from the repository root:

    python tests/support/make_rust_fixtures.py    # rewrite rust/tests/fixtures/
    python tests/support/make_rust_fixtures.py --check  # also print the package's deviation

File format (one item per line, '#' starts a comment line):

    s <key> <text>                          a string (kind, hold, a u64 seed)
    m <key> <rows> <cols> <v> <v> ...       a matrix, row-major, repr() floats

Inputs: the true plant (plant_a, plant_b, plant_m, plant_eps, optional
plant_omega, plant_lambda, u_min/u_max/u_rate, noise_std + s noise_seed), the
reference model (am, bm), the law either as the adaptive parameters the core
takes (a_c, b_c, eps_c, k_x, k_r, p, u, gamma_x, gamma_r, gamma_omega,
gamma_lambda, gamma, kappa, lambda_hat0, optional theta_max, lambda_bounds
as a 1×2 matrix) or as an LTI
controller (ss_a, ss_b, ss_c, ss_d); the run (r, optional d, x0, dt, s hold,
record_every). Expected: x, u, v, x_m, x_hat, dk_x, dk_r, omega_p, lambda_hat,
one row per recorded sample (every record_every-th step), each matrix
flattened row-major.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

# Found in the script's own folder, which Python puts first on sys.path.
from reference_cases import paper_case, random_case, run_package, run_reference
from reference_numpy import as_matrix, controller_matrices

HERE = os.path.dirname(os.path.abspath(__file__))
#: The repository root: this file is tests/support/make_rust_fixtures.py.
ROOT = os.path.dirname(os.path.dirname(HERE))
OUT = os.path.join(ROOT, "rust", "tests", "fixtures")
RECORD_EVERY = 10
EXPECTED = ["x", "u", "v", "x_m", "x_hat", "dK_x", "dK_r", "Omega_P", "Lambda_hat"]
KEY = dict(dK_x="dk_x", dK_r="dk_r", Omega_P="omega_p", Lambda_hat="lambda_hat")


# ----------------------------------------------------------------------------
# cases
# ----------------------------------------------------------------------------


#: Steps of every fixture run (0.3 s at the cases' dt of 1 ms).
STEPS = 300


def paper():
    return paper_case(N=STEPS)


def random(n, m, q, seed):
    return random_case(n, m, q, seed, N=STEPS)


def cases():
    """name -> (case, variant, hold, extensions): what each fixture covers."""
    out = {}
    c = paper()
    c["x0"] = np.array([0.05, -0.02])
    c["ctrl"]["Lambda_hat0"] = np.array([[1.05, 0.02], [-0.03, 0.95]])
    out["bomac_paper_linear"] = (c, "bomac", "linear", {})
    out["bomac_paper_zero"] = (paper(), "bomac", "zero", {})
    c = paper()
    c["ctrl"]["gamma"] = 0.02
    out["ocm_paper_linear"] = (c, "ocm", "linear", {})
    c = paper()
    c["ctrl"]["gamma"] = 0.01
    out["mrac_paper_zero"] = (c, "mrac", "zero", {})
    c = paper()
    dist = 0.2 * np.random.default_rng(3).normal(size=(c["r"].shape[0], 2))
    out["bomac_paper_limits_disturbance"] = (
        c,
        "bomac",
        "linear",
        dict(
            u_min=np.array([-0.05, -0.03]),
            u_max=np.array([0.03, 0.05]),
            u_rate=np.array([np.inf, 0.2]),
            d=dist,
        ),
    )
    # A coupled actuator (M not diagonal): a channel resting on its bound must
    # have u' = 0 in every RK4 stage, or the coupling carries it into the other.
    out["bomac_n3m2q2_limits_coupled_zero"] = (
        random(3, 2, 2, 32),
        "bomac",
        "zero",
        dict(
            u_min=np.array([-0.08, -0.08]),
            u_max=np.array([0.08, 0.08]),
            u_rate=np.array([2.0, np.inf]),
        ),
    )
    # Lambda_hat - Lambda_hat(0) reaches the bound 1.0, moves along it, then
    # comes back inside (inward motion is kept).
    out["bomac_n3m2q2_projection"] = (random(3, 2, 2, 12), "bomac", "linear", dict(theta_max=1.0))
    # Three inputs and one command: Lambda_hat is 3x3, so the projection's
    # offset Lambda_hat(0) spans nine entries; the unprojected
    # |Lambda_hat - Lambda_hat(0)| peaks at 1.27, so the bound 1.0 bites.
    out["bomac_n3m3q1_projection"] = (random(3, 3, 1, 16), "bomac", "linear", dict(theta_max=1.0))
    # Lambda_hat_22 would change sign (0.98 -> -0.25) and Lambda_hat_11 rise
    # past 1: lambda_bounds (0.5, 1.0) holds them at 0.5 and 1.0, while the
    # ball theta_max = 0.6 holds dK_r, Omega_P and Lambda_hat - Lambda_hat(0).
    out["bomac_n3m2q2_lambda_bounds"] = (
        random(3, 2, 2, 12),
        "bomac",
        "linear",
        dict(theta_max=0.6, lambda_bounds=(0.5, 1.0)),
    )
    out["bomac_n3m2q2_noise_zero"] = (
        random(3, 2, 2, 31),
        "bomac",
        "zero",
        dict(noise_std=np.array([0.01, 0.0, 0.02]), noise_seed=2**64 - 1),
    )
    out["ocm_n3m1q2_linear"] = (random(3, 1, 2, 15), "ocm", "linear", {})
    out["mrac_n4m2q3_projection_zero"] = (random(4, 2, 3, 14), "mrac", "zero", dict(theta_max=0.05))
    c = random(3, 2, 2, 33)
    rng = np.random.default_rng(5)
    # k = 2 controller states, input [r; x] of q + n = 5
    ss = (
        -2.0 * np.eye(2) + 0.3 * rng.normal(size=(2, 2)),
        rng.normal(size=(2, 5)),
        0.5 * rng.normal(size=(2, 2)),
        0.5 * rng.normal(size=(2, 5)),
    )
    out["statespace_n3m2q2_limits"] = (
        c,
        "statespace",
        "linear",
        dict(statespace=ss, u_min=-0.05, u_max=0.05, u_rate=3.0),
    )
    return out


# ----------------------------------------------------------------------------
# writing
# ----------------------------------------------------------------------------


def _law_inputs(case, variant, ext):
    """The adaptive parameters as the core takes them, from the reference's design."""
    c = case["ctrl"]
    n, m = np.asarray(c["B"]).shape
    q = np.asarray(c["Bm"]).shape[1]
    if variant == "statespace":
        a, b, cc, d = ext["statespace"]
        return dict(ss_a=a, ss_b=b, ss_c=cc, ss_d=d)
    mats = controller_matrices(
        variant, c["A"], c["B"], c["M"], c["eps"], c["Am"], c["Bm"], c["Q"], c["W"]
    )
    out = dict(
        eps_c=mats["eps"],
        k_x=mats["K_x"],
        k_r=mats["K_r"],
        p=mats["P"],
        gamma_x=as_matrix(c["Gamma_x"], n),
        gamma_r=as_matrix(c["Gamma_r"], q),
        gamma_omega=as_matrix(c["Gamma_Omega"], n),
        gamma=c["gamma"],
    )
    if variant == "mrac":
        out.update(
            a_c=np.asarray(c["A"], float),
            b_c=np.asarray(c["B"], float),
            u=np.zeros((n, n)),
            gamma_lambda=np.eye(m),
            kappa=0.0,
            lambda_hat0=np.eye(m),
        )
    else:
        bomac_ = variant == "bomac"
        # OCM's Λ̂ slot holds sgnΛ (I here); only BOMAL starts from Λ̂₀.
        lh0 = (
            np.asarray(c["Lambda_hat0"], float)
            if bomac_ and c["Lambda_hat0"] is not None
            else np.eye(m)
        )
        out.update(
            a_c=mats["A_P"],
            b_c=mats["B_P"],
            u=mats["U"] if bomac_ else np.zeros((n, n)),
            gamma_lambda=as_matrix(c["Gamma_Lambda"], m) if bomac_ else np.eye(m),
            kappa=c["kappa"] if bomac_ else 0.0,
            lambda_hat0=lh0,
        )
    if ext.get("theta_max") is not None:
        out["theta_max"] = ext["theta_max"]
    if ext.get("lambda_bounds") is not None:
        out["lambda_bounds"] = np.array([ext["lambda_bounds"]], dtype=float)
    return out


def _m(key, value):
    a = np.atleast_2d(np.asarray(value, dtype=float))
    vals = " ".join(repr(float(v)) for v in a.ravel())
    return f"m {key} {a.shape[0]} {a.shape[1]} {vals}".rstrip()


def fixture_text(name, case, variant, hold, ext):
    c, p = case["ctrl"], case["plant"]
    n, m = np.asarray(p["B"]).shape
    ref = run_reference(case, variant, hold, **ext)
    lines = [
        f"# {name}: generated by tests/support/make_rust_fixtures.py"
        " from tests/support/reference_numpy.py",
        f"s kind {variant}",
        f"s hold {hold}",
        _m("dt", case["dt"]),
        _m("record_every", RECORD_EVERY),
        _m("plant_a", p["A"]),
        _m("plant_b", p["B"]),
        _m("plant_m", as_matrix(p["M"], m)),
        _m("plant_eps", p["eps"]),
    ]
    if p.get("Omega") is not None:
        lines.append(_m("plant_omega", p["Omega"]))
    if p.get("Lambda") is not None:
        lines.append(_m("plant_lambda", as_matrix(p["Lambda"], m)))
    if any(k in ext for k in ("u_min", "u_max", "u_rate")):
        for k, default in (("u_min", -np.inf), ("u_max", np.inf), ("u_rate", np.inf)):
            lines.append(_m(k, np.broadcast_to(np.asarray(ext.get(k, default), float), (m,))))
    if "noise_std" in ext:
        lines.append(_m("noise_std", ext["noise_std"]))
        lines.append(f"s noise_seed {int(ext['noise_seed'])}")
    lines += [_m("am", c["Am"]), _m("bm", c["Bm"])]
    lines += [_m(k, v) for k, v in _law_inputs(case, variant, ext).items()]
    lines.append(_m("r", case["r"]))
    if ext.get("d") is not None:
        lines.append(_m("d", ext["d"]))
    lines.append(_m("x0", np.zeros(n) if case["x0"] is None else case["x0"]))
    for k in EXPECTED:
        arr = ref[k][::RECORD_EVERY]
        lines.append(_m("expected_" + KEY.get(k, k), arr.reshape(arr.shape[0], -1)))
    return "\n".join(lines) + "\n", ref


def package_deviation(case, variant, hold, ext, ref):
    """For --check only: max relative deviation of the installed package."""
    res = run_package(case, variant, hold, **ext)
    return max(
        float(np.max(np.abs(getattr(res, k) - ref[k])) / max(1.0, float(np.max(np.abs(ref[k])))))
        for k in EXPECTED
    )


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--check",
        action="store_true",
        help="also report how far the installed package is from each fixture",
    )
    ap.add_argument("--out", default=OUT)
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    for old in os.listdir(args.out):
        if old.endswith(".txt"):
            os.remove(os.path.join(args.out, old))
    for name, (case, variant, hold, ext) in cases().items():
        text, ref = fixture_text(name, case, variant, hold, ext)
        path = os.path.join(args.out, name + ".txt")
        with open(path, "w") as f:
            f.write(text)
        msg = f"{path}: {len(text) // 1024} KiB, max |x| {np.max(np.abs(ref['x'])):.3g}"
        if "u_min" in ext:
            lo = np.broadcast_to(ext["u_min"], ref["u"].shape[1:])
            hi = np.broadcast_to(ext["u_max"], ref["u"].shape[1:])
            msg += f", samples at a bound {int(np.sum((ref['u'] <= lo) | (ref['u'] >= hi)))}"
        if args.check:
            msg += f", package deviation {package_deviation(case, variant, hold, ext, ref):.2e}"
        print(msg)


if __name__ == "__main__":
    main()
