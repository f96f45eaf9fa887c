"""bomac.engine: trims that tell the truth (finite margins, negative where
surged, or a refusal that says why), and an EnginePlant that refuses a trim
it cannot hold."""

import itertools
import math

import pytest

import bomac
from bomac import engine

#: Corners of the envelope and the inputs (ours): Mach, altitude m, N_f as a
#: fraction of design, A8/A8d, health.
CORNERS = list(
    itertools.product(
        (0.0, 1.0), (0.0, 10000.0), (0.6, 0.8, 1.0), (0.5, 0.7, 1.0, 1.6), (None, engine.DEGRADED)
    )
)


def test_no_trim_over_the_corners_returns_nan():
    # Each corner either trims, with every value finite (margins negative
    # where the point is surged), or is refused with InvalidInputError.
    trimmed = refused = surged = 0
    for mach, alt, nf, a8, health in CORNERS:
        try:
            t = engine.trim(mach, alt, N_f=nf * engine.DESIGN_N_F, A_8=a8, health=health)
        except bomac.InvalidInputError as err:
            assert str(err).split(":")[0] in ("N_f", "target", "A_8"), str(err)
            refused += 1
            continue
        assert all(math.isfinite(v) for v in t.values()), (mach, alt, nf, a8, t)
        trimmed += 1
        surged += min(t["fan_surge_margin"], t["hpc_surge_margin"]) < 0
    # The grid reaches all three outcomes, so each branch above was exercised.
    assert trimmed and refused and surged


def test_a_surged_trim_reports_its_negative_margin_and_the_plant_refuses_it():
    # N_f 70 % with the nozzle closed to 0.7·A8d is past the fan's surge line.
    t = engine.trim(N_f=0.7 * engine.DESIGN_N_F, A_8=0.7)
    assert t["fan_surge_margin"] < 0
    with pytest.raises(bomac.InvalidInputError, match=r"^A_8: .*fan surge: surge margin fell"):
        engine.EnginePlant(N_f=0.7 * engine.DESIGN_N_F, A_8=0.7)
    # "flag" starts there and records the margin instead.
    flagged = engine.EnginePlant(N_f=0.7 * engine.DESIGN_N_F, A_8=0.7, on_limit="flag")
    assert flagged.trim()["fan_surge_margin"] == pytest.approx(t["fan_surge_margin"])


def test_the_working_line_trims_hold():
    # On its schedule the engine builds at every condition (no refusal).
    for mach, alt in bomac.presets.CONDITIONS.values():
        for nf in (0.7, 0.85, 1.0):
            t = engine.working_line_trim(nf, mach, alt)
            assert min(t["fan_surge_margin"], t["hpc_surge_margin"]) > 0
            engine.EnginePlant(
                mach, alt, N_f=nf * engine.DESIGN_N_F, A_8=t["A_8"] / t["A_8_design"]
            )
