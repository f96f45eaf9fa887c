"""Value equality (``==`` on contents, NaN equal to NaN at the same place) of
results, plants and controllers (that of cases is in test_case.py), checked by
round trips (save/load, pickle, building twice, replace with the same values)
and by one entry changed; hashes consistent with it (immutable plants and
controllers hash their contents, results are unhashable)."""

import dataclasses
import pickle

import numpy as np
import pytest

import bomac
from bomac.baselines import GainScheduled, LtiController
from bomac.equality import content_hash, values_equal
from builders import tank_design, tank_plant

A2 = np.array([[-1.0, 0.5], [0.0, -2.0]])
B2 = np.array([[1.0], [0.5]])
C2 = np.array([[1.0, 0.0]])
DT = 0.01


def plant2(**kw):
    args = dict(A=A2, B=B2, M=-20.0, eps=0.2, C=C2, output_names=["level"],
                output_units=["mm"], output_scale=[50.0], output_trim=[400.0])  # fmt: skip
    return bomac.Plant(**{**args, **kw})


def _flow(t, x, u):  # module level: pickles by reference
    return -x - 0.2 * x**3 + np.array([u[0], u[0]])


def _other_flow(t, x, u):
    return -x - 0.2 * x**3 + np.array([u[0], u[0]])


@pytest.fixture(scope="module")
def run4():
    _, r = bomac.commands.step(dt=DT, t_end=2.0, t_step=0.2, amplitude=[0.1, -0.05])
    return bomac.simulate(tank_plant(), bomac.Bomac(**tank_design()), r, dt=DT), r


# ------------------------------------------------------------------ helpers
def test_values_equal_is_nan_aware_and_the_hash_agrees():
    a = {"x": np.array([1.0, np.nan, -0.0]), "n": ("a", "b"), "k": 3}
    b = {"x": [1, float("nan"), 0.0], "n": ["a", "b"], "k": 3.0}
    assert values_equal(a, b) and content_hash(a) == content_hash(b)
    assert not values_equal(np.array([np.nan, 1.0]), np.array([1.0, np.nan]))
    assert not values_equal(np.eye(2), 1.0) and not values_equal(np.zeros(2), np.zeros(3))
    assert values_equal(_flow, _flow) and not values_equal(_flow, _other_flow)


# ------------------------------------------------------------------ results
def test_a_saved_result_equals_its_loaded_copy(tmp_path, run4):
    res, _ = run4
    res.meta["note"] = "ours"
    back = bomac.load_result(res.save(tmp_path / "run"))
    assert res == back and back == res and not (res != back)


def test_results_compare_nan_aware_and_differ_in_one_entry(run4):
    res, _ = run4
    a = dataclasses.replace(res, x=res.x.copy())
    b = dataclasses.replace(res, x=res.x.copy())
    a.x[5, 2] = b.x[5, 2] = np.nan
    assert a == b
    b.x[5, 2] = 0.0
    assert a != b
    c = dataclasses.replace(res, dK_x=res.dK_x.copy())
    c.dK_x[-1, 1, 3] += 1e-12
    assert c != res
    assert dataclasses.replace(res, meta={"other": 1}) != res
    assert dataclasses.replace(res, controller="fixed") != res
    assert res != "a result" and res != None  # noqa: E711
    with pytest.raises(TypeError, match="unhashable"):
        hash(res)


def test_a_stopped_runs_partial_result_round_trips(tmp_path):
    plant = plant2(Lambda=-3.0)
    Am, Bm = bomac.reference_model(A2, B2, C2, poles=[-3.0, -4.0])
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(plant, bomac.Fixed(A=A2, B=B2, Am=Am, Bm=Bm), np.ones((2001, 1)), dt=DT)
    part = info.value.result
    assert part.meta["diverged_step"] >= 1
    assert part == bomac.load_result(part.save(tmp_path / "part"))


# ------------------------------------------------------------------ plants
@pytest.mark.parametrize("make", [plant2, tank_plant])
def test_plants_equal_by_contents_with_a_consistent_hash(make):
    p = make()
    for twin in (make(), pickle.loads(pickle.dumps(p)), p.replace(eps=p.eps)):
        assert p == twin and hash(p) == hash(twin)
    assert len({p, make()}) == 1
    A = np.array(p.A)
    A[-1, 0] += 1e-12
    assert p != p.replace(A=A) and p != p.replace(noise_seed=1)
    assert p != p.replace(output_names=[f"z{i}" for i in range(p.q)])
    assert make(Lambda=2.0) == make(Lambda=2.0 * np.eye(p.m))  # the validated Λ is compared


