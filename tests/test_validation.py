"""Input rules: every public entry point rejects bad input with a
``bomac.InvalidInputError`` (a ``ValueError``) whose message starts with the
argument's name, accepts the documented conveniences (scalar·I weights, ints,
nested lists, any memory layout) with identical results, and a run that blows
up stops with ``bomac.SimulationDiverged`` carrying the time and the partial
result.

Baselines are the paper's numbers, ``bomac.presets.TURBOFAN``.
"""

from __future__ import annotations

import inspect
import re
import warnings

import numpy as np
import pytest

import bomac
from bomac.results import ARRAY_FIELDS
from bomac.turbofan.presets import TURBOFAN

# ------------------------------------------------------------------ baselines
T = {k: (np.array(v, dtype=float) if isinstance(v, np.ndarray) else v) for k, v in TURBOFAN.items()}
N, M_IN, Q_CMD = 2, 2, 2  # states, actuator inputs, commands of the turbofan case

#: Valid values of every argument of every constructor (the paper's turbofan numbers).
BASE = {
    **T,
    "Omega": np.zeros((N, M_IN)),
    "Lambda": np.eye(M_IN),
    "Lambda_hat0": np.eye(M_IN),
    # A one-state LTI controller with input [r; x] (q + n = 4) and output v (m = 2).
    "A_c": np.array([[-1.0]]),
    "B_c": np.ones((1, Q_CMD + N)),
    "C_c": np.ones((M_IN, 1)),
    "D_c": np.zeros((M_IN, Q_CMD + N)),
}


def _takes(fn) -> tuple[str, ...]:
    """The arguments of ``fn`` that have a baseline value, in its order."""
    return tuple(p for p in inspect.signature(fn).parameters if p in BASE)


#: Entry point -> (callable, the arguments it takes).
ENTRIES = {
    fn.__name__: (fn, _takes(fn))
    for fn in (
        bomac.design,
        bomac.Bomac,
        bomac.Ocm,
        bomac.Mrac,
        bomac.Fixed,
        bomac.Plant,
        bomac.StateSpaceController,
    )
}


def build(entry: str, **overrides):
    """Calls an entry point with the baseline, changing only ``overrides``
    (overrides the entry does not take are dropped)."""
    fn, names = ENTRIES[entry]
    kwargs = {k: BASE[k] for k in names}
    kwargs.update({k: v for k, v in overrides.items() if k in names})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # e.g. least-squares matching warnings
        return fn(**kwargs)


def named(name: str) -> str:
    """Regex: the message starts with the argument's name as a whole word."""
    return rf"^{re.escape(name)}\b"


def expect_invalid(name: str, fn, *args, **kwargs):
    """Asserts that fn(*args, **kwargs) raises InvalidInputError naming ``name``.

    Any other outcome (no error, another exception, a message naming something
    else) is an AssertionError, so known deviations can be marked
    ``xfail(strict=True, raises=AssertionError)``.
    """
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            fn(*args, **kwargs)
    except bomac.InvalidInputError as err:
        assert re.match(named(name), str(err)), f"message does not start with {name!r}: {err}"
        assert err.name == name, f"err.name is {err.name!r}, not {name!r}: {err}"
        return err
    except Exception as err:  # noqa: BLE001 - which exception is the point
        raise AssertionError(
            f"expected InvalidInputError naming {name!r}, got {type(err).__name__}: {err}"
        ) from None
    raise AssertionError(f"expected InvalidInputError naming {name!r}; nothing was raised")


def with_entry(a: np.ndarray, index, value) -> np.ndarray:
    out = np.array(a, dtype=float, copy=True)
    out[index] = value
    return out


def case_params(rules, *, xfail=None):
    """pytest params: every (entry, rule) where the entry takes the rule's argument.

    ``rules`` are (arg, label, overrides) with overrides a dict that contains
    ``arg``; ``xfail`` maps (entry, arg, label-or-None) to a reason.
    """
    xfail = xfail or {}
    out = []
    for arg, label, overrides in rules:
        for entry, (_, names) in ENTRIES.items():
            if arg not in names:
                continue
            reason = xfail.get((entry, arg, label)) or xfail.get((entry, arg, None))
            marks = (
                [pytest.mark.xfail(strict=True, raises=AssertionError, reason=reason)]
                if reason
                else []
            )
            out.append(
                pytest.param(entry, arg, overrides, marks=marks, id=f"{entry}-{arg}-{label}")
            )
    return out


# ------------------------------------------------------------------ exception classes
def test_exception_classes():
    assert issubclass(bomac.InvalidInputError, ValueError)
    assert issubclass(bomac.SimulationDiverged, RuntimeError)


