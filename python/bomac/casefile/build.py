"""Building a :class:`~bomac.Case` from a parsed case file: the plant, the
controller, the command and the output signals."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from .._checks import GRID_TOL, as_array, as_hold, as_positive, as_vector, whole_steps
from ..case import Case
from ..controllers import Controller, StateSpaceController
from ..errors import invalid
from ..plant import Plant
from ..turbofan.presets import idle_command, mission
from .schema import (
    _CASE_KEYS,
    _EMPTY_BLOCKS,
    _KNOT_KEYS,
    _MISSION_KEYS,
    _MISSIONS,
    _OUTPUT_KEYS,
    _REQUIRED_TABLES,
    _TABLES,
    CONTROLLER_KINDS,
    _call,
    _check_keys,
    _Context,
    _is_empty,
    _signature,
    _tname,
)


def _build_case(ctx: _Context, doc: dict[str, Any]) -> Case:
    _check_keys(ctx, (), doc, _TABLES, _REQUIRED_TABLES, what="table")
    for name in _TABLES:
        if name in doc and not isinstance(doc[name], dict):
            raise ctx.error((name,), f"must be a table ([{name}]), got {_tname(doc[name])}")

    # [case]
    sec = doc["case"]
    _check_keys(ctx, ("case",), sec, _CASE_KEYS, ("dt", "t_end"))
    default_name = ("case" if ctx.source.startswith("<") else Path(ctx.source).stem) or "case"
    name = sec.get("name", default_name)
    if not isinstance(name, str) or not name:
        raise ctx.error(("case", "name"), f"must be a non-empty string, got {name!r}")
    dt = _call(ctx, "case", lambda: as_positive("dt", sec["dt"]), {"dt"})
    t_end = _call(ctx, "case", lambda: as_positive("t_end", sec["t_end"]), {"t_end"})
    if whole_steps(t_end, dt) is None:
        why = f"must be a whole number of steps dt = {dt}, got {t_end}"
        raise ctx.error(("case", "t_end"), why)
    hold = _call(ctx, "case", lambda: as_hold(sec.get("hold", "linear")), {"hold"})

    plant = _build_plant(ctx, doc["plant"])
    controller = _build_controller(ctx, doc["controller"])
    try:
        n, m, q = controller.sizes
    except ValueError as exc:
        raise ctx.wrap("controller", exc, set(doc["controller"])) from None
    if (plant.n, plant.m) != (n, m):
        raise ctx.error(
            ("plant",),
            f"has n={plant.n} states and m={plant.m} inputs but the controller has n={n}, m={m}",
        )

    x0 = None
    if "x0" in sec:
        x0 = _vector(ctx, ("case", "x0"), sec["x0"], n)

    t, r = _build_command(ctx, doc["command"], dt, t_end, q, plant)

    out = doc.get("output", {})
    _check_keys(ctx, ("output",), out, _OUTPUT_KEYS, ())
    if plant.q != q:
        raise ctx.error(
            ("plant",),
            f"has q={plant.q} tracked outputs (rows of C) but the "
            f"command has q={q}: give plant.C with one row per "
            f"command",
        )
    plant = plant.replace(
        output_names=_names(ctx, out, "names", plant.q, "y"),
        output_units=_names(ctx, out, "units", plant.q, None),
        output_scale=_scales(ctx, out, "design_values", plant.q),
        output_trim=_trims(ctx, out, "trim_values", plant.q),
        output_reference=_references(ctx, out, "reference_values", "design_values", plant.q),
        input_names=_names(ctx, out, "input_names", m, "u"),
        input_units=_names(ctx, out, "input_units", m, None),
        input_scale=_scales(ctx, out, "input_design_values", m),
        input_trim=_trims(ctx, out, "input_trim_values", m),
        input_reference=_references(ctx, out, "input_reference_values", "input_design_values", m),
    )
    return Case(
        plant=plant,
        controller=controller,
        dt=dt,
        t=t,
        r=r,
        name=name,
        hold=hold,
        x0=x0,
        source=ctx.source,
    )


def _build_plant(ctx: _Context, sec: dict[str, Any]) -> Plant:
    required, optional = _signature(Plant)
    # A case file gives the actuator by its loose keys, M and eps required
    # (never as one bomac.Actuator).
    required += [k for k in ("M", "eps") if k not in required]
    optional = [k for k in optional if k not in ("M", "eps", "actuator")]
    _check_keys(ctx, ("plant",), sec, required + optional, required)
    kwargs = {k: ctx.number(("plant", k), v) for k, v in sec.items()}
    return _call(ctx, "plant", lambda: Plant(**kwargs), set(required + optional))


def _build_controller(ctx: _Context, sec: dict[str, Any]) -> Controller:
    if "kind" not in sec:
        raise ctx.error(
            ("controller",),
            "missing required key controller.kind (one of "
            f"{', '.join(map(repr, CONTROLLER_KINDS))})",
        )
    kind = sec["kind"]
    if not isinstance(kind, str) or kind not in CONTROLLER_KINDS:
        raise ctx.error(
            ("controller", "kind"),
            f"must be one of {', '.join(map(repr, CONTROLLER_KINDS))}, got {kind!r}",
        )
    cls = CONTROLLER_KINDS[kind]
    required, optional = _signature(cls)
    if cls is StateSpaceController:
        required = [k for k in required if k not in _EMPTY_BLOCKS]
        optional = list(_EMPTY_BLOCKS) + optional
    fields = required + optional
    _check_keys(
        ctx, ("controller",), sec, ["kind"] + fields, required, context=f' with kind = "{kind}"'
    )
    kwargs = {
        k: (v if k == "name" else ctx.number(("controller", k), v))
        for k, v in sec.items()
        if k != "kind"
    }
    if cls is StateSpaceController:
        if "name" in kwargs and not isinstance(kwargs["name"], str):
            raise ctx.error(("controller", "name"), f"must be a string, got {kwargs['name']!r}")
        _fill_empty_blocks(ctx, kwargs)
    return _call(ctx, "controller", lambda: cls(**kwargs), set(fields))


def _fill_empty_blocks(ctx: _Context, kwargs: dict[str, Any]) -> None:
    """Omitted or [] A_c, B_c, C_c: a controller without states (k = 0)."""
    empty = [k for k in _EMPTY_BLOCKS if _is_empty(kwargs.get(k, []))]
    if len(empty) == len(_EMPTY_BLOCKS):
        D = kwargs["D_c"]
        m, nq = D.shape if isinstance(D, np.ndarray) and D.ndim == 2 else (0, 0)
        kwargs.update(A_c=np.zeros((0, 0)), B_c=np.zeros((0, nq)), C_c=np.zeros((m, 0)))
    elif empty:
        dotted = ", ".join(f"controller.{k}" for k in empty)
        raise ctx.error(
            ("controller", empty[0]),
            f"A_c, B_c and C_c go together (omit all "
            f"three for a static controller "
            f"v = D_c [r; x]); missing or empty: "
            f"{dotted}",
        )


def _build_command(
    ctx: _Context, sec: dict[str, Any], dt: float, t_end: float, q: int, plant: Plant
) -> tuple[np.ndarray, np.ndarray]:
    if "mission" in sec:
        for key in _KNOT_KEYS:
            if key in sec:
                raise ctx.error(
                    ("command", key),
                    "not allowed with mission; give either "
                    "mission (with idle, breakpoints) or t and r",
                )
        _check_keys(ctx, ("command",), sec, _MISSION_KEYS, ("mission",))
        kind = sec["mission"]
        if not isinstance(kind, str) or kind not in _MISSIONS:
            raise ctx.error(
                ("command", "mission"),
                f"must be one of {', '.join(map(repr, _MISSIONS))}, got {kind!r}",
            )
        kwargs: dict[str, Any] = {}
        if "idle" in sec:
            kwargs["idle"] = tuple(_vector(ctx, ("command", "idle"), sec["idle"]))
        else:  # the plant's own idle: its steady state at 70 % of the first output
            try:
                kwargs["idle"] = idle_command(plant)
            except ValueError as exc:
                raise ctx.error(
                    ("command", "mission"), f"{exc}; give idle with {q} values"
                ) from None
        idle_len = len(kwargs["idle"])
        if idle_len != q:
            key = "idle" if "idle" in sec else "mission"
            raise ctx.error(
                ("command", key),
                f"the mission has {idle_len} commands but the "
                f"controller has q={q}" + ("" if "idle" in sec else f"; give idle with {q} values"),
            )
        if "breakpoints" in sec:
            kwargs["breakpoints"] = tuple(
                _vector(ctx, ("command", "breakpoints"), sec["breakpoints"], 4)
            )
        return _call(
            ctx, "command", lambda: mission(dt=dt, t_end=t_end, **kwargs), {"idle", "breakpoints"}
        )

    for key in ("idle", "breakpoints"):
        if key in sec:
            raise ctx.error(("command", key), 'only allowed with mission = "turbofan"')
    _check_keys(
        ctx,
        ("command",),
        sec,
        _KNOT_KEYS,
        _KNOT_KEYS,
        context=' (give either mission = "turbofan" or t and r)',
    )
    tk = _vector(ctx, ("command", "t"), sec["t"])
    if tk.size < 2:
        raise ctx.error(("command", "t"), f"needs at least 2 knots, got {tk.size}")
    if np.any(np.diff(tk) <= 0):
        raise ctx.error(("command", "t"), "must be strictly increasing")
    tol = GRID_TOL * max(1.0, t_end)
    if abs(tk[0]) > tol:
        raise ctx.error(("command", "t"), f"must start at 0, got {tk[0]:g}")
    if abs(tk[-1] - t_end) > tol:
        raise ctx.error(("command", "t"), f"must end at case.t_end = {t_end:g}, got {tk[-1]:g}")
    rk = _call(ctx, "command", lambda: _knot_values(ctx.number(("command", "r"), sec["r"])), {"r"})
    if rk.ndim == 1 and q == 1:
        rk = rk[:, None]
    if rk.shape != (tk.size, q):
        raise ctx.error(
            ("command", "r"),
            f"expected shape ({tk.size}, {q}) (one row per "
            f"knot of t, one column per command), got "
            f"{rk.shape}",
        )
    t = np.arange(int(round(t_end / dt)) + 1) * dt
    r = np.column_stack([np.interp(t, tk, rk[:, j]) for j in range(q)])
    return t, r


def _knot_values(value: Any) -> np.ndarray:
    arr = as_array("r", value)
    if arr.ndim not in (1, 2):
        raise invalid("r", f"must be a list of rows, got shape {arr.shape}")
    return arr


def _names(
    ctx: _Context, sec: dict[str, Any], key: str, size: int, prefix: str | None
) -> tuple[str, ...] | None:
    """Names (or units, with no prefix: then None means normalised)."""
    if key not in sec:
        return None if prefix is None else tuple(f"{prefix}{i + 1}" for i in range(size))
    names = sec[key]
    if not (isinstance(names, list) and all(isinstance(s, str) and s for s in names)):
        raise ctx.error(("output", key), f"must be a list of non-empty strings, got {names!r}")
    if len(names) != size:
        raise ctx.error(("output", key), f"expected {size} names, got {len(names)}")
    if prefix is not None and len(set(names)) != len(names):
        raise ctx.error(("output", key), f"names must be distinct, got {names!r}")
    return tuple(names)


def _scales(ctx: _Context, sec: dict[str, Any], key: str, size: int) -> np.ndarray:
    if key not in sec:
        return np.ones(size)
    vals = _vector(ctx, ("output", key), sec[key], size)
    if np.any(vals <= 0):
        raise ctx.error(("output", key), f"must all be > 0, got {vals.tolist()}")
    return vals


def _trims(ctx: _Context, sec: dict[str, Any], key: str, size: int) -> np.ndarray:
    if key not in sec:
        return np.zeros(size)
    return _vector(ctx, ("output", key), sec[key], size)


def _references(
    ctx: _Context, sec: dict[str, Any], key: str, scale_key: str, size: int
) -> np.ndarray:
    """``key``'s values, > 0; the scales of ``scale_key`` if it is not given."""
    if key not in sec:
        return _scales(ctx, sec, scale_key, size)
    return _scales(ctx, sec, key, size)


def _vector(
    ctx: _Context, path: tuple[str, str], value: Any, length: int | None = None
) -> np.ndarray:
    """A float vector at ``path`` (e.g. ``("case", "x0")``), errors located there."""
    table, key = path
    return _call(ctx, table, lambda: as_vector(key, ctx.number(path, value), length), {key})