def test_a_function_plant_equals_by_identity_of_f_and_h_and_equal_parameters():
    p = bomac.FunctionPlant(_flow, n=2, m=1, M=-20.0, eps=0.1)
    twin = bomac.FunctionPlant(_flow, n=2, m=1, M=-20.0, eps=0.1)
    assert p == twin and hash(p) == hash(twin)
    assert p == pickle.loads(pickle.dumps(p))
    assert p != bomac.FunctionPlant(_other_flow, n=2, m=1, M=-20.0, eps=0.1)  # same code
    assert p != p.replace(eps=0.2) and p != p.replace(h=lambda x, u: x, q=2)


def test_an_engine_plant_equals_by_its_parameters():
    p = bomac.engine.EnginePlant(mach=0.5, altitude_m=5000.0)
    twin = bomac.engine.EnginePlant(mach=0.5, altitude_m=5000.0)
    assert p == twin and hash(p) == hash(twin) and p == pickle.loads(pickle.dumps(p))
    assert p != p.replace(altitude_m=5001.0) and p != p.replace(health=bomac.engine.DEGRADED)
    assert p != p.with_protection(bomac.engine.default_protection(p))
    assert p != tank_plant(eps=0.1, M=-20.0)


# ------------------------------------------------------------------ controllers
def _controllers(**kw):
    d = tank_design(**kw)
    return {
        "bomac": bomac.Bomac(**d),
        "ocm": bomac.Ocm(**d),
        "mrac": bomac.Mrac(**d),
        "fixed": bomac.Fixed(**d),
        "statespace": bomac.StateSpaceController(
            np.zeros((0, 0)), np.zeros((0, 6)), np.zeros((2, 0)),
            np.ones((2, 6)) * kw.get("gamma", 1), Am=d["Am"], Bm=d["Bm"], name="static",
        ),
    }  # fmt: skip


@pytest.mark.parametrize("kind", ["bomac", "ocm", "mrac", "fixed", "statespace"])
def test_controllers_equal_when_built_twice_pickled_or_replaced_the_same(kind):
    c = _controllers()[kind]
    for twin in (_controllers()[kind], pickle.loads(pickle.dumps(c)), c.replace()):
        assert c == twin and hash(c) == hash(twin)
    changed = _controllers(gamma=0.02)[kind] if kind != "fixed" else None
    if kind == "fixed":
        Am = tank_design()["Am"].copy()
        Am[0, 0] -= 1e-9
        changed = c.replace(Am=Am)
    assert c != changed
    assert len({c, _controllers()[kind]}) == 1


def test_controller_equality_is_of_the_law_not_of_the_arguments_form():
    assert bomac.Bomac(**tank_design(Gamma_x=20.0)) == bomac.Bomac(
        **tank_design(Gamma_x=20 * np.eye(4))
    )
    assert bomac.Bomac(**tank_design()).replace(gamma=0.02) == bomac.Bomac(
        **tank_design(gamma=0.02)
    )
    assert bomac.Bomac(**tank_design()) != bomac.Ocm(**tank_design())  # same arguments, another law
    G = 20.0 * np.eye(4)
    c = bomac.Bomac(**tank_design(Gamma_x=G))
    before = hash(c)
    G[0, 0] = 5.0  # the caller's array changes; the controller (and its hash) does not
    assert hash(c) == before and c == bomac.Bomac(**tank_design())


def test_lti_baselines_equal_by_contents():
    def lti(d=3.0):
        return LtiController(A_c=[[-1.0]], B_c=[[1.0, -1.0]], C_c=[[2.0]], D_c=[[d, -2.0]],
                             name="pi", info={"poles": np.array([-1.0, np.nan])})  # fmt: skip

    assert lti() == lti() and lti() != lti(d=3.5)
    assert lti() == pickle.loads(pickle.dumps(lti()))
    with pytest.raises(TypeError, match="unhashable"):
        hash(lti())
    I1 = np.eye(1)
    gs = [GainScheduled(names=["low", "high"], values=np.array([0.5, 1.0]),
                        K_x=np.array([-4 * I1, -2 * I1]), K_i=np.array([8 * I1, k * I1]))
          for k in (4.0, 4.0, 5.0)]  # fmt: skip
    assert gs[0] == gs[1] and gs[0] != gs[2]