def test_baselines_are_valid():
    for entry in ENTRIES:
        build(entry)


# ------------------------------------------------ shapes, emptiness, types, finiteness
#: Wrong shape for each matrix (A's row count sets n, so for A wrong = non-square).
WRONG_SHAPE = {
    "A": np.ones((2, 3)),
    "B": np.ones((3, 2)),
    "M": -np.eye(3),
    "Am": -np.ones((2, 3)),  # Am sets n in StateSpaceController, so non-square
    "Bm": np.ones((3, 2)),
    "Q": np.eye(3),
    "W": np.eye(3),
    "Gamma_x": np.eye(3),
    "Gamma_r": np.eye(3),
    "Gamma_Omega": np.eye(3),
    "Gamma_Lambda": np.eye(3),
    "Omega": np.zeros((2, 3)),
    "Lambda": np.eye(3),
    "Lambda_hat0": np.eye(3),
    "A_c": np.ones((1, 2)),
    "B_c": np.ones((1, 3)),
    "C_c": np.ones((3, 1)),
    "D_c": np.ones((2, 3)),
}
#: The symmetric positive definite arguments (weights and adaptation rates).
SPD_ARGS = ("Q", "W", "Gamma_x", "Gamma_r", "Gamma_Omega", "Gamma_Lambda")
#: Arguments that accept a scalar (meaning scalar·I); all other matrices reject one.
SCALAR_OK = {"M", *SPD_ARGS, "Lambda", "Lambda_hat0"}
MATRICES = list(WRONG_SHAPE)
#: Arguments whose None means "use the default".
OPTIONAL = {"Omega", "Lambda", "Lambda_hat0"}

SHAPE_RULES = []
for _a in MATRICES:
    SHAPE_RULES += [
        (_a, "wrong-shape", {_a: WRONG_SHAPE[_a]}),
        (_a, "1-D", {_a: np.ones(2)}),
        (_a, "3-D", {_a: np.ones((2, 2, 2))}),
        (_a, "3-D-nested-list", {_a: np.ones((1, 2, 2)).tolist()}),
        (_a, "string", {_a: "abc"}),
        (_a, "ragged-list", {_a: [[1.0, 2.0], [3.0]]}),
        (_a, "object", {_a: {"a": 1}}),
        (_a, "complex", {_a: np.asarray(BASE[_a]) + 1j}),
        (_a, "bool-scalar", {_a: True}),
    ]
    if _a not in SCALAR_OK:
        SHAPE_RULES.append((_a, "scalar", {_a: 1.0}))
    if _a not in OPTIONAL:
        SHAPE_RULES.append((_a, "None", {_a: None}))
    if _a != "A_c":  # a (0, 0) A_c is a static controller (k = 0), which is valid
        SHAPE_RULES += [(_a, "empty-0x0", {_a: np.zeros((0, 0))}), (_a, "empty-list", {_a: []})]
SHAPE_RULES += [
    ("B", "empty-nx0", {"B": np.zeros((2, 0))}),
    ("Bm", "empty-nx0", {"Bm": np.zeros((2, 0))}),
    ("D_c", "empty-mx0", {"D_c": np.zeros((2, 0))}),
]


@pytest.mark.parametrize("entry, arg, overrides", case_params(SHAPE_RULES))
def test_bad_shape_or_type_names_argument(entry, arg, overrides):
    expect_invalid(arg, build, entry, **overrides)


FINITE_RULES = []
for _a in MATRICES:
    _base = np.asarray(BASE[_a], dtype=float)
    FINITE_RULES += [
        (_a, "nan", {_a: with_entry(_base, (0, 0), np.nan)}),
        (_a, "inf", {_a: with_entry(_base, (-1, -1), np.inf)}),
        (_a, "-inf", {_a: with_entry(_base, (0, -1), -np.inf)}),
    ]
    if _a in SCALAR_OK:
        FINITE_RULES += [(_a, "nan-scalar", {_a: np.nan}), (_a, "inf-scalar", {_a: np.inf})]


@pytest.mark.parametrize("entry, arg, overrides", case_params(FINITE_RULES))
def test_non_finite_matrix_names_argument(entry, arg, overrides):
    err = expect_invalid(arg, build, entry, **overrides)
    assert "NaN" in str(err) or "finite" in str(err)


# The empty-block leniency of StateSpaceController (any empty array stands for a
# zero-sized block, whatever its shape or dtype).
@pytest.mark.parametrize(
    "arg, value",
    [
        ("B_c", np.zeros((0, 3))),  # k = 0 but q + n = 4 columns expected
        ("C_c", np.zeros((3, 0))),  # m = 2 rows expected
        ("B_c", np.zeros((0, 4), dtype=str)),
    ],
)
def test_static_statespace_empty_blocks_checked(arg, value):
    kw = dict(A_c=np.zeros((0, 0)), B_c=np.zeros((0, 4)), C_c=np.zeros((2, 0)))
    kw[arg] = value
    try:
        build("StateSpaceController", **kw)
    except bomac.InvalidInputError as err:
        assert re.match(named(arg), str(err))
    else:
        raise AssertionError(f"{arg}={value!r} accepted")


