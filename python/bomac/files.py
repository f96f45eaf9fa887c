"""Files written whole or not at all: each goes to a temporary name in its
directory and is renamed into place, so a crash, Ctrl-C or a concurrent run
never leaves a truncated file behind."""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

from .errors import invalid

__all__ = ["output_dir", "write_atomic", "write_text", "save_figure", "exclusive", "write_manifest"]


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


@contextlib.contextmanager
def exclusive(out: Path, what: str = "out") -> Iterator[None]:
    """Holds ``out/.bomac.lock`` for the duration: a second run into the same
    directory fails at once instead of mixing its files with this one's."""
    path = Path(out) / ".bomac.lock"
    fh = open(path, "a+")
    try:
        try:
            import fcntl
        except ImportError:  # pragma: no cover - no advisory locks on this platform
            yield
            return
        try:
            fcntl.flock(fh.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            raise invalid(
                what,
                f"another bomac run is writing to {out}; wait for it or choose another directory",
            ) from None
        try:
            yield
        finally:
            fcntl.flock(fh.fileno(), fcntl.LOCK_UN)
    finally:
        fh.close()


def write_manifest(out: Path, files: list[Path], **info: Any) -> Path:
    """``manifest.json``: what a run wrote (relative paths and sizes), written
    last, so a directory without it holds an interrupted or failed run."""
    import json

    entries = [
        dict(path=str(Path(f).relative_to(out)), bytes=Path(f).stat().st_size) for f in files
    ]
    return write_text(out / "manifest.json", json.dumps(dict(info, files=entries), indent=2) + "\n")
