"""The numba peer of the benchmarks (benches/numba_peer.py) against bomac.

The peer is written from the equations and takes its design matrices from the
NumPy reference, so agreement on the MAE checks both against the Rust core.
The bound 1e-12 relative: the two integrate the same RK4 steps and differ only
in the order of floating-point operations; on this stable loop such round-off
stays near 1e-15 of the signal (the largest difference seen is 8e-15), so
1e-12 leaves room without letting a wrong term through (γ = 0.005 → 0.0051
moves the MAE by 4e-5 and 3e-6 relative on the 6 s mission).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

import bomac

pytestmark = pytest.mark.requires("numba")

BENCHES = Path(__file__).resolve().parent.parent / "benches"


@pytest.fixture(scope="module")
def peer():
    sys.path.insert(0, str(BENCHES))
    try:
        import numba_peer
    finally:
        sys.path.remove(str(BENCHES))
    return numba_peer


@pytest.mark.parametrize("scenario", ["nominal", "uncertain", "degraded-actuator"])
def test_peer_mae_matches_bomac_sweep(peer, scenario):
    case = bomac.presets.turbofan("slc", scenario=scenario, t_end=6.0)
    c = peer.loop_parameters(case.plant, bomac.presets.TURBOFAN)
    g = np.array([0.0, 0.005, 0.02])
    sw = bomac.sweep(
        case.plant,
        case.controller,
        case.r,
        case.dt,
        grid={"controller.gamma": g, "controller.kappa": g},
        progress=False,
        workers=2,
    )
    gammas = np.asarray(sw.params["controller.gamma"], dtype=float)
    kappas = np.asarray(sw.params["controller.kappa"], dtype=float)
    mae = peer.mae_cases(c, gammas, kappas, case.r, case.dt, case.design_x)
    assert not sw.diverged.any()
    np.testing.assert_allclose(mae, sw.metrics["MAE"], rtol=1e-12, atol=0)


def test_peer_mae_matches_one_simulate_run(peer):
    case = bomac.presets.turbofan("slc", t_end=6.0)
    c = peer.loop_parameters(case.plant, bomac.presets.TURBOFAN)
    res = case.simulate()
    # MAE straight from the recorded outputs: mean over the samples of |y − r|·design.
    expected = np.mean(np.abs(res.y - case.r) * case.design_x, axis=0)
    mae = peer.mae_cases(c, np.array([0.005]), np.array([0.005]), case.r, case.dt, case.design_x)
    np.testing.assert_allclose(mae[0], expected, rtol=1e-12, atol=0)
    # The bound resolves the law: a 2 % change of γ moves both MAEs far beyond it.
    nudged = peer.mae_cases(
        c, np.array([0.0051]), np.array([0.005]), case.r, case.dt, case.design_x
    )
    assert np.all(np.abs(nudged[0] / expected - 1.0) > 1e-7)