# ------------------------------------------------ A invertible, B full column rank
MODEL_RULES = [
    ("A", "singular", {"A": np.array([[1.0, 2.0], [2.0, 4.0]])}),
    ("A", "zero", {"A": np.zeros((2, 2))}),
    ("A", "ill-conditioned", {"A": np.array([[1.0, 1.0], [1.0, 1.0 + 1e-14]])}),
    ("B", "rank-deficient", {"B": np.array([[1.0, 2.0], [2.0, 4.0]])}),
    ("B", "zero", {"B": np.zeros((2, 2))}),
    # m = 3 > n = 2; M is a scalar so only B can be at fault.
    (
        "B",
        "more-columns-than-rows",
        {"B": np.array([[1.0, 0.0, 1.0], [0.0, 1.0, 1.0]]), "M": -20.0},
    ),
]
# The true plant is only simulated, never inverted: a singular A or a failed
# actuator channel (rank-deficient B) is a legitimate true plant (bomac.Plant
# Notes). The design-model entry points reject them.
PLANT_ACCEPTS = {(e, a) for e, a in [("Plant", "A"), ("Plant", "B")]}


@pytest.mark.parametrize("entry, arg, overrides", case_params(MODEL_RULES))
def test_model_rank_rules(entry, arg, overrides):
    if (entry, arg) in PLANT_ACCEPTS:
        m = np.shape(overrides.get("B", BASE["B"]))[1]
        plant = build(entry, **overrides, Omega=np.zeros((2, m)), Lambda=np.eye(m))
        assert isinstance(plant, bomac.Plant) and plant.m == m
        return
    try:
        build(entry, **overrides)
    except bomac.InvalidInputError as err:
        assert re.match(named(arg), str(err)), str(err)
    else:
        raise AssertionError(f"{entry} accepted {overrides}")


def test_rank_messages_say_what_is_wrong():
    assert "invertible" in str(expect_invalid("A", build, "design", A=np.zeros((2, 2))))
    assert "rank" in str(expect_invalid("B", build, "design", B=np.ones((2, 2))))
    err = expect_invalid("B", build, "Fixed", B=np.ones((2, 3)) + np.eye(2, 3))
    assert "columns" in str(err)


# ------------------------------------------------------------------ Hurwitz
NOT_HURWITZ = {
    "unstable": np.eye(2),
    "zero": np.zeros((2, 2)),
    "mixed": np.diag([-1.0, 1.0]),
    "oscillator": np.array([[0.0, 1.0], [-1.0, 0.0]]),
}
HURWITZ_RULES = [("Am", k, {"Am": v}) for k, v in NOT_HURWITZ.items()]
HURWITZ_RULES += [("M", k, {"M": v}) for k, v in NOT_HURWITZ.items()]
HURWITZ_RULES += [("M", "positive-scalar", {"M": 20.0}), ("M", "zero-scalar", {"M": 0.0})]


@pytest.mark.parametrize("entry, arg, overrides", case_params(HURWITZ_RULES))
def test_not_hurwitz_names_argument(entry, arg, overrides):
    err = expect_invalid(arg, build, entry, **overrides)
    assert "Hurwitz" in str(err)


# ------------------------------------------------------------------ symmetric positive definite
NOT_SPD = {
    "non-symmetric": np.array([[1.0, 0.5], [0.0, 1.0]]),
    "indefinite": np.diag([1.0, -1.0]),
    "negative-definite": -np.eye(2),
    "singular": np.diag([1.0, 0.0]),
    "zero-matrix": np.zeros((2, 2)),
    "symmetric-indefinite": np.array([[1.0, 2.0], [2.0, 1.0]]),
    "negative-scalar": -1.0,
    "zero-scalar": 0.0,
    "negative-int": -5,
}
SPD_RULES = [(a, k, {a: v}) for a in SPD_ARGS for k, v in NOT_SPD.items()]


@pytest.mark.parametrize("entry, arg, overrides", case_params(SPD_RULES))
def test_not_spd_names_argument(entry, arg, overrides):
    err = expect_invalid(arg, build, entry, **overrides)
    assert "symmetric" in str(err) or "positive definite" in str(err)


def _asymmetric(scale, rel):
    """An SPD matrix of size 2 and entries ~scale whose off-diagonal pair
    differs by rel * scale."""
    return scale * np.array([[2.0, 0.5 + rel], [0.5, 1.0]])


