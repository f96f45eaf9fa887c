"""The trajectories of one run, and how to keep them: pandas, python-control,
and ``.npz`` files that round-trip every array and name exactly."""

from __future__ import annotations

import json
import os
import tempfile
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from . import _native
from ._checks import HOLDS
from .equality import values_equal
from .errors import InvalidInputError, invalid
from .signals import NORMALISED, Signals

__all__ = ["SimulationResult", "load_result"]

#: Array fields, in the order they are saved: those the core records (its
#: ``RECORDED_FIELDS``), then the command ``r``, added here.
ARRAY_FIELDS: tuple[str, ...] = (*_native.RECORDED_FIELDS, "r")

#: Format tag of saved results (bumped when the layout changes).
FORMAT = "bomac-result-1"


@dataclass
class SimulationResult:
    """Trajectories of one run, time first.

    Attributes
    ----------
    t : (N+1,) ndarray
        Sample times, s.
    x, x_m, x_hat, e, e_P : (N+1, n) ndarray
        Plant, reference model, predictor, e = x_m − x, e_P = x̂ − x.
    u, v : (N+1, m) ndarray
        Actuator output and actuator command.
    r : (N+1, q) ndarray
        Command at the recorded times.
    y, y_m : (N+1, q) ndarray
        Tracked outputs h(x) (= C x for a linear plant) and the reference
        model's, h(x_m); the indices compare y with r.
    z : (N+1, k) ndarray
        Monitored outputs (e.g. an engine's T₄ and surge margins; k = 0 for
        a linear plant), named by ``monitored``.
    dK_x : (N+1, m, n), dK_r : (N+1, m, q), Omega_P : (N+1, n, m), Lambda_hat : (N+1, m, m)
        Adaptive parameters (zeros, zeros, zeros and I for non-adaptive controllers).
    u_at_limit, u_rate_limited : (N+1, m) bool ndarray
        Per channel, whether the actuator is at a position limit / rate limited.
    v_applied : (N+1, m) ndarray
        The actuator command after limit protection (``v`` itself when the
        plant has none; docs/theory.md, "Limit protection").
    limiter : (N+1, m) int ndarray
        Per channel, the limiter that owns the command: an index into
        ``limiters``, or −1 for the controller.
    limiters : tuple of str
        Names of the plant's limiters (empty without protection).
    dt : float
        Integration step, s.
    hold : str
        "linear" or "zero".
    controller : str
        The controller's kind (or a :class:`StateSpaceController`'s name).
    outputs, inputs : Signals
        Names, units, trims and scales of y and u (the plant's): y's
        physical value is ``outputs.to_physical(y)`` = trim + scale·y.
    monitored : tuple of str
        ``"name (unit)"`` of each column of z.
    meta : dict
        Free-form extra information (empty unless a caller fills it).

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", t_end=1.0)
    >>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt, record_every=10)
    >>> len(res), res.x.shape, res.y.shape, res.Lambda_hat.shape, res.controller
    (101, (101, 2), (101, 2), (101, 2, 2), 'bomac')
    >>> float(res.t[1]), float(res.t[-1]), res.outputs.names
    (0.01, 1.0, ('N_f', 'N_c'))
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    v: np.ndarray
    x_m: np.ndarray
    x_hat: np.ndarray
    e: np.ndarray
    e_P: np.ndarray
    dK_x: np.ndarray
    dK_r: np.ndarray
    Omega_P: np.ndarray
    Lambda_hat: np.ndarray
    u_at_limit: np.ndarray
    u_rate_limited: np.ndarray
    r: np.ndarray
    dt: float
    hold: str
    y: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    y_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    z: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    v_applied: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    limiter: np.ndarray = field(default_factory=lambda: np.zeros((0, 0), dtype=np.int32))
    limiters: tuple[str, ...] = ()
    controller: str = "controller"
    outputs: Signals | None = None
    inputs: Signals | None = None
    monitored: tuple[str, ...] = ()
    meta: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # A result from before limit protection: the command was applied as
        # given, and the controller owned every input.
        if self.v_applied.size == 0 and self.v.size:
            self.v_applied = self.v
        if self.limiter.size == 0 and self.u.size:
            self.limiter = np.full(self.u.shape, -1, dtype=np.int32)
        if self.outputs is None:
            self.outputs = Signals.make("output", self.y.shape[1] if self.y.ndim == 2 else 0)
        if self.inputs is None:
            self.inputs = Signals.make("input", self.u.shape[1])

    def __len__(self) -> int:
        return int(self.t.shape[0])

    def __eq__(self, other: object) -> bool:
        """Equal when every array, name and ``meta`` entry is (NaN-aware:
        NaN equals NaN at the same place; :mod:`bomac.equality`), so a saved
        result equals its loaded copy. Results can change in place, so they
        are unhashable."""
        if not isinstance(other, SimulationResult):
            return NotImplemented
        return values_equal(self, other)  # field by field, same class only

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        n, m, q = self.x.shape[1], self.u.shape[1], self.r.shape[1]
        span = f"t = {self.t[0]:g}…{self.t[-1]:g} s" if len(self) else "empty"
        return (
            f"SimulationResult({self.controller}, {len(self)} samples, {span}, dt={self.dt:g}, "
            f"n={n}, m={m}, q={q}, outputs={list(self.outputs.names)})"  # type: ignore[union-attr]
        )

    # ----------------------------------------------------------------- export

    def to_pandas(self, units: str = "physical") -> Any:
        """A ``pandas.DataFrame`` indexed by t, one column per named signal.

        Parameters
        ----------
        units : {"physical", "normalised"}
            ``"physical"`` (default): outputs, commands, reference-model
            outputs and actuator signals as trim + scale·value in their
            plant's units (``outputs``, ``inputs``); ``"normalised"``: the
            normalised deviations from trim the run integrated.

        Returns
        -------
        pandas.DataFrame
            Columns, each named with its unit: the outputs ``"<name> (<unit>)"``,
            commands ``"r_<name> (<unit>)"`` and reference-model outputs
            ``"<name>_m (<unit>)"``; the states ``"x1 (normalised)"…`` (always
            normalised); the actuator outputs ``"<input> (<unit>)"`` and
            commands ``"v_<input> (<unit>)"``; the monitored outputs
            (already physical, e.g. ``"T_4 (K)"``). In normalised units every
            unit is ``normalised``.

        Examples
        --------
        >>> import bomac
        >>> res = bomac.presets.turbofan("slc", t_end=0.1).simulate(record_every=50)
        >>> df = res.to_pandas()
        >>> list(df.columns)[:3], float(df["N_f (rpm)"].iloc[0])
        (['N_f (rpm)', 'r_N_f (rpm)', 'N_f_m (rpm)'], 10065.0)
        >>> float(res.to_pandas(units="normalised")["N_f (normalised)"].iloc[0])
        0.0
        """
        import pandas as pd

        if units not in ("physical", "normalised"):
            raise invalid("units", f'must be "physical" or "normalised", got {units!r}')
        out, inp = self.outputs, self.inputs
        assert out is not None and inp is not None
        physical = units == "physical"

        def column(sig: Signals, j: int, values: np.ndarray) -> np.ndarray:
            return sig.to_physical(values, j) if physical else values

        def unit(sig: Signals, j: int) -> str:
            return sig.units[j] if physical else NORMALISED

        cols: dict[str, np.ndarray] = {}
        for j, name in enumerate(out.names):
            u = unit(out, j)
            cols[f"{name} ({u})"] = column(out, j, self.y[:, j])
            cols[f"r_{name} ({u})"] = column(out, j, self.r[:, j])
            cols[f"{name}_m ({u})"] = column(out, j, self.y_m[:, j])
        for j in range(self.x.shape[1]):
            cols[f"x{j + 1} ({NORMALISED})"] = self.x[:, j]
        for j, name in enumerate(inp.names):
            u = unit(inp, j)
            cols[f"{name} ({u})"] = column(inp, j, self.u[:, j])
            cols[f"v_{name} ({u})"] = column(inp, j, self.v[:, j])
        for j, name in enumerate(self.monitored):
            cols[name] = self.z[:, j]
        return pd.DataFrame(cols, index=pd.Index(self.t, name="t (s)"))

    def to_timeresponse(self) -> Any:
        """A ``control.TimeResponseData`` with named outputs, states and inputs.

        Outputs are y, states x, inputs u (the actuator output the plant saw).
        """
        from .interop import require_control

        control = require_control("SimulationResult.to_timeresponse")
        out, inp = self.outputs, self.inputs
        assert out is not None and inp is not None
        return control.TimeResponseData(
            self.t,
            self.y.T,
            self.x.T,
            self.u.T,
            output_labels=list(out.names),
            input_labels=list(inp.names),
            state_labels=[f"x{j + 1}" for j in range(self.x.shape[1])],
            title=f"bomac {self.controller}",
        )

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes every array and name to a ``.npz`` file (no pickle), whole or not at all.

        Returns the path written (``.npz`` is appended if missing).
        """
        target = Path(path)
        if target.suffix != ".npz":
            target = target.with_name(target.name + ".npz")
        arrays = {name: np.asarray(getattr(self, name)) for name in ARRAY_FIELDS}
        header = dict(
            format=FORMAT,
            dt=self.dt,
            hold=self.hold,
            controller=self.controller,
            outputs=_signals_dict(self.outputs),
            inputs=_signals_dict(self.inputs),
            monitored=list(self.monitored),
            limiters=list(self.limiters),
            meta=_jsonable(self.meta),
        )
        arrays["header"] = np.array(json.dumps(header))
        directory = target.parent if str(target.parent) else Path(".")
        try:
            fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=directory)
        except OSError as exc:
            raise _named(exc, target) from None
        try:
            with os.fdopen(fd, "wb") as fh:
                np.savez(fh, **arrays)  # type: ignore[arg-type]
            os.replace(tmp, target)
        except OSError as exc:
            Path(tmp).unlink(missing_ok=True)
            raise _named(exc, target) from None
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return target


