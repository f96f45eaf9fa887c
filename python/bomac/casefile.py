"""Case files: a whole run (plant, controller, command) in one TOML file.

``bomac run --config case.toml`` and :func:`load_case` read them; the result
is a :class:`Case`, which behaves like :class:`bomac.presets.TurbofanCase`
(``case.plant``, ``case.controller``, ``case.dt``, ``case.t``, ``case.r``,
``case.simulate()``, ...) for any plant and controller.

Schema
------
Five tables; ``[output]`` is optional, the others are required. Matrices are
nested lists, one inner list per row; integers are accepted wherever numbers
are. Where the Python API accepts a scalar for a matrix (M, Q, W, every Γ,
Lambda, Lambda_hat0) the file may give one too, meaning scalar·I.

``[case]``
    ``dt`` (s, > 0) and ``t_end`` (s, a whole number of steps ``dt``) are
    required. Optional: ``name`` (default: the file's stem; it becomes
    ``case.condition``), ``hold`` (``"linear"``, the default, or ``"zero"``:
    the command inside a step, as in :func:`bomac.simulate`) and ``x0``
    (initial state, default 0).
``[plant]``
    The *true* plant, :class:`bomac.Plant`: ``A``, ``B``, ``M``, ``eps``
    required; ``Omega`` (matched uncertainty Ω*, default 0) and ``Lambda``
    (input effectiveness, default I) optional, and so is ``C`` (the output
    matrix, one row per command; default I, which needs as many commands as
    states), and so are the plant's extension keywords (actuator limits ``u_min``,
    ``u_max``, ``u_rate``, where TOML's ``inf`` / ``-inf`` mean no limit; sensor noise
    ``noise_std``, ``noise_seed``).
``[controller]``
    ``kind`` selects the class; the other keys are that class's constructor
    arguments, with the names of the Python API (required unless a default is shown;
    the adaptive kinds also take the optional projection bound ``theta_max``, and
    ``"bomac"`` the optional bound on Λ̂, ``lambda_bounds = [lam_min, lam_max]``):

    ================  ========================================================
    ``"bomac"``       A, B, M, eps, Am, Bm, Q, W, Gamma_x, Gamma_r, Gamma_Omega,
                      Gamma_Lambda, gamma, kappa, Lambda_hat0 (default I)
    ``"ocm"``         A, B, M, eps, Am, Bm, Q, Gamma_x, Gamma_r, gamma,
                      sign_Lambda (default all +1)
    ``"mrac"``        A, B, Am, Bm, Q, Gamma_x, Gamma_r, Gamma_Omega,
                      gamma (default 0)
    ``"fixed"``       A, B, Am, Bm
    ``"statespace"``  D_c, Am, Bm; A_c, B_c, C_c (omit them, or write ``[]``,
                      for a static controller v = D_c [r; x], which TOML cannot
                      write as 0×k matrices); name (default "statespace")
    ================  ========================================================

    A, B, M, eps here are the controller's *design model*; they may differ
    from ``[plant]`` (that is the point of adaptive control).
``[command]``
    Either the turbofan mission of :func:`bomac.presets.mission`,
    ``mission = "turbofan"`` with optional ``idle`` (the idle command, one
    value per command; default the plant's own idle, its steady state with
    the first output at −0.30 and the second input at trim,
    :func:`bomac.presets.idle_command`) and ``breakpoints`` (the
    four times of the ramps, s; default 5, 10, 20, 25, scaled by t_end/30 when
    t_end < 30);
    or explicit knots ``t = [...]`` (s, strictly increasing, from 0 to
    ``t_end``) and ``r = [[...], ...]`` (one row per knot, one column per
    command; a flat list when there is one command), linearly interpolated
    onto the grid 0, dt, ..., t_end. For a step, use a ramp one ``dt`` long.
``[output]``
    Optional, for indices and plots in physical units: ``names`` (one string
    per tracked output y = C x, default y1, y2, ...), ``units`` (default
    normalised), ``design_values`` (output scale, > 0, default 1),
    ``trim_values`` (each output's physical value at the trim, default 0:
    physical value = trim + scale·y), ``reference_values`` (what
    percentages are of, > 0, default the scale), ``input_names`` (default
    u1, u2, ...), ``input_units``, ``input_design_values`` (default 1),
    ``input_trim_values`` (default 0) and ``input_reference_values``.

The allowed keys are read from the constructors' signatures, so a keyword
added to :class:`bomac.Plant` or a controller class is a case-file key too.
Any other key or table is an error. Every error is a
:class:`bomac.InvalidInputError` (a ``ValueError``) whose message starts with
the file, the line of the offending key (or of its table, for a missing key)
and the dotted key, then says what is wrong, e.g.::

    case.toml:27: controller.Gamma_x: must be positive definite; smallest eigenvalue is -1

Full example (the paper's case, its section IV, as in ``examples/turbofan_slc.toml``
of the repository)::

    [case]
    name = "turbofan-slc"
    dt = 0.001                  # s
    t_end = 30.0                # s
    hold = "linear"
    x0 = [0.0, 0.0]

    [plant]                     # the true plant
    A = [[-6.5499, 5.5686],
         [0.1298, -3.7204]]
    B = [[0.4829, 1.9816],
         [0.6643, -0.01428]]
    M = [[-20.0, 0.0], [0.0, -20.0]]
    eps = 0.1
    # Omega = [[0.0, 0.0], [0.0, 0.0]]
    # Lambda = [[1.0, 0.0], [0.0, 1.0]]

    [controller]
    kind = "bomac"
    A = [[-6.5499, 5.5686], [0.1298, -3.7204]]
    B = [[0.4829, 1.9816], [0.6643, -0.01428]]
    M = [[-20.0, 0.0], [0.0, -20.0]]
    eps = 0.1
    Am = [[-10.0, 0.0], [0.0, -10.0]]
    Bm = [[10.0, 0.0], [0.0, 10.0]]
    Q = [[10.0, 0.0], [0.0, 10.0]]
    W = [[1850.0, 0.0], [0.0, 1850.0]]
    Gamma_x = [[100.0, 0.0], [0.0, 100.0]]
    Gamma_r = 100.0             # scalar = 100·I
    Gamma_Omega = [[1000.0, 0.0], [0.0, 50.0]]
    Gamma_Lambda = [[45.0, 0.0], [0.0, 673.0]]
    gamma = 0.005
    kappa = 0.005

    [command]
    mission = "turbofan"
    # idle = [-0.30, -0.2409]   # default: the plant's own idle, computed
    breakpoints = [5.0, 10.0, 20.0, 25.0]
    # or instead: t = [0.0, 5.0, 10.0, 30.0]
    #             r = [[0.0, 0.0], [0.0, 0.0], [-0.3, -0.2409], [-0.3, -0.2409]]

    [output]
    names = ["N_f", "N_c"]
    design_values = [10065.0, 12832.0]      # rpm
    trim_values = [10065.0, 12832.0]        # trim = full thrust: design·(1 + y)
    units = ["rpm", "rpm"]
    input_names = ["W_f", "A_8"]
    input_units = ["kg/s", "m²"]
    input_design_values = [1.144, 0.298058]
    input_trim_values = [1.144, 0.298058]

``tomllib`` (Python ≥ 3.11) reads the file; on Python 3.10 the ``tomli``
package stands in for it.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

try:  # Python >= 3.11
    import tomllib
except ModuleNotFoundError:  # pragma: no cover - Python 3.10
    import tomli as tomllib  # type: ignore[no-redef]

from .case import Case
from .controllers import Bomac, Controller, Fixed, Mrac, Ocm, StateSpaceController
from .errors import InvalidInputError, invalid
from .plant import Plant
from .presets import idle_command, mission
from .validation import as_array, as_positive, as_vector

__all__ = ["Case", "load_case", "loads_case", "CONTROLLER_KINDS"]

#: ``[controller] kind`` → class.
CONTROLLER_KINDS: dict[str, type[Controller]] = {
    "bomac": Bomac,
    "ocm": Ocm,
    "mrac": Mrac,
    "fixed": Fixed,
    "statespace": StateSpaceController,
}

_TABLES = ("case", "plant", "controller", "command", "output")
_REQUIRED_TABLES = ("case", "plant", "controller", "command")
_CASE_KEYS = ("name", "dt", "t_end", "hold", "x0")
_MISSION_KEYS = ("mission", "idle", "breakpoints")
_KNOT_KEYS = ("t", "r")
_OUTPUT_KEYS = (
    "names",
    "units",
    "design_values",
    "trim_values",
    "reference_values",
    "input_names",
    "input_units",
    "input_design_values",
    "input_trim_values",
    "input_reference_values",
)
#: State-space blocks that may be omitted (or []) for a static controller.
_EMPTY_BLOCKS = ("A_c", "B_c", "C_c")
_MISSIONS = ("turbofan",)


# --------------------------------------------------------------------- public


def load_case(path: str | Path) -> Case:
    """Read a case file (TOML; schema in :mod:`bomac.casefile`).

    Parameters
    ----------
    path : str or path-like
        The file. Its stem is the case's name unless ``[case] name`` is given.

    Returns
    -------
    Case
        Plant, controller, time grid and command, ready for ``case.simulate()``.

    Raises
    ------
    InvalidInputError
        The file cannot be read, is not valid TOML, or a value is wrong; the
        message gives the file, the line and the dotted key.

    Examples
    --------
    From the repository's root:

    >>> import bomac.casefile
    >>> case = bomac.casefile.load_case("examples/turbofan_slc.toml")  # doctest: +SKIP
    >>> case.controller.kind, case.r.shape  # doctest: +SKIP
    ('bomac', (30001, 2))
    """
    source = str(path)
    try:
        with open(path, "rb") as fh:  # at most one byte past the cap: /dev/zero ends too
            data = fh.read(MAX_CASE_FILE_BYTES + 1)
    except OSError as exc:
        raise _located(
            InvalidInputError(f"{source}: cannot read case file: {exc.strerror or exc}"),
            source,
            None,
            None,
        ) from exc
    try:
        # utf-8-sig: a byte-order mark (as some Windows editors write) is not TOML syntax.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _located(
            InvalidInputError(f"{source}: case file is not UTF-8 text ({exc})"), source, None, None
        ) from None
    return loads_case(text, source=source)


def loads_case(text: str, source: str = "<string>") -> Case:
    """Read a case from TOML text (schema in :mod:`bomac.casefile`).

    Parameters
    ----------
    text : str
        The case file's contents.
    source : str, optional
        Name used in error messages (and, unless it is ``"<...>"``, its stem
        is the default case name).

    Returns
    -------
    Case

    Raises
    ------
    InvalidInputError
        Not valid TOML, unknown or missing key, or a bad value; the message
        starts with ``source:line: dotted.key:``, and the error's ``source``,
        ``line`` (int, or None when no line applies) and ``key`` (dotted, or
        None) attributes say the same.

    Examples
    --------
    >>> import bomac.casefile
    >>> text = '''
    ... [case]
    ... name = "first-order"
    ... dt = 0.01
    ... t_end = 2.0
    ...
    ... [plant]
    ... A = [[-1.0]]
    ... B = [[1.0]]
    ... M = -20.0
    ... eps = 0.1
    ...
    ... [controller]
    ... kind = "bomac"
    ... A = [[-1.0]]
    ... B = [[1.0]]
    ... M = -20.0
    ... eps = 0.1
    ... Am = [[-2.0]]
    ... Bm = [[2.0]]
    ... Q = 1.0
    ... W = 1.0
    ... Gamma_x = 1.0
    ... Gamma_r = 1.0
    ... Gamma_Omega = 1.0
    ... Gamma_Lambda = 1.0
    ... gamma = 0.0
    ... kappa = 0.0
    ...
    ... [command]
    ... t = [0.0, 1.0, 2.0]
    ... r = [0.0, 0.1, 0.1]
    ... '''
    >>> case = bomac.casefile.loads_case(text)
    >>> case.condition, case.r.shape, float(case.r[50, 0])
    ('first-order', (201, 1), 0.05)
    >>> try:
    ...     bomac.casefile.loads_case(text.replace("Gamma_x = 1.0", "Gamma_x = -1.0"))
    ... except bomac.InvalidInputError as exc:
    ...     print(exc)
    <string>:23: controller.Gamma_x: must be positive definite; smallest eigenvalue is -1
    """
    _check_size(text, source)
    try:
        doc = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise _syntax_error(source, exc) from None
    ctx = _Context(source, _key_lines(text))
    return _build_case(ctx, doc)


#: The largest case file read, bytes: a case is a few kB; a command of 30,001
#: samples written out is under 1 MB.
MAX_CASE_FILE_BYTES = 4 * 2**20
#: The most parts a dotted key may have. The schema's deepest key has 2;
#: tomllib's time grows with the square of a key's parts (20,000 take 12 s).
MAX_KEY_PARTS = 16


def _check_size(text: str, source: str) -> None:
    """Refuse, before parsing, a text over the size cap or a key of too many parts."""
    if len(text.encode("utf-8", "surrogatepass")) > MAX_CASE_FILE_BYTES:
        raise _located(
            InvalidInputError(
                f"{source}: case file is larger than {MAX_CASE_FILE_BYTES // 2**20} MiB"
            ),
            source,
            None,
            None,
        )
    for number, line in enumerate(text.splitlines(), start=1):
        head = line.lstrip()
        key = head[: head.find("]")] if head.startswith("[") else head.split("=", 1)[0]
        if key.count(".") >= MAX_KEY_PARTS:
            raise _located(
                InvalidInputError(
                    f"{source}:{number}: a key has {key.count('.') + 1} dotted parts, more "
                    f"than {MAX_KEY_PARTS}"
                ),
                source,
                number,
                None,
            )


# ------------------------------------------------------------------ building


class _Context:
    """The source name and key lines, for error messages."""

    def __init__(self, source: str, lines: dict[tuple[str, ...], int]) -> None:
        self.source = source
        self.lines = lines

    def line(self, path: tuple[str, ...]) -> int | None:
        """Line of the key, else of the nearest enclosing table that has one."""
        for k in range(len(path), 0, -1):
            if path[:k] in self.lines:
                return self.lines[path[:k]]
        return None

    def error(
        self, path: tuple[str, ...], message: str, line_of: tuple[str, ...] | None = None
    ) -> InvalidInputError:
        line = self.line(path if line_of is None else line_of)
        where = f"{self.source}:{line}" if line is not None else self.source
        return _located(
            InvalidInputError(f"{where}: {'.'.join(path)}: {message}"),
            self.source,
            line,
            ".".join(path),
        )

    def number(self, path: tuple[str, ...], value: Any) -> Any:
        """A numeric value: nested lists become float64 arrays; booleans are refused.

        (The Python API reads a bool array as 0/1; in a file it is a typo.)
        """
        if _has_bool(value):
            raise self.error(path, "must be numeric, got a boolean")
        return _array(value)

    def wrap(self, table: str, exc: Exception, known: set[str]) -> InvalidInputError:
        """A constructor's error located at ``table.<its .name>``."""
        msg = str(exc)
        name = getattr(exc, "name", None)
        if isinstance(name, str) and msg.startswith(f"{name}: "):
            detail = msg[len(name) + 2 :]
            if name in known:
                return self.error((table, name), detail)
            if name == table:
                return self.error((table,), detail)
        return self.error((table,), msg)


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
    steps = int(round(t_end / dt))
    if steps < 1 or abs(steps * dt - t_end) > 1e-9 * max(1.0, t_end):
        raise ctx.error(("case", "t_end"), f"must be a whole number of steps dt={dt}, got {t_end}")
    hold = sec.get("hold", "linear")
    if not isinstance(hold, str) or hold not in ("linear", "zero"):
        raise ctx.error(("case", "hold"), f"must be 'linear' or 'zero', got {hold!r}")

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
    tol = 1e-9 * max(1.0, t_end)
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


