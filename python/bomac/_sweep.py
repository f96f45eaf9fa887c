"""Parameter sweeps, run in parallel in Rust (Monte Carlo studies are sweeps
of seeded plant draws, in :mod:`bomac.monte_carlo`).

Each case is reduced to tracking indices on the fly (no trajectories kept),
so memory does not grow with the number of cases or steps. The indices are
those of a whole run, :func:`bomac.metrics.tracking_indices` (docs/theory.md,
"Indices"), with its names and units: with ``error="command"`` every index of
a case equals :func:`bomac.metrics.result_indices` of that case's
:func:`bomac.simulate` run (to round-off).
"""

from __future__ import annotations

import math
import operator
import os
from abc import abstractmethod
from collections.abc import Callable, Iterable, Iterator, Mapping, MutableMapping, Sequence
from dataclasses import dataclass, field
from typing import Any, overload

import numpy as np

from . import _native
from ._checks import as_error_signal, as_hold, as_int, as_nonnegative, as_positive, as_vector
from ._simulate import DIVERGENCE_BOUND, _cancel_tokens, _check_pair, as_command
from .controllers import Controller
from .errors import Cancelled, invalid
from .plant import ActuatedPlant

__all__ = ["SweepResult", "sweep", "expand_grid", "SWEEP_INDICES"]

#: Upper bound on threads per chunk (a typo like 10**6 must not start a million threads).
MAX_WORKERS: int = _native.MAX_THREADS

#: Default cap on the cases per thread of a chunk (the memory of one chunk).
MAX_CASES_PER_THREAD = 128

#: The most cases the Rust sweep integrates at once, one SIMD lane each: its
#: kernel's AVX-512 build runs 8, the others 4 (``_native.lane_width()`` is
#: the width a sweep here runs at; docs/theory.md). Default chunks hold whole
#: groups of either width, whichever build ``BOMAC_SIMD`` picks.
SWEEP_LANES: int = _native.MAX_LANE_WIDTH

#: Indices a sweep computes per case and output: those of
#: :func:`bomac.metrics.tracking_indices` (:data:`bomac.metrics.INDEX_NAMES`),
#: named once, in the Rust core that computes them.
SWEEP_INDICES: tuple[str, ...] = tuple(_native.INDEX_NAMES)


