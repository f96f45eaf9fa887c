"""bomac.case.Case: value equality (``==`` on contents, checked by building
twice, pickling and replacing with the same values, and by one entry changed;
a case is unhashable), for a case of the tests' own and for the paper's."""

import dataclasses
import pickle

import numpy as np
import pytest

import bomac
from builders import tank_design, tank_plant

DT = 0.01


def test_cases_equal_when_built_twice_or_replaced_with_the_same_values():
    def build(**kw):
        t, r = bomac.commands.step(dt=DT, t_end=1.0, t_step=0.1, amplitude=[0.1, -0.05])
        ctrl = bomac.Bomac(**tank_design())
        args = dict(plant=tank_plant(), controller=ctrl, dt=DT, t=t, r=r, name="tank")
        return bomac.Case(**{**args, **kw})

    case = build()
    assert case == build() and case == dataclasses.replace(case, dt=DT, name="tank")
    assert case == pickle.loads(pickle.dumps(case))
    r = case.r.copy()
    r[7, 1] += 1e-9
    assert case != dataclasses.replace(case, r=r)
    assert case != build(controller=bomac.Bomac(**tank_design(gamma=0.02)))
    assert case != build(plant=tank_plant(eps=0.25)) and case != build(x0=np.zeros(4))
    with pytest.raises(TypeError, match="unhashable"):
        hash(case)


def test_the_paper_case_equals_itself_built_twice():
    a, b = (bomac.presets.turbofan("slc", t_end=1.0) for _ in range(2))
    assert a == b and a != bomac.presets.turbofan("slc", "uncertain", t_end=1.0)
