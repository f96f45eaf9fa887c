"""The controller family: structural identities between members and
every controller running the paper's mission."""

import numpy as np
import pytest

import bomac
from bomac import _core
from bomac.turbofan.presets import TURBOFAN


def test_fixed_equals_a_static_state_space_controller_with_kr_kx():
    case = bomac.presets.turbofan("slc", scenario="uncertain")
    fixed = bomac.Fixed(A=TURBOFAN["A"], B=TURBOFAN["B"], Am=TURBOFAN["Am"], Bm=TURBOFAN["Bm"])
    d = case.controller.design
    ss = bomac.StateSpaceController(
        np.zeros((0, 0)),
        np.zeros((0, 4)),
        np.zeros((2, 0)),
        np.hstack([d.K_r, d.K_x]),
        Am=TURBOFAN["Am"],
        Bm=TURBOFAN["Bm"],
    )
    a = bomac.simulate(case.plant, fixed, case.r, dt=case.dt)
    b = bomac.simulate(case.plant, ss, case.r, dt=case.dt)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v)
    # ...and v really is K_x x + K_r r at every recorded sample.
    np.testing.assert_allclose(a.v, a.x @ d.K_x.T + a.r @ d.K_r.T, rtol=0, atol=1e-14)


def test_bomac_with_vanishing_rates_is_the_fixed_gain_loop():
    # With tiny rates BOMAC stays within O(rate) of the fixed-gain loop.
    case = bomac.presets.turbofan("slc", t_end=3.5)
    quiet = case.controller.replace(
        Gamma_x=1e-12, Gamma_r=1e-12, Gamma_Omega=1e-12, Gamma_Lambda=1e-12
    )
    fixed = bomac.presets.make_controller("fixed")
    a = bomac.simulate(case.plant, quiet, case.r, dt=case.dt)
    b = bomac.simulate(case.plant, fixed, case.r, dt=case.dt)
    assert np.max(np.abs(a.x - b.x)) < 1e-9


def test_ocm_without_modification_is_bomac_without_predictor_and_omega_laws():
    # With γ = 0, (24) adapts ΔK_x − Ω_Pᵀ by ε(B_PᵀPe)(Γ_x x)ᵀ: BOMAL's ΔK_x
    # law once s₂ (W, κ, Γ_Λ → 0) and the separate Ω_P law (Γ_Ω → 0) vanish.
    case = bomac.presets.turbofan("slc", t_end=3.5, scenario="uncertain")
    p = {**TURBOFAN, "gamma": 0.0}
    bomac_like = bomac.Bomac(
        **{**p, "W": 1e-300, "kappa": 0.0, "Gamma_Lambda": 1e-300, "Gamma_Omega": 1e-300}
    )
    ocm = bomac.Ocm(**p)
    a = bomac.simulate(case.plant, bomac_like, case.r, dt=case.dt)
    b = bomac.simulate(case.plant, ocm, case.r, dt=case.dt)
    np.testing.assert_allclose(a.x, b.x, rtol=0, atol=1e-12)
    np.testing.assert_allclose(a.dK_x, b.dK_x, rtol=0, atol=1e-9)
    assert np.max(np.abs(b.dK_x[-1])) > 1e-3
    assert not np.any(b.Omega_P) and np.array_equal(b.Lambda_hat[-1], np.eye(2))


def test_ocm_modification_acts_on_the_adaptive_part_of_v_only():
    # γ > 0: BOMAL's s₁ modification uses the whole v, (24) only −ΘᵀΦ, so the
    # same γ pulls the two laws apart while their γ = 0 versions coincide.
    case = bomac.presets.turbofan("slc", t_end=3.5, scenario="uncertain")
    p = {**TURBOFAN, "gamma": 0.5}
    bomac_like = bomac.Bomac(
        **{**p, "W": 1e-300, "kappa": 0.0, "Gamma_Lambda": 1e-300, "Gamma_Omega": 1e-300}
    )
    a = bomac.simulate(case.plant, bomac_like, case.r, dt=case.dt)
    b = bomac.simulate(case.plant, bomac.Ocm(**p), case.r, dt=case.dt)
    assert np.max(np.abs(a.dK_x - b.dK_x)) > 1e-3 * np.max(np.abs(b.dK_x))