# ------------------------------------------------------------------- helpers


def _vector(
    ctx: _Context, path: tuple[str, str], value: Any, length: int | None = None
) -> np.ndarray:
    """A float vector at ``path`` (e.g. ``("case", "x0")``), errors located there."""
    table, key = path
    return _call(ctx, table, lambda: as_vector(key, ctx.number(path, value), length), {key})


def _call(ctx: _Context, table: str, fn: Callable[[], Any], known: set[str]) -> Any:
    """``fn()``, its ValueError located at ``table.<argument named in it>``."""
    try:
        return fn()
    except ValueError as exc:
        if getattr(exc, "key", None) is not None and getattr(exc, "source", None) == ctx.source:
            raise  # already located
        raise ctx.wrap(table, exc, known) from None


def _located(
    err: InvalidInputError, source: str, line: int | None, key: str | None
) -> InvalidInputError:
    """``err`` with ``source``, ``line`` and ``key`` attributes."""
    err.source, err.line, err.key = source, line, key  # type: ignore[attr-defined]
    err.name = key or ""  # the dotted key, "" when the error is the whole file
    return err


def _check_keys(
    ctx: _Context,
    path: tuple[str, ...],
    sec: dict[str, Any],
    allowed: Any,
    required: Any,
    what: str = "key",
    context: str = "",
) -> None:
    """Unknown keys first (each with its line), then missing ones (the table's line)."""
    allowed = list(allowed)
    where = f"[{'.'.join(path)}]" if path else "the file"
    for key in sec:
        if key not in allowed:
            raise ctx.error(
                path + (key,),
                f"unknown {what}; allowed {what}s in {where}{context}: {', '.join(allowed)}",
            )
    missing = [k for k in required if k not in sec]
    if missing:
        dotted = ", ".join(".".join(path + (k,)) for k in missing)
        plural = "s" if len(missing) > 1 else ""
        if path:
            raise ctx.error(path, f"missing required {what}{plural} {dotted}{context}")
        raise _located(
            InvalidInputError(
                f"{ctx.source}: missing required {what}{plural} "
                + ", ".join(f"[{k}]" for k in missing)
            ),
            ctx.source,
            None,
            ", ".join(missing),
        )


