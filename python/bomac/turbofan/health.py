"""Monte Carlo of engine health: the nonlinear turbofan with its fan and HPC
efficiency and flow capacity drawn per case, flown under one fixed
controller, as a :func:`bomac.sweep`.

The health factors are the engine model's multipliers on the component maps
(docs/engine.md, "Engine health"): 1.0 is a new engine; a factor 0.97 is the
3 % loss of :data:`bomac.engine.DEGRADED`. Each draw is trimmed at its own
design fan speed (x = 0 is every draw's own steady state), so a case differs
from the healthy engine in how it responds, not in where it starts.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from .._checks import as_int
from .._sweep import LazyCases, SweepResult
from ..errors import invalid
from ..monte_carlo import sweep_draws
from .engine import HEALTHY, EnginePlant, check_factors

__all__ = ["HEALTH_RANGE", "HealthDraws", "health_monte_carlo"]

#: Range of each health factor drawn (ours): from a new engine (1.0) to the
#: 3 % efficiency and flow-capacity loss of ``DEGRADED``, the engine model's
#: worn engine (docs/engine.md). Each factor is drawn uniformly and
#: independently.
HEALTH_RANGE: Mapping[str, tuple[float, float]] = MappingProxyType(
    {name: (0.97, 1.0) for name in HEALTHY}
)


def _check_range(health_range: Any) -> dict[str, tuple[float, float]]:
    """``health_range`` as {factor: (low, high)}, 0 < low <= high, finite; the
    factors not named are not drawn (kept at 1.0)."""
    if not isinstance(health_range, Mapping) or not health_range:
        raise invalid(
            "health_range",
            f"must be a non-empty dict of factor -> (low, high), factors {sorted(HEALTHY)}",
        )
    check_factors("health_range", health_range)
    out = {}
    for name in HEALTHY:  # the engine's factor order, whatever the caller's
        if name not in health_range:
            continue
        lohi = np.asarray(health_range[name], dtype=float)
        if lohi.shape != (2,) or not np.all(np.isfinite(lohi)) or not 0 < lohi[0] <= lohi[1]:
            raise invalid(
                "health_range",
                f"{name!r} must be (low, high) with 0 < low <= high, finite, "
                f"got {health_range[name]!r}",
            )
        out[name] = (float(lohi[0]), float(lohi[1]))
    return out


class HealthDraws(LazyCases):
    """Seeded draws of the engine's health factors, one ``plant.health`` dict
    per case; the result's params hold one column per factor drawn,
    ``plant.health.<factor>``.

    Draw i takes its factors in the engine's order (fan_eff, fan_flow,
    hpc_eff, hpc_flow; those in ``health_range`` only), uniform in their
    ranges, from one ``numpy.random.default_rng(seed)``: 1,000 draws are
    4,000 numbers, kept as they are. Factors not drawn keep their value in
    ``base`` (the case's engine).

    Examples
    --------
    >>> draws = HealthDraws(4, seed=1, health_range={"fan_eff": (0.9, 1.0)})
    >>> len(draws), sorted(draws[0]["plant.health"]), draws.column_names()
    (4, ['fan_eff'], ['plant.health.fan_eff'])
    >>> HealthDraws(1, 1, {"fan_eff": (0.9, 0.9)}, base={"hpc_eff": 0.95})[0]
    {'plant.health': {'hpc_eff': 0.95, 'fan_eff': 0.9}}
    >>> bool(0.9 <= draws.column("plant.health.fan_eff").min() <= 1.0)
    True
    """

    # Every factor lies in a checked positive range, but a draw can still be
    # an engine that cannot be trimmed: each case is built before the run.
    valid_by_construction = False

    def __init__(
        self,
        n: int,
        seed: int,
        health_range: Any = HEALTH_RANGE,
        base: Mapping[str, float] | None = None,
    ):
        ranges = _check_range(health_range)
        self._names = list(ranges)
        # A factor not drawn keeps the base engine's value (a partial health
        # dict would reset it to a new engine's 1.0).
        self._base = {} if base is None else {k: float(v) for k, v in base.items()}
        rng = np.random.default_rng(as_int("seed", seed, minimum=0))
        low, high = (np.array([r[k] for r in ranges.values()]) for k in (0, 1))
        self._values = rng.uniform(low, high, size=(as_int("n", n, minimum=1), len(ranges)))
        self._values.setflags(write=False)

    def __len__(self) -> int:
        return int(self._values.shape[0])

    def case(self, i: int) -> dict[str, Any]:
        drawn = dict(zip(self._names, self._values[i].tolist()))
        return {"plant.health": {**self._base, **drawn}}

    def column_names(self) -> list[str]:
        return [f"plant.health.{name}" for name in self._names]

    def columns(self) -> dict[str, np.ndarray]:
        return {c: self._values[:, j] for j, c in enumerate(self.column_names())}


def health_monte_carlo(
    case: Any,
    n: int,
    seed: int,
    health_range: Mapping[str, tuple[float, float]] = HEALTH_RANGE,
    workers: int | None = None,
    progress: bool = True,
    executor: Any = None,
    **sweep_kw: Any,
) -> SweepResult:
    """Monte Carlo of engine health on a nonlinear turbofan case.

    Each of ``n`` draws replaces the case's engine by one with its health
    factors drawn uniformly in ``health_range`` (default
    :data:`HEALTH_RANGE`: each of fan and HPC efficiency and flow capacity
    in [0.97, 1.0], from a new engine to ``DEGRADED``), trimmed at its own
    design fan speed and flown over the case's mission under the case's
    controller, unchanged: a study of one controller's robustness to wear.
    A draw the engine cannot fly (a surge margin below zero, a flame-out)
    stops with ``diverged`` set and its time in ``diverged_t``.

    Parameters
    ----------
    case : TurbofanCase
        A nonlinear case (``bomac.presets.turbofan(..., plant="nonlinear")``).
    n : int
        Number of draws.
    seed : int
        Seed of ``numpy.random.default_rng``.
    health_range : dict, optional
        ``factor -> (low, high)`` for the factors to draw; factors left out
        stay at the case's engine's own.
    workers, progress, executor, **sweep_kw
        Passed to :func:`bomac.sweep`.

    Returns
    -------
    SweepResult
        ``params`` holds ``plant.health.<factor>`` per draw.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", plant="nonlinear", t_end=0.2)
    >>> mc = bomac.presets.health_monte_carlo(case, n=2, seed=3, progress=False)
    >>> len(mc), sorted(mc.params)[0], mc.metrics["MAE"].shape
    (2, 'plant.health.fan_eff', (2, 2))
    """
    plant = case.plant
    if not isinstance(plant, EnginePlant):
        raise invalid(
            "case",
            f"health_monte_carlo draws the nonlinear engine's health; case.plant is a "
            f"{type(plant).__name__} (use bomac.presets.turbofan(..., plant='nonlinear'), "
            f"or bomac.monte_carlo for the linear model)",
        )
    draws = HealthDraws(n, seed, health_range, base=plant.health)
    return sweep_draws(case, draws, workers, progress, executor, **sweep_kw)
