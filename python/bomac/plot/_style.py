"""What every figure shares: controller names and colours, signal labels, axes
grids, the marks of a stopped run, and the runs of a comparison."""

from __future__ import annotations

import re
import textwrap
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..signals import Signals

#: Names shown in legends, by controller kind.
DISPLAY_NAMES: dict[str, str] = {
    "bomac": "BOMAC",
    "ocm": "OCM",
    "mrac": "MRAC",
    "fixed": "fixed gain",
    "lmi-ogsc": "LMI-OGSC",
    "mu-synthesis": "μ-synthesis",
}


#: Fixed colours per controller so every figure uses the same one.
_COLOURS: dict[str, str] = {
    "bomac": "tab:red",
    "ocm": "tab:blue",
    "mrac": "tab:purple",
    "fixed": "tab:green",
    "lmi-ogsc": "tab:orange",
    "mu-synthesis": "tab:brown",
}


_SPARE_COLOURS = ("tab:cyan", "tab:olive", "tab:pink", "tab:gray", "gold", "navy")


_LINESTYLES = ("--", "-", "-.", ":", (0, (5, 1)), (0, (3, 1, 1, 1, 1, 1)))


_TEX = {"N_f": "$N_f$", "N_c": "$N_c$", "W_f": "$W_f$", "A_8": "$A_8$"}


#: Similarity-model flight conditions, for titles.
_CONDITION_TITLES = {
    "slc": "SLC (sea level, Ma 0)",
    "ma0.5-h5": "Ma 0.5, H 5 km",
    "ma1.0-h10": "Ma 1.0, H 10 km",
}


def display_name(kind: str) -> str:
    """The legend name of a controller kind.

    Parameters
    ----------
    kind : str
        Controller kind or report name, e.g. ``"bomac"``.

    Returns
    -------
    str
        ``"BOMAC"``, ``"LMI-OGSC"``, … or ``kind`` itself when unknown.

    Examples
    --------
    >>> display_name("bomac"), display_name("mu-synthesis"), display_name("mine")
    ('BOMAC', 'μ-synthesis', 'mine')
    """
    return DISPLAY_NAMES.get(kind, kind)


def _colour(kind: str, index: int) -> str:
    return _COLOURS.get(kind, _SPARE_COLOURS[index % len(_SPARE_COLOURS)])


def _tex(name: str) -> str:
    return _TEX.get(name, name)


def _case_title(case: Any) -> str:
    cond = getattr(case, "condition", None)
    scen = getattr(case, "scenario", None)
    parts = []
    if cond is not None:
        parts.append(_CONDITION_TITLES.get(cond, str(cond)))
    if scen is not None:
        parts.append(f"{scen} scenario")
    return ", ".join(parts)


def _diverged_at(result: Any) -> float | None:
    meta = getattr(result, "meta", None) or {}
    t = meta.get("diverged_at")
    return None if t is None else float(t)


def _unstable_at(result: Any) -> float | None:
    """When a run went unstable (``meta["unstable_at"]``, set by the report
    from :func:`bomac.verdicts.stability`), or diverged; None if it is stable."""
    meta = getattr(result, "meta", None) or {}
    t = meta.get("unstable_at")
    return _diverged_at(result) if t is None else float(t)


def _label(name: str, result: Any) -> str:
    t = _diverged_at(result)
    if t is not None:
        return f"{name} (diverged at {t:.3g} s)"
    u = _unstable_at(result)
    return f"{name} (unstable from {u:.3g} s, clipped)" if u is not None else name


def _axes_grid(
    ax: Any, rows: int, cols: int, figsize: tuple[float, float], sharex: bool = True
) -> tuple[Figure, np.ndarray]:
    """Axes (rows, cols): new ones on a new Figure, or the user's reshaped."""
    if ax is None:
        fig = Figure(figsize=figsize, layout="constrained")
        axes = np.asarray(fig.subplots(rows, cols, sharex=sharex, squeeze=False), dtype=object)
        return fig, axes
    axes = np.asarray(ax, dtype=object).ravel()
    if axes.size != rows * cols:
        raise ValueError(
            f"ax: expected {rows * cols} Axes ({rows} rows × {cols} columns), got {axes.size}"
        )
    return axes[0].figure, axes.reshape(rows, cols)


def _check_case(case: Any, func: str) -> None:
    """Refuses Axes passed where the case goes (``f(result, axes)``): Axes are ``ax=``."""
    first = case
    if isinstance(case, np.ndarray) and case.dtype == object and case.size:
        first = case.flat[0]
    elif isinstance(case, (list, tuple)) and case:
        first = case[0]
    if hasattr(first, "get_figure") and hasattr(first, "plot"):
        raise TypeError(
            f"{func}(result, case=None, *, ax=None, ...): Axes go in ax=, not in the "
            "second argument (the case)"
        )