def _signature(cls: type) -> tuple[list[str], list[str]]:
    """Required and optional constructor arguments of ``cls``."""
    params = [
        p
        for p in inspect.signature(cls).parameters.values()
        if p.kind not in (p.VAR_KEYWORD, p.VAR_POSITIONAL)
    ]
    required = [p.name for p in params if p.default is inspect.Parameter.empty]
    optional = [p.name for p in params if p.default is not inspect.Parameter.empty]
    return required, optional


def _array(value: Any) -> Any:
    """Nested lists of numbers → float64 array; anything else unchanged.

    Values that are not plain numbers (bools, strings, ragged lists, tables)
    are passed on as they are, for the constructors to reject by name.
    """
    if not isinstance(value, list) or _has_bool(value):
        return value
    try:
        arr = np.array(value)
    except (ValueError, TypeError):
        return value
    if arr.dtype.kind in "if" or (arr.size == 0 and arr.dtype.kind == "f"):
        return arr.astype(np.float64)
    return value


def _has_bool(value: Any) -> bool:
    if isinstance(value, list):
        return any(_has_bool(v) for v in value)
    return isinstance(value, bool)


def _is_empty(value: Any) -> bool:
    return (isinstance(value, list) and not value) or (
        isinstance(value, np.ndarray) and value.size == 0
    )


