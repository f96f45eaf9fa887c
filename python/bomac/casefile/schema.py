"""What a case file may hold: its tables and keys, the controller kinds, and
the context that locates an error at its file, line and key."""

from __future__ import annotations

import inspect
from collections.abc import Callable
from typing import Any

import numpy as np

from ..controllers import Bomac, Controller, Fixed, Mrac, Ocm, StateSpaceController
from ..errors import InvalidInputError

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
