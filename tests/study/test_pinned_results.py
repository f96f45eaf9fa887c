"""The paper's case, bit for bit, on any CPU: every recorded array and every
index of each preset run, flown on a stored design, against the one golden
file ``tests/study/golden/paper_case.json``.

What is pinned how
------------------
* **The design, by value.** Every BLAS-dependent step on the path of
  ``presets.turbofan(...).simulate()`` is one of the :data:`SEAMS`:
  ``bomac._design._compute_design`` (the BOMAC and the OCM design, behind
  ``bomac.design``'s cache: B⁺, A_P, B_P, K_x, K_r, P, U), ``matching_gains``
  and ``lyapunov`` as ``bomac.controllers`` calls them (``Fixed``'s and
  ``Mrac``'s K_x, K_r; ``Mrac``'s P) and ``bomac.presets.uncertainty_omega``
  (the "uncertain" plant's Ω* = −0.4·(B⁺A)ᵀ at each condition). The
  controllers are designed at sea level whatever the condition, so there
  are seven distinct calls. The file keeps each one's inputs and outputs as
  ``float.hex`` (exact float64, −0.0 included) under ``"design"``.
* **The runs, bit for bit, on the stored design.** The pinned-run tests wrap
  each seam (test code, by monkeypatch): a call whose inputs equal a stored
  entry's bit for bit returns that entry's outputs, laid out as the
  computed ones; the design and gain caches are emptied before and after,
  so no injected design reaches another test. Every seam call on a run's
  path must hit a stored entry, and the sha256 of every recorded array's
  float64 bytes and ``float.hex`` of every index, under ``"runs"``, must be
  identical. The runs are written the same way, on the stored design
  restored from its hex.
* **The local design, to a tolerance.** :func:`test_local_design_agrees_with_stored`
  computes the design on this CPU and compares it with the stored one
  within :data:`DESIGN_RTOL` (justified there).

Why one file holds on every CPU: the Rust core uses no run-time-dispatched
FMA on this path and rounds alike on every x86 CPU, but the design does not:
NumPy's and SciPy's OpenBLAS pick their kernels at run time, so B⁺, A_P, the
least squares and Ω* round differently with each kernel family (AVX-512,
AVX2, Sandy Bridge, …), and every run inherits it; there used to be a
golden file per family, and a CPU of a third family had none. Fed the same
design, the core gives the same bits everywhere. Checked when this file
replaced the two: its runs are the AVX2 file's, all 36 (it was written on
an AVX2 machine, whose design it stores); and the AVX-512 file's design
(its B⁺ and A_P, and Ω* at Ma 1.0 / 10 km: the values that differed),
recovered from its digests and injected on the AVX2 machine, reproduced
all 36 of the AVX-512 file's runs. ``OPENBLAS_CORETYPE=SandyBridge`` runs
this file on another kernel family on any x86 CPU (the design then differs
in its last bits; every test here must still pass).

A refactor must leave all of this unchanged. A change that is meant to alter
a result (a new default, a corrected equation, a change to the design)
regenerates the file with ``python tests/study/test_pinned_results.py --write``
and says why in its commit. A new BLAS-dependent step on the path needs a
seam here: outside the seams it would make the runs differ on another
kernel family (as ``OPENBLAS_CORETYPE=SandyBridge`` shows).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib
import inspect
import json
import re
import sys
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import bomac
from bomac import presets
from bomac.metrics import result_indices
from bomac.results import ARRAY_FIELDS

GOLDEN_DIR = Path(__file__).resolve().parent / "golden"
GOLDEN = GOLDEN_DIR / "paper_case.json"
#: The idle these digests were written with (70 %, 85 %), given explicitly now
#: that the default idle is each plant's own; the engine cannot hold it in
#: steady state, so its runs skip the feasibility check.
LEGACY = presets.LEGACY_IDLE
LINEAR_CONTROLLERS = ("bomac", "ocm", "mrac", "fixed")
DESIGN_FIELDS = ("A_P", "B_P", "K_x", "K_r", "P", "U", "B_pinv")


# ------------------------------------------------------------------ seams


@dataclasses.dataclass(frozen=True)
class Seam:
    """A BLAS-dependent function on the pinned path: where it is looked up,
    its outputs by name, and how stored outputs take their place."""

    module: str
    name: str
    outputs: Callable[[Any], dict[str, Any]]
    rebuild: Callable[[Any, dict[str, np.ndarray]], Any]

    @property
    def path(self) -> str:
        return f"{self.module}.{self.name}"


def _like(original: np.ndarray, value: np.ndarray) -> np.ndarray:
    """``value``'s bits in an array laid out as ``original`` (order, dtype,
    write flag), so the injected output differs from the computed one in its
    values alone."""
    if value.shape != original.shape:
        raise AssertionError(f"stored shape {value.shape}, computed {original.shape}")
    out = np.empty_like(original)
    out[...] = value
    if not original.flags.writeable:
        out.setflags(write=False)
    return out


def _floats(value: np.ndarray) -> tuple[float, ...]:
    return tuple(float(v) for v in value)


SEAMS = (
    # The BOMAC and OCM designs, whole: B⁺ = (BᵀB)⁻¹Bᵀ, A_P, B_P, the least
    # squares of (19) and the Lyapunov solves (39). ``bomac.design`` calls it
    # through its cache (by module attribute, so the patch reaches it).
    Seam(
        "bomac._design",
        "_compute_design",
        outputs=lambda d: {
            **{f: getattr(d, f) for f in DESIGN_FIELDS},
            "matching_residual": d.matching_residual,
        },
        rebuild=lambda d, o: dataclasses.replace(
            d,
            **{f: _like(getattr(d, f), o[f]) for f in DESIGN_FIELDS},
            matching_residual=_floats(o["matching_residual"]),
        ),
    ),
    # Fixed's and Mrac's K_x, K_r (least squares).
    Seam(
        "bomac.controllers",
        "matching_gains",
        outputs=lambda r: {"K_x": r[0], "K_r": r[1], "residual": r[2]},
        rebuild=lambda r, o: (_like(r[0], o["K_x"]), _like(r[1], o["K_r"]), _floats(o["residual"])),
    ),
    # Mrac's P (AmᵀP + PAm = −Q). Its B_pinv (np.linalg.pinv) is not given to
    # the core, so it is not on the path.
    Seam(
        "bomac.controllers",
        "lyapunov",
        outputs=lambda X: {"X": X},
        rebuild=lambda X, o: _like(X, o["X"]),
    ),
    # The "uncertain" true plant's Ω* = −0.4·(B⁺A)ᵀ (pseudo-inverse, product).
    Seam(
        "bomac.turbofan.presets",
        "uncertainty_omega",
        outputs=lambda Omega: {"Omega": Omega},
        rebuild=lambda Omega, o: _like(Omega, o["Omega"]),
    ),
)
# Not seams, as they set no bit of a run: the feasibility check of the idle
# (a least squares that decides only whether to refuse it, with a margin
# far above round-off), the premises' checks (warnings), Mrac's and the
# designs' B⁺ (kept, not given to the core).


def _key(inputs: dict[str, np.ndarray]) -> tuple:
    """Equal keys mean inputs equal bit for bit (−0.0 is not 0.0), by name
    (the file keeps them sorted)."""
    return tuple((k, a.dtype.str, a.shape, a.tobytes()) for k, a in sorted(inputs.items()))


def _inputs(fn: Callable, args: tuple, kwargs: dict) -> dict[str, np.ndarray] | None:
    """A call's arguments by name, defaults included, as float arrays."""
    bound = inspect.signature(fn).bind(*args, **kwargs)
    bound.apply_defaults()
    try:
        return {k: np.asarray(v, dtype=float) for k, v in bound.arguments.items()}
    except (TypeError, ValueError):
        return None  # not numbers: no stored design can match it