def _tname(value: Any) -> str:
    return {
        str: "a string",
        bool: "a boolean",
        int: "an integer",
        float: "a float",
        list: "an array",
    }.get(type(value), type(value).__name__)


def _syntax_error(source: str, exc: Exception) -> InvalidInputError:
    msg = str(exc)
    m = re.search(r"\s*\(at line (\d+), column (\d+)\)\s*\Z", msg)
    if m:
        return _located(
            InvalidInputError(
                f"{source}:{m.group(1)}:{m.group(2)}: TOML syntax "
                f"error: {msg[: m.start()]} (line {m.group(1)}, "
                f"column {m.group(2)})"
            ),
            source,
            int(m.group(1)),
            None,
        )
    return _located(InvalidInputError(f"{source}: TOML syntax error: {msg}"), source, None, None)


# ------------------------------------------------------------ key positions

_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def _skip_blank(text: str, i: int) -> int:
    while i < len(text) and text[i] in " \t":
        i += 1
    return i


def _parse_key(text: str, i: int) -> tuple[list[str], int]:
    """A (dotted) key starting at ``i``: its parts and the index after it."""
    parts: list[str] = []
    while True:
        i = _skip_blank(text, i)
        c = text[i]
        if c == '"':
            j = i + 1
            while text[j] != '"':
                j += 2 if text[j] == "\\" else 1
            parts.append(tomllib.loads(f"k = {text[i : j + 1]}")["k"])
            i = j + 1
        elif c == "'":
            j = text.index("'", i + 1)
            parts.append(text[i + 1 : j])
            i = j + 1
        else:
            m = _BARE_KEY.match(text, i)
            if m is None:
                raise ValueError(f"no key at offset {i}")
            parts.append(m.group())
            i = m.end()
        i = _skip_blank(text, i)
        if i < len(text) and text[i] == ".":
            i += 1
            continue
        return parts, i