@dataclass
class SweepResult:
    """Indices of every case of a sweep.

    Attributes
    ----------
    params : dict of str to ndarray
        Swept name → value per case, along the first axis: a float array for
        scalars, a (cases, …) array for arrays of one shape, else an object array.
    metrics : dict of str to ndarray
        Each index of :data:`SWEEP_INDICES` → (cases, outputs): MAE and RMSE
        in the units of ``scale`` (the plant's output units by default), IAE
        and ITAE in those units times s and s², and the ``*_pct`` indices
        (largest error, overshoot, steady-state error worst over the holds
        and the last hold's) in % of each output's reference value, as
        :func:`bomac.metrics.tracking_indices` defines them, of the sweep's
        error signal. NaN for diverged cases.
    diverged : (cases,) bool ndarray
    diverged_t : (cases,) ndarray
        Time of divergence, s (NaN where the case finished).
    output_names : tuple of str
    output_units : tuple of str
        Unit of each output's error ("normalised" without a physical scale).
    cases : sequence of dict
        The per-case overrides (``cases[i]`` is case i's dict). A grid's and a
        Monte Carlo study's are built when read, not stored case by case.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", t_end=0.5)
    >>> res = bomac.sweep(case.plant, case.controller, case.r, case.dt,
    ...                   grid={"controller.gamma": [0.0, 0.01]}, progress=False)
    >>> len(res), res.params["controller.gamma"].tolist(), res.diverged.tolist()
    (2, [0.0, 0.01], [False, False])
    >>> list(res.metrics)[:5], res.metrics["RMSE"].shape
    (['MAE', 'RMSE', 'IAE', 'ITAE', 'max_dynamic_error_pct'], (2, 2))
    """

    params: MutableMapping[str, np.ndarray]
    metrics: dict[str, np.ndarray]
    diverged: np.ndarray
    diverged_t: np.ndarray
    output_names: tuple[str, ...]
    cases: Sequence[dict[str, Any]] = field(repr=False, default_factory=list)
    output_units: tuple[str, ...] = ()

    def __repr__(self) -> str:
        swept = ", ".join(self.params) or "none"
        return (
            f"SweepResult({len(self)} cases over {swept}, outputs={list(self.output_names)}, "
            f"{int(self.diverged.sum())} diverged)"
        )

    def __len__(self) -> int:
        return int(self.diverged.shape[0])

    def summary(self, percentiles: Sequence[float] = (5.0, 50.0, 95.0)) -> dict[str, Any]:
        """Per index and output: the given percentiles over the cases that
        finished, and how many diverged (a Monte Carlo study's summary).

        Examples
        --------
        >>> import bomac
        >>> mc = bomac.monte_carlo(bomac.presets.turbofan("slc", t_end=0.5), n=4, seed=1,
        ...                        progress=False)
        >>> s = mc.summary()
        >>> sorted(s["MAE"]["N_f"]), s["diverged"]
        (['p5', 'p50', 'p95'], 0)
        """
        ok = ~self.diverged
        out: dict[str, Any] = {"cases": len(self), "diverged": int(self.diverged.sum())}
        for idx, arr in self.metrics.items():
            out[idx] = {}
            for j, name in enumerate(self.output_names):
                vals = arr[ok, j]
                out[idx][name] = {
                    f"p{p:g}": (float(np.percentile(vals, p)) if vals.size else float("nan"))
                    for p in percentiles
                }
        return out

    def to_pandas(self) -> Any:
        """One row per case: the swept parameters (scalars) and each index per output.

        Examples
        --------
        >>> import bomac
        >>> case = bomac.presets.turbofan("slc", t_end=0.5)
        >>> res = bomac.sweep(case.plant, case.controller, case.r, case.dt,
        ...                   grid={"controller.gamma": [0.0, 0.01]}, progress=False)
        >>> list(res.to_pandas().columns)[:3]
        ['controller.gamma', 'diverged', 'diverged_t']
        """
        try:
            import pandas as pd
        except ImportError as exc:  # pragma: no cover - depends on the environment
            raise ImportError("SweepResult.to_pandas needs pandas: pip install pandas") from exc
        cols: dict[str, Any] = {}
        for name, values in self.params.items():
            cols[name] = list(values) if values.dtype == object or values.ndim > 1 else values
        cols["diverged"] = self.diverged
        cols["diverged_t"] = self.diverged_t
        for idx, arr in self.metrics.items():
            for j, out in enumerate(self.output_names):
                cols[f"{idx}_{out}"] = arr[:, j]
        return pd.DataFrame(cols)


def _grid_axes(grid: Mapping[str, Any]) -> tuple[list[str], list[Sequence[Any]]]:
    """The names of a grid and the values of each, checked."""
    if not isinstance(grid, Mapping) or not grid:
        raise invalid("grid", "must be a non-empty dict of name -> sequence of values")
    names = list(grid)
    values: list[Sequence[Any]] = []
    for name in names:
        seq = grid[name]
        if (
            isinstance(seq, (str, bytes))
            or not isinstance(seq, Iterable)
            or isinstance(seq, np.ndarray)
            and seq.ndim == 0
        ):
            raise invalid("grid", f"{name!r} must map to a sequence of values")
        # An array stays one (its entries are made when a case is built).
        vals: Any = seq if isinstance(seq, np.ndarray) else list(seq)
        if len(vals) == 0:
            raise invalid("grid", f"{name!r} has no values")
        values.append(vals)
    return names, values


def expand_grid(grid: Mapping[str, Any]) -> list[dict[str, Any]]:
    """The cartesian product of a grid, as a list of case dicts (last name fastest).

    Parameters
    ----------
    grid : dict of str to sequence
        Name (``"plant.<field>"`` or ``"controller.<field>"``) → values; non-empty.

    Returns
    -------
    list of dict
        One dict of name → value per combination.

    Examples
    --------
    >>> expand_grid({"controller.gamma": [0, 1], "controller.kappa": [2, 3]})[1]
    {'controller.gamma': 0, 'controller.kappa': 3}
    """
    return list(GridCases(*_grid_axes(grid)))