def _signals(case: Any, kind: str, result: Any = None) -> Signals:
    """The output or input signals (names, units, scales): the case's, else
    the result's (every result carries its plant's)."""
    for source in (case, result):
        sig = getattr(source, kind, None)
        if isinstance(sig, Signals):
            return sig
    count = len(getattr(case, "output_names" if kind == "outputs" else "input_names", ()))
    return Signals.make(kind[:-1], count)


def _value(sig: Signals, i: int, s: np.ndarray) -> np.ndarray:
    """Signal i in its physical unit, trim + scale·s (the deviation s itself
    for a signal with the default trim 0 and scale 1)."""
    return sig.to_physical(s, i)


def _pick_outputs(sig: Signals, output: str | Sequence[str] | None) -> list[int]:
    names = list(sig.names)
    if output is None:
        return list(range(len(names)))
    wanted = [output] if isinstance(output, str) else list(output)
    idx = []
    for w in wanted:
        if w not in names:
            raise ValueError(f"output: must be one of {names}, got {w!r}")
        idx.append(names.index(w))
    return idx


def _nominal_actuator(case: Any) -> tuple[float, Any] | None:
    """ε and M of the actuator reference: the controller's nominal ones, else
    the case's plant's (a controller without a model of the actuator, such as
    fixed gains); None when the case has neither."""
    ctrl: Any = getattr(case, "controller", None)
    params: Mapping[str, Any] = ctrl.params() if hasattr(ctrl, "params") else {}
    if "eps" in params and "M" in params:
        return float(params["eps"]), params["M"]
    plant = getattr(case, "plant", None)
    if plant is not None and hasattr(plant, "eps") and hasattr(plant, "M"):
        return float(plant.eps), plant.M
    return None


def _stop(result: Any) -> tuple[float, str] | None:
    """(t, "stopped at t = … s: reason") of a run that stopped, else None."""
    t = _diverged_at(result)
    if t is None:
        return None
    meta = getattr(result, "meta", None) or {}
    reason = str(meta.get("diverged_reason", "") or "")
    # The core's message starts "simulation diverged/stopped at t = … (step k): ".
    reason = re.sub(r"^simulation (diverged|stopped) at t = [^:]*:\s*", "", reason)
    return t, f"stopped at t = {t:.4g} s" + (f": {reason}" if reason else "")


def _mark_stop(a: Any, result: Any, color: str = "black", text: bool = True) -> None:
    """A vertical line where a stopped run stopped, and (``text``) its label."""
    stop = _stop(result)
    if stop is None:
        return
    t, label = stop
    a.axvline(t, color=color, lw=1.0, ls="--", alpha=0.8)
    if text:
        a.annotate(
            textwrap.fill(label, 60),
            (t, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(-3, -3),
            textcoords="offset points",
            ha="right",
            va="top",
            fontsize=7,
            color=color,
        )


def _runs(results: Any, func: str) -> list[tuple[str, str, Any]]:
    """(label, kind, result) per run: a mapping label → result, a sequence of
    results, or one result. A sequence's labels come from each result:
    ``meta["label"]`` if set, else its controller's display name, numbered
    where repeated."""
    if isinstance(results, Mapping):
        items = [(str(k), v) for k, v in results.items()]
        runs = [
            (display_name(k), k if k in _COLOURS else str(getattr(v, "controller", k)), v)
            for k, v in items
        ]
    else:
        seq = [results] if hasattr(results, "t") else list(results)
        runs = []
        for res in seq:
            kind = str(getattr(res, "controller", "controller"))
            meta = getattr(res, "meta", None) or {}
            runs.append((str(meta.get("label") or display_name(kind)), kind, res))
        seen: dict[str, int] = {}
        for lab, _, _ in runs:
            seen[lab] = seen.get(lab, 0) + 1
        count: dict[str, int] = {}
        for j, (lab, kind, res) in enumerate(runs):
            if seen[lab] > 1:
                count[lab] = count.get(lab, 0) + 1
                runs[j] = (f"{lab} ({count[lab]})", kind, res)
    if not runs:
        raise ValueError(f"results: {func} needs at least one result")
    return runs


def _run_colours(runs: list[tuple[str, str, Any]]) -> list[str]:
    """A colour per run: its kind's, or a spare one for a kind already drawn."""
    used: set[str] = set()
    out = []
    spare = 0
    for _, kind, _ in runs:
        if kind in _COLOURS and kind not in used:
            out.append(_COLOURS[kind])
        else:
            out.append(_SPARE_COLOURS[spare % len(_SPARE_COLOURS)])
            spare += 1
        used.add(kind)
    return out


#: How :func:`summary` writes a note on a bar: vertical, small, dark red, just above.
_BAR_NOTE: dict[str, Any] = dict(
    textcoords="offset points", rotation=90, ha="center", va="bottom", fontsize=7, color="darkred"
)
