"""Monte Carlo robustness studies: seeded random draws of the true plant, run
as a :func:`bomac.sweep`.

The draws are not stored: the generator's state is kept at the start of every
block of draws, and a block is drawn again (the same numbers) when a chunk of
the study, or a column of the result, needs it. A study of 200,000 draws so
holds a few hundred generator states instead of 200,000 plants.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from ._checks import LruCache, as_array, as_int, as_nonnegative
from ._sweep import LazyCases, SweepResult, sweep
from .errors import invalid
from .plant import Plant

__all__ = ["monte_carlo"]

#: Draws per block: the unit drawn again on demand (one generator state kept per block).
DRAW_BLOCK = 256


def _random_omega(
    rng: np.random.Generator,
    A: np.ndarray,
    B: np.ndarray,
    Lam: np.ndarray,
    bound: float,
    max_tries: int = 1000,
) -> np.ndarray:
    """A random Ω* with entries within ±bound·‖B⁺A‖ and A + BΛΩ*ᵀ Hurwitz."""
    n, m = B.shape
    size = bound * float(np.linalg.norm(np.linalg.pinv(B) @ A, 2))
    for _ in range(max_tries):
        omega = rng.uniform(-size, size, (n, m))
        if np.max(np.linalg.eigvals(A + B @ Lam @ omega.T).real) < 0:
            return omega
    raise invalid(
        "omega_bound", f"no Hurwitz A + BΩ*ᵀ found in {max_tries} draws; use a smaller bound"
    )


class PlantDraws(LazyCases):
    """Seeded draws of the true plant, (s·A, s·B, Ω*, ε) per draw, made again
    from the generator's state at the start of their block when read.

    Draw i takes its scale s (only with a ``scale_range``; else s = 1 and no
    number is drawn), then Ω* (redrawn until A + BΛΩ*ᵀ is Hurwitz, so a draw
    uses a varying count of numbers), then ε, from one generator in order;
    blocks are therefore found by drawing everything once, here.

    Examples
    --------
    >>> import bomac
    >>> plant = bomac.presets.turbofan("slc").plant
    >>> draws = PlantDraws(np.random.default_rng(1), plant, 600, 0.3, (0.05, 0.1), (0.5, 1.0))
    >>> len(draws), len(draws._states), sorted(draws[599])
    (600, 3, ['plant.A', 'plant.B', 'plant.Omega', 'plant.eps'])
    >>> bool(np.array_equal(draws[300]["plant.Omega"], draws.column("plant.Omega")[300]))
    True
    """

    NAMES = ("plant.A", "plant.B", "plant.Omega", "plant.eps")

    # s > 0 scales a checked plant, Ω* is finite and ε lies in a checked
    # positive range: no draw can fail to build.
    valid_by_construction = True

    def __init__(
        self,
        rng: np.random.Generator,
        base: Plant,
        n: int,
        omega_bound: float,
        eps_range: tuple[float, float],
        scale_range: tuple[float, float] | None,
    ):
        self.A, self.B, self.Lambda = base.A, base.B, base.Lambda
        self._n, self._bound = n, omega_bound
        self._eps_range, self._scale_range = eps_range, scale_range
        self._bits_type = type(rng.bit_generator)
        self._per_block = DRAW_BLOCK
        self._states: list[Mapping[str, Any]] = []
        self._blocks = LruCache(4)
        # Every draw once a column is read (the caller asked for them all).
        self._all: tuple[np.ndarray, ...] | None = None
        for start in range(0, n, self._per_block):
            self._states.append(rng.bit_generator.state)
            self._draw(rng, min(self._per_block, n - start))

    def _draw(self, rng: np.random.Generator, count: int) -> tuple[np.ndarray, ...]:
        """The next ``count`` draws of ``rng``: (scales, Ω*, ε), a row each."""
        scales, eps = np.empty(count), np.empty(count)
        omega = np.empty((count, *self.B.shape))
        for i in range(count):
            s = 1.0 if self._scale_range is None else rng.uniform(*self._scale_range)
            omega[i] = _random_omega(rng, s * self.A, s * self.B, self.Lambda, self._bound)
            eps[i] = rng.uniform(*self._eps_range)
            scales[i] = s
        return scales, omega, eps

    def _block(self, k: int) -> tuple[np.ndarray, ...]:
        """(scales, Ω*, ε) of block k, drawn again from its kept state."""
        size = self._per_block
        if self._all is not None:
            return tuple(a[k * size : (k + 1) * size] for a in self._all)

        def redraw() -> tuple[np.ndarray, ...]:
            bits = self._bits_type()
            bits.state = self._states[k]
            return self._draw(np.random.Generator(bits), min(size, self._n - k * size))

        return self._blocks.get_or_compute((k,), redraw)

    def __len__(self) -> int:
        return self._n

    def case(self, i: int) -> dict[str, Any]:
        scales, omega, eps = self._block(i // self._per_block)
        j = i % self._per_block
        s = scales[j]
        return dict(zip(self.NAMES, (s * self.A, s * self.B, omega[j], eps[j])))

    def column_names(self) -> list[str]:
        return [*self.NAMES, "scale"]

    def column(self, name: str) -> np.ndarray:
        if name not in self.column_names():
            raise KeyError(name)
        if self._all is None:
            parts = [self._block(k) for k in range(len(self._states))]
            self._all = tuple(np.concatenate([p[at] for p in parts]) for at in range(3))
            for arr in self._all:
                arr.setflags(write=False)  # the columns handed out are the draws themselves
        scales, omega, eps = self._all
        if name in ("plant.A", "plant.B"):
            base = self.A if name == "plant.A" else self.B
            return scales[:, None, None] * base
        return {"scale": scales, "plant.Omega": omega, "plant.eps": eps}[name]

    def columns(self) -> dict[str, np.ndarray]:
        return {name: self.column(name) for name in self.column_names()}

    def __getstate__(self) -> dict[str, Any]:
        # The block cache holds a lock (which does not pickle) and is cheap to refill.
        return {k: v for k, v in self.__dict__.items() if k != "_blocks"}

    def __setstate__(self, state: dict[str, Any]) -> None:
        self.__dict__.update(state)
        self._blocks = LruCache(4)


def _positive_range(name: str, value: Any) -> tuple[float, float]:
    """(low, high) with 0 < low <= high, both finite."""
    arr = as_array(name, value)
    if arr.shape != (2,):
        raise invalid(name, f"must be a (low, high) pair, got {value!r}")
    lo, hi = float(arr[0]), float(arr[1])
    if not 0 < lo <= hi:
        raise invalid(name, f"must satisfy 0 < low <= high, got {value!r}")
    return lo, hi


def monte_carlo(
    case: Any,
    n: int,
    seed: int,
    omega_bound: float = 0.3,
    eps_range: tuple[float, float] | None = None,
    scale_range: tuple[float, float] | None = None,
    workers: int | None = None,
    progress: bool = True,
    executor: Any = None,
    **sweep_kw: Any,
) -> SweepResult:
    """Monte Carlo robustness study of a case, on top of :func:`sweep`.

    Each draw (seeded, reproducible) changes the true plant only, relative to
    the case's own plant, with the uncertainty of the paper's plant model (1)
    and actuator (2):

    - a matched uncertainty Ω* with entries uniform in ±omega_bound·‖B⁺A‖₂,
      redrawn until A + BΛΩ*ᵀ is Hurwitz;
    - an actuator degradation ε uniform in ``eps_range`` (default: from half
      the case's ε to its ε);
    - only when ``scale_range`` is given, first of all, a scale s uniform in
      it applied to A and B (s·A, s·B; Ω*'s bound is then of the scaled
      ones). The paper's turbofan draws the flight-condition similarity s ∈
      (0.5, 1) of its section IV this way: pass
      ``**bomac.presets.TURBOFAN_DRAW``. No other plant scales by default.

    in that order, from one ``numpy.random.default_rng(seed)``.

    Parameters
    ----------
    case : Case or any object with plant, controller, r, dt, design_x
    n : int
        Number of draws.
    seed : int
        Seed of ``numpy.random.default_rng``.
    omega_bound : float, default 0.3
        Bound of Ω*'s entries, a fraction of ‖B⁺A‖₂; 0 draws Ω* = 0.
    eps_range : (low, high), optional
        Range of the true ε; default (ε/2, ε) of the case's plant. ``(ε, ε)``
        keeps the actuator.
    scale_range : (low, high), optional
        Range of the scale s of A and B; default none (s = 1, nothing drawn).
    workers, progress, executor, **sweep_kw
        Passed to :func:`sweep`.

    Returns
    -------
    SweepResult
        ``params`` holds ``plant.A``, ``plant.B``, ``plant.Omega``, ``plant.eps``
        and ``scale`` per draw (each made when first read; ``scale`` is 1
        without a ``scale_range``).

    Examples
    --------
    Your own plant: the draws are its matched uncertainty and actuator only.

    >>> import numpy as np, bomac
    >>> A, B = np.array([[-1.0, 0.5], [0.0, -2.0]]), np.array([[1.0], [0.5]])
    >>> Am, Bm = bomac.reference_model(A, B, [[1.0, 0.0]], poles=[-3.0, -4.0])
    >>> t, r = bomac.commands.step(dt=0.01, t_end=2.0, t_step=0.1, amplitude=0.1)
    >>> case = bomac.Case(plant=bomac.Plant(A=A, B=B, M=-20.0, eps=0.1, C=[[1.0, 0.0]]),
    ...                   controller=bomac.Fixed(A=A, B=B, Am=Am, Bm=Bm), dt=0.01, t=t, r=r)
    >>> mc = bomac.monte_carlo(case, n=4, seed=1, progress=False)
    >>> mc.params["scale"].tolist(), bool(np.all(mc.params["plant.A"] == A))
    ([1.0, 1.0, 1.0, 1.0], True)

    The paper's turbofan, with its flight-condition scale:

    >>> case = bomac.presets.turbofan("slc", t_end=0.5)
    >>> a = bomac.monte_carlo(case, n=4, seed=1, progress=False, **bomac.presets.TURBOFAN_DRAW)
    >>> b = bomac.monte_carlo(case, n=4, seed=1, progress=False, **bomac.presets.TURBOFAN_DRAW)
    >>> bool((a.metrics["MAE"] == b.metrics["MAE"]).all()), bool(a.params["scale"].min() < 1)
    (True, True)
    """
    n = as_int("n", n, minimum=1)
    seed = as_int("seed", seed, minimum=0)
    omega_bound = as_nonnegative("omega_bound", omega_bound)
    base = case.plant
    if not isinstance(base, Plant):
        # Every draw scales A and B and draws Ω* (the matched uncertainty of
        # the linear plant (1)): a FunctionPlant or an engine has neither.
        raise invalid(
            "case",
            f"monte_carlo draws s·A, s·B (scale_range) and Ω* (omega_bound) of a linear "
            f"bomac.Plant; case.plant is a {type(base).__name__}, which has no A, B or Ω. "
            f"Study it with bomac.sweep(..., cases=[...]) of your own draws "
            f"(e.g. 'plant.eps')",
        )
    if eps_range is None:
        eps_range = (0.5 * base.eps, base.eps)
    eps_lohi = _positive_range("eps_range", eps_range)
    scale_lohi = None if scale_range is None else _positive_range("scale_range", scale_range)
    draws = PlantDraws(np.random.default_rng(seed), base, n, omega_bound, eps_lohi, scale_lohi)
    return sweep_draws(case, draws, workers, progress, executor, **sweep_kw)


def sweep_draws(
    case: Any,
    draws: LazyCases,
    workers: int | None,
    progress: bool,
    executor: Any,
    **sweep_kw: Any,
) -> SweepResult:
    """A study's draws of ``case`` run as a :func:`sweep` of its plant,
    controller, command and step, its indices scaled and named as the case's
    own (``design_x``, ``output_names``) unless ``sweep_kw`` says otherwise."""
    sweep_kw.setdefault("scale", getattr(case, "design_x", None))
    sweep_kw.setdefault("output_names", getattr(case, "output_names", None))
    return sweep(
        case.plant,
        case.controller,
        case.r,
        case.dt,
        cases=draws,
        workers=workers,
        progress=progress,
        executor=executor,
        **sweep_kw,
    )
