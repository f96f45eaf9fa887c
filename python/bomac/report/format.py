"""Markdown and number formatting shared by the report's sections."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from ..turbofan import presets


def g(v: float, digits: int = 6) -> str:
    """A number in ``digits`` significant digits, with a true minus sign."""
    return f"{v:.{digits}g}".replace("-", "−")


def fmt_matrix(a: Any) -> str:
    """A matrix on one line: ``c·I``, ``diag(...)`` or nested brackets."""
    a = np.asarray(a, dtype=float)
    if a.ndim == 0:
        return g(float(a))
    if a.ndim == 2 and a.shape[0] == a.shape[1] and np.allclose(a, np.diag(np.diag(a))):
        d = np.diag(a)
        if np.all(d == d[0]):
            return f"{g(d[0])}·I"
        return "diag(" + ", ".join(g(v) for v in d) + ")"
    rows = ["[" + ", ".join(g(v) for v in row) + "]" for row in np.atleast_2d(a)]
    return "[" + ", ".join(rows) + "]"


def num(v: float | None, fmt: str) -> str:
    """``format(v, fmt)``, or "NaN" for a missing or NaN value."""
    if v is None or (isinstance(v, float) and math.isnan(v)):
        return "NaN"
    return format(v, fmt)


def md_table(header: Sequence[str], body: Iterable[Sequence[Any]]) -> list[str]:
    """The lines of a Markdown table."""
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in body]
    return lines


def bound_text(bound: float, inclusive: bool) -> str:
    return f"{'≤' if inclusive else '<'} {bound:g} %"


def condition_line(cond: str) -> tuple[str, str, str, str]:
    """Name, Mach, altitude (km) and similarity scale of a flight condition."""
    mach, alt = presets.CONDITIONS[cond]
    from ..turbofan.atmosphere import similarity_scale

    return (f"`{cond}`", f"{mach:g}", f"{alt / 1000:g}", f"{similarity_scale(mach, alt):.4f}")
