"""Validated inputs cannot change behind the package's back: plants and
controllers keep read-only private copies, and cached designs stay pristine."""

import numpy as np
import pytest

import bomac
from bomac.turbofan.presets import TURBOFAN


def test_changing_the_callers_arrays_later_changes_nothing():
    A = TURBOFAN["A"].copy()
    M = -20.0 * np.eye(2)
    G = 100.0 * np.eye(2)
    plant = bomac.Plant(A=A, B=TURBOFAN["B"], M=M, eps=0.1)
    ctrl = bomac.Bomac(**{**TURBOFAN, "Gamma_x": G})
    r = bomac.presets.turbofan("slc", t_end=1.0).r
    before = bomac.simulate(plant, ctrl, r, dt=1e-3)
    A[0, 0], M[:] = 100.0, 20.0 * np.eye(2)  # an unstable plant, a non-Hurwitz actuator
    G[:] = -1000.0 * np.eye(2)  # an indefinite rate
    after = bomac.simulate(plant, ctrl, r, dt=1e-3)
    assert np.array_equal(before.x, after.x)
    assert plant.A[0, 0] == TURBOFAN["A"][0, 0] and ctrl.Gamma_x_[0, 0] == 100.0


@pytest.mark.parametrize(
    "get",
    [
        lambda p, c: p.A,
        lambda p, c: p.M,
        lambda p, c: p.u_max,
        lambda p, c: c.Gamma_x_,
        lambda p, c: c.design.P,
        lambda p, c: c.Lambda_hat0_,
    ],
)
def test_stored_arrays_are_read_only(get):
    case = bomac.presets.turbofan("slc")
    arr = get(case.plant, case.controller)
    with pytest.raises(ValueError, match="read-only"):
        arr[0] = 1.0


def test_a_forced_writable_design_does_not_corrupt_the_cache():
    args = [TURBOFAN[k] for k in ("A", "B", "M", "eps", "Am", "Bm", "Q", "W")]
    d1 = bomac.design(*args)
    d1.P.setflags(write=True)
    d1.P[:] = 0.0
    d2 = bomac.design(*args)
    np.testing.assert_array_equal(d2.P, 0.05 * np.eye(2))


def test_cached_adaptation_rates_are_private_and_follow_the_input():
    # Γs are cached by their exact input (sweeps rebuild controllers with the
    # same Γs): the cache must not share arrays or outlive a changed input.
    G = np.diag([1000.0, 50.0])
    c1 = bomac.Bomac(**{**TURBOFAN, "Gamma_Omega": G})
    c2 = bomac.Bomac(**{**TURBOFAN, "Gamma_Omega": G})
    assert c1.Gamma_Omega_ is not c2.Gamma_Omega_
    assert np.array_equal(c1.Gamma_Omega_, G) and not c2.Gamma_Omega_.flags.writeable
    c2.Gamma_Omega_.setflags(write=True)
    c2.Gamma_Omega_[0, 0] = -5.0  # forcing one copy writable leaves the cache intact
    assert bomac.Bomac(**{**TURBOFAN, "Gamma_Omega": G}).Gamma_Omega_[0, 0] == 1000.0
    G[0, 0] = -1.0  # the same array object, now indefinite
    with pytest.raises(bomac.InvalidInputError, match="Gamma_Omega.*positive definite"):
        bomac.Bomac(**{**TURBOFAN, "Gamma_Omega": G})


@pytest.mark.parametrize("field", ["Gamma_x", "Q"])
def test_validation_caches_never_let_a_bool_through(field):
    # A 0-d bool array and a plain bool have the same bytes, dtype and shape;
    # the first may be validated (and cached), the second must still be refused.
    try:
        bomac.Bomac(**{**TURBOFAN, field: np.array(True)})
    except bomac.InvalidInputError:
        pass
    for value in (True, np.True_):
        with pytest.raises(bomac.InvalidInputError, match=rf"^{field}: must be numeric"):
            bomac.Bomac(**{**TURBOFAN, field: value})


def test_a_replaced_controller_owns_its_arrays():
    # replace(gamma=...) skips the checks but not the private copies: forcing
    # the copy's arrays writable leaves the original alone.
    c1 = bomac.presets.make_controller("bomac")
    c2 = c1.replace(gamma=0.02)
    for get in (lambda c: c.Gamma_x_, lambda c: c.Lambda_hat0_, lambda c: c.design.P):
        a, b = get(c1), get(c2)
        assert a is not b and not b.flags.writeable and np.array_equal(a, b)
        b.setflags(write=True)
        b[0, 0] = -7.0
        assert a[0, 0] != -7.0