class LazyCases(Sequence[dict[str, Any]]):
    """Per-case overrides built one case at a time when asked for, so a study
    of many cases holds no dict per case."""

    #: True where every case is valid by construction (derived from inputs
    #: already checked), so :func:`sweep` does not build them all before the run.
    valid_by_construction = False

    @abstractmethod
    def __len__(self) -> int: ...

    @abstractmethod
    def case(self, i: int) -> dict[str, Any]:
        """The overrides of case ``i`` (0 <= i < len)."""

    @abstractmethod
    def columns(self) -> dict[str, np.ndarray]:
        """Name → value per case (as :attr:`SweepResult.params`)."""

    def column_names(self) -> list[str]:
        """The swept names, in :meth:`columns` order."""
        return list(self.case(0)) if len(self) else []

    def column(self, name: str) -> np.ndarray:
        """One entry of :meth:`columns`, built alone."""
        return self.columns()[name]

    @overload
    def __getitem__(self, i: int) -> dict[str, Any]: ...

    @overload
    def __getitem__(self, i: slice) -> list[dict[str, Any]]: ...

    def __getitem__(self, i: int | slice) -> dict[str, Any] | list[dict[str, Any]]:
        if isinstance(i, slice):
            return [self.case(k) for k in range(*i.indices(len(self)))]
        k = operator.index(i)
        if not -len(self) <= k < len(self):
            raise IndexError(f"case {i} of {len(self)}")
        return self.case(k % len(self))

    def __repr__(self) -> str:
        names = ", ".join(self.case(0)) if len(self) else "none"
        return f"<{len(self)} cases of {names}>"


class GridCases(LazyCases):
    """The cartesian product of a grid's values, last name fastest.

    Examples
    --------
    >>> cases = GridCases(["a", "b"], [[0, 1], [2, 3, 4]])
    >>> len(cases), cases[4], cases[-1] == {"a": 1, "b": 4}
    (6, {'a': 1, 'b': 3}, True)
    >>> cases.columns()["b"].tolist()
    [2.0, 3.0, 4.0, 2.0, 3.0, 4.0]
    """

    def __init__(self, names: list[str], values: list[Sequence[Any]]):
        self.names, self.values = names, values
        sizes = [len(v) for v in values]
        self.strides = [math.prod(sizes[j + 1 :]) for j in range(len(sizes))]
        self._count = math.prod(sizes)

    def __len__(self) -> int:
        return self._count

    def case(self, i: int) -> dict[str, Any]:
        return {
            name: vals[(i // stride) % len(vals)]
            for name, vals, stride in zip(self.names, self.values, self.strides)
        }

    def column_names(self) -> list[str]:
        return list(self.names)

    def column(self, name: str) -> np.ndarray:
        j = self.names.index(name)
        vals, stride = self.values[j], self.strides[j]
        col = _param_array(vals)
        if len(col) == self._count:
            return col
        # Each value repeated stride times, that block tiled: one allocation.
        outer = self._count // (len(vals) * stride)
        tiled = np.empty((outer, len(vals), stride, *col.shape[1:]), dtype=col.dtype)
        tiled[...] = col[None, :, None]
        return tiled.reshape(self._count, *col.shape[1:])

    def columns(self) -> dict[str, np.ndarray]:
        return {name: self.column(name) for name in self.names}


class ColumnCases(LazyCases):
    """Cases whose values are the rows of per-case arrays (case i of name k is
    ``columns[k][i]``).

    Examples
    --------
    >>> cases = ColumnCases({"plant.eps": np.array([0.1, 0.2])})
    >>> len(cases), float(cases[1]["plant.eps"])
    (2, 0.2)
    """

    def __init__(self, columns: dict[str, np.ndarray]):
        self._columns = columns
        self._count = len(next(iter(columns.values())))

    def __len__(self) -> int:
        return self._count

    def case(self, i: int) -> dict[str, Any]:
        return {name: col[i] for name, col in self._columns.items()}

    def columns(self) -> dict[str, np.ndarray]:
        return dict(self._columns)


class ParamColumns(MutableMapping[str, np.ndarray]):
    """:attr:`SweepResult.params` of a study whose cases are built on demand:
    each column is built when first read, so a large study holds no column
    nobody asked for.

    Examples
    --------
    >>> params = ParamColumns(GridCases(["a"], [[1.0, 2.0]]))
    >>> list(params), params["a"].tolist()
    (['a'], [1.0, 2.0])
    """

    def __init__(self, source: LazyCases):
        self._source = source
        self._names = source.column_names()
        self._built: dict[str, np.ndarray] = {}

    def __getitem__(self, name: str) -> np.ndarray:
        if name not in self._built:
            if name not in self._names:
                raise KeyError(name)
            self._built[name] = self._source.column(name)
        return self._built[name]

    def __setitem__(self, name: str, value: np.ndarray) -> None:
        if name not in self._names:
            self._names.append(name)
        self._built[name] = value

    def __delitem__(self, name: str) -> None:
        self._names.remove(name)
        self._built.pop(name, None)

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._names))

    def __len__(self) -> int:
        return len(self._names)

    def __repr__(self) -> str:
        return f"ParamColumns({self._names})"