def _hex(value: Any) -> Any:
    a = np.asarray(value, dtype=float)
    return float(a).hex() if a.ndim == 0 else [_hex(v) for v in a]


def _unhex(value: Any) -> np.ndarray:
    def floats(v: Any) -> Any:
        return float.fromhex(v) if isinstance(v, str) else [floats(x) for x in v]

    return np.array(floats(value), dtype=float)


@dataclasses.dataclass
class SeamLog:
    """The seam calls of a block: each distinct call's inputs and outputs (as
    computed here) by seam and key, and the calls no stored entry matched."""

    calls: dict[str, dict[tuple, dict[str, dict[str, np.ndarray]]]]
    misses: list[str]


def _clear_caches() -> None:
    # By module path: ``bomac.design`` the attribute is the function.
    importlib.import_module("bomac._design")._DESIGN_CACHE.clear()
    importlib.import_module("bomac.controllers")._GAIN_CACHE.clear()


@contextlib.contextmanager
def through_seams(stored: dict[str, dict[tuple, dict]] | None = None) -> Iterator[SeamLog]:
    """Logs every seam call in the block; with ``stored`` (see :func:`decode`),
    a call whose inputs equal a stored entry's returns that entry's outputs.

    The design and gain caches are emptied on the way in (a cached design
    would skip the seam) and on the way out (an injected one must not reach
    other tests)."""
    log = SeamLog({s.path: {} for s in SEAMS}, [])

    def wrap(seam: Seam, original: Callable) -> Callable:
        def call(*args: Any, **kwargs: Any) -> Any:
            result = original(*args, **kwargs)
            inputs = _inputs(original, args, kwargs)
            if inputs is None:
                log.misses.append(f"{seam.path}(non-numeric arguments)")
                return result
            key = _key(inputs)
            outputs = {k: np.asarray(v, dtype=float) for k, v in seam.outputs(result).items()}
            log.calls[seam.path].setdefault(key, {"in": inputs, "out": outputs})
            if stored is None:
                return result
            entry = stored.get(seam.path, {}).get(key)
            if entry is None:
                shapes = {k: v.shape for k, v in inputs.items()}
                log.misses.append(f"{seam.path}{shapes}")
                return result
            return seam.rebuild(result, entry["out"])

        return call

    _clear_caches()
    try:
        with pytest.MonkeyPatch.context() as mp:
            for seam in SEAMS:
                module = importlib.import_module(seam.module)
                mp.setattr(module, seam.name, wrap(seam, getattr(module, seam.name)))
            yield log
    finally:
        _clear_caches()