@pytest.mark.parametrize("arg", SPD_ARGS)
@pytest.mark.parametrize("scale", [1.0, 1000.0])
def test_weight_asymmetric_beyond_rounding_is_rejected_as_not_symmetric(arg, scale):
    # 1e-8 relative asymmetry is 100x the rounding allowed (1e-10) and far
    # from any matrix meant to be symmetric: it must be refused by name.
    entry = "Bomac"
    err = expect_invalid(arg, build, entry, **{arg: _asymmetric(scale, 1e-8)})
    assert "symmetric" in str(err)


@pytest.mark.parametrize("arg", SPD_ARGS)
def test_weight_symmetric_to_rounding_is_accepted(arg):
    # 1e-13 relative: the rounding of a product like G Gᵀ computed in float64
    ctrl = build("Bomac", **{arg: _asymmetric(1000.0, 1e-13)})
    assert ctrl.sizes == (2, 2, 2)


# ------------------------------------------------------------------ scalars eps, gamma, kappa
BAD_EPS = {
    "zero": 0.0,
    "negative": -0.1,
    "nan": np.nan,
    "inf": np.inf,
    "-inf": -np.inf,
    "int-zero": 0,
    "string": "0.1",
    "None": None,
    "list": [0.1],
    "array-1": np.array([0.1]),
    "bool": True,
    "complex": 0.1 + 0j,
    "np-nan": np.float64("nan"),
}
BAD_NONNEG = {
    "negative": -1.0,
    "tiny-negative": -1e-12,
    "int-negative": -1,
    "nan": np.nan,
    "inf": np.inf,
    "string": "a",
    "None": None,
    "list": [0.005],
    "bool": True,
    "complex": 0.005 + 0j,
}
SCALAR_RULES = [("eps", k, {"eps": v}) for k, v in BAD_EPS.items()]
SCALAR_RULES += [(a, k, {a: v}) for a in ("gamma", "kappa") for k, v in BAD_NONNEG.items()]


@pytest.mark.parametrize("entry, arg, overrides", case_params(SCALAR_RULES))
def test_bad_scalar_names_argument(entry, arg, overrides):
    expect_invalid(arg, build, entry, **overrides)


@pytest.mark.parametrize("entry", ["Bomac", "Ocm", "Mrac"])
def test_zero_gamma_kappa_accepted(entry):
    build(entry, gamma=0.0, kappa=0)


@pytest.mark.parametrize("value", [0.1, 1, np.float32(0.1), np.int64(1), np.array(0.1)])
def test_eps_numeric_forms_accepted(value):
    assert build("design", eps=value).eps == float(value)


# ------------------------------------------------------------------ simulate
@pytest.fixture(scope="module")
def short():
    """A 0.2 s turbofan mission (200 steps)."""
    return bomac.presets.turbofan("slc", t_end=0.2)


SIM_RULES = [
    ("dt", 0.0),
    ("dt", -1e-3),
    ("dt", np.nan),
    ("dt", np.inf),
    ("dt", "1e-3"),
    ("dt", None),
    ("dt", [1e-3]),
    ("dt", True),
    ("dt", 1e-3 + 0j),
    ("hold", "cubic"),
    ("hold", "Linear"),
    ("hold", None),
    ("hold", 0),
    ("hold", ""),
    ("record_every", 0),
    ("record_every", -1),
    ("record_every", 1.0),
    ("record_every", 2.5),
    ("record_every", "2"),
    ("record_every", None),
    ("record_every", True),
    ("divergence_bound", 0.0),
    ("divergence_bound", -1.0),
    ("divergence_bound", np.nan),
    ("divergence_bound", "big"),
    ("x0", np.zeros(3)),
    ("x0", np.zeros(1)),
    ("x0", []),
    ("x0", np.zeros((2, 1))),
    ("x0", np.zeros((1, 2))),
    ("x0", 0.0),
    ("x0", [np.nan, 0.0]),
    ("x0", [0.0, np.inf]),
    ("x0", [-np.inf, 0.0]),
    ("x0", "ab"),
    ("x0", [[0.0], [0.0, 1.0]]),
]


@pytest.mark.parametrize("arg, value", SIM_RULES, ids=[f"{a}-{v!r}" for a, v in SIM_RULES])
def test_simulate_bad_option_names_argument(short, arg, value):
    kwargs = {"dt": short.dt, arg: value}
    expect_invalid(arg, bomac.simulate, short.plant, short.controller, short.r, **kwargs)


def _r(short):
    return short.r.copy()


