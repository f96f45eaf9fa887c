"""Property tests on invalid input: every bad argument is an ``InvalidInputError``
naming it.

Random INVALID inputs, one argument of Plant / controller / simulate
   corrupted at a time: wrong shapes, empty arrays, NaN/±inf in a random
   entry, non-Hurwitz Am/M, indefinite or non-symmetric Q/W/Γ, singular A or
   rank-deficient B of the design model, negative or zero ε/dt/bound, negative
   γ/κ, bad record_every/hold, strings, None, object arrays, complex arrays,
   3-D arrays, bools, huge values (1e300) and numpy scalar types. Every case
   is rejected with ``InvalidInputError`` (message starting with the
   argument's name) when it must be, and otherwise is either accepted (with a
   correct result) or rejected with ``InvalidInputError`` (or the run
   diverges); no other exception type, never a panic. The same for the
   arguments of ``ClosedLoop.step``/``RealTimeController.step`` (x, r) and
   their constructors, and of ``bomac.sweep`` (workers, chunk_size, cases,
   grid, error, scale, output_names, ...).

Then edge cases the properties once found broken, each named after the
behaviour it holds.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import assume, event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bomac
from property_strategies import (
    CTRL_ARGS,
    PLANT_ARGS,
    SETTINGS,
    SIM_ARGS,
    _entry,
    _one,
    _small_case,
    attempt,
    build,
    check_result,
    configs,
    examples,
    fl,
    mat,
    pipeline,
)

# ========================================================= 3. invalid inputs


def _as_array(value, shape):
    """The argument as a float array of its full shape (scalar·I expanded)."""
    if value is None:
        return np.zeros(shape)
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 0 and len(shape) == 2:
        arr = float(arr) * np.eye(shape[0])
    return arr.copy()


def _valid_shape(name, shape, correct):
    """Whether an array of ``shape`` is acceptable where ``correct`` is expected."""
    if name == "r":  # any number of samples >= 2; 1-D when q = 1
        q = correct[1]
        return (len(shape) == 2 and shape[1] == q and shape[0] >= 2) or (
            q == 1 and len(shape) == 1 and shape[0] >= 2
        )
    return shape == correct


def _wrong_shape(draw, name, correct):
    """A shape that is not acceptable for argument ``name`` (and not a scalar)."""

    def ok(s):
        return not _valid_shape(name, s, correct)

    shape = draw(
        st.one_of(
            st.tuples(st.integers(0, 6)),
            st.tuples(st.integers(0, 6), st.integers(0, 6)),
            st.tuples(st.integers(1, 2), st.integers(0, 4), st.integers(0, 4)),
        ).filter(ok)
    )
    return shape


SPD_ARGS = {"Q", "W", "Gamma_x", "Gamma_r", "Gamma_Omega", "Gamma_Lambda"}
SCALAR_OK = SPD_ARGS | {"M", "Lambda", "Lambda_hat0"}  # a scalar means scalar·I
OPTIONAL = {"Omega", "Lambda", "Lambda_hat0", "x0"}
POSITIVE = {"eps", "dt", "divergence_bound"}
NONNEG = {"gamma", "kappa"}
#: Corruptions of an array argument by a value of the wrong type (each named by
#: the error message).
WRONG_TYPE = ("string", "none", "object", "object_none", "complex", "3d", "bool")


def _shape_of(cfg, target, name):
    n, m, q = cfg["n"], cfg["m"], cfg["q"]
    k = np.asarray(cfg["ctrl"].get("A_c", np.zeros((0, 0)))).shape[0]
    rows = np.asarray(cfg["sim"]["r"]).shape[0]
    return {
        "A": (n, n),
        "B": (n, m),
        "M": (m, m),
        "Am": (n, n),
        "Bm": (n, q),
        "Q": (n, n),
        "W": (n, n),
        "Gamma_x": (n, n),
        "Gamma_r": (q, q),
        "Gamma_Omega": (n, n),
        "Gamma_Lambda": (m, m),
        "Omega": (n, m),
        "Lambda": (m, m),
        "Lambda_hat0": (m, m),
        "A_c": (k, k),
        "B_c": (k, q + n),
        "C_c": (m, k),
        "D_c": (m, q + n),
        "r": (rows, q),
        "x0": (n,),
    }.get(name)


@st.composite
def corruption(draw, cfg, target, name, value):
    """(new value, must_reject, label) for one argument."""
    shape = _shape_of(cfg, target, name)
    if name == "hold":
        bad = draw(st.sampled_from(["cubic", "", "LINEAR", None, 1, True, b"zero", ["linear"]]))
        return bad, True, f"hold={bad!r}"
    if name == "record_every":
        bad = draw(
            st.sampled_from(
                [0, -1, -5, 1.0, 2.5, "2", None, True, False, np.float64(1.0), [1], np.array([2])]
            )
        )
        return bad, True, f"record_every={bad!r}"
    if shape is None:  # eps, dt, bound, gamma, kappa
        kinds = [
            "nan",
            "neg",
            "string",
            "none",
            "bool",
            "complex",
            "list",
            "array1",
            "object",
            "huge",
            "numpy_scalar",
        ]
        if name in POSITIVE:
            kinds.append("zero")
        how = draw(st.sampled_from(kinds))
        x = float(value)
        if how == "nan":
            return draw(st.sampled_from([math.nan, math.inf, -math.inf])), True, how
        if how == "neg":
            return -draw(fl(1e-12, 1e6)), True, how
        if how == "zero":
            return draw(st.sampled_from([0.0, -0.0, 0])), True, how
        if how == "string":
            return draw(st.sampled_from(["0.1", "abc", ""])), True, how
        if how == "none":
            return None, True, how
        if how == "bool":
            return draw(st.booleans()), True, how
        if how == "complex":
            return complex(x, draw(fl(0.1, 1.0))), True, how
        if how == "list":
            return [x], True, how
        if how == "array1":
            return np.array([x]), True, how
        if how == "object":
            return np.array(x, dtype=object), True, how
        if how == "huge":
            return draw(st.sampled_from([1e300, 1e200, 1.7e308])), False, how
        # numpy scalar types / 0-d arrays / Fractions are just numbers.
        return (
            draw(
                st.sampled_from(
                    [
                        np.float32(x),
                        np.float64(x),
                        np.array(x),
                        Fraction(x).limit_denominator(10**6),
                    ]
                )
            ),
            False,
            how,
        )

    # Array-valued arguments.
    kinds = ["nan", "shape", "empty", *WRONG_TYPE, "bool_array", "huge"]
    if (target, name) in {("ctrl", "Am"), ("ctrl", "M"), ("plant", "M")}:
        kinds.append("nonhurwitz")
    if name in SPD_ARGS:
        kinds.append("indefinite")
        if shape[0] >= 2:
            kinds.append("nonsymmetric")
    if (target, name) in {("ctrl", "A"), ("ctrl", "B")}:
        kinds.append("singular")
    if (target, name) in {("plant", "A"), ("plant", "B")}:
        kinds.append("plant_singular")  # the true plant may be singular
    how = draw(st.sampled_from(kinds))
    full = _as_array(value, shape)
    if name == "r" and full.ndim == 1:
        full = full[:, None]
    if how == "nan":
        if full.size == 0:  # k = 0 blocks: a 1x1 NaN instead
            full = np.ones((1,) * max(full.ndim, 1))
        full[_entry(draw, full.shape)] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        return full, True, how
    if how in ("shape", "empty"):
        if how == "shape":
            new = _wrong_shape(draw, name, shape)
        else:
            new = draw(st.sampled_from([(0,), (0, 0), (0, max(shape[-1], 1)), (1, 0)]))
            assume(not _valid_shape(name, new, shape))
        bad = draw(hnp.arrays(np.float64, new, elements=fl(-2.0, 2.0)))
        if how == "empty" and draw(st.booleans()):
            bad = bad.tolist()  # [] / [[]]
        return bad, True, f"{how} {new}"
    if how == "string":
        return draw(st.sampled_from(["abc", "1.0", "", ["1", "2"], [["a"]]])), True, how
    if how == "none":
        return None, name not in OPTIONAL, how
    if how == "object":
        return full.astype(object), True, how
    if how == "object_none":
        lst = full.astype(object)
        if lst.size == 0:
            return [None], True, how
        lst[_entry(draw, lst.shape)] = None
        return lst.tolist(), True, how
    if how == "complex":
        z = full.astype(complex)
        if z.size == 0:
            return np.array([1j]), True, how
        z[_entry(draw, z.shape)] += 1j * draw(fl(0.1, 2.0))
        return z, True, how
    if how == "3d":
        return full[None, ...], True, how
    if how == "bool":
        return draw(st.booleans()), True, how
    if how == "bool_array":
        return full != 0, False, how
    if how == "huge":
        if draw(st.booleans()) and full.size:
            full[_entry(draw, full.shape)] = draw(st.sampled_from([1e300, -1e300, 1e200]))
        else:
            full = full * draw(st.sampled_from([1e300, 1e150, -1e300]))
        return full, False, how
    if how == "nonhurwitz":
        worst = float(np.max(np.linalg.eigvals(full).real))
        return full + (draw(fl(0.0, 5.0)) - worst) * np.eye(shape[0]), True, how
    if how == "indefinite":
        lo = float(np.min(np.linalg.eigvalsh(full)))
        s = draw(fl(0.01, 10.0)) * max(1.0, abs(lo))
        if draw(st.booleans()) and np.ndim(value) == 0:
            return -draw(st.sampled_from([0.0, 1.0, 1e-3])) * abs(float(value)), True, how
        return full - (lo + s) * np.eye(shape[0]), True, how
    if how == "nonsymmetric":
        i, j = draw(st.permutations(range(shape[0])))[:2]
        full[i, j] += draw(fl(0.01, 1.0)) * max(1.0, float(np.max(np.abs(full))))
        return full, True, how
    if how in ("singular", "plant_singular"):
        if name == "A" or full.shape[1] == 1:
            full[:, _entry(draw, (full.shape[1],))[0]] = 0.0
        else:
            i, j = draw(st.permutations(range(full.shape[1])))[:2]
            full[:, i] = full[:, j]
        return full, how == "singular", how
    raise AssertionError(how)


NAMED_BY_MESSAGE = {
    "nan",
    *WRONG_TYPE,
    "neg",
    "zero",
    "list",
    "array1",
    "nonhurwitz",
    "indefinite",
    "nonsymmetric",
    "singular",
}


@settings(max_examples=examples(150), **SETTINGS)
@given(cfg=configs(max_n=3, max_samples=8), data=st.data())
def test_invalid_inputs_rejected_with_invalid_input_error(cfg, data):
    kind = cfg["kind"]
    targets = (
        [("ctrl", a) for a in CTRL_ARGS[kind]]
        + [("plant", a) for a in PLANT_ARGS]
        + [("sim", a) for a in SIM_ARGS]
    )
    target, name = data.draw(st.sampled_from(targets))
    kw = {"ctrl": dict(cfg["ctrl"]), "plant": dict(cfg["plant"]), "sim": dict(cfg["sim"])}
    bad, must_reject, label = data.draw(corruption(cfg, target, name, kw[target].get(name)))
    kw[target][name] = bad
    outcome, value = pipeline(kind, kw["ctrl"], kw["plant"], kw["sim"])
    event(f"{'must' if must_reject else 'may'} reject: {outcome}")
    if must_reject:
        assert outcome == "invalid", (
            f"{target}.{name} ({label}) = {bad!r} was not rejected: {outcome} {value!r}"
        )
        # Every refusal names what it refuses, as its message's first word.
        assert str(value).startswith(f"{value.name}: "), (label, value.name, str(value))
        if label in NAMED_BY_MESSAGE:  # ... and that is the corrupted argument
            assert value.name == name, (label, name, str(value))
    elif outcome == "ok" and label != "huge":
        steps = np.asarray(kw["sim"]["r"]).shape[0] - 1
        check_result(value, {**cfg, **kw}, steps // kw["sim"]["record_every"] + 1)


STEP_BAD = [
    # (label, bad value from the correct vector, must be rejected)
    ("short", lambda v: v[:-1], True),
    ("long", lambda v: np.append(v, 0.0), True),
    ("nan", lambda v: np.where(np.arange(v.size) == 0, np.nan, v), True),
    ("inf", lambda v: np.where(np.arange(v.size) == v.size - 1, -np.inf, v), True),
    ("string", lambda v: "abc", True),
    ("list_of_str", lambda v: [str(x) for x in v], True),
    ("none", lambda v: None, True),
    ("dict", lambda v: {0: 1.0}, True),
    ("2d", lambda v: v[None, :], True),
    ("nested_list", lambda v: [[x] for x in v], True),
    ("3d", lambda v: v[None, None, :], True),
    ("object_none", lambda v: [None] * v.size, True),
    ("int_list", lambda v: [int(round(x)) for x in v], False),
    ("tuple", lambda v: tuple(v), False),
    ("float32", lambda v: v.astype(np.float32), False),
    ("object_floats", lambda v: v.astype(object), False),
    ("bool_list", lambda v: [bool(x) for x in v], False),
    ("strided", lambda v: np.repeat(v, 2)[::2], False),
    ("reversed", lambda v: v[::-1].copy()[::-1], False),
    ("big_endian", lambda v: v.astype(">f8"), False),
    ("huge", lambda v: v * 1e300, False),
]


@pytest.mark.parametrize("which", ["loop_r", "rt_x", "rt_r"])
@pytest.mark.parametrize("label, make, must_reject", STEP_BAD, ids=[b[0] for b in STEP_BAD])
@settings(max_examples=examples(4), **SETTINGS)
@given(cfg=configs(max_n=3, max_samples=5), data=st.data())
def test_invalid_step_arguments(which, label, make, must_reject, cfg, data):
    n, q = cfg["n"], cfg["q"]
    plant, ctrl = build(cfg)
    dt = cfg["sim"]["dt"]
    x = data.draw(mat(1, n))[0]
    r = data.draw(mat(1, q))[0]
    good = {"loop_r": r, "rt_x": x, "rt_r": r}[which]
    bad = make(good.copy())

    def call(arg):
        if which == "loop_r":
            return bomac.ClosedLoop(plant, ctrl, dt=dt).step(arg)
        rt = bomac.RealTimeController(ctrl, dt=dt)
        return rt.step(arg, r) if which == "rt_x" else rt.step(x, arg)

    outcome, value = attempt(lambda: call(bad))
    if must_reject:
        assert outcome == "invalid", f"{which}={bad!r} ({label}) accepted: {value!r}"
    elif outcome == "ok" and label in (
        "int_list",
        "tuple",
        "strided",
        "reversed",
        "big_endian",
        "object_floats",
    ):
        ref = np.asarray(bad, dtype=float)
        ref_out, ref_val = attempt(lambda: call(ref))
        assert ref_out == "ok"
        np.testing.assert_array_equal(value, ref_val)


@settings(max_examples=examples(60), **SETTINGS)
@given(cfg=configs(max_n=3, max_samples=5), data=st.data())
def test_invalid_constructor_arguments_of_step_objects(cfg, data):
    plant, ctrl = build(cfg)
    n = cfg["n"]
    name = data.draw(st.sampled_from(["dt", "divergence_bound", "x0", "plant", "controller"]))
    kw = dict(dt=cfg["sim"]["dt"], x0=None, divergence_bound=1e6)
    if name in ("dt", "divergence_bound"):
        bad, must, _ = data.draw(corruption(cfg, "sim", name, kw[name]))
    elif name == "x0":
        bad, must, _ = data.draw(corruption(cfg, "sim", "x0", np.zeros(n)))
    else:
        bad = data.draw(st.sampled_from([None, "plant", 1.0, object(), ctrl, plant]))
        must = bad is not {"plant": plant, "controller": ctrl}[name]
    for which in ("loop", "rt"):
        if which == "rt" and name == "plant":
            continue
        args = dict(plant=plant, controller=ctrl, **kw)
        args[name] = bad
        if which == "loop":
            outcome, value = attempt(lambda: bomac.ClosedLoop(**args))
        else:
            args.pop("plant")
            outcome, value = attempt(lambda: bomac.RealTimeController(**args))
        if must:
            assert outcome == "invalid", f"{which} {name}={bad!r}: {outcome} {value!r}"


SWEEP_BAD = [
    dict(workers=0),
    dict(workers=-1),
    dict(workers=1.5),
    dict(workers="2"),
    dict(workers=True),
    dict(chunk_size=0),
    dict(chunk_size=-3),
    dict(chunk_size=2.0),
    dict(cases=[]),
    dict(cases=[1]),
    dict(cases=[{"foo": 1}]),
    dict(cases=[{"controller.nope": 1}]),
    dict(cases=[{"plant.eps": -1.0}]),
    dict(cases=[{"plant.eps": float("nan")}]),
    dict(cases=[{"controller.gamma": -0.1}]),
    dict(cases=[{"plant.A": np.eye(3)}]),
    dict(cases=[{"controller.Q": "abc"}]),
    dict(cases=[{"plant.Omega": np.full((2, 2), np.nan)}]),
    dict(cases=None, grid={}),
    dict(cases=None, grid={"plant.eps": []}),
    dict(cases=None, grid={"plant.eps": "ab"}),
    dict(cases=None, grid={"eps": [0.1]}),
    dict(cases=None, grid=[("plant.eps", [0.1])]),
    dict(grid={"plant.eps": [0.1]}),
    dict(cases=None),
    dict(error="bad"),
    dict(error=None),
    dict(hold="cubic"),
    dict(dt=0.0),
    dict(dt=-1e-3),
    dict(dt=float("nan")),
    dict(dt="1e-3"),
    dict(scale=np.ones(3)),
    dict(scale=[1.0, np.nan]),
    dict(scale="ab"),
    dict(output_names=["a"]),
    dict(x0=np.ones(3)),
    dict(x0=[np.inf, 0]),
    dict(r=np.ones((1, 2))),
    dict(r=np.ones((5, 3))),
    dict(r=np.full((5, 2), np.nan)),
    dict(r="abc"),
    dict(divergence_bound=0.0),
    dict(divergence_bound=np.inf),
    dict(plant="plant"),
    dict(controller=None),
]


@pytest.mark.parametrize(
    "bad",
    [*SWEEP_BAD, dict(cases=5), dict(output_names=5)],
    ids=lambda d: ",".join(f"{k}" for k in d),
)
def test_invalid_sweep_arguments(bad):
    plant, ctrl, r = _small_case()
    kw = dict(
        plant=plant,
        controller=ctrl,
        r=r,
        dt=1e-3,
        cases=[{"plant.eps": 0.3}],
        workers=1,
        progress=False,
    )
    kw.update(bad)
    outcome, value = attempt(lambda: bomac.sweep(**kw))
    assert outcome == "invalid", f"{bad} not rejected: {outcome} {value!r}"


# ====================================================== edge cases found by the properties
# Each holds one behaviour the properties above once found broken: the bad
# input is an InvalidInputError naming it, not a stray exception.


@pytest.mark.parametrize("eps, Am", [(5e-324, -1.0), (1e-310, -1.0), (0.05, -1e308)])
def test_design_rejects_tiny_eps_or_huge_am_naming_no_stray_error(eps, Am):
    with pytest.raises(bomac.InvalidInputError):
        bomac.design(A=-_one(), B=_one(), M=-1.0, eps=eps, Am=Am * _one(), Bm=_one(), Q=1.0, W=1.0)


def test_design_names_b_when_its_gram_matrix_underflows():
    # B = 1e-170: BᵀB = 1e-340 underflows to 0, so B⁺ does not exist in float64
    # (this used to escape as numpy's LinAlgError).
    with pytest.raises(bomac.InvalidInputError, match=r"^B: "):
        bomac.design(
            A=-_one(), B=_one(1e-170), M=-1.0, eps=0.5, Am=-_one(), Bm=_one(), Q=1.0, W=1.0
        )


def test_step_rejects_complex_arrays():
    ctrl = bomac.Fixed(A=-_one(), B=_one(), Am=-2 * _one(), Bm=2 * _one())
    rt = bomac.RealTimeController(ctrl, dt=1e-3)
    with pytest.raises(bomac.InvalidInputError):
        rt.step(np.array([1 + 5j]), [0.0])


def test_step_rejects_bytes():
    ctrl = bomac.Fixed(A=-np.eye(2), B=np.eye(2), Am=-2 * np.eye(2), Bm=2 * np.eye(2))
    plant = bomac.Plant(A=-np.eye(2), B=np.eye(2), M=-1.0, eps=0.5)
    loop = bomac.ClosedLoop(plant, ctrl, dt=1e-3)
    with pytest.raises(bomac.InvalidInputError):
        loop.step(b"ab")


@pytest.mark.parametrize("which", ["simulate", "sweep"])
def test_huge_integer_arguments_are_clamped_or_rejected(which):
    plant, ctrl, r = _small_case()
    if which == "simulate":
        # Any record_every beyond N + 1 records sample 0 alone: accepted as such.
        res = bomac.simulate(plant, ctrl, r, dt=1e-3, record_every=2**70)
        assert len(res) == 1 and res.t[0] == 0.0
    else:
        with pytest.raises(bomac.InvalidInputError, match=r"^workers\b"):
            bomac.sweep(plant, ctrl, r, 1e-3, cases=[{}], workers=2**70, progress=False)


@pytest.mark.parametrize(
    "bad",
    [
        dict(omega_bound="x"),
        dict(omega_bound=None),
        dict(eps_range=(0.1,)),
        dict(eps_range=5),
        dict(scale_range=(1.0, np.inf)),
    ],
    ids=lambda d: next(iter(d)),
)
def test_monte_carlo_rejects_bad_ranges(bad):
    case = bomac.presets.turbofan("slc", t_end=0.01)
    with pytest.raises(bomac.InvalidInputError):
        bomac.monte_carlo(case, n=2, seed=1, progress=False, workers=1, **bad)


def test_ideal_gains_rejects_a_singular_uncertain_plant():
    d = bomac.design(
        A=-np.eye(2),
        B=np.eye(2),
        M=-1.0,
        eps=0.5,
        Am=-2 * np.eye(2),
        Bm=2 * np.eye(2),
        Q=1.0,
        W=1.0,
    )
    with pytest.raises(bomac.InvalidInputError):
        bomac.ideal_gains(d, np.eye(2))  # A + BΩᵀ = 0
