"""Monte Carlo studies: the documented seeded draws, made again block by block
from kept generator states, run as a sweep; results reproduce and pickle."""

import pickle
import sys

import numpy as np
import pytest

import bomac
from builders import TANK_A, TANK_B, tank_plant, tank_reference_model
from sweep_checks import case_sweep, direct_indices, rtol


@pytest.fixture(scope="module")
def case():
    # The draws and their indices are the subject, not the idle: a 3.5 s mission
    # for speed, to the former idle, which BOMAC flies squeezed this much (to
    # (47)'s own, deeper idle some draws diverge).
    return bomac.presets.turbofan("slc", t_end=3.5, dt=2e-3, idle=bomac.presets.LEGACY_IDLE)


def test_monte_carlo_is_reproducible_and_seed_dependent(case):
    a = bomac.monte_carlo(case, n=6, seed=7, progress=False)
    b = bomac.monte_carlo(case, n=6, seed=7, progress=False)
    c = bomac.monte_carlo(case, n=6, seed=8, progress=False)
    for k in ("plant.Omega", "plant.eps", "scale"):
        assert all(np.array_equal(x, y) for x, y in zip(a.params[k], b.params[k]))
    assert np.array_equal(a.metrics["MAE"], b.metrics["MAE"], equal_nan=True)
    assert not np.array_equal(a.params["plant.eps"], c.params["plant.eps"])
    # Every draw keeps A + BΩ*ᵀ Hurwitz and ε within the range.
    for A, B, Om in zip(a.params["plant.A"], a.params["plant.B"], a.params["plant.Omega"]):
        assert np.linalg.eigvals(A + B @ Om.T).real.max() < 0
    assert np.all((a.params["plant.eps"] >= 0.05) & (a.params["plant.eps"] <= 0.1))


def draws_by_hand(case, n, seed, omega_bound=0.3, scale_range=(0.5, 1.0)):
    """monte_carlo's documented draws, made here one by one: the scale (with a
    scale_range), then Ω* (redrawn until Hurwitz), then ε, per draw."""
    rng = np.random.default_rng(seed)
    base = case.plant
    draws, scales = [], []
    for _ in range(n):
        s = 1.0 if scale_range is None else rng.uniform(*scale_range)
        A, B = s * base.A, s * base.B
        size = omega_bound * np.linalg.norm(np.linalg.pinv(B) @ A, 2)
        while True:
            omega = rng.uniform(-size, size, B.shape)
            if np.linalg.eigvals(A + B @ base.Lambda @ omega.T).real.max() < 0:
                break
        eps = rng.uniform(0.5 * base.eps, base.eps)
        draws.append({"plant.A": A, "plant.B": B, "plant.Omega": omega, "plant.eps": eps})
        scales.append(s)
    return draws, scales


def test_monte_carlo_runs_the_documented_draws(case):
    mc = bomac.monte_carlo(
        case, n=5, seed=11, chunk_size=2, progress=False, **bomac.presets.TURBOFAN_DRAW
    )
    draws, scales = draws_by_hand(case, 5, 11)
    for name in draws[0]:
        np.testing.assert_array_equal(mc.params[name], [d[name] for d in draws])
        assert all(np.array_equal(c[name], d[name]) for c, d in zip(mc.cases, draws))
    np.testing.assert_array_equal(mc.params["scale"], scales)
    # The same indices as a sweep of those draws given explicitly...
    explicit = case_sweep(case, cases=draws)
    for name in mc.metrics:
        assert np.array_equal(mc.metrics[name], explicit.metrics[name], equal_nan=True)
    # ...and as recorded runs of two of them.
    for i in (0, 4):
        plant = case.plant.replace(**{k.split(".")[1]: v for k, v in draws[i].items()})
        want = direct_indices(plant, case.controller, case)
        for name in mc.metrics:
            np.testing.assert_allclose(mc.metrics[name][i], want[name], rtol=rtol(name))