R_RULES = {
    "three-columns": lambda r: np.zeros((len(r), 3)),
    "one-column": lambda r: r[:, :1],
    "1-D": lambda r: r[:, 0],
    "transposed": lambda r: r.T,
    "one-sample": lambda r: r[:1],
    "one-sample-list": lambda r: [[0.0, 0.0]],
    "empty": lambda r: np.zeros((0, 2)),
    "empty-list": lambda r: [],
    "3-D": lambda r: r[:, :, None],
    "3-D-list": lambda r: r[:, None, :].tolist(),
    "scalar": lambda r: 0.0,
    "None": lambda r: None,
    "nan": lambda r: with_entry(r, (3, 0), np.nan),
    "inf": lambda r: with_entry(r, (-1, 1), np.inf),
    "-inf": lambda r: with_entry(r, (0, 0), -np.inf),
    "nan-list": lambda r: with_entry(r, (3, 1), np.nan).tolist(),
}


@pytest.mark.parametrize("rule", list(R_RULES))
def test_simulate_bad_command_names_r(short, rule):
    expect_invalid(
        "r", bomac.simulate, short.plant, short.controller, R_RULES[rule](_r(short)), dt=short.dt
    )


@pytest.mark.parametrize(
    "value",
    [
        "abc",
        [[0.0, 0.0], [0.0]],
        {"r": 1},
        np.array([[0.0, 0.0], ["a", 0.0]], dtype=object),
        np.zeros((5, 2)) + 1j,  # silently drops the imaginary part
    ],
    ids=["string", "ragged", "dict", "object-array", "complex"],
)
def test_simulate_r_of_wrong_type_names_r(short, value):
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            bomac.simulate(short.plant, short.controller, value, dt=short.dt)
    except bomac.InvalidInputError as err:
        assert re.match(named("r"), str(err)), str(err)
    except Exception as err:  # noqa: BLE001 - the point is which exception
        raise AssertionError(f"{type(err).__name__}: {err}") from None
    else:
        raise AssertionError("accepted")


def test_simulate_hold_array_names_hold(short):
    expect_invalid(
        "hold",
        bomac.simulate,
        short.plant,
        short.controller,
        short.r,
        dt=short.dt,
        hold=np.array(["linear", "zero"]),
    )


@pytest.mark.parametrize(
    "plant", ["x", None, 3, bomac.presets.TURBOFAN], ids=["string", "None", "int", "dict"]
)
def test_simulate_plant_of_wrong_type(short, plant):
    expect_invalid("plant", bomac.simulate, plant, short.controller, short.r, dt=short.dt)


def test_simulate_plant_and_controller_swapped(short):
    expect_invalid("plant", bomac.simulate, short.controller, short.plant, short.r)


@pytest.mark.parametrize(
    "controller", [None, "bomac", 1.0, object()], ids=["None", "string", "float", "object"]
)
def test_simulate_controller_of_wrong_type(short, controller):
    expect_invalid("controller", bomac.simulate, short.plant, controller, short.r, dt=short.dt)


@pytest.mark.parametrize("entry", ["Bomac", "Ocm", "Mrac", "Fixed", "StateSpaceController"])
@pytest.mark.parametrize(
    "plant_kw",
    [
        dict(A=-np.eye(3), B=np.ones((3, 2)) + np.eye(3, 2), M=-20.0, eps=0.1),  # n = 3
        dict(A=-np.eye(1), B=np.ones((1, 1)), M=-20.0, eps=0.1),  # n = 1, m = 1
        dict(A=T["A"], B=T["B"][:, :1], M=-20.0, eps=0.1),  # n = 2, m = 1
    ],
    ids=["n3m2", "n1m1", "n2m1"],
)
def test_simulate_size_mismatch_names_plant(short, entry, plant_kw):
    plant = bomac.Plant(**plant_kw)
    ctrl = build(entry)
    err = expect_invalid("plant", bomac.simulate, plant, ctrl, short.r, dt=short.dt)
    assert "n=" in str(err)


def test_simulate_accepts_documented_options(short):
    bomac.simulate(short.plant, short.controller, short.r, dt=short.dt, hold="zero")
    res = bomac.simulate(
        short.plant, short.controller, short.r, dt=short.dt, record_every=np.int64(5)
    )
    assert len(res) == 41


# ------------------------------------------------------------------ scalars mean scalar·I
def _assert_same_result(a, b):
    for name in ARRAY_FIELDS:
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name), err_msg=name)


def test_design_scalar_weights_mean_identity():
    scalar = build("design", Q=10.0, W=1850.0, M=-20.0)
    matrix = build("design", Q=10.0 * np.eye(2), W=1850.0 * np.eye(2), M=-20.0 * np.eye(2))
    for name in ("P", "U", "A_P", "B_P", "K_x", "K_r", "Q", "W", "M"):
        np.testing.assert_array_equal(getattr(scalar, name), getattr(matrix, name), err_msg=name)