def _split_overrides(case: Mapping[str, Any], source: str) -> tuple[dict, dict]:
    plant_kw: dict[str, Any] = {}
    ctrl_kw: dict[str, Any] = {}
    for name, value in case.items():
        target, _, fld = str(name).partition(".")
        if target == "plant" and fld:
            plant_kw[fld] = value
        elif target == "controller" and fld:
            ctrl_kw[fld] = value
        else:
            raise invalid(
                source,
                f"names must look like 'controller.<field>' or 'plant.<field>', got {name!r}",
            )
    return plant_kw, ctrl_kw


def _case_cores(
    plant: ActuatedPlant,
    controller: Controller,
    case: Mapping[str, Any],
    source: str,
    i: int,
) -> tuple[_native.PlantCore, _native.LawCore]:
    """The Rust plant and law of case ``i``, checked as ``replace`` checks its
    arguments. Overrides of the controller's scalars alone (a γ × κ sweep)
    change a copy of the Rust law and build no Python controller."""
    plant_kw, ctrl_kw = _split_overrides(case, source)
    try:
        p = plant.replace(**plant_kw) if plant_kw else plant
        law = controller._core_with(ctrl_kw)
    except ValueError as exc:
        raise invalid("cases", f"case {i} ({dict(case)}): {exc}") from None
    if law.sizes != controller.sizes or (p.n, p.m) != (plant.n, plant.m):
        raise invalid("cases", f"case {i} changes the sizes of the loop")
    return p._core(), law


@dataclass(frozen=True)
class _Chunk:
    """The cases of one chunk as the base plant and controller and each case's
    overrides: small to hand to an executor, and the plants and laws are
    built where the chunk runs, one chunk at a time."""

    plant: ActuatedPlant
    controller: Controller
    cases: Sequence[Mapping[str, Any]]
    source: str
    offset: int

    def __len__(self) -> int:
        return len(self.cases)

    def cores(self) -> list[tuple[_native.PlantCore, _native.LawCore]]:
        return [
            _case_cores(self.plant, self.controller, case, self.source, i)
            for i, case in enumerate(self.cases, start=self.offset)
        ]


#: Chunks handed to an executor ahead of the results being collected: enough
#: to keep a cluster busy, few enough that memory stays one chunk per slot.
MAX_IN_FLIGHT = 8


def _run_spans(
    executor: Any,
    spans: list[tuple[int, int]],
    chunk: Any,
    args: tuple[Any, ...],
    store: Callable[[tuple[int, int], Any], None],
    stop: _native.CancelToken,
    cancel: _native.CancelToken | None,
) -> None:
    """Runs the chunks in order, here or on ``executor`` (at most
    ``MAX_IN_FLIGHT`` at a time), handing each chunk's output to ``store``.

    ``stop`` is this sweep's own token, given to every chunk with the
    caller's ``cancel``: on Ctrl-C, a failed chunk or a cancel it is raised
    and never lowered, so every chunk still running in this process's
    executor threads (which receive no signal) stops at its next check,
    however late that is, and no other run is touched."""
    if executor is None:
        for span in spans:
            _check_cancel(cancel)
            store(span, _run_chunk(chunk(span), *args))
        return
    from collections import deque

    pending: Any = deque()
    try:
        for span in spans:
            _check_cancel(cancel)
            pending.append((span, executor.submit(_run_chunk, chunk(span), *args)))
            if len(pending) >= MAX_IN_FLIGHT:
                done_span, fut = pending.popleft()
                store(done_span, _result(fut, cancel))
        while pending:
            done_span, fut = pending.popleft()
            store(done_span, _result(fut, cancel))
    except BaseException:
        # Ctrl-C, a failed chunk or a cancel: the chunks not yet started never
        # run, and those running here stop.
        stop.cancel()
        for _, fut in pending:
            fut.cancel()
        raise


