"""bomac.turbofan.health: the Monte Carlo of engine health."""

import numpy as np
import pytest

import bomac
from bomac.errors import InvalidInputError
from bomac.metrics import INDEX_NAMES
from bomac.turbofan.health import HEALTH_RANGE, HealthDraws
from sweep_checks import direct_indices, rtol


@pytest.fixture(scope="module")
def case():
    """The nonlinear engine on a 0.3 s mission: the draws' responses differ
    from the first step (the controller acts from t = 0)."""
    return bomac.presets.turbofan("slc", plant="nonlinear", t_end=0.3)


def test_draws_are_the_seeded_uniform_numbers_in_the_engine_factor_order():
    draws = HealthDraws(5, seed=7)
    # The draw is numpy's, in order: per case the four factors as the engine lists them.
    low, high = (np.array([HEALTH_RANGE[k][j] for k in bomac.engine.HEALTHY]) for j in (0, 1))
    want = np.random.default_rng(7).uniform(low, high, size=(5, 4))
    got = np.array([list(draws[i]["plant.health"].values()) for i in range(5)])
    np.testing.assert_array_equal(got, want)
    assert list(draws[0]["plant.health"]) == list(bomac.engine.HEALTHY)
    cols = draws.columns()
    assert list(cols) == [f"plant.health.{k}" for k in bomac.engine.HEALTHY]
    np.testing.assert_array_equal(np.column_stack(list(cols.values())), want)
    assert np.all((want >= 0.97) & (want <= 1.0))


def test_factors_not_drawn_keep_the_case_engine_values():
    base = dict(bomac.engine.DEGRADED)
    draws = HealthDraws(3, seed=1, health_range={"hpc_flow": (0.9, 0.95)}, base=base)
    for i in range(3):
        h = draws[i]["plant.health"]
        assert {k: v for k, v in h.items() if k != "hpc_flow"} == {
            k: v for k, v in base.items() if k != "hpc_flow"
        }
        assert 0.9 <= h["hpc_flow"] <= 0.95
    assert draws.column_names() == ["plant.health.hpc_flow"]


def test_each_draw_flies_as_its_own_engine_simulated_alone(case):
    mc = bomac.presets.health_monte_carlo(case, n=2, seed=11, progress=False, workers=2)
    assert list(mc.params) == [f"plant.health.{k}" for k in bomac.engine.HEALTHY]
    assert not mc.diverged.any()
    for i in range(2):
        health = {k: mc.params[f"plant.health.{k}"][i] for k in bomac.engine.HEALTHY}
        plant = bomac.engine.EnginePlant(health=health, protection=case.plant.protection)
        want = direct_indices(plant, case.controller, case)
        for name in INDEX_NAMES:
            np.testing.assert_allclose(mc.metrics[name][i], want[name], rtol=rtol(name))
    # The draws are different engines: their errors differ.
    assert mc.metrics["MAE"][0, 0] != mc.metrics["MAE"][1, 0]


def test_the_study_is_reproducible_from_its_seed(case):
    a, b, c = (
        bomac.presets.health_monte_carlo(case, n=2, seed=s, progress=False) for s in (5, 5, 6)
    )
    np.testing.assert_array_equal(a.metrics["ITAE"], b.metrics["ITAE"])
    assert not np.array_equal(a.params["plant.health.fan_eff"], c.params["plant.health.fan_eff"])


@pytest.mark.parametrize(
    "health_range, says",
    [
        ({}, "non-empty"),
        ({"lpt_eff": (0.9, 1.0)}, "unknown factor"),
        ({"fan_eff": (1.0, 0.9)}, "low <= high"),
        ({"fan_eff": (0.0, 1.0)}, "0 < low"),
        ({"fan_eff": (np.nan, 1.0)}, "finite"),
        ({"fan_eff": 0.9}, "(low, high)"),
    ],
)
def test_a_bad_health_range_is_refused_by_name(health_range, says):
    with pytest.raises(InvalidInputError, match=r"^health_range") as err:
        HealthDraws(2, 0, health_range)
    assert err.value.name == "health_range"
    assert says in str(err.value)


def test_a_linear_case_is_refused_with_the_way_to_study_it():
    with pytest.raises(InvalidInputError, match=r"^case.*monte_carlo") as err:
        bomac.presets.health_monte_carlo(bomac.presets.turbofan("slc"), n=2, seed=0)
    assert err.value.name == "case"


def test_n_and_seed_are_checked():
    with pytest.raises(InvalidInputError, match="^n"):
        HealthDraws(0, 0)
    with pytest.raises(InvalidInputError, match="^seed"):
        HealthDraws(1, -1)
