"""Property tests of the raw ``bomac._core`` functions, bypassing the Python
validation.

The raw ``bomac._core`` functions (PlantCore, LawCore.adaptive/state_space,
   simulate, ClosedLoopCore, RealTimeCore, sweep) called directly, bypassing
   the Python validation, with one fault at a time or none: inconsistent
   matrix sizes, zero-size dimensions (n, m, q, k = 0), NaN/inf entries,
   wrong dtypes/ndims/types, NaN/negative/zero dt and bounds, record_every =
   0 / negative / 2**64, bad hold/error/kind strings, workers = 0 / negative /
   2**64, mismatched (plant, law) pairs and sweeps mixing loop sizes, bad
   step()/reset() vectors, bad limits/noise/disturbance: only
   ``InvalidInputError`` (or pyo3's TypeError/OverflowError from argument
   conversion; ``SimulationDiverged`` from step) — never a
   ``pyo3_runtime.PanicException``, never a crash; every call with a fault
   is rejected (a draw that is in fact valid, such as ``None`` for an
   optional argument or an ``r`` of another valid length, is not a fault);
   fault-free raw calls succeed and return consistently shaped arrays; any memory layout gives
   identical results in Rust too, and the same as the Python wrappers.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import bomac
from bomac import _core
from property_strategies import (
    LAYOUTS,
    SETTINGS,
    _entry,
    build,
    configs,
    examples,
    fl,
    quiet,
    raw,
    spec_shapes,
)


# ================================================== 5. raw bomac._core fuzzing
def _plant_core(a, b, m, eps, omega=None, lambda_=None, c=None, **options):
    """The raw PlantCore of the loose arguments drawn: M, eps and the options
    through an ActuatorCore (each alone may be at fault)."""
    return _core.PlantCore(a, b, _core.ActuatorCore(m, eps, **options), omega, lambda_, c=c)


def _good_array(draw, shape, kind="rand"):
    arr = draw(hnp.arrays(np.float64, shape, elements=fl(-1.0, 1.0)))
    if len(shape) == 2 and shape[0] == shape[1]:
        if kind == "am":  # invertible, Hurwitz
            arr = arr * 0.1 - 2.0 * np.eye(shape[0])
        elif kind == "eye":
            arr = arr * 0.1 + np.eye(shape[0])
    if arr.ndim == 2 and draw(st.integers(0, 4)) == 0:
        arr = np.asfortranarray(arr)
    return arr


def _bad_array(draw, shape):
    """A wrong type / dtype / ndim (pyo3 TypeError), a wrong shape, or a NaN/inf."""
    how = draw(st.sampled_from(["type", "shape", "shape", "nan"]))
    if how == "type":
        return draw(
            st.sampled_from(
                [
                    None,
                    "abc",
                    [[1.0]],
                    1.0,
                    np.ones(shape, dtype=np.int64),
                    np.ones(shape, np.float32),
                    np.ones((1, *shape)),
                    np.ones(shape, dtype=complex),
                    np.ones(shape, dtype=object),
                    np.ones(shape, ">f8"),
                    np.ones(shape, dtype=bool),
                ]
                + ([np.ones(shape[:1])] if len(shape) == 2 else [np.ones((1, 1))])
            )
        )
    if how == "nan" and math.prod(shape):
        arr = np.ones(shape)
        arr[_entry(draw, shape)] = draw(st.sampled_from([np.nan, np.inf, -np.inf]))
        return arr
    new = draw(st.tuples(*[st.integers(0, 4) for _ in shape]).filter(lambda s: s != shape))
    return draw(hnp.arrays(np.float64, new, elements=fl(-1.0, 1.0)))


def _args(draw, arrays, scalars):
    """Keyword arguments with at most one fault; returns (kwargs, faulty name or None).

    ``arrays``: name -> (shape, kind); ``scalars``: name -> (good values, bad values)."""
    names = list(arrays) + list(scalars)
    fault = draw(st.one_of(st.none(), st.sampled_from(names)))
    kw = {}
    for name, (shape, kind) in arrays.items():
        kw[name] = _bad_array(draw, shape) if name == fault else _good_array(draw, shape, kind)
    for name, (good, bad) in scalars.items():
        kw[name] = draw(st.sampled_from(bad if name == fault else good))
    return kw, fault


def _benign_r(fault, kw, q):
    """Whether a 'faulty' r drawn as a wrong shape is in fact a valid command:
    float64, 2-D, q columns, at least 2 rows, finite, as long as any d."""
    r = kw.get("r")
    if (
        fault != "r"
        or not isinstance(r, np.ndarray)
        or r.dtype != np.float64
        or not r.dtype.isnative
        or r.ndim != 2
    ):
        return False
    rows_ok = "d" not in kw or (
        isinstance(kw["d"], np.ndarray) and kw["d"].ndim == 2 and kw["d"].shape[0] == r.shape[0]
    )
    return r.shape[1] == q and r.shape[0] >= 2 and bool(np.all(np.isfinite(r))) and rows_ok


def _raw_vector(size):
    """A step() argument: right or wrong length, list or array, or not a vector."""
    return st.one_of(
        st.lists(fl(-1, 1), min_size=size, max_size=size),
        hnp.arrays(np.float64, (size,), elements=fl(-1, 1)),
        st.lists(fl(-1, 1), max_size=4),
        st.sampled_from(
            [
                None,
                "ab",
                [np.nan] * max(size, 1),
                [np.inf] * max(size, 1),
                np.ones((size, 1)),
                np.ones(size)[::-1],
                1.0,
                {},
                [[1.0]],
            ]
        ),
    )


def _static_loop(d_c=0.0):
    """A raw 1-state plant (A = M = −1, B = 1, ε = 1) and a static state-space law
    for it (k = 0 states, D_c = d_c everywhere, Am = −1, Bm = 1)."""
    plant = _core.PlantCore(a=-np.eye(1), b=np.eye(1), actuator=_core.ActuatorCore(-np.eye(1), 1.0))
    law = _core.LawCore.state_space(
        a_c=np.zeros((0, 0)),
        b_c=np.zeros((0, 2)),
        c_c=np.zeros((1, 0)),
        d_c=np.full((1, 2), d_c),
        am=-np.eye(1),
        bm=np.eye(1),
    )
    return plant, law


def _reset_x0(n):
    """A reset() argument: none, a zero state, or one of the wrong length or NaN."""
    return st.one_of(
        st.none(),
        st.just(np.zeros(n)),
        st.sampled_from([np.zeros(n + 1), np.full(n + 1, np.nan)]),
    )


@settings(max_examples=examples(200), **SETTINGS)
@given(data=st.data())
def test_raw_core_never_panics(data):
    d = data.draw
    n, m, q, k = (
        d(st.integers(0, 3)),
        d(st.integers(0, 3)),
        d(st.integers(0, 3)),
        d(st.integers(0, 2)),
    )
    pos_good, pos_bad = [0.5, 1.0, 1e-3, 1e300], [0.0, -1.0, np.nan, np.inf, -np.inf]

    # Plant (possibly of other sizes than the law: a mismatched pair).
    pn, pm = (n, m) if d(st.integers(0, 4)) else (d(st.integers(0, 3)), d(st.integers(0, 3)))
    pkw, pfault = _args(
        d,
        {"a": ((pn, pn), "am"), "b": ((pn, pm), "rand"), "m": ((pm, pm), "am")},
        {"eps": (pos_good, pos_bad)},
    )
    extra_fault = False
    for name, shape, kind in (("omega", (pn, pm), "rand"), ("lambda_", (pm, pm), "eye")):
        if d(st.booleans()):  # optional: absent or given
            if pfault is None and not extra_fault and d(st.integers(0, 5)) == 0:
                pkw[name] = _bad_array(d, shape)
                extra_fault = pkw[name] is not None  # None is "absent": valid
            else:
                pkw[name] = _good_array(d, shape, kind)
    if d(st.booleans()):
        lim_fault = pfault is None and not extra_fault and d(st.integers(0, 3)) == 0
        lo = d(hnp.arrays(np.float64, (pm,), elements=fl(-2.0, -0.01)))
        lim = dict(u_min=lo, u_max=-lo, u_rate=np.full(pm, d(st.sampled_from([0.5, np.inf]))))
        if lim_fault:
            which = d(st.sampled_from(sorted(lim)))
            lim[which] = d(
                st.sampled_from(
                    [
                        np.full(pm + 1, 1.0),
                        np.full(max(pm, 1), np.nan),
                        np.ones((pm, 1)),
                        np.zeros(max(pm, 1)) if which == "u_rate" else np.full(max(pm, 1), np.nan),
                    ]
                )
            )
            extra_fault = True
        pkw.update(lim)
    if d(st.booleans()):
        std_fault = pfault is None and not extra_fault and d(st.integers(0, 3)) == 0
        pkw["noise_std"] = (
            d(
                st.sampled_from(
                    [
                        np.full(pn + 1, 0.1),
                        np.full(max(pn, 1), -0.1),
                        np.full(max(pn, 1), np.inf),
                        np.full(max(pn, 1), np.nan),
                    ]
                )
            )
            if std_fault
            else d(hnp.arrays(np.float64, (pn,), elements=fl(0.0, 0.1)))
        )
        pkw["noise_seed"] = d(
            st.sampled_from([0, 1, 2**64 - 1] + ([-1, 2**64] if std_fault else []))
        )
        extra_fault = extra_fault or std_fault
    ok_p, plant = raw(_plant_core, **pkw)
    if pfault is None and not extra_fault:
        assert ok_p, f"valid PlantCore rejected: {plant}"
    else:
        assert not ok_p, f"PlantCore accepted a fault ({pfault or 'omega/lambda/limits/noise'})"

    # Law.
    adaptive = d(st.booleans())
    if adaptive:
        arrays = {
            "am": ((n, n), "am"),
            "bm": ((n, q), "rand"),
            "a_c": ((n, n), "am"),
            "b_c": ((n, m), "rand"),
            "k_x": ((m, n), "rand"),
            "k_r": ((m, q), "rand"),
            "p": ((n, n), "eye"),
            "u": ((n, n), "eye"),
            "gamma_x": ((n, n), "eye"),
            "gamma_r": ((q, q), "eye"),
            "gamma_omega": ((n, n), "eye"),
            "gamma_lambda": ((m, m), "eye"),
            "lambda_hat0": ((m, m), "eye"),
        }
        scalars = {
            "kind": (["bomac", "ocm", "mrac"], ["nope", "BOMAC", ""]),
            "eps_c": (pos_good, pos_bad),
            "gamma": ([0.0, 0.01], [-1.0, np.nan]),
            "kappa": ([0.0, 0.01], [-1e-9, np.inf]),
        }
        lkw, lfault = _args(d, arrays, scalars)
        ok_l, law = raw(_core.LawCore.adaptive, **lkw)
    else:
        arrays = {
            "a_c": ((k, k), "am"),
            "b_c": ((k, q + n), "rand"),
            "c_c": ((m, k), "rand"),
            "d_c": ((m, q + n), "rand"),
            "am": ((n, n), "am"),
            "bm": ((n, q), "rand"),
        }
        lkw, lfault = _args(d, arrays, {})
        ok_l, law = raw(_core.LawCore.state_space, **lkw)
    if lfault is None:
        assert ok_l, f"valid LawCore rejected: {law}"
        assert law.sizes == (n, m, q)
    elif adaptive and lfault == "bm" and ok_l:
        # The raw adaptive LawCore checks Bm against Am only: a Bm with another
        # column count than K_r is refused where the law is used (every use
        # below must reject it, as for a mismatched pair).
        event("raw: Bm/K_r mismatch deferred to use")
    else:
        assert not ok_l, f"LawCore accepted the fault in {lfault}: {lkw[lfault]!r}"
    if not (ok_p and ok_l):
        return
    valid_pair = (pn, pm) == (n, m) and pfault is None and lfault is None
    event(f"raw: built, {'valid' if valid_pair else 'mismatched'} pair")

    every_good, every_bad = [1, 2, 7, 2**64 - 1], [0, -1, 2**64]
    skw, sfault = _args(
        d,
        {"r": ((d(st.integers(2, 6)), q), "rand"), "x0": ((n,), "rand")},
        {
            "dt": ([1e-3, 1e-2, 0.5, 1e300], pos_bad),
            "hold": (["linear", "zero"], ["cubic", "", "ZERO"]),
            "record_every": (every_good, every_bad),
            "divergence_bound": ([1e6, 1.0, 1e-3, 1e300], pos_bad),
        },
    )
    if d(st.booleans()):
        rows = skw["r"].shape[0] if isinstance(skw["r"], np.ndarray) and skw["r"].ndim else 2
        if sfault is None and d(st.integers(0, 3)) == 0:
            skw["d"] = _bad_array(d, (rows, m))
            sfault = "d" if skw["d"] is not None else None  # None is "absent": valid
        else:
            skw["d"] = _good_array(d, (rows, m))
    ok, out = raw(_core.simulate, plant=plant, law=law, **skw)
    event(f"raw simulate: {'ok' if ok else type(out).__name__}")
    if valid_pair and sfault is None and q > 0:
        assert ok, f"valid raw simulate rejected: {out}"
    if not valid_pair or q == 0 or (sfault is not None and not _benign_r(sfault, skw, q)):
        assert not ok, f"raw simulate accepted a fault ({sfault or 'sizes'})"
    if ok:
        arrays_out, div = out
        count = arrays_out["t"].shape[0]
        for name, shape in spec_shapes(n, m, q).items():
            if name != "r":
                assert arrays_out[name].shape == (count, *shape), name
        steps = skw["r"].shape[0] - 1
        every = skw["record_every"]
        if div is None:
            assert count == steps // every + 1
            assert all(np.all(np.isfinite(arrays_out[a])) for a in ("x", "u", "x_m", "x_hat"))
        else:
            step, t, message = div
            assert isinstance(message, str) and 1 <= step <= steps
            assert count == (step - 1) // every + 1

    ckw, cfault = _args(
        d,
        {"x0": ((n,), "rand")},
        {"dt": ([1e-3, 0.5], pos_bad), "divergence_bound": ([1e6, 1.0], pos_bad)},
    )
    ok, loop = raw(_core.ClosedLoopCore, plant=plant, law=law, **ckw)
    if valid_pair and cfault is None:
        assert ok, f"valid ClosedLoopCore rejected: {loop}"
    else:
        assert not ok, f"ClosedLoopCore accepted a fault ({cfault or 'sizes'})"
    if ok:
        for _ in range(d(st.integers(1, 3))):
            ok_s, x = raw(loop.step, d(_raw_vector(q)), diverged_ok=True)
            if ok_s:
                assert x.shape == (n,)
        raw(loop.reset, d(_reset_x0(n)))
        loop.state, loop.adaptive, loop.x, loop.u, loop.x_m, loop.t  # getters never fail

    ok, rt = raw(_core.RealTimeCore, law=law, **ckw)
    if lfault is None and cfault is None:
        assert ok, f"valid RealTimeCore rejected: {rt}"
    else:
        assert not ok, f"RealTimeCore accepted the fault in {cfault}"
    if ok:
        for _ in range(d(st.integers(1, 3))):
            ok_s, v = raw(rt.step, d(_raw_vector(n)), d(_raw_vector(q)), diverged_ok=True)
            if ok_s:
                assert v.shape == (m,)
        raw(rt.reset, d(_reset_x0(n)))
        rt.adaptive, rt.x_m, rt.t

    other = d(st.sampled_from(["same", "same", "empty", "mixed"]))
    cases = {"same": [(plant, law)] * d(st.integers(1, 3)), "empty": []}.get(other)
    if cases is None:
        p2, l2 = _static_loop()
        cases = [(plant, law), (p2, l2), (p2, law)]
    wkw, wfault = _args(
        d,
        {"r": ((d(st.integers(2, 6)), q), "rand"), "x0": ((n,), "rand"), "scale": ((n,), "rand")},
        {
            "dt": ([1e-3, 0.5], pos_bad),
            "hold": (["linear", "zero"], ["x"]),
            "error": (["reference"] + (["command"] if q == n else []), ["bad"]),
            "workers": ([1, 2], [0, -1, 2**64]),
            "divergence_bound": ([1e6, 1.0], pos_bad),
        },
    )
    ok, res = raw(_core.sweep, cases=cases, **wkw)
    event(f"raw sweep: {'ok' if ok else type(res).__name__}")
    if valid_pair and wfault is None and other == "same" and q > 0:
        assert ok, f"valid raw sweep rejected: {res}"
    if other == "same" and (
        not valid_pair or q == 0 or (wfault is not None and not _benign_r(wfault, wkw, q))
    ):
        assert not ok, f"raw sweep accepted a fault ({wfault or 'sizes'})"
    if other == "mixed" and (n, m, q) != (1, 1, 1):
        assert not ok, "a sweep mixing loop sizes was accepted"
    if ok:
        c = len(cases)
        assert res["diverged"].shape == (c,) and res["diverged_t"].shape == (c,)
        for name in _core.INDEX_NAMES:
            assert res[name].shape == (c, n if c else 0)


@settings(max_examples=examples(40), **SETTINGS)
@given(cfg=configs(max_n=4, max_samples=15, kinds=("bomac", "statespace")), data=st.data())
def test_raw_core_memory_layouts_identical(cfg, data):
    plant, ctrl = build(cfg)
    layouts = tuple(k for k in LAYOUTS if k != "big_endian")  # pyo3: TypeError, by design
    lay = lambda a: LAYOUTS[data.draw(st.sampled_from(layouts))](np.asarray(a, dtype=float))
    if cfg["kind"] == "bomac":
        dz = ctrl.design

        def law(f):
            return _core.LawCore.adaptive(
                kind="bomac",
                am=f(dz.Am),
                bm=f(dz.Bm),
                a_c=f(dz.A_P),
                b_c=f(dz.B_P),
                eps_c=dz.eps,
                k_x=f(dz.K_x),
                k_r=f(dz.K_r),
                p=f(dz.P),
                u=f(dz.U),
                gamma_x=f(ctrl.Gamma_x_),
                gamma_r=f(ctrl.Gamma_r_),
                gamma_omega=f(ctrl.Gamma_Omega_),
                gamma_lambda=f(ctrl.Gamma_Lambda_),
                gamma=ctrl.gamma_,
                kappa=ctrl.kappa_,
                lambda_hat0=f(ctrl.Lambda_hat0_),
            )
    else:

        def law(f):
            return _core.LawCore.state_space(
                a_c=f(ctrl.A_c_),
                b_c=f(ctrl.B_c_),
                c_c=f(ctrl.C_c_),
                d_c=f(ctrl.D_c_),
                am=f(ctrl.Am_),
                bm=f(ctrl.Bm_),
            )

    def plant_core(f):
        return _core.PlantCore(
            a=f(plant.A),
            b=f(plant.B),
            actuator=_core.ActuatorCore(f(plant.M), plant.eps),
            omega=f(plant.Omega),
            lambda_=f(plant.Lambda),
        )

    q = cfg["q"]
    r = np.asarray(cfg["sim"]["r"], dtype=float).reshape(-1, q)
    x0 = np.zeros(cfg["n"]) if cfg["sim"]["x0"] is None else cfg["sim"]["x0"]
    ident = lambda a: np.ascontiguousarray(a, dtype=float)
    run = lambda f, g: _core.simulate(
        plant=plant_core(f),
        law=law(f),
        r=g(r),
        x0=g(x0),
        dt=cfg["sim"]["dt"],
        hold=cfg["sim"]["hold"],
    )
    a, div_a = quiet(run, ident, ident)
    # The Python wrapper passes exactly these arrays.
    b0, div_b0 = quiet(
        _core.simulate,
        plant=plant._core(),
        law=ctrl._core(),
        r=r,
        x0=x0,
        dt=cfg["sim"]["dt"],
        hold=cfg["sim"]["hold"],
    )
    b, div_b = quiet(run, lay, lay)
    assert div_a == div_b == div_b0
    for name in a:
        np.testing.assert_array_equal(a[name], b[name], err_msg=name)
        np.testing.assert_array_equal(a[name], b0[name], err_msg=name)


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_raw_sweep_rejects_non_finite_scale(bad):
    p, law = _static_loop(d_c=1.0)
    ok, _ = raw(
        _core.sweep,
        cases=[(p, law)],
        r=np.ones((4, 1)),
        x0=np.zeros(1),
        scale=np.array([bad]),
        dt=1e-3,
        hold="linear",
        error="reference",
        workers=1,
        divergence_bound=1e6,
    )
    assert not ok, "a non-finite scale was accepted"


def test_raw_sweep_rejects_r_with_wrong_column_count():
    plant, law = _static_loop()
    with pytest.raises(bomac.InvalidInputError):
        _core.sweep(
            cases=[(plant, law)],
            r=np.ones((3, 2)),
            x0=np.zeros(1),
            dt=0.1,
            hold="linear",
            scale=np.ones(1),
            error="reference",
            workers=1,
        )
