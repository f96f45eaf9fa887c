"""Files written whole or not at all: each goes to a temporary name in its
directory and is renamed into place, so a crash, Ctrl-C or a concurrent run
never leaves a truncated file behind."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path
from typing import Any, Callable

from .errors import invalid

__all__ = ["output_dir", "write_atomic", "write_text", "save_figure"]


def output_dir(path: Any, name: str = "out") -> Path:
    """An output directory that exists and is writable (created if needed),
    checked before any work is done.

    Raises
    ------
    InvalidInputError
        ``path`` is empty, is a file, or cannot be created or written.
    """
    if path is None or str(path) == "":
        raise invalid(name, "must name a directory, got an empty path")
    out = Path(path)
    if out.exists() and not out.is_dir():
        raise invalid(name, f"{out} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise invalid(name, f"cannot create {out}: {exc.strerror or exc}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise invalid(name, f"{out} is not writable")
    return out


def write_atomic(path: Path, write: Callable[[Any], None], binary: bool = False) -> Path:
    """Calls ``write(fh)`` on a temporary file beside ``path``, then renames it."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        fh: Any = os.fdopen(fd, "wb") if binary else os.fdopen(fd, "w", encoding="utf-8")
        with fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def write_text(path: Path, text: str) -> Path:
    """Writes ``text`` (UTF-8) to ``path`` whole or not at all."""
    return write_atomic(path, lambda fh: fh.write(text))


def save_figure(fig: Any, path: Path, dpi: int = 120) -> Path:
    """Saves a matplotlib figure to ``path`` (format from its suffix) whole or not at all."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    return write_atomic(path, lambda fh: fig.savefig(fh, dpi=dpi, format=fmt), binary=True)
