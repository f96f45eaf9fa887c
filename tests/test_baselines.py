"""Tests for the paper's baseline controllers (bomac.baselines).

The baselines need optional packages (cvxpy; python-control, slycot, dkpy):
tests that need them carry the ``requires`` marker and skip, naming the extra,
when they are missing.  A missing compiled core is an error here, not a skip.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest

import bomac
import bomac.baselines as bl
import bomac.turbofan.baselines as tb
from bomac.turbofan.atmosphere import similarity_scale

#: The packages of each baseline design.
LMI = pytest.mark.requires("cvxpy")
_NEEDS_MU = pytest.mark.requires("cvxpy", "control", "slycot", "dkpy")


def MU(test):
    """μ-synthesis tests: they need the baselines extra and are slow (one D-K
    iteration takes 30–40 s on 2 cores), so they run in CI's slow pass."""
    return pytest.mark.slow(_NEEDS_MU(test))


# The paper's plant (47) at SLC.
A = np.array([[-6.5499, 5.5686], [0.1298, -3.7204]])
B = np.array([[0.4829, 1.9816], [0.6643, -0.01428]])
n, m = B.shape


def _augmented(A_, B_):
    n_, m_ = B_.shape
    A_a = np.block([[A_, np.zeros((n_, n_))], [-np.eye(n_), np.zeros((n_, n_))]])
    B_a = np.vstack([B_, np.zeros((n_, m_))])
    return A_a, B_a


def _dc_gain_numpy(ctrl, A_, B_):
    """Closed-loop DC gain r -> x (fast actuator), derived here from scratch."""
    n_ = A_.shape[0]
    q = ctrl.B_c.shape[1] - n_
    Br, Bx = ctrl.B_c[:, :q], ctrl.B_c[:, q:]
    Dr, Dx = ctrl.D_c[:, :q], ctrl.D_c[:, q:]
    A_cl = np.block([[A_ + B_ @ Dx, B_ @ ctrl.C_c], [Bx, ctrl.A_c]])
    B_cl = np.vstack([B_ @ Dr, Br])
    C_cl = np.hstack([np.eye(n_), np.zeros((n_, ctrl.A_c.shape[0]))])
    return -C_cl @ np.linalg.solve(A_cl, B_cl), np.linalg.eigvals(A_cl)


# ---------------------------------------------------------------------------
# numpy-only parts
# ---------------------------------------------------------------------------
def test_lmi_controller_realisation_and_closed_loop():
    K_x = np.array([[-1.0, -2.0], [0.5, -1.5]])
    K_i = np.array([[3.0, 1.0], [-1.0, 2.0]])
    c = bl.lmi_controller(K_x, K_i)
    np.testing.assert_array_equal(c.A_c, np.zeros((n, n)))
    np.testing.assert_array_equal(c.B_c, np.hstack([np.eye(n), -np.eye(n)]))
    np.testing.assert_array_equal(c.C_c, K_i)
    np.testing.assert_array_equal(c.D_c, np.hstack([np.zeros((m, n)), K_x]))
    A_a, B_a = _augmented(A, B)
    np.testing.assert_allclose(c.closed_loop(A, B), A_a + B_a @ np.hstack([K_x, K_i]))
    # derivative / output agree with the matrices
    xc, r, x = np.array([0.1, -0.2]), np.array([0.3, 0.4]), np.array([-0.5, 0.6])
    np.testing.assert_allclose(c.derivative(xc, r, x), r - x)
    np.testing.assert_allclose(c.output(xc, r, x), K_x @ x + K_i @ xc)


def test_error_feedback_realisation():
    Ak = np.array([[-3.0]])
    Bk = np.array([[1.0, 2.0]])
    Ck = np.array([[1.0], [0.5]])
    Dk = np.array([[0.1, 0.2], [0.3, 0.4]])
    c = bl.error_feedback_controller(Ak, Bk, Ck, Dk)
    np.testing.assert_array_equal(c.B_c, np.hstack([Bk, -Bk]))
    np.testing.assert_array_equal(c.D_c, np.hstack([Dk, -Dk]))
    xc, r, x = np.array([0.7]), np.array([1.0, 2.0]), np.array([0.5, -1.0])
    np.testing.assert_allclose(c.output(xc, r, x), Ck @ xc + Dk @ (r - x))


