"""bomac._simulate's divergence message: a run that blows up within its first
steps at a dt above RK4's bound for the loop says dt may be the cause."""

import numpy as np
import pytest

import bomac
from bomac.loop import RK4_STABILITY_LIMIT, rk4_step_bound

#: A 2-state, 1-input plant with one fast mode (200 1/s) and one slow (1 1/s).
A_FAST = np.array([[-200.0, 0.0], [0.0, -1.0]])
B_FAST = np.array([[1.0], [1.0]])


def _fast():
    plant = bomac.Plant(A=A_FAST, B=B_FAST, M=-20.0, eps=0.5)
    ctrl = bomac.Fixed(A=A_FAST, B=B_FAST, Am=[[-200.0, 0.0], [0.0, -2.0]], Bm=[[0.0], [1.0]])
    return plant, ctrl


def test_an_early_divergence_above_the_rk4_bound_says_dt_may_be_too_large():
    plant, ctrl = _fast()
    bound, rate = rk4_step_bound(plant, ctrl)
    assert rate == pytest.approx(200.0) and bound == pytest.approx(RK4_STABILITY_LIMIT / 200.0)
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(plant, ctrl, np.ones((1001, 1)), dt=0.02)
    msg = str(info.value)
    assert info.value.step <= 50
    assert "dt = 0.02 s may be too large for this plant" in msg
    assert f"dt < {bound:.3g} s" in msg and "bomac.suggest_dt" in msg
    # The partial result keeps the core's reason, without the hint.
    assert "may be too large" not in info.value.result.meta["diverged_reason"]
    # Below the bound the same loop runs.
    res = bomac.simulate(plant, ctrl, np.ones((1001, 1)), dt=0.01)
    assert np.isfinite(res.x).all()


@pytest.mark.filterwarnings("ignore:violated")  # these loops are unstable on purpose
def test_no_hint_for_a_late_divergence_or_one_below_the_bound():
    ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    # An unstable true plant: it diverges whatever dt, late at a small one...
    slow = bomac.Plant(A=[[1.5]], B=[[1.0]], M=-20.0, eps=0.5)
    with pytest.raises(bomac.SimulationDiverged) as late:
        bomac.simulate(slow, ctrl, np.ones((5001, 1)), dt=0.01)
    assert late.value.step > 50 and "may be too large" not in str(late.value)
    # ...and early when it is violently unstable, at a dt RK4 follows.
    fast = bomac.Plant(A=[[60.0]], B=[[1.0]], M=-20.0, eps=0.5)
    assert rk4_step_bound(fast, ctrl)[0] > 0.01
    with pytest.raises(bomac.SimulationDiverged) as early:
        bomac.simulate(fast, ctrl, np.ones((5001, 1)), dt=0.01)
    assert early.value.step <= 50 and "may be too large" not in str(early.value)


def test_early_means_the_first_one_percent_of_a_long_run():
    plant, ctrl = _fast()
    # dt = 0.015 just above the bound: the mode grows slowly, past step 50.
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(plant, ctrl, np.ones((100_001, 1)), dt=0.015)
    assert 50 < info.value.step <= 1000
    assert "dt = 0.015 s may be too large" in str(info.value)
