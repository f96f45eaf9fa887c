"""The paper's case, bit for bit: every recorded array and every index of each
preset run, and the design matrices, against digests committed in
``tests/golden/paper_case.json``.

A refactor must leave these unchanged. A change that is meant to alter a
result (a new default, a corrected equation) regenerates the file with
``python tests/test_pinned_results.py --write`` and says why in its commit.
The digests are of the float64 bytes. The Rust core uses no run-time-dispatched
FMA on this path, but the design does not round alike on every CPU: NumPy's and
SciPy's OpenBLAS pick their kernels at run time, and the pseudo-inverse behind
A_P and B⁺ rounds differently with the AVX-512 kernels than with the AVX2 ones
(the last bits of A_P and B_pinv, then every run downstream). So there is one
golden file per kernel family, ``paper_case.json`` for CPUs with AVX-512F and
``paper_case_avx2.json`` for the others, each written on such a machine.
"""

from __future__ import annotations

import hashlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

import bomac
from bomac import presets
from bomac.metrics import result_indices
from bomac.results import ARRAY_FIELDS

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"


def _golden_file() -> Path:
    """This CPU's golden file: the BLAS kernel family follows AVX-512F."""
    try:
        from numpy._core._multiarray_umath import __cpu_features__
    except ImportError:  # NumPy 1.x
        from numpy.core._multiarray_umath import __cpu_features__
    return GOLDEN_DIR / (
        "paper_case.json" if __cpu_features__.get("AVX512F") else "paper_case_avx2.json"
    )


GOLDEN = _golden_file()
#: The idle these digests were written with (70 %, 85 %), given explicitly now
#: that the default idle is each plant's own; the engine cannot hold it in
#: steady state, so its runs skip the feasibility check.
LEGACY = presets.LEGACY_IDLE
LINEAR_CONTROLLERS = ("bomac", "ocm", "mrac", "fixed")
DESIGN_FIELDS = ("A_P", "B_P", "K_x", "K_r", "P", "U", "B_pinv")


def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str((a.dtype.str, a.shape)).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _run_record(case: presets.TurbofanCase) -> dict:
    try:
        res = case.simulate()
        diverged = None
    except bomac.SimulationDiverged as err:
        res, diverged = err.result, [int(err.step), float(err.t).hex()]
    rec: dict = {f: _digest(getattr(res, f)) for f in ARRAY_FIELDS}
    rec["diverged"] = diverged
    if diverged is None:
        rec["indices"] = {
            out: {k: float(v).hex() for k, v in sorted(vals.items())}
            for out, vals in result_indices(res).items()
        }
    return rec


def _cases():
    for cond in presets.CONDITIONS:
        for scen in presets.SCENARIOS:
            for ctrl in LINEAR_CONTROLLERS:
                yield (
                    f"linear/{cond}/{scen}/{ctrl}",
                    lambda c=cond, s=scen, k=ctrl: presets.turbofan(c, s, k, idle=LEGACY),
                )


def _design_record() -> dict:
    d = presets.make_controller("bomac").design
    return {f: _digest(getattr(d, f)) for f in DESIGN_FIELDS}


def compute() -> dict:
    return {
        "design": _design_record(),
        "runs": {name: _run_record(make()) for name, make in _cases()},
    }


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text())


def test_design_matrices_are_bit_identical(golden):
    assert _design_record() == golden["design"]


@pytest.mark.parametrize("name", [name for name, _ in _cases()])
def test_preset_run_is_bit_identical(golden, name):
    make = dict(_cases())[name]
    want = golden["runs"][name]
    got = _run_record(make())
    changed = [k for k in want if got.get(k) != want[k]]
    assert not changed, f"{name}: changed {changed}"


def test_every_pinned_run_is_still_a_preset():
    # A preset dropped from the list must not silently drop out of the pin.
    assert set(json.loads(GOLDEN.read_text())["runs"]) == {n for n, _ in _cases()}


# ------------------------------------------------------------ engine runs
#
# The engine runs are pinned by value, not by digest, in one file for every
# CPU: the design's last bits differ between BLAS kernel families (above), and
# in the engine loop they reach the gas-path Newton, whose stopping test
# (tolerance 1e-8) can then take one iteration more or less. Values within
# ENGINE_RTOL are the same run; a change to the engine, the mission, the
# protection or a law moves them by orders of magnitude more.
ENGINE_GOLDEN = GOLDEN_DIR / "engine_runs.json"
ENGINE_RTOL = 1e-6
#: Samples (s) whose states, inputs and monitored outputs are pinned.
ENGINE_TIMES = (0.0, 5.0, 7.5, 10.0, 15.0, 20.0, 22.5, 25.0, 30.0)


def _engine_cases():
    for cond in presets.CONDITIONS:
        for ctrl in ("bomac", "fixed"):
            yield (
                f"nonlinear/{cond}/nominal/{ctrl}",
                lambda c=cond, k=ctrl: presets.turbofan(c, "nominal", k, plant="nonlinear"),
            )


def _engine_record(case: presets.TurbofanCase) -> dict:
    try:
        res = case.simulate(record_every=10)
        diverged = None
    except bomac.SimulationDiverged as err:
        res, diverged = err.result, float(err.t)
    rows = [int(np.argmin(np.abs(res.t - t))) for t in ENGINE_TIMES if t <= res.t[-1]]
    rec: dict = {name: getattr(res, name)[rows].tolist() for name in ("x", "u", "v_applied", "z")}
    rec["limiter"] = res.limiter[rows].tolist()
    rec["diverged"] = diverged
    if diverged is None:
        rec["indices"] = {
            out: dict(sorted(vals.items())) for out, vals in result_indices(res).items()
        }
    return rec


@pytest.fixture(scope="module")
def engine_golden() -> dict:
    return json.loads(ENGINE_GOLDEN.read_text())


@pytest.mark.parametrize("name", [name for name, _ in _engine_cases()])
def test_engine_run_is_unchanged(engine_golden, name):
    want = engine_golden[name]
    got = _engine_record(dict(_engine_cases())[name]())
    assert got["diverged"] == want["diverged"], name
    assert got["limiter"] == want["limiter"], name
    for key in ("x", "u", "v_applied", "z"):
        np.testing.assert_allclose(got[key], want[key], rtol=ENGINE_RTOL, atol=1e-9, err_msg=key)
    for out, vals in want.get("indices", {}).items():
        for k, v in vals.items():
            assert got["indices"][out][k] == pytest.approx(v, rel=ENGINE_RTOL, abs=1e-9), (out, k)


def test_every_pinned_engine_run_is_still_a_preset():
    assert set(json.loads(ENGINE_GOLDEN.read_text())) == {n for n, _ in _engine_cases()}


if __name__ == "__main__":
    if sys.argv[1:] not in (["--write"], ["--write-engine"]):
        sys.exit("usage: python tests/test_pinned_results.py --write | --write-engine")
    GOLDEN_DIR.mkdir(exist_ok=True)
    if sys.argv[1] == "--write":
        GOLDEN.write_text(json.dumps(compute(), indent=1, sort_keys=True) + "\n")
        print(f"wrote {GOLDEN}")
    else:
        engine = {name: _engine_record(make()) for name, make in _engine_cases()}
        ENGINE_GOLDEN.write_text(json.dumps(engine, indent=1, sort_keys=True) + "\n")
        print(f"wrote {ENGINE_GOLDEN}")