def test_slow_actuator_closed_loop_shape():
    c = bl.lmi_controller(np.zeros((m, n)), np.eye(m, n))
    A_cl, B_cl, C_cl, D_cl = c.closed_loop_slow_actuator(A, B, 0.1, -20 * np.eye(m))
    assert A_cl.shape == (n + m + n, n + m + n)
    assert B_cl.shape == (n + m + n, n) and C_cl.shape == (n, n + m + n)


def test_bad_input_names_argument():
    with pytest.raises(ValueError, match="K_i"):
        bl.lmi_controller(np.zeros((2, 2)), np.zeros((3, 2)))
    c = bl.lmi_controller(np.zeros((m, n)), np.eye(m, n))
    with pytest.raises(bl.BaselineInputError, match="B"):
        c.closed_loop(A, np.ones((2, 3)))


def test_require_reports_missing_package():
    with pytest.raises(bl.MissingDependencyError) as ei:
        bl.require(["numpy", "bomac_no_such_module_xyz"], "the test baseline")
    msg = str(ei.value)
    assert "the test baseline needs bomac_no_such_module_xyz" in msg
    assert "pip install 'bomac[baselines]'" in msg
    assert isinstance(ei.value, ImportError)
    assert ei.value.missing == ("bomac_no_such_module_xyz",)
    assert bl.require("numpy") is np


def test_missing_cvxpy_raises_helpful_error(monkeypatch):
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    with pytest.raises(bl.MissingDependencyError) as ei:
        bl.design_lmi_ogsc(A, B)
    msg = str(ei.value)
    assert "the LMI baseline needs cvxpy" in msg
    assert "pip install 'bomac[baselines]'" in msg
    with pytest.raises(ImportError, match="cvxpy"):
        bl.design_mu(A, B)


@pytest.mark.requires("cvxpy", "control", "slycot")
def test_missing_dkpy_raises_helpful_error(monkeypatch):
    # Only dkpy missing: the others must be there for design_mu to get that far.
    monkeypatch.setitem(sys.modules, "dkpy", None)
    with pytest.raises(
        bl.MissingDependencyError, match=r"needs dkpy: pip install 'bomac\[baselines\]'"
    ):
        bl.design_mu(A, B)


# ---------------------------------------------------------------------------
# LMI-OGSC (needs cvxpy)
# ---------------------------------------------------------------------------
REGION = dict(decay=5.0, damping_deg=45.0, radius=30.0)


def _check_region(poles, decay, damping_deg, radius, tol=1e-6):
    th = np.deg2rad(damping_deg)
    assert np.all(poles.real <= -decay + tol), poles
    assert np.all(np.abs(poles.imag) <= np.tan(th) * (-poles.real) + tol), poles
    assert np.all(np.abs(poles) <= radius + tol), poles


@pytest.fixture(scope="module")
def lmi_ctrl():
    return bl.design_lmi_ogsc(A, B, **REGION)


@LMI
def test_lmi_poles_in_region(lmi_ctrl):
    K_x, K_i = lmi_ctrl.info["K_x"], lmi_ctrl.info["K_i"]
    A_a, B_a = _augmented(A, B)
    poles = np.linalg.eigvals(A_a + B_a @ np.hstack([K_x, K_i]))
    _check_region(poles, **REGION)
    np.testing.assert_allclose(np.sort_complex(poles), np.sort_complex(lmi_ctrl.poles(A, B)))
    assert all(lmi_ctrl.info["region_ok"].values())
    assert lmi_ctrl.info["solver"] in ("CLARABEL", "SCS")


