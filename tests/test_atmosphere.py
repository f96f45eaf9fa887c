"""bomac.turbofan.atmosphere: the core's ISA against its closed form, its one
range, and the similarity scale of section IV."""

import math

import numpy as np
import pytest

import bomac
from bomac.turbofan.atmosphere import isa, similarity_scale, total_ratios

# The ISA's published constants (ICAO Doc 7488), written here independently.
T0, P0, LAPSE, G0, R = 288.15, 101325.0, 0.0065, 9.80665, 287.05287


def isa_closed_form(h):
    if h <= 11000.0:
        T = T0 - LAPSE * h
        return T, P0 * (T / T0) ** (G0 / (R * LAPSE))
    T11 = T0 - LAPSE * 11000.0
    p11 = P0 * (T11 / T0) ** (G0 / (R * LAPSE))
    return T11, p11 * math.exp(-G0 * (h - 11000.0) / (R * T11))


@pytest.mark.parametrize("h", [-500.0, 0.0, 5000.0, 11000.0, 15000.0, 20000.0])
def test_isa_is_its_closed_form(h):
    np.testing.assert_allclose(isa(h), isa_closed_form(h), rtol=1e-14)


def test_isa_known_values():
    # ICAO tables: 11 km is 216.65 K, 22 632 Pa; 20 km 5474.9 Pa.
    T, p = isa(11000.0)
    assert T == pytest.approx(216.65, abs=1e-9) and p == pytest.approx(22632.1, rel=1e-5)
    assert isa(20000.0)[1] == pytest.approx(5474.89, rel=1e-5)


def test_total_ratios_are_isentropic():
    for mach, h in [(0.0, 0.0), (0.5, 5000.0), (1.0, 10000.0), (2.0, 20000.0)]:
        T, p = isa_closed_form(h)
        k = 1.0 + 0.2 * mach**2
        np.testing.assert_allclose(total_ratios(mach, h), (T / T0 * k, p / P0 * k**3.5), rtol=1e-14)


@pytest.mark.parametrize(
    ("args", "name"),
    [((-501.0,), "altitude"), ((20000.1,), "altitude"), ((float("nan"),), "altitude")],
)
def test_isa_refuses_outside_the_range_the_engine_covers(args, name):
    with pytest.raises(
        bomac.InvalidInputError, match=rf"^{name}: must be in \[-500, 20000\] m"
    ) as e:
        isa(*args)
    assert e.value.name == name


def test_total_ratios_refuse_a_mach_past_two():
    with pytest.raises(bomac.InvalidInputError, match=r"^mach: must be in \[0, 2\]") as e:
        total_ratios(2.5, 0.0)
    assert e.value.name == "mach"


def test_similarity_scale_is_delta_over_root_theta():
    theta, delta = total_ratios(1.0, 10000.0)
    assert similarity_scale(1.0, 10000.0) == delta / math.sqrt(theta)
    assert similarity_scale(0.0, 0.0) == 1.0
