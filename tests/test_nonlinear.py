"""FunctionPlant (a user's f(t, x, u) in Python inside the Rust loop) and
linearize."""

import numpy as np
import pytest

import bomac


@pytest.fixture(scope="module")
def paper():
    return bomac.presets.turbofan("slc", scenario="uncertain", t_end=2.0)


def test_function_plant_of_47_equals_the_rust_linear_plant(paper):
    p = paper.plant
    A_eff = p.A + p.B @ p.Lambda @ p.Omega.T
    B_eff = p.B @ p.Lambda
    fplant = bomac.FunctionPlant(lambda t, x, u: A_eff @ x + B_eff @ u, n=2, m=2, M=p.M, eps=p.eps)
    want = paper.simulate()
    got = bomac.simulate(fplant, paper.controller, paper.r, dt=paper.dt)
    for name in ("x", "u", "v", "x_m", "x_hat", "Omega_P", "Lambda_hat", "y"):
        a, b = getattr(got, name), getattr(want, name)
        assert np.abs(a - b).max() <= 1e-12 * max(1.0, np.abs(b).max()), name


def test_function_plant_sees_time_and_output_function():
    seen = []

    def f(t, x, u):
        seen.append(t)
        return -x + u + np.sin(t)

    plant = bomac.FunctionPlant(f, n=1, m=1, M=-20.0, eps=1.0, h=lambda x, u: 2.0 * x, q=1)
    ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    res = bomac.simulate(plant, ctrl, np.zeros((11, 1)), dt=0.1)
    # RK4 stages at t_k, t_k + h/2 (twice) and t_k + h.
    assert seen[:4] == pytest.approx([0.0, 0.05, 0.05, 0.1], abs=1e-15)
    np.testing.assert_array_equal(res.y, 2.0 * res.x)


def test_an_exception_in_f_surfaces_as_itself_with_the_time():
    def f(t, x, u):
        if t > 0.25:
            raise ZeroDivisionError("the model broke")
        return -x + u

    plant = bomac.FunctionPlant(f, n=1, m=1, M=-20.0, eps=1.0)
    ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    with pytest.raises(ZeroDivisionError, match="the model broke") as info:
        bomac.simulate(plant, ctrl, np.zeros((11, 1)), dt=0.1)
    notes = getattr(info.value, "__notes__", [])
    if notes:  # Python >= 3.11
        assert "t = 0.300000 s" in notes[0]


def test_a_wrong_return_is_a_clear_error():
    plant = bomac.FunctionPlant(lambda t, x, u: [1.0, 2.0, 3.0], n=2, m=1, M=-1.0, eps=1.0)
    ctrl = bomac.Fixed(A=-np.eye(2), B=[[1.0], [0.0]], Am=-2 * np.eye(2), Bm=[[2.0], [0.0]])
    with pytest.raises(
        bomac.InvalidInputError,
        match=r"^f: must return a 1-D float array \(or a list\) of 2 real numbers, "
        r"got a sequence of shape \(3,\)",
    ):
        bomac.simulate(plant, ctrl, np.zeros((3, 1)), dt=0.1)


@pytest.mark.parametrize(
    "kw, match",
    [
        (dict(f=None), r"^f: must be callable"),
        (dict(n=0), r"^n: must be an integer in \[1, 10000\]"),
        (dict(h=lambda x, u: x), r"^q: is required with h"),
        (dict(q=3), r"^q: must equal n"),
        (dict(eps=-1.0), r"^eps: "),
    ],
)
def test_bad_function_plants_name_the_argument(kw, match):
    args = {**dict(f=lambda t, x, u: -x, n=2, m=1, M=-1.0, eps=1.0), **kw}
    with pytest.raises(bomac.InvalidInputError, match=match):
        bomac.FunctionPlant(**args)


def test_linearize_an_analytic_nonlinear_plant():
    # Pendulum with a cubic damper: the Jacobian is known in closed form.
    def f(t, x, u):
        return np.array([x[1], -np.sin(x[0]) - 0.5 * x[1] ** 3 + u[0] * np.cos(x[0])])

    def h(x, u):
        return np.array([x[0] + x[1] ** 2])

    plant = bomac.FunctionPlant(f, n=2, m=1, M=-1.0, eps=1.0, h=h, q=1)
    x0, u0 = np.array([0.3, 0.2]), np.array([0.5])
    A, B, C, D = bomac.linearize(plant, x0, u0)
    A_true = np.array([[0.0, 1.0], [-np.cos(0.3) - 0.5 * np.sin(0.3), -1.5 * 0.2**2]])
    B_true = np.array([[0.0], [np.cos(0.3)]])
    C_true = np.array([[1.0, 2 * 0.2]])
    # Central differences: error ~ step² · f''' ≈ 1e-12, round-off ~ 1e-16/1e-6.
    np.testing.assert_allclose(A, A_true, atol=1e-8)
    np.testing.assert_allclose(B, B_true, atol=1e-8)
    np.testing.assert_allclose(C, C_true, atol=1e-8)
    np.testing.assert_allclose(D, 0.0, atol=1e-8)


def test_linearize_a_linear_plant_is_exact_and_feeds_design(paper):
    lin = bomac.linearize(paper.plant)
    p = paper.plant
    np.testing.assert_array_equal(lin.A, p.A + p.B @ p.Lambda @ p.Omega.T)
    d = bomac.design(
        A=lin.A, B=lin.B, M=-20.0, eps=0.1, Am=-10 * np.eye(2), Bm=10 * np.eye(2), Q=10.0, W=1850.0
    )
    assert d.K_x.shape == (2, 2)