def _check_cancel(cancel: _native.CancelToken | None) -> None:
    if cancel is not None and cancel.cancelled:
        err = Cancelled("sweep: cancelled")
        err.t = err.step = None  # no one run stopped: the sweep did
        raise err


def _result(fut: Any, cancel: _native.CancelToken | None, poll_s: float = 0.05) -> Any:
    """``fut.result()``, waited for in short slices: a SIGINT that the OS hands
    to a worker thread wakes nobody blocked on a lock, so the main thread
    returns to Python often enough to run the KeyboardInterrupt handler; and
    a cancel is seen at once even when the chunk runs in another process,
    which the token does not reach."""
    while True:
        try:
            return fut.result(timeout=poll_s)
        except TimeoutError:
            _check_cancel(cancel)


def _run_chunk(
    chunk: _Chunk,
    r: np.ndarray,
    x0: np.ndarray,
    dt: float,
    hold: str,
    scale: np.ndarray,
    error: str,
    workers: int,
    bound: float,
    reference: np.ndarray | None,
    steady_window: float,
    tol: float,
    tokens: list[_native.CancelToken],
) -> dict[str, np.ndarray]:
    """Runs one chunk of cases in Rust (module-level so executors can pickle it)."""
    return _native.sweep(
        chunk.cores(),
        r,
        x0,
        dt,
        hold,
        scale,
        error,
        workers,
        bound,
        reference=reference,
        steady_window=steady_window,
        tol=tol,
        case_offset=chunk.offset,
        cancel=tokens,
    )


def _param_array(values: Sequence[Any]) -> np.ndarray:
    """One entry per value: a float array for scalars, an array stacked along a
    first axis for arrays of one shape, else an object array."""
    if all(
        isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool)
        for v in values
    ):
        return np.array(values, dtype=float)
    if (
        all(isinstance(v, np.ndarray) and v.dtype.kind in "iuf" for v in values)
        and len({v.shape for v in values}) == 1
    ):
        return np.stack(values)
    out = np.empty(len(values), dtype=object)
    for i, v in enumerate(values):
        out[i] = v
    return out


def _case_source(
    grid: Mapping[str, Any] | None, cases: Sequence[Mapping[str, Any]] | None
) -> Sequence[Mapping[str, Any]]:
    """The cases of a sweep, checked: a grid's and a study's built on demand."""
    if (grid is None) == (cases is None):
        raise invalid("grid", "give exactly one of grid= or cases=")
    if grid is not None:
        return GridCases(*_grid_axes(grid))
    if isinstance(cases, LazyCases):
        return cases
    if isinstance(cases, (str, bytes, Mapping)) or not isinstance(cases, Iterable):
        raise invalid("cases", f"must be a non-empty list of dicts, got {type(cases).__name__}")
    case_list = list(cases)
    if not case_list or not all(isinstance(c, Mapping) for c in case_list):
        raise invalid("cases", "must be a non-empty list of dicts")
    return case_list


