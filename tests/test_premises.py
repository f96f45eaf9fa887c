"""bomac.check_design: the premises of docs/theory.md, "When BOMAC applies and how to
tune it", on plants of the tests' own, including the worked example stated there."""

import warnings

import numpy as np
import pytest

import bomac
from bomac import premises, verdicts

A = np.array([[-2.0, 1.0, 0.0], [0.5, -3.0, 1.0], [0.0, 0.4, -1.5]])
B = np.array([[1.0, 0.0], [0.2, 0.5], [0.0, 1.0]])
C = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
OMEGA = [[0.1, 0.0], [0.0, 0.1], [0.05, 0.0]]


def process(eps, gamma=50.0, **kw):
    """The README's three-state process: a BOMAC design and its true plant
    (actuator 10 % slower, matched uncertainty)."""
    Am, Bm = bomac.reference_model(A, B, C, poles=[-3.0, -4.0, -5.0])
    ctrl = bomac.Bomac(
        A=A, B=B, M=-20.0, eps=eps, Am=Am, Bm=Bm, Q=10.0, W=100.0, Gamma_x=gamma,
        Gamma_r=gamma, Gamma_Omega=gamma, Gamma_Lambda=gamma / 2, gamma=0.01, kappa=0.01, **kw,
    )  # fmt: skip
    plant = bomac.Plant(A=A, B=B, M=-20.0, eps=0.9 * eps, C=C, Omega=OMEGA)
    return plant, ctrl


def premises_of(check):
    return [(f.severity, f.premise) for f in check.findings]


def step_run(plant, ctrl):
    t, r = bomac.commands.step(dt=1e-3, t_end=10.0, t_step=0.2, amplitude=[0.1, -0.05])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", bomac.DesignWarning)
        return bomac.simulate(plant, ctrl, r, dt=1e-3)


def test_an_actuator_faster_than_the_plant_violates_the_reduction_and_simulate_warns():
    plant, ctrl = process(0.1)
    check = bomac.check_design(plant, ctrl)
    assert ("violated", "actuator_slower") in premises_of(check) and not check.ok
    assert "1.71 × the plant's slowest" in str(check)
    r = np.zeros((11, 2))
    with pytest.warns(bomac.DesignWarning, match="actuator_slower"):
        bomac.simulate(plant, ctrl, r, dt=1e-3)


def test_the_worked_example_holds_its_premises_and_is_stable():
    plant, ctrl = process(0.04, lambda_bounds=(0.2, 5.0))
    check = bomac.check_design(plant, ctrl)
    assert premises_of(check) == [("note", "full_row_rank")] and check.ok
    assert "rank 2 < 3" in str(check)
    with warnings.catch_warnings():
        warnings.simplefilter("error", bomac.DesignWarning)  # nothing violated: no warning
        res = step_run(plant, ctrl)
    v = verdicts.stability(res)
    assert v.verdict == "stable" and 100 * np.abs(res.y - res.y_m).max() < 7.0


def test_rates_far_out_of_scale_are_named_with_a_suggestion_and_the_run_diverges():
    plant, ctrl = process(0.04, gamma=1e6, lambda_bounds=(0.2, 5.0))
    found = bomac.check_design(plant, ctrl).of("warning")
    assert [f.premise for f in found] == ["gamma_scale"]
    assert "Gamma_Lambda's adaptation rate is 131 ×" in found[0].message
    assert "Gamma_Lambda ≈ 2.61 gives 0.3" in found[0].message
    with pytest.raises(bomac.SimulationDiverged) as info:
        step_run(plant, ctrl)
    assert info.value.t == pytest.approx(2.63, abs=0.01)


def test_the_suggested_rate_gives_the_target_ratio():
    plant, ctrl = process(0.04, gamma=1e6)
    (lam,) = [
        f for f in bomac.check_design(plant, ctrl).of("warning") if "Gamma_Lambda" in f.message
    ]
    suggested = float(lam.message.split("Gamma_Lambda ≈ ")[1].split()[0])
    _, tuned = process(0.04, gamma=2 * suggested)  # Γ_Λ = gamma / 2
    d = tuned.design
    coupling = np.max(np.linalg.eigvalsh(d.B_P.T @ d.U @ d.B_P))
    ratio = d.eps * np.sqrt(suggested * coupling) / 3.0  # ω_m = 3 1/s
    assert ratio == pytest.approx(premises.RATE_RATIO_TARGET, rel=5e-3)  # 3 printed digits