def test_design_int_scalar_weights_mean_identity():
    a = build("design", Q=10, W=1850, M=-20)
    b = build("design", Q=10.0 * np.eye(2), W=1850.0 * np.eye(2), M=-20.0 * np.eye(2))
    np.testing.assert_array_equal(a.P, b.P)
    np.testing.assert_array_equal(a.U, b.U)


SCALAR_GAINS = dict(
    Q=10.0,
    W=1850.0,
    M=-20.0,
    Gamma_x=100.0,
    Gamma_r=100.0,
    Gamma_Omega=1000.0,
    Gamma_Lambda=45.0,
    Lambda_hat0=0.9,
)


@pytest.mark.parametrize("entry", ["Bomac", "Ocm", "Mrac"])
def test_controller_scalar_gains_mean_identity(short, entry):
    scalar = build(entry, **SCALAR_GAINS)
    matrix = build(entry, **{k: v * np.eye(2) for k, v in SCALAR_GAINS.items()})
    a = bomac.simulate(short.plant, scalar, short.r, dt=short.dt)
    b = bomac.simulate(short.plant, matrix, short.r, dt=short.dt)
    _assert_same_result(a, b)
    assert np.any(a.dK_x != 0) or entry == "Fixed"  # the adaptation really ran


def test_plant_scalar_actuator_and_effectiveness_mean_identity(short):
    a = bomac.Plant(A=T["A"], B=T["B"], M=-20.0, eps=0.1, Lambda=0.8)
    b = bomac.Plant(A=T["A"], B=T["B"], M=-20.0 * np.eye(2), eps=0.1, Lambda=0.8 * np.eye(2))
    _assert_same_result(
        bomac.simulate(a, short.controller, short.r, dt=short.dt),
        bomac.simulate(b, short.controller, short.r, dt=short.dt),
    )


# ------------------------------------------------------------------ ints, lists, layouts
#: An integer-valued model (matching exact since B is square and invertible).
INT_MODEL = dict(
    A=[[-2, 1], [0, -3]],
    B=[[1, 0], [1, 1]],
    M=[[-20, 0], [0, -10]],
    eps=1,
    Am=[[-10, 0], [0, -10]],
    Bm=[[10, 0], [0, 10]],
    Q=[[10, 0], [0, 10]],
    W=[[1, 0], [0, 1]],
    Gamma_x=[[2, 0], [0, 1]],
    Gamma_r=[[1, 0], [0, 2]],
    Gamma_Omega=[[3, 0], [0, 1]],
    Gamma_Lambda=[[1, 0], [0, 2]],
    gamma=1,
    kappa=1,
    Omega=[[1, 0], [0, -1]],
    Lambda=[[1, 0], [0, 1]],
    Lambda_hat0=[[1, 0], [0, 1]],
    x0=[1, -1],
)


def _int_case(convert):
    kw = {k: (convert(v) if isinstance(v, list) else v) for k, v in INT_MODEL.items()}
    plant = bomac.Plant(**{k: kw[k] for k in ("A", "B", "M", "eps", "Omega", "Lambda")})
    ctrl = bomac.Bomac(**{k: kw[k] for k in ENTRIES["Bomac"][1]})
    d = bomac.design(**{k: kw[k] for k in ENTRIES["design"][1]})
    return plant, ctrl, d, kw["x0"]


def _run_int_case(convert, r):
    plant, ctrl, d, x0 = _int_case(convert)
    return d, bomac.simulate(plant, ctrl, r, dt=1e-3, x0=x0)


@pytest.mark.parametrize(
    "convert",
    [
        lambda v: v,  # nested lists of ints
        lambda v: np.array(v),  # int64 arrays
        lambda v: np.array(v, dtype=np.int32),
        lambda v: np.array(v, dtype=np.float32),  # exactly representable values
        lambda v: np.asfortranarray(np.array(v, dtype=float)),
    ],
    ids=["int-lists", "int64", "int32", "float32", "fortran"],
)
def test_int_and_list_inputs_match_float_arrays(short, convert):
    r = short.r[:101]
    ref_d, ref = _run_int_case(lambda v: np.array(v, dtype=float), r)
    d, res = _run_int_case(convert, r)
    for name in ("P", "U", "A_P", "B_P", "K_x", "K_r"):
        np.testing.assert_array_equal(getattr(d, name), getattr(ref_d, name), err_msg=name)
    _assert_same_result(res, ref)