@pytest.mark.parametrize("sign", [[1.0, 0.5], [[1.0, 1.0], [0.0, -1.0]], [1.0], [0.0, 1.0]])
def test_ocm_sign_of_lambda_must_be_plus_or_minus_one_on_a_diagonal(sign):
    with pytest.raises(bomac.InvalidInputError, match=r"^sign_Lambda: "):
        bomac.Ocm(**TURBOFAN, sign_Lambda=sign)


@pytest.mark.parametrize("kind", bomac.presets.available_controllers())
def test_every_controller_runs_the_slc_mission_without_divergence(kind):
    case = bomac.presets.turbofan("slc", controller=kind)
    res = case.simulate()
    assert len(res) == 30001 and np.isfinite(res.x).all()
    # Every controller brings the engine back to full thrust at the end.
    assert np.max(np.abs(res.x[-1])) < 5e-3


def test_every_design_family_class_takes_the_same_arguments():
    import bomac.presets

    kw = dict(bomac.presets.TURBOFAN)
    case = bomac.presets.turbofan("slc", t_end=0.5)
    for cls in (bomac.Bomac, bomac.Ocm, bomac.Mrac, bomac.Fixed):
        ctrl = cls(**kw)
        res = bomac.simulate(case.plant, ctrl, case.r, dt=case.dt)
        assert np.all(np.isfinite(res.x)), cls
    # The ignored arguments change nothing: Fixed from Bomac's kwargs is Fixed.
    a = bomac.simulate(case.plant, bomac.Fixed(**kw), case.r, dt=case.dt)
    b = bomac.simulate(case.plant, bomac.presets.make_controller("fixed"), case.r, dt=case.dt)
    np.testing.assert_array_equal(a.x, b.x)
    with pytest.raises(bomac.InvalidInputError, match=r"^controller: Fixed got unknown"):
        bomac.Fixed(**kw, Gamma_typo=1.0)


@pytest.mark.parametrize("kind", ["bomac", "ocm", "mrac"])
def test_replacing_only_scalars_equals_building_anew(kind):
    # replace(gamma=, kappa=) copies the controller instead of redesigning it;
    # the copy must be the controller the constructor would build.
    base = bomac.presets.make_controller(kind)
    changes = {"gamma": 0.013, **({"kappa": 0.007} if kind == "bomac" else {})}
    quick = base.replace(**changes)
    built = type(base)(**{**base.params(), **changes})
    assert quick.params() == built.params() and base.params()["gamma"] != 0.013
    assert quick.gamma_ == 0.013 and base.gamma_ != 0.013
    case = bomac.presets.turbofan("slc", t_end=2.0, scenario="uncertain")
    a = bomac.simulate(case.plant, quick, case.r, dt=case.dt)
    b = bomac.simulate(case.plant, built, case.r, dt=case.dt)
    c = bomac.simulate(case.plant, base, case.r, dt=case.dt)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.v, b.v)
    assert not np.array_equal(a.x, c.x)  # the change reached the law


@pytest.mark.parametrize("name, value", [("gamma", -1.0), ("kappa", float("nan"))])
def test_replacing_a_scalar_checks_it_as_the_constructor_does(name, value):
    base = bomac.presets.make_controller("bomac")
    with pytest.raises(bomac.InvalidInputError) as quick:
        base.replace(**{name: value})
    with pytest.raises(bomac.InvalidInputError) as built:
        bomac.Bomac(**{**base.params(), name: value})
    assert str(quick.value) == str(built.value) and quick.value.name == name


def test_the_rust_law_takes_new_scalars_only_on_an_adaptive_law():
    # The sweep's quick path (LawCore.with_scalars) checks as the constructor
    # does, and refuses a law that has no γ or κ.
    law = bomac.presets.make_controller("bomac")._core()
    assert law.with_scalars(gamma=0.01).sizes == law.sizes
    with pytest.raises(bomac.InvalidInputError, match=r"^gamma\b") as err:
        law.with_scalars(gamma=-1.0)
    assert err.value.name == "gamma"
    with pytest.raises(bomac.InvalidInputError, match=r"^kappa\b"):
        law.with_scalars(kappa=float("inf"))
    fixed = bomac.presets.make_controller("fixed")._core()
    with pytest.raises(bomac.InvalidInputError, match=r"^controller: only an adaptive") as err:
        fixed.with_scalars(gamma=0.01)
    assert err.value.name == "controller"


# ---------------------------------------------------------------- the raw law
# The core's own refusal, without the Python checks in front of it.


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