def encode(calls: dict[str, dict[tuple, dict]]) -> dict:
    """The golden file's ``"design"``: per seam, its distinct calls in call
    order, inputs and outputs as ``float.hex``."""
    return {
        path: [
            {part: {k: _hex(v) for k, v in entry[part].items()} for part in ("in", "out")}
            for entry in entries.values()
        ]
        for path, entries in calls.items()
    }


def decode(design: dict) -> dict[str, dict[tuple, dict]]:
    """:func:`encode` undone: per seam, the stored entries by input key."""
    out: dict[str, dict[tuple, dict]] = {}
    for path, entries in design.items():
        out[path] = {}
        for entry in entries:
            inputs = {k: _unhex(v) for k, v in entry["in"].items()}
            out[path][_key(inputs)] = {
                "in": inputs,
                "out": {k: _unhex(v) for k, v in entry["out"].items()},
            }
    return out


# --------------------------------------------------------------- the runs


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


def _injected(stored: dict, name: str, run: Callable[[], Any]) -> Any:
    """``run()`` on the stored design; fails if a seam call on its path has no
    stored entry (its inputs changed, or a new call joined the path)."""
    with through_seams(stored) as log:
        out = run()
    assert not log.misses, (
        f"{name}: no stored design for {log.misses}; if the change is meant, "
        f"regenerate with python tests/study/test_pinned_results.py --write"
    )
    return out


def _local_design() -> dict[str, dict[tuple, dict]]:
    """This machine's design: every seam call of building each pinned case
    (linear and engine; building calls every seam), nothing injected."""
    with through_seams() as log:
        for _, make in (*_cases(), *_engine_cases()):
            make()
    return log.calls


def compute() -> dict:
    """The golden file's contents on this machine: its design, and the runs
    flown on that design restored from its hex (so the write checks that
    the stored design restores the runs bit for bit)."""
    design = encode(_local_design())
    stored = decode(design)
    runs = {
        name: _injected(stored, name, lambda m=make: _run_record(m())) for name, make in _cases()
    }
    return {"design": design, "runs": runs}


@pytest.fixture(scope="module")
def golden() -> dict:
    return json.loads(GOLDEN.read_text())


@pytest.fixture(scope="module")
def stored(golden) -> dict:
    return decode(golden["design"])


@pytest.mark.parametrize("name", [name for name, _ in _cases()])
def test_preset_run_is_bit_identical(golden, stored, name):
    make = dict(_cases())[name]
    want = golden["runs"][name]
    got = _injected(stored, name, lambda: _run_record(make()))
    changed = [k for k in want if got.get(k) != want[k]]
    assert not changed, f"{name}: changed {changed}"