def _strided(a):
    """The same values as a non-contiguous view into a bigger array."""
    a = np.asarray(a, dtype=float)
    big = np.full((3 * a.shape[0], 2 * a.shape[1]), np.nan)
    big[::3, 1::2] = a
    view = big[::3, 1::2]
    assert a.size <= 1 or not (view.flags.c_contiguous or view.flags.f_contiguous)
    return view


def _transposed(a):
    """The same values as the transpose of a C array (F-ordered view)."""
    view = np.array(np.asarray(a, dtype=float).T, order="C").T
    assert view.flags.f_contiguous and not view.flags.c_contiguous or view.size <= 1
    return view


def _strided_vector(v):
    big = np.full(2 * len(v), np.nan)
    big[1::2] = v
    return big[1::2]


#: layout name -> (matrix conversion, command conversion, x0 conversion)
LAYOUTS = {
    "c-contiguous": (
        lambda a: np.ascontiguousarray(a, dtype=float),
        lambda r: np.ascontiguousarray(r),
        lambda x: np.asarray(x, dtype=float),
    ),
    "strided": (_strided, _strided, _strided_vector),
    "transposed": (_transposed, _transposed, lambda x: np.asarray(x, dtype=float)),
    "fortran": (np.asfortranarray, np.asfortranarray, np.asfortranarray),
    "nested-list": (lambda a: np.asarray(a).tolist(), lambda r: r.tolist(), list),
}


def _run_layout(short, layout):
    mat, cmd, vec = LAYOUTS[layout]
    kw = {
        k: (mat(BASE[k]) if isinstance(BASE[k], np.ndarray) else BASE[k])
        for k in ENTRIES["Bomac"][1]
    }
    ctrl = bomac.Bomac(**kw)
    d = bomac.design(**{k: kw[k] for k in ENTRIES["design"][1]})
    omega = bomac.presets.uncertainty_omega(BASE["A"], BASE["B"])
    plant = bomac.Plant(
        A=mat(BASE["A"]),
        B=mat(BASE["B"]),
        M=mat(BASE["M"]),
        eps=0.1,
        Omega=mat(omega),
        Lambda=mat(0.9 * np.eye(2)),
    )
    res = bomac.simulate(plant, ctrl, cmd(short.r), dt=short.dt, x0=vec(np.array([0.1, -0.3])))
    return d, res


@pytest.mark.parametrize("layout", [k for k in LAYOUTS if k != "c-contiguous"])
def test_memory_layout_does_not_matter(short, layout):
    ref_d, ref = _run_layout(short, "c-contiguous")
    d, res = _run_layout(short, layout)
    for name in ("P", "U", "A_P", "B_P", "K_x", "K_r"):
        np.testing.assert_array_equal(getattr(d, name), getattr(ref_d, name), err_msg=name)
    _assert_same_result(res, ref)
    assert np.any(ref.x != 0) and np.any(ref.dK_x != 0)


@pytest.mark.parametrize("entry", ["Mrac", "Fixed", "StateSpaceController"])
def test_other_controllers_layout_independent(short, entry):
    names = ENTRIES[entry][1]
    c_kw = {
        k: np.ascontiguousarray(BASE[k]) if isinstance(BASE[k], np.ndarray) else BASE[k]
        for k in names
    }
    f_kw = {k: np.asfortranarray(v) if isinstance(v, np.ndarray) else v for k, v in c_kw.items()}
    s_kw = {
        k: _strided(v) if isinstance(v, np.ndarray) and v.ndim == 2 else v for k, v in c_kw.items()
    }
    ref = bomac.simulate(short.plant, ENTRIES[entry][0](**c_kw), short.r, dt=short.dt)
    for kw in (f_kw, s_kw):
        res = bomac.simulate(short.plant, ENTRIES[entry][0](**kw), short.r, dt=short.dt)
        _assert_same_result(res, ref)


def test_int_command_and_x0_match_float(short):
    r_int = np.zeros((51, 2), dtype=int)
    r_int[10:] = [-1, 1]
    a = bomac.simulate(short.plant, short.controller, r_int, dt=short.dt, x0=[1, 0])
    b = bomac.simulate(
        short.plant, short.controller, r_int.astype(float), dt=short.dt, x0=np.array([1.0, 0.0])
    )
    c = bomac.simulate(short.plant, short.controller, r_int.tolist(), dt=short.dt, x0=(1, 0))
    _assert_same_result(a, b)
    _assert_same_result(c, b)


def test_inputs_are_not_modified(short):
    kw = {
        k: np.array(BASE[k]) if isinstance(BASE[k], np.ndarray) else BASE[k]
        for k in ENTRIES["Bomac"][1]
    }
    before = {k: np.copy(v) for k, v in kw.items() if isinstance(v, np.ndarray)}
    r = short.r.copy()
    bomac.simulate(short.plant, bomac.Bomac(**kw), r, dt=short.dt)
    for k, v in before.items():
        np.testing.assert_array_equal(kw[k], v, err_msg=k)
    np.testing.assert_array_equal(r, short.r)