def _named(exc: OSError, target: Path) -> OSError:
    """The same kind of OSError, naming the file the caller asked for (not the
    hidden temporary file it was being written to)."""
    err = type(exc)(exc.errno, f"cannot save {target}: {exc.strerror or exc}")
    err.filename = str(target)
    return err


def load_result(path: str | os.PathLike[str]) -> SimulationResult:
    """Reads a result written by :meth:`SimulationResult.save`, bit for bit.

    Examples
    --------
    >>> import bomac, tempfile, pathlib, numpy as np
    >>> case = bomac.presets.turbofan("slc", t_end=0.5)
    >>> res = case.simulate(record_every=50)
    >>> path = res.save(pathlib.Path(tempfile.mkdtemp()) / "run")
    >>> back = bomac.load_result(path)
    >>> bool(np.array_equal(back.x, res.x)), back.outputs == res.outputs
    (True, True)
    """
    _check_declared_size(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            header = json.loads(str(data["header"]))
            if not isinstance(header, dict) or header.get("format") != FORMAT:
                got = header.get("format") if isinstance(header, dict) else header
                raise invalid("path", f"{path} is not a {FORMAT} file (format {got!r})")
            arrays = {name: data[name] for name in ARRAY_FIELDS if name in data.files}
            missing = set(ARRAY_FIELDS) - set(arrays) - set(_ADDED_FIELDS)
            if missing:
                raise invalid("path", f"{path} lacks the array(s) {sorted(missing)}")
            _check_arrays(path, arrays)
            fields_: dict[str, Any] = dict(
                dt=_finite_positive(path, "dt", header.get("dt")),
                hold=header.get("hold"),
                controller=str(header.get("controller")),
                outputs=Signals(**_tuples(header["outputs"])),
                inputs=Signals(**_tuples(header["inputs"])),
                monitored=tuple(header["monitored"]),
                limiters=tuple(header.get("limiters", ())),
                meta=dict(header.get("meta", {})),
            )
    except InvalidInputError:
        raise
    except Exception as exc:  # a damaged file: zip, npy, JSON or header errors alike
        why = f"{type(exc).__name__}: {exc}"
        raise invalid("path", f"cannot read a bomac result from {path}: {why}") from None
    if not isinstance(fields_["hold"], str) or fields_["hold"] not in HOLDS:
        raise invalid("path", f"{path}: hold must be 'linear' or 'zero', got {fields_['hold']!r}")
    return SimulationResult(**arrays, **fields_)


#: Arrays added after the first format: a file without them loads with their
#: defaults (the applied command v, the controller owning every input).
_ADDED_FIELDS = ("v_applied", "limiter")


def _check_declared_size(path: Any) -> None:
    """Refuses a file whose arrays declare more bytes than the file can hold
    (``save`` writes them uncompressed): a damaged or hostile archive would
    otherwise be expanded in memory before any check."""
    import stat
    import zipfile

    # A device or a pipe (/dev/zero) has no end to read up to: only a regular
    # file can be a saved result.
    try:
        regular = stat.S_ISREG(os.stat(path).st_mode)
    except OSError:
        regular = True  # the read below names what is wrong
    if not regular:
        raise invalid("path", f"{path} is not a regular file, so not a bomac result")
    try:
        size = os.path.getsize(path)
        with zipfile.ZipFile(path) as zf:
            declared = sum(info.file_size for info in zf.infolist())
    except (OSError, zipfile.BadZipFile, ValueError) as exc:
        why = f"{type(exc).__name__}: {exc}"
        raise invalid("path", f"cannot read a bomac result from {path}: {why}") from None
    if declared > 2 * size + (1 << 20):
        raise invalid(
            "path",
            f"{path}: its arrays declare {declared} bytes in a file of {size}; "
            "save() writes them uncompressed, so this is not a bomac result",
        )


def _finite_positive(path: Any, name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise invalid("path", f"{path}: {name} must be a number > 0, got {value!r}")
    if not np.isfinite(value):
        raise invalid("path", f"{path}: {name} must be finite, got {value!r}")
    return float(value)


def _check_arrays(path: Any, arrays: dict[str, np.ndarray]) -> None:
    """Shapes and dtypes against the samples of ``t`` and the sizes n, m, q
    read from x, u and r."""
    t = arrays["t"]
    if t.ndim != 1 or t.size == 0 or t.dtype.kind != "f":
        raise invalid(
            "path", f"{path}: t must be a non-empty float vector, got {t.dtype} {t.shape}"
        )
    n_samples = t.shape[0]
    for name in ("x", "u", "r"):
        if arrays[name].ndim != 2:
            raise invalid("path", f"{path}: {name} must be 2-D, got shape {arrays[name].shape}")
    n, m, q = arrays["x"].shape[1], arrays["u"].shape[1], arrays["r"].shape[1]
    expected = dict(
        x=(n,), u=(m,), v=(m,), x_m=(n,), x_hat=(n,), e=(n,), e_P=(n,),
        dK_x=(m, n), dK_r=(m, q), Omega_P=(n, m), Lambda_hat=(m, m),
        u_at_limit=(m,), u_rate_limited=(m,), v_applied=(m,), limiter=(m,), r=(q,),
    )  # fmt: skip
    for name, arr in arrays.items():
        if name == "t":
            continue
        if arr.dtype.kind not in "fbiu" or arr.shape[:1] != (n_samples,):
            raise invalid(
                "path",
                f"{path}: {name} has shape {arr.shape} ({arr.dtype}) for {n_samples} samples of t",
            )
        want = expected.get(name)
        if want is not None and arr.shape[1:] != want:
            raise invalid(
                "path", f"{path}: {name} has shape {arr.shape}, expected {(n_samples, *want)}"
            )


def _signals_dict(s: Signals | None) -> dict[str, list[Any]]:
    assert s is not None
    return {f.name: list(getattr(s, f.name)) for f in fields(s)}


def _tuples(d: dict[str, list[Any]]) -> dict[str, tuple[Any, ...]]:
    return {k: tuple(v) for k, v in d.items()}


def _jsonable(meta: dict[str, Any]) -> dict[str, Any]:
    """The JSON-representable part of ``meta`` (numbers, strings, lists)."""
    out: dict[str, Any] = {}
    for k, v in meta.items():
        try:
            json.dumps(v)
        except TypeError:
            continue
        out[str(k)] = v
    return out