def _skip_string(text: str, i: int) -> int:
    """Index just after the string starting at ``i``."""
    for quote, escapes in (('"""', True), ("'''", False)):
        if text.startswith(quote, i):
            j = i + 3
            while not text.startswith(quote, j):
                j += 2 if (escapes and text[j] == "\\") else 1
            j += 3
            while j < len(text) and text[j] == quote[0]:  # up to two quotes before the end
                j += 1
            return j
    quote = text[i]
    j = i + 1
    while text[j] != quote:
        j += 2 if (quote == '"' and text[j] == "\\") else 1
    return j + 1


def _key_lines(text: str) -> dict[tuple[str, ...], int]:
    """Line (1-based) of every table header and key in valid TOML ``text``.

    Keys are paths, e.g. ``("controller", "Gamma_x")``; a table's line is
    that of its header, or of the first dotted key that creates it. Keys
    inside inline tables are recorded too; array elements are not.
    """
    lines: dict[tuple[str, ...], int] = {}
    try:
        _scan(text, lines)
    except (ValueError, IndexError):  # pragma: no cover - only on text tomllib rejects
        pass
    return lines


def _scan(text: str, lines: dict[tuple[str, ...], int]) -> None:
    table: tuple[str, ...] = ()
    stack: list[tuple[str, tuple[str, ...]]] = []  # open '[' / '{' with the key assigned
    last_key: tuple[str, ...] = ()
    expect_key = True
    line, i, n = 1, 0, len(text)
    while i < n:
        c = text[i]
        if c == "\n":
            line += 1
            i += 1
            if not stack:
                expect_key = True
            continue
        if c in " \t\r":
            i += 1
            continue
        if c == "#":
            j = text.find("\n", i)
            i = n if j < 0 else j
            continue
        if expect_key:
            expect_key = False
            if stack and stack[-1][0] == "{" and c == "}":
                stack.pop()
                i += 1
                continue
            if not stack and c == "[":
                double = text.startswith("[[", i)
                parts, i = _parse_key(text, i + (2 if double else 1))
                table = tuple(parts)
                lines.setdefault(table, line)
                i = text.index("]", i) + (2 if double else 1)
                continue
            base = stack[-1][1] if stack else table
            parts, i = _parse_key(text, i)
            last_key = base + tuple(parts)
            for k in range(len(base) + 1, len(last_key) + 1):
                lines.setdefault(last_key[:k], line)
            i = _skip_blank(text, i) + 1  # past '='
            continue
        if c in "\"'":
            j = _skip_string(text, i)
            line += text.count("\n", i, j)
            i = j
            continue
        if c == "[":
            stack.append(("[", last_key))
        elif c == "{":
            stack.append(("{", last_key))
            expect_key = True
        elif c in "]}":
            stack.pop()
        elif c == "," and stack and stack[-1][0] == "{":
            expect_key = True
        i += 1