# ------------------------------------------------------------------ divergence
@pytest.fixture(scope="module")
def reversed_b():
    """The turbofan mission with the fixed-gain controller on a plant whose B has
    the opposite sign: the loop is unstable and leaves the default bound (1e6)
    during the mission (at about 20.2 s of 35 s)."""
    case = bomac.presets.turbofan("slc", controller="fixed")
    plant = bomac.Plant(A=T["A"], B=-T["B"], M=T["M"], eps=T["eps"])
    with pytest.raises(bomac.SimulationDiverged) as info:
        bomac.simulate(plant, case.controller, case.r, dt=case.dt)
    return case, info.value


def _check_diverged(err, dt, t_end):
    # Caught as SimulationDiverged: that it is a RuntimeError is test_exception_classes.
    assert isinstance(err.t, float)
    assert isinstance(err.step, int) and not isinstance(err.step, bool)
    assert 0 < err.t < t_end
    assert err.t == err.step * dt
    res = err.result
    assert isinstance(res, bomac.SimulationResult)
    assert len(res) == err.step
    assert res.t[-1] < err.t
    assert res.t[-1] == pytest.approx((err.step - 1) * dt)
    for name in ARRAY_FIELDS:
        arr = getattr(res, name)
        assert arr.shape[0] == err.step, name
        assert np.all(np.isfinite(arr)), name
    # The message gives the time.
    m = re.search(r"t\s*=\s*([0-9.eE+-]+)\s*s", str(err))
    assert m, str(err)
    assert float(m.group(1)) == pytest.approx(err.t, abs=dt)


def test_unstable_turbofan_raises_simulation_diverged(reversed_b):
    case, err = reversed_b
    _check_diverged(err, case.dt, case.t[-1])
    assert 5.0 < err.t  # it blows up after the first ramp, not at once
    assert np.max(np.abs(err.result.x)) <= 1e6
    np.testing.assert_array_equal(err.result.r, case.r[: err.step])


def test_partial_result_matches_the_start_of_a_bounded_run(reversed_b):
    """The partial result is the real trajectory: rerunning with the command
    cut short reproduces it sample for sample."""
    case, err = reversed_b
    plant = bomac.Plant(A=T["A"], B=-T["B"], M=T["M"], eps=T["eps"])
    res = bomac.simulate(plant, case.controller, case.r[: err.step], dt=case.dt)
    _assert_same_result(res, err.result)


def test_non_finite_state_raises_simulation_diverged():
    """A bound too large to trip: the run stops when the state overflows."""
    plant = bomac.Plant(A=[[50.0]], B=[[1.0]], M=-1.0, eps=1.0)
    ctrl = bomac.Fixed(A=[[-1.0]], B=[[1.0]], Am=[[-2.0]], Bm=[[2.0]])
    r = np.ones((20001, 1))
    with pytest.raises(bomac.SimulationDiverged, match="finite") as info:
        bomac.simulate(plant, ctrl, r, dt=1e-3, divergence_bound=1e308)
    _check_diverged(info.value, 1e-3, 20.0)


@pytest.mark.parametrize("controller", ["bomac", "fixed"])
def test_divergence_bound_stops_a_normal_run(controller):
    case = bomac.presets.turbofan("slc", controller=controller, t_end=10.0)
    res = case.simulate()  # a normal run: fine with the default bound
    assert np.all(np.isfinite(res.x))
    with pytest.raises(bomac.SimulationDiverged, match=r"bound") as info:
        case.simulate(divergence_bound=1e-3)
    _check_diverged(info.value, case.dt, 10.0)
    # Everything kept is the normal run's trajectory.
    np.testing.assert_array_equal(info.value.result.x, res.x[: info.value.step])


def test_a_bound_the_initial_state_already_breaks_says_so():
    # Λ̂(0) = I is part of an adaptive controller's state, so a bound below 1
    # stops the run at step 1; the message must explain that, not just the size.
    case = bomac.presets.turbofan("slc", t_end=1.0)
    with pytest.raises(bomac.SimulationDiverged, match="initial state was already outside") as info:
        case.simulate(divergence_bound=0.5)
    assert info.value.step == 1
    fixed = bomac.presets.turbofan("slc", controller="fixed", t_end=1.0)
    with pytest.raises(bomac.SimulationDiverged) as info:
        fixed.simulate(divergence_bound=1e-3)  # x0 = 0 is inside: a genuine excursion
    assert "initial state" not in str(info.value) and info.value.step > 1