@LMI
def test_lmi_realisation_and_sensible_gains(lmi_ctrl):
    K_x, K_i = lmi_ctrl.info["K_x"], lmi_ctrl.info["K_i"]
    np.testing.assert_array_equal(lmi_ctrl.A_c, np.zeros((n, n)))
    np.testing.assert_array_equal(lmi_ctrl.B_c, np.hstack([np.eye(n), -np.eye(n)]))
    np.testing.assert_allclose(lmi_ctrl.C_c, K_i)
    np.testing.assert_allclose(lmi_ctrl.D_c, np.hstack([np.zeros((m, n)), K_x]))
    assert np.abs(np.hstack([K_x, K_i])).max() < 50.0
    poles = lmi_ctrl.poles(A, B)
    assert poles.real.max() < -5.0 and poles.real.min() > -30.0


@LMI
def test_lmi_zero_steady_state_error(lmi_ctrl):
    G0, poles = _dc_gain_numpy(lmi_ctrl, A, B)
    assert np.all(poles.real < 0)
    np.testing.assert_allclose(G0, np.eye(n), atol=1e-8)
    np.testing.assert_allclose(lmi_ctrl.dc_gain(A, B), np.eye(n), atol=1e-8)


@LMI
def test_lmi_other_region_is_respected():
    region = dict(decay=3.0, damping_deg=30.0, radius=20.0)
    c = bl.design_lmi_ogsc(A, B, **region)
    _check_region(c.poles(A, B), **region)


@LMI
def test_lmi_infeasible_region_raises():
    with pytest.raises(bl.BaselineInputError, match="radius"):
        bl.design_lmi_ogsc(A, B, decay=10.0, radius=5.0)
    with pytest.raises(bl.BaselineInputError, match="damping_deg"):
        bl.design_lmi_ogsc(A, B, damping_deg=95.0)


@LMI
def test_lmi_rejects_too_few_inputs():
    with pytest.raises(bl.BaselineInputError, match="rank"):
        bl.design_lmi_ogsc(A, B[:, :1])


@LMI
def test_gain_scheduled_exact_at_design_points():
    conds = {
        "slc": (A, B, 1.0),
        "ma0.5-h5": (0.655 * A, 0.655 * B, 0.655),
        "ma1.0-h10": (0.512 * A, 0.512 * B, 0.512),
    }
    gs = bl.design_lmi_gain_scheduled(conds, **REGION)
    np.testing.assert_array_equal(gs.values, np.sort([1.0, 0.655, 0.512]))
    for name, (A_, B_, s) in conds.items():
        d = gs.designs[name]
        c = gs.at(s)
        np.testing.assert_array_equal(c.info["K_x"], d.info["K_x"])
        np.testing.assert_array_equal(c.info["K_i"], d.info["K_i"])
        np.testing.assert_array_equal(c.D_c, d.D_c)
        np.testing.assert_array_equal(c.C_c, d.C_c)
        assert c.info["design_point"] == name and not c.info["interpolated"]
        _check_region(c.poles(A_, B_), **REGION)
    # linear in between, clamped outside
    mid = 0.5 * (0.655 + 1.0)
    Kx_mid, Ki_mid = gs.gains(mid)
    np.testing.assert_allclose(
        Kx_mid, 0.5 * (gs.designs["slc"].info["K_x"] + gs.designs["ma0.5-h5"].info["K_x"])
    )
    np.testing.assert_allclose(
        Ki_mid, 0.5 * (gs.designs["slc"].info["K_i"] + gs.designs["ma0.5-h5"].info["K_i"])
    )
    assert gs.at(mid).info["interpolated"]
    np.testing.assert_array_equal(gs.gains(2.0)[0], gs.designs["slc"].info["K_x"])
    np.testing.assert_array_equal(gs.gains(0.1)[1], gs.designs["ma1.0-h10"].info["K_i"])


@LMI
def test_gain_scheduled_rejects_duplicate_values():
    with pytest.raises(bl.BaselineInputError, match="distinct"):
        bl.design_lmi_gain_scheduled({"a": (A, B, 1.0), "b": (A, B, 1.0)})


