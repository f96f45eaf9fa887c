"""What the sweep and Monte Carlo tests share: a sweep of a preset case as the
case itself scales and names its indices, and what they compare a study's
indices with: the same indices computed from a separate recorded ``simulate``
run; a small plant of the tests' own with a command that has a step,
ramps and holds; and what a case diverging mid-run beside others must give,
on the scalar path as in the lanes."""

import numpy as np
import pytest

import bomac
from bomac.metrics import INDEX_NAMES, result_indices, tracking_indices

#: The indices that are sums over the run: a sweep's equal the recorded run's
#: to round-off (sums in another order). The others are maxima of |y − r|,
#: some tiny beside y (a settled steady-state error), where the last bits of y
#: that the lane kernel's fused a·b + c changes show: 1e-9.
SUMS = ("MAE", "RMSE", "IAE", "ITAE")


def rtol(name):
    """The relative tolerance of index ``name`` of a sweep against a recorded run."""
    return 1e-12 if name in SUMS else 1e-9


def sweep_of(case, controller=None, **kw):
    """``bomac.sweep`` on the preset ``case``'s plant, command and dt, with its
    controller (or ``controller``), no progress bar; ``kw``: grid or cases, ..."""
    controller = case.controller if controller is None else controller
    return bomac.sweep(case.plant, controller, case.r, case.dt, progress=False, **kw)


def case_sweep(case, controller=None, **kw):
    """:func:`sweep_of` with the indices scaled by the case's design values and
    named by its outputs."""
    return sweep_of(case, controller, scale=case.design_x, output_names=case.output_names, **kw)


def direct_indices(plant, controller, case):
    """Every sweep index of a recorded simulate run (the metrics module), per
    output, scaled by the case's design values."""
    res = bomac.simulate(plant, controller, case.r, dt=case.dt)
    idx = tracking_indices(res.t, res.y, res.r, case.design_x, case.output_names)
    return {k: [idx[o][k] for o in case.output_names] for k in INDEX_NAMES}


def assert_equals_result_indices(res, i, plant, controller, r, dt):
    """Case ``i`` of the sweep ``res`` has, index by index, the
    ``result_indices`` of ``simulate(plant, controller, r, dt)``, to 1e-9."""
    want = result_indices(bomac.simulate(plant, controller, r, dt=dt))
    assert tuple(res.metrics) == INDEX_NAMES
    for name in INDEX_NAMES:
        np.testing.assert_allclose(
            res.metrics[name][i],
            [want[o][name] for o in res.output_names],
            rtol=1e-9,
            err_msg=f"case {i}: {name}",
        )


#: The tests' own loop: two outputs with physical units whose percentages are
#: of values other than their scales.
A_OWN = np.array([[-1.2, 0.4], [0.1, -0.8]])
B_OWN = np.array([[1.0, 0.3], [-0.2, 0.9]])


def own_plant(**kw):
    """A 2×2 plant behind its slow actuator, outputs "p" (bar) and "T" (K)."""
    return bomac.Plant(
        A=A_OWN,
        B=B_OWN,
        M=-20.0,
        eps=0.1,
        output_names=["p", "T"],
        output_units=["bar", "K"],
        output_scale=[50.0, 300.0],
        output_reference=[40.0, 600.0],
        **kw,
    )


def own_controller(kind="bomac"):
    """BOMAL designed on :func:`own_plant`, or its fixed gains alone (a law
    the lane kernel does not take)."""
    model = dict(A=A_OWN, B=B_OWN, Am=-4.0 * np.eye(2), Bm=4.0 * np.eye(2))
    if kind == "fixed":
        return bomac.Fixed(**model)
    return bomac.Bomac(
        **model,
        M=-20.0,
        eps=0.1,
        Q=10.0,
        W=100.0,
        Gamma_x=10.0,
        Gamma_r=10.0,
        Gamma_Omega=10.0,
        Gamma_Lambda=5.0,
        gamma=0.005,
        kappa=0.005,
    )


def own_command(dt=2e-3):
    """A hold, a step of p at 1 s, ramps of both (2.5–3.5 s, 5–6 s) and
    holds between and after them, to 7.5 s."""
    _, r = bomac.commands.profile(
        [
            (0.0, [0.0, 0.0]),
            (1.0, [0.0, 0.0]),
            (1.0, [0.1, 0.0]),
            (2.5, [0.1, 0.0]),
            (3.5, [-0.05, 0.08]),
            (5.0, [-0.05, 0.08]),
            (6.0, [0.05, -0.02]),
        ],
        dt,
        t_end=7.5,
    )
    return r


def assert_diverges_mid_run_beside_the_others(plant, controller, cases, dt=2e-3):
    """Sweeps ``cases`` of ``plant`` on :func:`own_command`, exactly one of
    them with an unstable ``"plant.A"``: that case diverges mid-run (after the
    step at 1 s, before the end at 7.5 s) at the time ``simulate`` stops at,
    with every index NaN; each other case has the ``result_indices`` of its own
    ``simulate`` run."""
    r = own_command(dt)
    (bad,) = [i for i, c in enumerate(cases) if "plant.A" in c]
    res = bomac.sweep(plant, controller, r, dt, cases=cases, progress=False)
    assert res.diverged.tolist() == [i == bad for i in range(len(cases))]
    with pytest.raises(bomac.SimulationDiverged) as err:
        bomac.simulate(plant.replace(A=cases[bad]["plant.A"]), controller, r, dt=dt)
    assert 1.0 < err.value.t < 7.0 and res.diverged_t[bad] == err.value.t
    for name in INDEX_NAMES:
        assert np.isnan(res.metrics[name][bad]).all(), name
    for i, c in enumerate(cases):
        if i != bad:
            case_plant = plant.replace(**{k.split(".")[1]: v for k, v in c.items()})
            assert_equals_result_indices(res, i, case_plant, controller, r, dt)