def test_every_pinned_run_is_still_a_preset(golden):
    # A preset dropped from the list must not silently drop out of the pin.
    assert set(golden["runs"]) == {n for n, _ in _cases()}


def test_the_injection_reaches_the_runs(stored):
    # The seams are live, and round-off matters: A_P's off-diagonal entries,
    # zero in exact arithmetic, are ~3e-15 of round-off here; moved by 2⁻⁵⁰
    # (as OpenBLAS's Sandy Bridge kernels round them) they move the run.
    name, make = next(iter(_cases()))
    path = "bomac._design._compute_design"
    nudged = {**stored, path: {}}
    for key, entry in stored[path].items():
        A_P = entry["out"]["A_P"] + 2.0**-50 * (1.0 - np.eye(2))
        nudged[path][key] = {"in": entry["in"], "out": {**entry["out"], "A_P": A_P}}
    base = _injected(stored, name, lambda: _run_record(make()))
    moved = _injected(nudged, name, lambda: _run_record(make()))
    assert base["x"] != moved["x"]


# ------------------------------------------------------- the local design
#
# The design computed here must equal the stored one to round-off. What
# round-off can be: each seam is a handful of backward-stable LAPACK/BLAS
# operations on 2×2 matrices (LU solves with A and BᵀB, products, an SVD for
# the pseudo-inverse, least squares, Bartels-Stewart for the Lyapunov
# equations), whose normwise relative forward error is a small multiple of
# u = 2⁻⁵³ ≈ 1.1e-16 times the condition number of the problem. For the
# paper's model κ₂(A) = 3.42, κ₂(B) = 3.16, κ₂(BᵀB) = 9.99, so A_P =
# A⁻¹BM(BᵀB)⁻¹BᵀA (and B⁺, the least squares, Ω*) amplify by at most about
# κ(A)·κ(B)² = 34, and the Lyapunov operators X ↦ FᵀX + XF (F = Am/ε =
# −100·I; Am = −10·I for MRAC) have condition 1: a few times 1e-15 at most.
# Another kernel family changes the order and the fusing of the same
# operations, and the differences measured are well inside that, as a
# fraction of each matrix's largest entry: the AVX-512 design (recovered
# from its old golden file) against the stored AVX2 one, 1.8e-16 in A_P,
# 4.4e-17 in B⁺, 3.1e-18 in Ω* (everything else equal); OpenBLAS's Sandy
# Bridge kernels (OPENBLAS_CORETYPE) against the AVX2 ones, at most 2.0e-16.
# Normwise, never entrywise: A_P's off-diagonal entries, zero in exact
# arithmetic, are ~3e-15 of round-off whose digits differ wholly.
#
# DESIGN_RTOL = 1e-12 of each matrix's largest entry (max-abs difference):
# 1e-12 ≥ 10·MAX_AMPLIFICATION·u = 5.6e-13, with MAX_AMPLIFICATION = 500 a
# bound on the conditioning that the test checks (15 times the model's 34)
# and the factor 10 for the dimension-dependent constants of the error
# bounds; 5000 times the largest difference measured. An intended change (a
# model or weight entry, given to four or five significant digits, moved by
# one in its last; a corrected equation) moves the design by 1e-5 or more,
# seven orders above it. The matching residuals, round-off themselves, are
# compared on the scale Design.matching_exact judges them on.
DESIGN_RTOL = 1e-12
MAX_AMPLIFICATION = 500.0
UNIT_ROUNDOFF = 2.0**-53
assert 10 * MAX_AMPLIFICATION * UNIT_ROUNDOFF <= DESIGN_RTOL


def _amplification(entry: dict) -> float:
    """A bound on how much the entry's computation amplifies round-off: κ(B)²
    for what solves with BᵀB or inverts B in least squares, times κ(A) for
    what solves with or multiplies by A, times the Lyapunov operator's
    condition for what solves a Lyapunov equation."""
    x = entry["in"]
    cond = np.linalg.cond
    factors = []
    if "B" in x:
        factors.append(cond(x["B"]) ** 2)
    if "A" in x:
        factors.append(cond(x["A"]))
    F = x.get("F", x["Am"] / x["eps"] if "eps" in x else None)
    if F is not None:
        eye = np.eye(F.shape[0])
        factors.append(cond(np.kron(eye, F.T) + np.kron(F.T, eye)))
    return float(np.prod(factors))