def test_an_unstable_open_loop_plant_violates_the_reduced_model():
    unstable = A + 2.0 * np.eye(3)  # eigenvalues −1.53, +0.20, +0.83
    Am, Bm = bomac.reference_model(unstable, B, C, poles=[-3.0, -4.0, -5.0])
    ctrl = bomac.Ocm(A=unstable, B=B, M=-20.0, eps=0.01, Am=Am, Bm=Bm, Q=10.0, Gamma_x=1.0,
                     Gamma_r=1.0, Gamma_Omega=1.0, gamma=0.01)  # fmt: skip
    plant = bomac.Plant(A=unstable, B=B, M=-20.0, eps=0.01, C=C)
    found = premises_of(bomac.check_design(plant, ctrl))
    assert ("violated", "open_loop_stable") in found
    assert ("note", "true_plant") in found  # the true plant is unstable too


def test_a_true_input_effectiveness_of_the_other_sign_is_violated():
    plant, ctrl = process(0.04, lambda_bounds=(0.2, 5.0))
    flipped = plant.replace(Lambda=np.diag([1.0, -0.5]))
    check = bomac.check_design(flipped, ctrl)
    (f,) = check.of("violated")
    assert f.premise == "lambda_sign" and "[1.0, -1.0]" in f.message


def test_bomac_without_lambda_bounds_is_warned_that_its_sign_is_not_held():
    plant, ctrl = process(0.04)
    assert ("warning", "lambda_sign") in premises_of(bomac.check_design(plant, ctrl))


def test_a_least_squares_reference_model_is_a_matching_warning():
    Am = -3.0 * np.eye(3)  # not reachable through B's two columns
    ctrl = bomac.Mrac(A=A, B=B, M=-20.0, eps=0.04, Am=Am, Bm=np.eye(3)[:, :2] * 3.0, Q=10.0,
                      Gamma_x=1.0, Gamma_r=1.0, Gamma_Omega=1.0)  # fmt: skip
    found = bomac.check_design(bomac.Plant(A=A, B=B, M=-20.0, eps=0.04), ctrl).of("warning")
    assert [f.premise for f in found] == ["matching"]


def test_an_unstable_lti_loop_and_a_plant_without_matrices():
    ctrl = bomac.StateSpaceController(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
                                      [[0.0, 5.0]], Am=[[-1.0]], Bm=[[1.0]])  # fmt: skip
    plant = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-1.0, eps=1.0)  # v = +5x: positive feedback
    (f,) = bomac.check_design(plant, ctrl).of("violated")
    assert f.premise == "closed_loop_stable"
    nl = bomac.FunctionPlant(lambda t, x, u: -x + u, n=1, m=1, M=-1.0, eps=1.0)
    assert premises_of(bomac.check_design(nl, ctrl)) == [("note", "true_plant")]


def test_the_papers_case_violates_nothing():
    case = bomac.presets.turbofan("slc")
    check = bomac.check_design(case.plant, case.controller)
    assert not check.of("violated")


def test_what_is_not_a_plant_and_controller_pair_is_refused_by_name():
    # Found by an adversarial pass: check_design(plant, None) said every premise held.
    plant, ctrl = process(0.04)
    with pytest.raises(bomac.InvalidInputError, match="^controller: must be a bomac controller"):
        bomac.check_design(plant, None)
    with pytest.raises(bomac.InvalidInputError, match="^plant: must be a bomac plant"):
        bomac.check_design("hello", ctrl)
    small = bomac.Plant(A=[[-1.0]], B=[[1.0]], M=-1.0, eps=1.0)
    with pytest.raises(bomac.InvalidInputError, match="^plant: has n=1, m=1 but the controller"):
        bomac.check_design(small, ctrl)


def test_a_degenerate_design_is_checked_without_raising():
    # A zero reference-model input (so no adaptation coupling to scale a rate
    # by) made the rate suggestion divide by zero inside simulate's check.
    Am = -3.0 * np.eye(3)
    ctrl = bomac.Mrac(A=A, B=B, M=-20.0, eps=0.04, Am=Am, Bm=np.zeros((3, 2)), Q=10.0,
                      Gamma_x=1.0, Gamma_r=1.0, Gamma_Omega=1.0)  # fmt: skip
    plant = bomac.Plant(A=A, B=np.zeros((3, 2)), M=-20.0, eps=0.04)
    premises.warn_if_violated(plant, ctrl)  # nothing raised
    assert isinstance(bomac.check_design(plant, ctrl), bomac.DesignCheck)
