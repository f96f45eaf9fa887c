"""bomac.Actuator: the one actuator value every plant kind takes or builds
(docs/development.md, "An actuator option")."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import bomac
from bomac import _core

M2 = -20.0 * np.eye(2)
LOOSE = dict(
    M=-20.0,
    eps=0.1,
    u_min=[-0.4, -np.inf],
    u_max=0.3,
    u_rate=[2.0, 0.5],
    noise_std=[1e-3, 2e-3],
    noise_seed=5,
)


def _act(**kw):
    return bomac.Actuator(**{**LOOSE, "M": M2, **kw})


# ------------------------------------------------------------------ the value
def test_defaults_fill_every_channel():
    act = bomac.Actuator(M2, 0.1)
    assert act.m == 2 and act.eps == 0.1 and act.noise_seed == 0
    np.testing.assert_array_equal(act.u_min, [-np.inf, -np.inf])
    np.testing.assert_array_equal(act.u_max, [np.inf, np.inf])
    np.testing.assert_array_equal(act.u_rate, [np.inf, np.inf])
    assert act.noise_std == 0.0
    # A number is the same on every input; a number M is 1×1.
    np.testing.assert_array_equal(bomac.Actuator(M2, 0.1, u_rate=3).u_rate, [3.0, 3.0])
    assert bomac.Actuator(-1.0, 0.1).M.shape == (1, 1)


def test_equality_and_hash_are_by_value():
    a, b = _act(), _act(u_min=np.array([-0.4, -np.inf]), M=[[-20, 0], [0, -20]])
    assert a == b and hash(a) == hash(b) and a is not b
    assert a != _act(eps=0.2) and a != _act(noise_seed=6) and a != _act(u_max=[0.3, 0.4])
    assert bomac.Actuator(M2, 0.1) == bomac.Actuator(M2, 0.1, noise_std=0.0, u_rate=np.inf)
    assert a != "actuator" and len({a, b, _act(eps=0.2)}) == 2


def test_fields_and_arrays_are_read_only():
    act = _act()
    for name in ("M", "u_min", "u_max", "u_rate", "noise_std"):
        with pytest.raises(ValueError, match="read-only"):
            getattr(act, name)[0] = 1.0
    with pytest.raises(AttributeError):
        act.eps = 0.2
    # The caller's array can change afterwards without changing the actuator.
    mine = np.array([2.0, 0.5])
    act = _act(u_rate=mine)
    mine[0] = 99.0
    assert act.u_rate[0] == 2.0


def test_repr_shows_what_differs_from_the_defaults():
    assert repr(bomac.Actuator(M2, 0.1)) == "Actuator(m=2, eps=0.1)"
    text = repr(bomac.Actuator(M2, 0.1, u_rate=1.0, noise_seed=3))
    assert text == "Actuator(m=2, eps=0.1, u_rate=[1.0, 1.0], noise_seed=3)"


def test_pickles_copies_and_replaces():
    act = _act()
    for back in (pickle.loads(pickle.dumps(act)), copy.copy(act), copy.deepcopy(act)):
        assert back == act and type(back) is bomac.Actuator
    assert act.replace(eps=0.05).eps == 0.05 and act.replace(eps=0.05).u_rate[1] == 0.5
    assert act.options().keys() == {
        "M",
        "eps",
        "u_min",
        "u_max",
        "u_rate",
        "noise_std",
        "noise_seed",
    }


# ------------------------------------------------------------------ refusals
@pytest.mark.parametrize(
    "kw, name, kind",
    [
        (dict(M=np.eye(2)), "M", "custom"),  # not Hurwitz (NumPy's check)
        (dict(M=np.ones(2)), "M", "type"),
        (dict(M=np.ones((2, 3))), "M", "shape"),
        (dict(M=[[np.nan, 0.0], [0.0, -1.0]]), "M", "not_finite"),
        (dict(M=None), "M", "custom"),
        (dict(M="abc"), "M", "custom"),
        (dict(eps=0.0), "eps", "not_positive"),
        (dict(eps=np.nan), "eps", "not_positive"),
        (dict(eps="0.1"), "eps", "type"),
        (dict(eps=[0.1]), "eps", "type"),
        (dict(eps=True), "eps", "type"),
        (dict(eps=None), "eps", "type"),
        (dict(u_min=[0.0, 0.0], u_max=[0.0, 1.0]), "u_min", "order"),
        (dict(u_min=[np.nan, 0.0]), "u_min", "nan"),
        (dict(u_max=[1.0, 2.0, 3.0]), "u_max", "length"),
        (dict(u_max=np.ones((2, 1))), "u_max", "type"),
        (dict(u_rate=[-1.0, 1.0]), "u_rate", "out_of_range"),
        (dict(u_rate=0), "u_rate", "out_of_range"),
        (dict(u_rate="fast"), "u_rate", "type"),
        (dict(noise_std=[-0.1, 0.0]), "noise_std", "negative"),
        (dict(noise_std=np.inf), "noise_std", "negative"),
        (dict(noise_std=[[0.1]]), "noise_std", "type"),
        (dict(noise_seed=-1), "noise_seed", "out_of_range"),
        (dict(noise_seed=2**64), "noise_seed", "out_of_range"),
        (dict(noise_seed=1.5), "noise_seed", "type"),
        (dict(noise_seed=True), "noise_seed", "type"),
    ],
)
def test_every_refusal_names_its_argument_and_kind(kw, name, kind):
    with pytest.raises(bomac.InvalidInputError, match=rf"^{name}\b") as info:
        _act(**kw)
    assert (info.value.name, info.value.kind) == (name, kind), str(info.value)


def test_the_core_refuses_an_unknown_option_by_the_known_ones():
    with pytest.raises(bomac.InvalidInputError) as info:
        _core.ActuatorCore(M2, 0.1, u_mni=1.0)
    err = info.value
    assert (err.name, err.kind) == ("actuator", "choice")
    assert err.facts["allowed"] == ("u_min", "u_max", "u_rate", "noise_std", "noise_seed")
    assert err.facts["got"] == "u_mni"


def test_the_core_hands_back_its_values_with_the_defaults():
    core = _core.ActuatorCore(M2, 0.1, u_max=1.0, noise_std=None)
    assert core.m == 2
    opts = core.options
    np.testing.assert_array_equal(opts["u_max"], [1.0, 1.0])
    np.testing.assert_array_equal(opts["u_min"], [-np.inf, -np.inf])
    assert (opts["eps"], opts["noise_std"], opts["noise_seed"]) == (0.1, 0.0, 0)
    np.testing.assert_array_equal(core.for_plant(3, 2), np.zeros(3))
    with pytest.raises(bomac.InvalidInputError, match=r"^M: expected shape \(3, 3\)"):
        core.for_plant(3, 3)


# ------------------------------------------------------------------ the plants
def _engine_loose():
    return dict(LOOSE, noise_std=[1e-3, 2e-3], u_min=[-0.4, -0.2])


def _f(t, x, u):
    return -x + u


PLANTS = {
    "Plant": lambda **kw: bomac.Plant(A=-np.eye(2), B=np.eye(2), **kw),
    "FunctionPlant": lambda **kw: bomac.FunctionPlant(_f, n=2, m=2, **kw),
    "EnginePlant": lambda **kw: bomac.engine.EnginePlant(**kw),
}


@pytest.mark.parametrize("kind", sorted(PLANTS))
def test_loose_arguments_and_actuator_build_the_same_plant(kind):
    make = PLANTS[kind]
    loose = _engine_loose() if kind == "EnginePlant" else LOOSE
    act = bomac.Actuator(**{**loose, "M": M2})
    a, b = make(**loose), make(actuator=act)
    assert a == b and hash(a) == hash(b)
    assert a.actuator == act == b.actuator
    for name in ("M", "eps", "u_min", "u_max", "u_rate", "noise_std", "noise_seed"):
        assert bomac.equality.values_equal(getattr(a, name), getattr(b, name)), name
    assert a.noise_std.shape == (2,) and not a.noise_std.flags.writeable
    assert pickle.loads(pickle.dumps(b)) == b
    assert b.replace(eps=0.05).actuator == act.replace(eps=0.05)
    assert b.replace(actuator=act.replace(noise_seed=9)).noise_seed == 9


def test_a_number_noise_std_is_for_every_state():
    plant = bomac.Plant(A=-np.eye(3), B=np.ones((3, 2)), M=-20.0, eps=0.1, noise_std=0.01)
    np.testing.assert_array_equal(plant.noise_std, [0.01] * 3)
    assert plant.actuator.noise_std == 0.01
    with pytest.raises(bomac.InvalidInputError, match=r"^noise_std: expected 3 values") as info:
        bomac.Plant(A=-np.eye(3), B=np.ones((3, 2)), M=-20.0, eps=0.1, noise_std=[0.0, 0.0])
    assert info.value.kind == "length"


def test_the_actuator_must_fit_the_plant():
    with pytest.raises(bomac.InvalidInputError, match=r"^M: expected shape \(2, 2\)") as info:
        bomac.Plant(A=-np.eye(2), B=np.eye(2), actuator=bomac.Actuator(-1.0, 0.1))
    assert info.value.kind == "shape"


@pytest.mark.parametrize("kind", sorted(PLANTS))
def test_an_actuator_with_a_loose_argument_is_refused_naming_actuator(kind):
    act = bomac.Actuator(M2, 0.1)
    for loose in (dict(eps=0.1), dict(u_rate=1.0), dict(noise_seed=0)):
        with pytest.raises(bomac.InvalidInputError, match=r"^actuator\b") as info:
            PLANTS[kind](actuator=act, **loose)
        assert info.value.name == "actuator" and next(iter(loose)) in str(info.value)
    with pytest.raises(bomac.InvalidInputError, match=r"^actuator\b") as info:
        PLANTS[kind](actuator={"M": M2, "eps": 0.1})
    assert info.value.kind == "type"


def test_a_plant_without_any_actuator_is_refused_naming_M():
    with pytest.raises(bomac.InvalidInputError, match=r"^M: is required"):
        bomac.Plant(A=-np.eye(2), B=np.eye(2))


@pytest.mark.parametrize("kind", ["Plant", "FunctionPlant"])
def test_simulate_is_bit_identical_both_ways_with_limits_and_noise(kind):
    make = PLANTS[kind]
    ctrl = bomac.Fixed(A=-np.eye(2), B=np.eye(2), Am=-2.0 * np.eye(2), Bm=2.0 * np.eye(2))
    r = np.ones((401, 2))
    a = bomac.simulate(make(**LOOSE), ctrl, r, dt=1e-3)
    b = bomac.simulate(make(actuator=bomac.Actuator(**{**LOOSE, "M": M2})), ctrl, r, dt=1e-3)
    assert a.u_rate_limited.any() and a.u_at_limit.any()  # the limits act
    quiet = bomac.simulate(make(**{**LOOSE, "noise_std": 0.0}), ctrl, r, dt=1e-3)
    assert not np.array_equal(a.v, quiet.v)  # the noise acts
    for name in _core.RECORDED_FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_the_engine_runs_bit_identical_both_ways():
    case = bomac.presets.turbofan("slc", plant="nonlinear", t_end=0.2)
    loose = case.plant.replace(u_rate=[0.5, 0.5], noise_std=1e-3, noise_seed=4)
    act = bomac.Actuator(-20.0 * np.eye(2), 0.1, u_rate=0.5, noise_std=1e-3, noise_seed=4)
    other = bomac.engine.EnginePlant(actuator=act, protection=case.plant.protection)
    assert loose == other
    a = bomac.simulate(loose, case.controller, case.r, dt=case.dt)
    b = bomac.simulate(other, case.controller, case.r, dt=case.dt)
    for name in ("x", "u", "x_hat", "z"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)