def _scale(entry: dict, name: str, want: np.ndarray) -> float:
    if name in ("matching_residual", "residual"):
        x = entry["in"]  # as Design.matching_exact
        return max(1.0, float(np.max(np.abs(x["Am"] - x["A"]))), float(np.max(np.abs(x["Bm"]))))
    return float(np.max(np.abs(want)))


def test_local_design_agrees_with_stored(stored):
    local = _local_design()
    for path in stored.keys() | local.keys():
        # The seams' inputs are the preset's own values (no BLAS before them):
        # exactly the stored ones on any CPU.
        assert stored.get(path, {}).keys() == local.get(path, {}).keys(), (
            f"{path}: the pinned cases call it with other inputs than those stored; "
            f"regenerate with python tests/study/test_pinned_results.py --write"
        )
    for path, entries in stored.items():
        for key, entry in entries.items():
            amp = _amplification(entry)
            assert amp <= MAX_AMPLIFICATION, (
                f"{path}: conditioning {amp:.3g} beyond the {MAX_AMPLIFICATION:g} "
                f"DESIGN_RTOL is justified for"
            )
            for name, want in entry["out"].items():
                got = local[path][key]["out"][name]
                err = float(np.max(np.abs(got - want), initial=0.0))
                tol = DESIGN_RTOL * _scale(entry, name, want)
                assert err <= tol, f"{path} {name}: off by {err:.3g} > {tol:.3g}"


def test_the_stored_design_restores_bit_for_bit(golden, stored):
    # float.hex round-trips every stored value exactly, -0.0 included.
    assert encode(stored) == golden["design"]


# ------------------------------------------------------------ engine runs
#
# The engine runs are pinned by value, in ``engine_runs.json``, one file for
# every CPU, and flown on the stored design like the linear ones (the same
# seams: BOMAC's design and Fixed's gains at sea level). Flown so, they
# reproduce the file exactly on the AVX2 machine the stored design is from. The
# tolerance dates from when each CPU flew its own design: the design's last
# bits reach the gas-path Newton, whose stopping test (tolerance 1e-8) can
# then take one iteration more or less, and the AVX-512 design moves the
# BOMAC runs by up to 0.59 of it. Values within ENGINE_RTOL are the same
# run; a change to the engine, the mission, the protection or a law moves
# them by orders of magnitude more.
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
def test_engine_run_is_unchanged(engine_golden, stored, name):
    want = engine_golden[name]
    make = dict(_engine_cases())[name]
    got = _injected(stored, name, lambda: _engine_record(make()))
    assert got["diverged"] == want["diverged"], name
    assert got["limiter"] == want["limiter"], name
    for key in ("x", "u", "v_applied", "z"):
        np.testing.assert_allclose(got[key], want[key], rtol=ENGINE_RTOL, atol=1e-9, err_msg=key)
    for out, vals in want.get("indices", {}).items():
        for k, v in vals.items():
            assert got["indices"][out][k] == pytest.approx(v, rel=ENGINE_RTOL, abs=1e-9), (out, k)


def test_every_pinned_engine_run_is_still_a_preset(engine_golden):
    assert set(engine_golden) == {n for n, _ in _engine_cases()}


def _dumps(data: dict) -> str:
    """JSON with each row of hex numbers on one line (a 2×2 matrix reads as
    two rows)."""
    text = json.dumps(data, indent=1, sort_keys=True)
    row = re.compile(r'\[\s+("[^"\[\]]*"(?:,\s+"[^"\[\]]*")*)\s+\]')
    return row.sub(lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text) + "\n"


if __name__ == "__main__":
    if sys.argv[1:] not in (["--write"], ["--write-engine"]):
        sys.exit("usage: python tests/study/test_pinned_results.py --write | --write-engine")
    GOLDEN_DIR.mkdir(exist_ok=True)
    if sys.argv[1] == "--write":
        GOLDEN.write_text(_dumps(compute()))
        print(f"wrote {GOLDEN}")
    else:
        stored_design = decode(json.loads(GOLDEN.read_text())["design"])
        engine = {
            name: _injected(stored_design, name, lambda m=make: _engine_record(m()))
            for name, make in _engine_cases()
        }
        ENGINE_GOLDEN.write_text(json.dumps(engine, indent=1, sort_keys=True) + "\n")
        print(f"wrote {ENGINE_GOLDEN}")
