"""A disk cache of baseline designs, so a second ``bomac reproduce`` does not
redo the μ-synthesis (10–20 s of D–K iteration).

An entry is the controller's four matrices (``.npz``, read without pickle)
and its JSON-able ``info``, under a key hashed from everything the design
depends on: the plant, the design function's name, and the versions of bomac
and of the design libraries. The directory is ``$BOMAC_CACHE_DIR`` if set
(an empty value turns the cache off), else ``$XDG_CACHE_HOME/bomac`` or
``~/.cache/bomac``. A missing, unreadable or corrupt entry is a miss: the
design is then computed and the entry rewritten.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import zipfile
from collections.abc import Callable, Sequence
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np

from ..baselines.statespace import LtiController
from ..files import write_atomic

__all__ = ["cache_dir", "cached_design"]


def cache_dir() -> Path | None:
    """Where designs are cached, or None when caching is off."""
    env = os.environ.get("BOMAC_CACHE_DIR")
    if env is not None:
        return Path(env) if env.strip() else None
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "bomac"


def _version(dist: str) -> str:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return "absent"


def _key(name: str, arrays: Sequence[np.ndarray], libraries: Sequence[str]) -> str:
    h = hashlib.sha256(name.encode())
    for a in arrays:
        a = np.ascontiguousarray(a, dtype=np.float64)
        h.update(repr(a.shape).encode())
        h.update(a.tobytes())
    for dist in ("bomac", *libraries):
        h.update(f"{dist}={_version(dist)}".encode())
    return h.hexdigest()[:32]


def _jsonable(info: dict[str, Any]) -> dict[str, Any]:
    """The entries of ``info`` that JSON can hold (arrays as lists)."""
    out = {}
    for k, v in info.items():
        v = v.tolist() if isinstance(v, np.ndarray) else v
        try:
            json.dumps(v, allow_nan=True)
        except (TypeError, ValueError):
            continue
        out[str(k)] = v
    return out


def _load(path: Path) -> LtiController | None:
    try:
        with np.load(path.with_suffix(".npz"), allow_pickle=False) as z:
            mats = {k: np.array(z[k]) for k in ("A_c", "B_c", "C_c", "D_c")}
        meta = json.loads(path.with_suffix(".json").read_text(encoding="utf-8"))
        return LtiController(**mats, name=str(meta["name"]), info=dict(meta["info"]))
    except (OSError, ValueError, KeyError, TypeError, EOFError, zipfile.BadZipFile):
        return None  # a damaged entry is a miss: designed again and rewritten


def _store(path: Path, c: LtiController) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        buf = io.BytesIO()
        np.savez(buf, A_c=c.A_c, B_c=c.B_c, C_c=c.C_c, D_c=c.D_c)
        write_atomic(path.with_suffix(".npz"), lambda fh: fh.write(buf.getvalue()), binary=True)
        meta = dict(name=c.name, info={**_jsonable(c.info), "cached": True})
        write_atomic(path.with_suffix(".json"), lambda fh: json.dump(meta, fh))
    except OSError:
        pass  # a read-only home is no reason to fail the design


def cached_design(
    name: str,
    design: Callable[[], LtiController],
    arrays: Sequence[np.ndarray],
    libraries: Sequence[str] = (),
) -> LtiController:
    """``design()``, or its cached result for the same inputs and library versions.

    Examples
    --------
    >>> import os, tempfile, numpy as np
    >>> from bomac.baselines import LtiController
    >>> from bomac.baselines.design_cache import cached_design
    >>> os.environ["BOMAC_CACHE_DIR"] = tempfile.mkdtemp()
    >>> calls = []
    >>> def design():
    ...     calls.append(1)
    ...     return LtiController(A_c=[[-1.0]], B_c=[[1.0, 0.0]], C_c=[[2.0]],
    ...                          D_c=[[0.0, -1.0]], name="demo")
    >>> a = cached_design("demo", design, [np.eye(2)])
    >>> b = cached_design("demo", design, [np.eye(2)])
    >>> len(calls), b.C_c.tolist(), b.info["cached"]
    (1, [[2.0]], True)
    >>> del os.environ["BOMAC_CACHE_DIR"]
    """
    root = cache_dir()
    if root is None:
        return design()
    path = root / f"{name}-{_key(name, arrays, libraries)}"
    hit = _load(path)
    if hit is not None:
        return hit
    c = design()
    _store(path, c)
    return c