def test_draws_made_again_across_blocks_equal_the_documented_draws(monkeypatch):
    """Blocks of 4 draws: case i, each column and a pickled copy all give the
    draws made one by one from the seed, whichever block is read first."""
    module = sys.modules["bomac.monte_carlo"]
    monkeypatch.setattr(module, "DRAW_BLOCK", 4)
    short = bomac.presets.turbofan("slc", t_end=0.004)
    rng = np.random.default_rng(5)
    draws = module.PlantDraws(rng, short.plant, 11, 0.3, (0.05, 0.1), (0.5, 1.0))
    assert len(draws._states) == 3
    want, scales = draws_by_hand(short, 11, 5)
    for i in (10, 0, 5, 4, 3, 8):  # out of order: each block drawn again from its state
        for name, value in want[i].items():
            assert np.array_equal(draws[i][name], value), (i, name)
    for name in want[0]:
        np.testing.assert_array_equal(draws.column(name), [d[name] for d in want])
    np.testing.assert_array_equal(draws.column("scale"), scales)
    # Once a column is read, cases come from the full draws: still the same.
    assert all(np.array_equal(draws[i]["plant.Omega"], want[i]["plant.Omega"]) for i in (7, 2))
    copy = pickle.loads(pickle.dumps(draws))
    assert np.array_equal(copy[9]["plant.Omega"], want[9]["plant.Omega"])


def test_a_monte_carlo_result_pickles_with_its_draws(case):
    short = bomac.presets.turbofan("slc", t_end=0.004)
    mc = bomac.monte_carlo(short, n=6, seed=2, progress=False)
    back = pickle.loads(pickle.dumps(mc))
    np.testing.assert_array_equal(back.params["plant.Omega"], mc.params["plant.Omega"])
    assert np.array_equal(back.metrics["MAE"], mc.metrics["MAE"], equal_nan=True)
    assert back.cases[5]["plant.eps"] == mc.cases[5]["plant.eps"]


# ---------------------------------------------------------------- the defaults
@pytest.fixture(scope="module")
def tank():
    """A 4-state, 2-input, 2-output plant of the tests' own under fixed gains."""
    Am, Bm = tank_reference_model()
    plant = tank_plant(eps=0.2)
    t, r = bomac.commands.step(dt=0.01, t_end=3.0, t_step=0.2, amplitude=[0.1, -0.05])
    ctrl = bomac.Fixed(A=TANK_A, B=TANK_B, Am=Am, Bm=Bm)
    return bomac.Case(plant=plant, controller=ctrl, dt=0.01, t=t, r=r, name="tank")


def test_by_default_a_plant_is_not_scaled_only_its_uncertainty_and_actuator_drawn(tank):
    mc = bomac.monte_carlo(tank, n=8, seed=4, progress=False)
    # No flight-condition scale: A and B are the plant's own in every draw.
    assert all(np.array_equal(A, TANK_A) for A in mc.params["plant.A"])
    assert all(np.array_equal(B, TANK_B) for B in mc.params["plant.B"])
    np.testing.assert_array_equal(mc.params["scale"], np.ones(8))
    # The documented Ω* and ε draws, from the same generator without a scale.
    draws, _ = draws_by_hand(tank, 8, 4, scale_range=None)
    for name in ("plant.Omega", "plant.eps"):
        np.testing.assert_array_equal(mc.params[name], [d[name] for d in draws])
    assert not mc.diverged.any()


def test_a_scale_is_drawn_only_when_stated(tank):
    mc = bomac.monte_carlo(tank, n=6, seed=4, progress=False, scale_range=(0.8, 1.0))
    draws, scales = draws_by_hand(tank, 6, 4, scale_range=(0.8, 1.0))
    np.testing.assert_array_equal(mc.params["scale"], scales)
    np.testing.assert_array_equal(mc.params["plant.A"], [d["plant.A"] for d in draws])
    assert min(scales) < 1.0


def test_the_turbofan_draw_is_a_named_read_only_preset(case):
    draw = bomac.presets.TURBOFAN_DRAW
    assert draw["scale_range"] == (0.5, 1.0) and draw["omega_bound"] == 0.3
    with pytest.raises(TypeError):
        draw["scale_range"] = (1.0, 1.0)
    # It gives the study the draws it had before the scale became opt-in.
    mc = bomac.monte_carlo(case, n=4, seed=7, progress=False, **draw)
    _, scales = draws_by_hand(case, 4, 7)
    np.testing.assert_array_equal(mc.params["scale"], scales)
