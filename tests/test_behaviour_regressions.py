"""Behaviours that once went unchecked, each pinned by a test that fails without it.

Every test states the behaviour in its name and checks a value worked out by
hand (or a rejection), never a number copied from a run.
"""

from __future__ import annotations

import numpy as np
import pytest

import bomac
from bomac import _core
from bomac.metrics import tracking_indices


def _hold_with_one_error(at):
    """A 1.501 s hold of r = 0 on a 1 ms grid (t = k * 1e-3) with a 1 %
    error at sample ``at`` and none elsewhere."""
    t = 1e-3 * np.arange(1502)
    r = np.zeros((t.size, 1))
    x = r.copy()
    x[at] = 0.01
    return t, x, r


def test_steady_state_window_includes_its_first_sample_despite_rounding_in_t():
    # The 1 s window of a hold ending at t = 1.501 starts at 0.501 = t[501].
    # In float64, t[1501] - 1.0 = 0.5010000000000001 > t[501], so without a
    # rounding slack the window would lose its first sample and report 0 %.
    t, x, r = _hold_with_one_error(501)
    assert t[1501] - 1.0 > t[501]  # the rounding this is about
    ind = tracking_indices(t, x, r, [1.0])["y1"]
    assert ind["steady_state_error_pct"] == pytest.approx(1.0, rel=1e-12)


def test_steady_state_window_excludes_the_sample_before_it():
    t, x, r = _hold_with_one_error(500)  # t = 0.500 is outside [0.501, 1.501]
    ind = tracking_indices(t, x, r, [1.0])["y1"]
    assert ind["steady_state_error_pct"] == 0.0
    assert ind["max_dynamic_error_pct"] == pytest.approx(1.0, rel=1e-12)


def _raw_law(gamma=0.0, kappa=0.0):
    I2 = np.eye(2)
    return _core.LawCore.adaptive(
        kind="bomac",
        am=-10 * I2,
        bm=10 * I2,
        a_c=-20 * I2,
        b_c=I2,
        eps_c=0.1,
        k_x=I2,
        k_r=I2,
        p=I2,
        u=I2,
        gamma_x=I2,
        gamma_r=I2,
        gamma_omega=I2,
        gamma_lambda=I2,
        gamma=gamma,
        kappa=kappa,
        lambda_hat0=I2,
    )


@pytest.mark.parametrize(
    "name, value", [("gamma", -1e-9), ("kappa", -1e-9), ("gamma", np.nan), ("kappa", np.inf)]
)
def test_raw_core_rejects_negative_or_non_finite_gamma_and_kappa(name, value):
    assert _raw_law().sizes == (2, 2, 2)
    with pytest.raises(bomac.InvalidInputError, match=rf"^{name}: "):
        _raw_law(**{name: value})


def test_position_limit_stops_the_actuator_in_every_rk4_stage():
    """Two coupled actuator channels, u' = M (u - v), M = [[-1, 0.2], [0.3, -1]],
    v = r = (1, 0): channel 0 runs into u_max = 0.5 and must rest there with
    u0' = 0 in every RK4 stage (not only be clipped after the step). Then
    channel 1 obeys the linear u1' = -(u1 - u1*), u1* = -0.3 (0.5 - 1) / -1 = -0.15,
    exactly, and RK4 multiplies u1 - u1* by g(-dt), the degree-4 Taylor
    polynomial of exp(-dt), every step. Were stage values of u0 allowed past
    the bound, the coupling M[1, 0] would carry that into u1."""
    M = np.array([[-1.0, 0.2], [0.3, -1.0]])
    plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=M, eps=1.0, u_max=[0.5, np.inf])
    ctrl = bomac.StateSpaceController(
        np.zeros((0, 0)),
        np.zeros((0, 4)),
        np.zeros((2, 0)),
        np.hstack([np.eye(2), np.zeros((2, 2))]),
        Am=-np.eye(2),
        Bm=np.eye(2),
    )  # v = r
    dt, N = 1e-2, 400
    r = np.tile([1.0, 0.0], (N + 1, 1))
    res = bomac.simulate(plant, ctrl, r, dt=dt, hold="zero")
    k0 = int(np.argmax(res.u[:, 0] >= 0.5))
    assert 0 < k0 < N // 2
    assert np.all(res.u[k0:, 0] == 0.5)
    g = 1 - dt + dt**2 / 2 - dt**3 / 6 + dt**4 / 24
    steps = np.arange(N + 1 - k0)
    u_star = -0.15
    want = u_star + (res.u[k0, 1] - u_star) * g**steps
    np.testing.assert_allclose(res.u[k0:, 1], want, rtol=0, atol=1e-14)
    assert abs(res.u[k0, 1] - u_star) > 0.02  # u1 is still moving: the test bites