def _columns(cases: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    """Name → value per case (None where a case does not set the name)."""
    if isinstance(cases, LazyCases):
        return cases.columns()
    keys = list(dict.fromkeys(k for c in cases for k in c))
    return {k: _param_array([c.get(k) for c in cases]) for k in keys}


def _check_workers(workers: Any) -> int:
    if workers is None:
        workers = os.cpu_count() or 1
    return as_int("workers", workers, minimum=1, maximum=MAX_WORKERS)


def _spans(total: int, workers: int, chunk_size: Any) -> list[tuple[int, int]]:
    """(start, stop) of each chunk of cases."""
    if chunk_size is None:
        # About 20 chunks (progress updates) but never more than
        # MAX_CASES_PER_THREAD per thread (a chunk's plants and controllers
        # are in memory at once), each a whole number of cases per thread, so
        # no thread idles at the end of a chunk, and of lane groups per
        # thread (the Rust sweep integrates up to SWEEP_LANES cases at once).
        per_thread = math.ceil(total / (20 * workers))
        per_thread = SWEEP_LANES * math.ceil(per_thread / SWEEP_LANES)
        chunk_size = workers * min(per_thread, MAX_CASES_PER_THREAD)
    chunk_size = as_int("chunk_size", chunk_size, minimum=1)
    return [(i, min(i + chunk_size, total)) for i in range(0, total, chunk_size)]


def _output_names(plant: ActuatedPlant, output_names: Any) -> tuple[str, ...]:
    ny = plant.q
    if output_names is None:
        return plant.outputs.names
    if isinstance(output_names, (str, bytes)) or not isinstance(output_names, Iterable):
        raise invalid("output_names", f"must be a sequence of {ny} names, got {output_names!r}")
    names = tuple(str(o) for o in output_names)
    if len(names) != ny:
        raise invalid("output_names", f"expected {ny} names, got {len(names)}")
    return names


def _reference(plant: ActuatedPlant, reference: Any, own_scale: bool, ny: int) -> np.ndarray | None:
    """What the percentages are of (None: the scale), as ``result_indices``
    takes them from the plant's outputs."""
    if reference is not None:
        ref = as_vector("reference", reference, ny)
        if np.any(ref <= 0):
            raise invalid("reference", f"must all be > 0, got {ref.tolist()}")
        return ref
    return plant.outputs.reference_array if own_scale else None


def sweep(
    plant: ActuatedPlant,
    controller: Controller,
    r: Any,
    dt: float = 1e-3,
    grid: Mapping[str, Any] | None = None,
    cases: Sequence[Mapping[str, Any]] | None = None,
    workers: int | None = None,
    progress: bool = True,
    hold: str = "linear",
    x0: Any = None,
    scale: Any = None,
    error: str = "command",
    output_names: Sequence[str] | None = None,
    executor: Any = None,
    chunk_size: int | None = None,
    divergence_bound: float = DIVERGENCE_BOUND,
    reference: Any = None,
    steady_window: float = 1.0,
    tol: float = 1e-12,
    cancel: _native.CancelToken | None = None,
) -> SweepResult:
    """Run many variants of one closed loop in parallel and reduce each to indices.

    Every case is built and checked before any work; then the cases run in
    chunks, and only one chunk's plants and controllers (per executor slot)
    exist at a time, so memory beyond the result does not grow with the
    number of cases.

    Parameters
    ----------
    plant : Plant
        The base true plant.
    controller : Controller
        The base controller.
    r : (N+1, q) array_like
        Command samples, shared by all cases.
    dt : float
        Step, s.
    grid : dict, optional
        ``"controller.<field>"`` / ``"plant.<field>"`` → sequence of values
        (scalars or arrays); their cartesian product is run.
    cases : list of dict, optional
        Explicit per-case overrides instead of ``grid``.
    workers : int, optional
        Threads per chunk (default: all cores).
    progress : bool
        Show a progress bar.
    hold, x0, divergence_bound
        As in :func:`bomac.simulate`.
    scale : (q,) array_like, optional
        Multiplies the error per tracked output (default: the plant's
        ``outputs.scale``, its design values).
    reference : (q,) array_like, optional
        The value each output's percentages are of, in the units of
        ``scale``, finite and > 0 (``tracking_indices``' ``reference_values``).
        Default: the plant's ``outputs.reference`` when ``scale`` is the
        plant's own, else ``scale`` (a percentage is then 100·abs(y − r)).
    error : {"command", "reference"}
        The error signal every index is of: y − r (the tracked outputs
        against the command; then each case's indices are
        :func:`bomac.metrics.result_indices` of its :func:`bomac.simulate`
        run), or y − y_m (against the reference model's outputs, with the
        same definitions and the holds and ramp directions still of r; the
        overshoot is NaN when the outputs are not one per command).
    steady_window, tol
        As in :func:`bomac.metrics.tracking_indices`: the steady-state error
        of a hold of r is over its last ``steady_window`` s, and consecutive
        samples of r within ``tol`` are one hold.
    output_names : sequence of str, optional
        Default: the plant's output names.
    executor : concurrent.futures.Executor, optional
        Hands chunks of cases to this executor (e.g. Dask's
        ``client.get_executor()``); each chunk still runs in Rust.
    chunk_size : int, optional
        Cases per chunk (default: about 1/20 of the cases, a multiple of
        ``workers``, a multiple of 4 (the cases integrated at once) and at most
        128 per worker).
    cancel : CancelToken, optional
        Another thread's way to stop the sweep: ``cancel.cancel()`` makes it
        raise :class:`bomac.Cancelled` (chunks running in this process stop
        at their next check; chunks already sent to other processes finish
        there, and their results are dropped).

    Returns
    -------
    SweepResult

    Raises
    ------
    Exception
        Whatever a FunctionPlant's f or h raised in any case, as itself, with
        a note of the time and the case number; every case stops.
    Cancelled
        ``cancel`` was cancelled.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", t_end=1.0)
    >>> res = bomac.sweep(case.plant, case.controller, case.r, case.dt,
    ...                   grid={"controller.gamma": [0.001, 0.005],
    ...                         "controller.kappa": [0.001, 0.005]},
    ...                   scale=case.design_x, progress=False)
    >>> res.metrics["MAE"].shape, bool(res.diverged.any())
    ((4, 2), False)
    >>> res.metrics["overshoot_pct"].shape
    (4, 2)
    """
    n, m, q = _check_pair(plant, controller)
    if executor is not None and not callable(getattr(executor, "submit", None)):
        raise invalid(
            "executor",
            f"must have a submit() method like a "
            f"concurrent.futures.Executor, got {type(executor).__name__}",
        )
    source = "grid" if grid is not None else "cases"
    case_seq = _case_source(grid, cases)
    dt = as_positive("dt", dt)
    hold = as_hold(hold)
    error = as_error_signal(error)
    ny = plant.q
    if error == "command" and q != ny:
        raise invalid(
            "error",
            f"'command' compares the outputs y with r and needs one output "
            f"per command (plant has {ny} outputs, the command {q}); give "
            f"the plant C, or use error='reference'",
        )
    workers = _check_workers(workers)
    tokens = _cancel_tokens(cancel)
    bound = as_positive("divergence_bound", divergence_bound)
    r_arr = as_command(r, q)
    x0_arr = np.zeros(n) if x0 is None else as_vector("x0", x0, n)
    scale_arr = plant.outputs.scale_array if scale is None else as_vector("scale", scale, ny)
    if not np.all(scale_arr > 0):
        raise invalid(
            "scale",
            f"must be > 0 (one normalised unit in each output's unit), got {scale_arr.tolist()}",
        )
    names = _output_names(plant, output_names)
    # A scale other than the plant's own puts the indices in units we do not know.
    own_scale = np.array_equal(scale_arr, plant.outputs.scale_array)
    units = plant.outputs.units if own_scale else ("",) * ny
    ref_arr = _reference(plant, reference, own_scale, ny)
    window = as_positive("steady_window", steady_window)
    tol = as_nonnegative("tol", tol)

    # Every case is built and checked before any work, then dropped (cases
    # valid by construction, such as Monte Carlo draws, need no such pass).
    if not getattr(case_seq, "valid_by_construction", False):
        for i, case in enumerate(case_seq):
            _case_cores(plant, controller, case, source, i)
    total = len(case_seq)
    spans = _spans(total, workers, chunk_size)
    # This sweep's own stop flag (see _run_spans), with the caller's token.
    stop = _native.CancelToken()
    args = (
        r_arr, x0_arr, dt, hold, scale_arr, error, workers, bound, ref_arr, window, tol,
        [*tokens, stop],
    )  # fmt: skip

    def chunk(span: tuple[int, int]) -> _Chunk:
        return _Chunk(plant, controller, case_seq[span[0] : span[1]], source, span[0])

    out: dict[str, np.ndarray] = {}  # each chunk's output, copied in place
    from tqdm.auto import tqdm

    with tqdm(total=total, desc="sweep", unit="case", disable=not progress) as bar:

        def store(span: tuple[int, int], part: dict[str, np.ndarray]) -> None:
            for k, arr in part.items():
                if k not in out:
                    out[k] = np.empty((total,) + arr.shape[1:], dtype=arr.dtype)
                out[k][span[0] : span[1]] = arr
            bar.update(span[1] - span[0])

        _run_spans(executor, spans, chunk, args, store, stop, cancel)

    return SweepResult(
        params=ParamColumns(case_seq) if isinstance(case_seq, LazyCases) else _columns(case_seq),
        metrics={k: out[k] for k in SWEEP_INDICES},
        diverged=out["diverged"],
        diverged_t=out["diverged_t"],
        output_names=names,
        output_units=units,
        cases=(case_seq if isinstance(case_seq, LazyCases) else [dict(c) for c in case_seq]),
    )