# ---------------------------------------------------------------------------
# mu-synthesis (needs control, slycot, cvxpy, dkpy)
# ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def mu_ctrl():
    return bl.design_mu(A, B)


@MU
def test_mu_dk_iteration_bound(mu_ctrl):
    info = mu_ctrl.info
    assert info["method"] == "dk-iteration"
    assert np.isfinite(info["gamma"]) and info["gamma"] > 0
    assert np.isfinite(info["mu_peak"]) and info["mu_peak"] > 0
    # D-K improves on the first (plain H-infinity) step, and the fitted-D
    # H-infinity bound of the chosen step bounds mu of that controller.
    assert info["mu_history"][info["iteration"]] <= info["mu_history"][0]
    assert info["mu_peak_full"] <= 1.01 * info["gamma"]
    # the delivered (snapped, reduced) controller keeps mu within tolerance
    assert info["mu_peak"] <= 1.05 * info["mu_peak_full"] + 1e-9
    assert info["order"] <= info["order_full"]


@MU
def test_mu_closed_loop_stable_and_sensible(mu_ctrl):
    _, poles = _dc_gain_numpy(mu_ctrl, A, B)
    assert np.all(poles.real < 0)
    # bandwidth comparable with the reference model (no slow tail, no stiff modes)
    assert poles.real.max() < -2.0
    assert np.abs(poles).max() < 1000.0
    assert np.abs(mu_ctrl.info["K_integral"]).max() < 100.0


@MU
def test_mu_structure_error_feedback(mu_ctrl):
    q = n
    B_k = mu_ctrl.B_c[:, :q]
    D_k = mu_ctrl.D_c[:, :q]
    np.testing.assert_array_equal(mu_ctrl.B_c[:, q:], -B_k)
    np.testing.assert_array_equal(mu_ctrl.D_c[:, q:], -D_k)
    # the first n states are exact integrators of e = r - x
    np.testing.assert_array_equal(mu_ctrl.A_c[:n, :], 0.0)
    np.testing.assert_array_equal(B_k[:n], np.eye(n))


@MU
def test_mu_zero_steady_state_error(mu_ctrl):
    G0, _ = _dc_gain_numpy(mu_ctrl, A, B)
    np.testing.assert_allclose(G0, np.eye(n), atol=1e-8)
    np.testing.assert_allclose(mu_ctrl.dc_gain(A, B), np.eye(n), atol=1e-8)


@MU
def test_hinf_mixsyn_fallback():
    c = bl.design_mu(A, B, method="hinf-mixsyn", omega=np.logspace(-2, 3, 16))
    assert c.info["method"] == "hinf-mixsyn"
    assert np.isfinite(c.info["gamma"]) and np.isfinite(c.info["mu_peak"])
    G0, poles = _dc_gain_numpy(c, A, B)
    assert np.all(poles.real < 0)
    np.testing.assert_allclose(G0, np.eye(n), atol=1e-8)


@MU
def test_mu_bad_method():
    with pytest.raises(bl.BaselineInputError, match="method"):
        bl.design_mu(A, B, method="magic")


# ---------------------------------------------------------------------------
# the turbofan designs used by bomac.presets (bomac.turbofan.baselines)
# ---------------------------------------------------------------------------
def test_available_respects_missing_packages(monkeypatch):
    assert set(tb.available()) <= set(tb.KNOWN)
    monkeypatch.setitem(sys.modules, "cvxpy", None)
    assert tb.available() == ()  # both baselines need cvxpy


@LMI
def test_turbofan_lmi_controller_in_bomac():
    ctrl = tb.turbofan_controller("lmi-ogsc", "ma1.0-h10")
    assert isinstance(ctrl, bomac.StateSpaceController)
    s = similarity_scale(1.0, 10000.0)
    d = tb.turbofan_design("lmi-ogsc", "ma1.0-h10")
    _check_region(d.poles(s * A, s * B), **REGION)
    with pytest.raises(ValueError, match="controller"):
        tb.turbofan_controller("h2", "slc")
