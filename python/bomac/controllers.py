"""Controllers accepted by :func:`bomac.simulate`: the adaptive family of
docs/theory.md (BOMAL (43), OCM, MRAC), the fixed gains of (18)–(19) and any
LTI state-space controller.

Each controller keeps its constructor arguments (so it can be pickled, copied
with :meth:`replace`, or written to a case file) and builds its Rust law once,
on first use. Every design-family class (:class:`Bomac`, :class:`Ocm`,
:class:`Mrac`, :class:`Fixed`) accepts the whole set of :class:`Bomac`'s
arguments and ignores the ones it does not use, so switching controller is a
one-word change: ``bomac.Fixed(**kwargs)`` with the kwargs of a ``Bomac``.
"""

from __future__ import annotations

import copy
from typing import Any

import numpy as np

from . import _native
from ._checks import (
    LruCache,
    as_matrix,
    as_nonnegative,
    as_positive,
    cache_key,
    require_hurwitz,
    require_spd,
)
from ._design import Design, check_model, design, frozen_copy, lyapunov, matching_gains
from .equality import content_hash, values_equal
from .errors import invalid

__all__ = [
    "Controller",
    "Bomac",
    "Ocm",
    "Mrac",
    "Fixed",
    "StateSpaceController",
    "DESIGN_ARGUMENTS",
]

#: The arguments of the design family (those of :class:`Bomac`); the other
#: classes accept and ignore the ones they do not use.
DESIGN_ARGUMENTS = (
    "A",
    "B",
    "M",
    "eps",
    "Am",
    "Bm",
    "Q",
    "W",
    "Gamma_x",
    "Gamma_r",
    "Gamma_Omega",
    "Gamma_Lambda",
    "gamma",
    "kappa",
    "Lambda_hat0",
    "sign_Lambda",
    "theta_max",
    "lambda_bounds",
)


def _arguments(scope: dict[str, Any]) -> dict[str, Any]:
    """The design-family arguments among a constructor's ``locals()``, in the
    order of its signature.

    Called first thing in ``__init__``, when the only locals are the
    arguments, so the parameters are recorded as given without retyping the
    signature.
    """
    return {k: v for k, v in scope.items() if k in DESIGN_ARGUMENTS}


def _unused(cls: str, extra: dict[str, Any]) -> None:
    """Accepts the design-family arguments a class does not use; refuses others."""
    unknown = sorted(set(extra) - set(DESIGN_ARGUMENTS))
    if unknown:
        raise invalid(
            "controller",
            f"{cls} got unknown argument(s) {unknown}; the design "
            f"family takes {list(DESIGN_ARGUMENTS)}",
        )


#: Recently validated adaptation rates by their exact input: a sweep over γ or
#: κ rebuilds thousands of controllers whose Γs are the same, and the symmetry
#: and eigenvalue checks were most of the cost of each rebuild.
_GAIN_CACHE = LruCache(64)


def _gain(name: str, value: Any, size: int) -> np.ndarray:
    """An adaptation-rate matrix: symmetric positive definite, scalar = scalar·I."""
    key = cache_key((value,))

    def validate() -> np.ndarray:
        G = as_matrix(name, value, (size, size), identity_size=size)
        require_spd(name, G)
        return G

    G = _GAIN_CACHE.get_or_compute(None if key is None else (size, *key), validate)
    # Each controller gets its own read-only copy, as with cached designs.
    G = G.copy()
    G.setflags(write=False)
    return G


class Controller:
    """Base class: constructor arguments, sizes, and the cached Rust law.

    Not used directly: :class:`Bomac`, :class:`Ocm`, :class:`Mrac`,
    :class:`Fixed` and :class:`StateSpaceController` derive from it, and
    :func:`bomac.simulate` accepts any of them.

    Parameters
    ----------
    **params
        The subclass's constructor arguments, kept as given: :meth:`params`
        returns them, :meth:`replace` rebuilds from them, and they are readable
        as attributes (``ctrl.gamma``).

    Examples
    --------
    >>> import bomac
    >>> ctrl = bomac.presets.turbofan("slc").controller
    >>> isinstance(ctrl, bomac.Controller), ctrl.kind, ctrl.sizes
    (True, 'bomac', (2, 2, 2))
    >>> ctrl.params()["gamma"], ctrl.kappa
    (0.005, 0.005)
    """

    #: Short name used in reports and results.
    kind: str = "controller"

    #: Arguments that set nothing but a non-negative scalar attribute (name →
    #: attribute): :meth:`replace` changing only these copies the controller
    #: and checks just them, as the constructor would, and a sweep changes
    #: them in the Rust law's copy (``LawCore.with_scalars``, whose keywords
    #: are these names). A sweep over γ or κ builds thousands of controllers
    #: that share everything else.
    _SCALAR_ARGUMENTS: dict[str, str] = {}

    def __init__(self, **params: Any) -> None:
        self._params = params
        self._core_cache: _native.LawCore | None = None

    def params(self) -> dict[str, Any]:
        """The constructor arguments."""
        return dict(self._params)

    def replace(self, **changes: Any) -> Controller:
        """A copy with some constructor arguments changed.

        Examples
        --------
        >>> import bomac
        >>> case = bomac.presets.turbofan("slc")
        >>> case.controller.replace(gamma=0.01).gamma
        0.01
        """
        unknown = set(changes) - set(self._params)
        if unknown:
            raise invalid(
                "controller",
                f"has no field(s) {sorted(unknown)}; fields are {sorted(self._params)}",
            )
        checked = self._scalar_changes(changes)
        if checked is not None:
            return self._with_scalars(changes, checked)
        return type(self)(**{**self._params, **changes})

    def _scalar_changes(self, changes: dict[str, Any]) -> dict[str, float] | None:
        """``changes`` checked as the constructor checks them, if it sets some
        of :attr:`_SCALAR_ARGUMENTS` and nothing else; else None."""
        if not changes or not changes.keys() <= self._SCALAR_ARGUMENTS.keys():
            return None
        return {name: as_nonnegative(name, value) for name, value in changes.items()}

    def _core_with(self, changes: dict[str, Any]) -> _native.LawCore:
        """The Rust law of ``self.replace(**changes)``; where only
        :attr:`_SCALAR_ARGUMENTS` change, made from this one's in Rust (the
        same law, bit for bit) without a Python copy."""
        if not changes:
            return self._core()
        checked = self._scalar_changes(changes)
        if checked is None:
            return self.replace(**changes)._core()
        return self._core().with_scalars(**checked)

    def _with_scalars(self, changes: dict[str, Any], checked: dict[str, float]) -> Controller:
        """A copy with some of :attr:`_SCALAR_ARGUMENTS` changed (``changes``
        as given, ``checked`` their checked values) and its own read-only
        copies of the checked arrays and the design, as a rebuild would give
        it, without checking or designing them again."""
        new = copy.copy(self)
        new._params = {**self._params, **changes}
        new._core_cache = None
        for attr, value in list(vars(new).items()):
            if isinstance(value, np.ndarray):
                value = value.copy()
                value.setflags(write=False)
                setattr(new, attr, value)
            elif isinstance(value, Design):
                setattr(new, attr, frozen_copy(value))
        for name, value in checked.items():
            setattr(new, self._SCALAR_ARGUMENTS[name], value)
        return new

    @property
    def sizes(self) -> tuple[int, int, int]:
        """(n, m, q): states, actuator inputs, commands."""
        return tuple(self._core().sizes)  # type: ignore[return-value]

    def _build(self) -> _native.LawCore:  # pragma: no cover - overridden
        raise TypeError(f"{type(self).__name__} cannot be simulated")

    def _core(self) -> _native.LawCore:
        if self._core_cache is None:
            self._core_cache = self._build()
        return self._core_cache

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_core_cache"] = None
        return state

    def _contents(self) -> dict[str, Any]:
        """What equality and the hash compare: the validated, read-only
        parameters (not the arguments as given, which the caller may change)."""
        return {k: v for k, v in vars(self).items() if k not in ("_params", "_core_cache")}

    def __eq__(self, other: object) -> bool:
        """Equal when of the same class with equal validated parameters
        (NaN-aware, :mod:`bomac.equality`): the same law, whether a rate was
        given as s or as s·I; arguments a class ignores are not compared."""
        if not isinstance(other, Controller):
            return NotImplemented
        return type(self) is type(other) and values_equal(self._contents(), other._contents())

    def __hash__(self) -> int:
        # Immutable (read-only validated copies): a hash of the contents.
        return content_hash((type(self).__qualname__, self._contents()))

    def __getattr__(self, name: str) -> Any:
        params = self.__dict__.get("_params", {})
        if name in params:
            return params[name]
        raise AttributeError(f"{type(self).__name__!s} has no attribute {name!r}")

    def __repr__(self) -> str:
        return f"{type(self).__name__}()"


class _AdaptiveBase(Controller):
    """Shared pieces of the adaptive family."""

    design: Design
    #: The checked ``lambda_bounds`` (BOMAC's; None for the laws that do not
    #: estimate Λ̂).
    lambda_bounds_: tuple[float, ...] | None = None

    def _law(
        self,
        kind: str,
        a_c: np.ndarray,
        b_c: np.ndarray,
        eps_c: float,
        P: np.ndarray,
        U: np.ndarray,
        Gamma_Lambda: np.ndarray,
        gamma: float,
        kappa: float,
        Lambda_hat0: np.ndarray,
    ) -> _native.LawCore:
        d = self.design
        return _native.LawCore.adaptive(
            kind,
            am=d.Am,
            bm=d.Bm,
            a_c=a_c,
            b_c=b_c,
            eps_c=eps_c,
            k_x=d.K_x,
            k_r=d.K_r,
            p=P,
            u=U,
            gamma_x=self.Gamma_x_,
            gamma_r=self.Gamma_r_,
            gamma_omega=self.Gamma_Omega_,
            gamma_lambda=Gamma_Lambda,
            gamma=gamma,
            kappa=kappa,
            lambda_hat0=Lambda_hat0,
            theta_max=self.theta_max_,
            lambda_bounds=self.lambda_bounds_,
        )

    def _projection(self, theta_max: Any) -> None:
        self.theta_max_ = None if theta_max is None else as_positive("theta_max", theta_max)

    def _rates(self, Gamma_x: Any, Gamma_r: Any, Gamma_Omega: Any) -> None:
        n, m = self.design.B.shape
        q = self.design.Bm.shape[1]
        self.Gamma_x_ = _gain("Gamma_x", Gamma_x, n)
        self.Gamma_r_ = _gain("Gamma_r", Gamma_r, q)
        self.Gamma_Omega_ = _gain("Gamma_Omega", Gamma_Omega, n)


class Bomac(_AdaptiveBase):
    """The bi-objective optimal modification adaptive controller, BOMAL (43).

    Parameters
    ----------
    A, B, M, eps, Am, Bm, Q, W
        The nominal model and design weights, as in :func:`bomac.design`.
    Gamma_x, Gamma_r, Gamma_Omega, Gamma_Lambda : array_like or float
        Symmetric positive-definite adaptation rates (n×n, q×q, n×n, m×m);
        a scalar means scalar·I.
    gamma, kappa : float
        Modification parameters γ, κ ≥ 0.
    Lambda_hat0 : (m, m) array_like, optional
        Initial input-effectiveness estimate Λ̂(0) (default I).
    theta_max : float, optional
        Projection bound (an extension, off by default): ΔK_x, ΔK_r, Ω_P and
        Λ̂ − Λ̂(0) are each kept in a Frobenius ball of this radius at every
        sample (the derivative's outward part removed on the sphere, and the
        state put back onto it after any step that leaves it,
        docs/theory.md), which keeps the parameters bounded whatever the
        plant does (e.g. under actuator saturation). ``None`` is the paper's
        law; a run that never reaches the bound is that law's run, bit for bit.
    lambda_bounds : (lam_min, lam_max), optional
        Sign-preserving bound on Λ̂ (an extension, off by default), with
        0 < lam_min < lam_max: each diagonal entry Λ̂ᵢᵢ times the sign of
        Λ̂(0)ᵢᵢ is kept in [lam_min, lam_max] at every sample, so no estimate
        of an input's effectiveness changes sign (which would reverse that
        control direction) or grows past lam_max. The off-diagonal entries
        are not bounded. The magnitude of Λ̂(0)ᵢᵢ must lie in the interval. ``None``: no
        such bound. Only BOMAC estimates Λ̂: :class:`Ocm` and :class:`Mrac`
        accept and ignore it, as they do ``Gamma_Lambda``.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> case = bomac.presets.turbofan("slc", t_end=1.0)
    >>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt)
    >>> res.x.shape
    (1001, 2)
    """

    kind = "bomac"

    _SCALAR_ARGUMENTS = {"gamma": "gamma_", "kappa": "kappa_"}

    def __init__(
        self,
        A: Any,
        B: Any,
        M: Any,
        eps: Any,
        Am: Any,
        Bm: Any,
        Q: Any,
        W: Any,
        Gamma_x: Any,
        Gamma_r: Any,
        Gamma_Omega: Any,
        Gamma_Lambda: Any,
        gamma: Any,
        kappa: Any,
        Lambda_hat0: Any = None,
        theta_max: Any = None,
        lambda_bounds: Any = None,
    ) -> None:
        super().__init__(**_arguments(locals()))
        self._projection(theta_max)
        self.lambda_bounds_ = _pair("lambda_bounds", lambda_bounds)
        self.design = design(A, B, M, eps, Am, Bm, Q, W)
        m = self.design.B.shape[1]
        self._rates(Gamma_x, Gamma_r, Gamma_Omega)
        self.Gamma_Lambda_ = _gain("Gamma_Lambda", Gamma_Lambda, m)
        self.gamma_ = as_nonnegative("gamma", gamma)
        self.kappa_ = as_nonnegative("kappa", kappa)
        self.Lambda_hat0_ = (
            np.eye(m)
            if Lambda_hat0 is None
            else as_matrix("Lambda_hat0", Lambda_hat0, (m, m), identity_size=m)
        )
        self.Lambda_hat0_.setflags(write=False)
        if self.lambda_bounds_ is not None:
            # The Rust law checks the bounds (against Λ̂(0) too): build it
            # now, so a bad value fails here, not at the first run.
            self._core()

    def _build(self) -> _native.LawCore:
        d = self.design
        return self._law(
            "bomac",
            d.A_P,
            d.B_P,
            d.eps,
            d.P,
            d.U,
            self.Gamma_Lambda_,
            self.gamma_,
            self.kappa_,
            self.Lambda_hat0_,
        )


class Ocm(_AdaptiveBase):
    """The optimal control modification (24) on the reduced model.

    One adaptive gain Θᵀ = [Ω_Pᵀ − ΔK_x, −ΔK_r] on Φ = [x; r], with the sign
    of Λ known and no estimate of it, no predictor in the law, and the
    modification acting on the adaptive part of v only (docs/theory.md,
    "Adaptive laws")::

        Θ̇ = −ε Γ_Θ Φ [eᵀ P B_P sgnΛ − ε γ Φᵀ Θ B_Pᵀ P Aₘ⁻¹ B_P],  Γ_Θ = blockdiag(Γ_x, Γ_r)

    The gain is recorded as ``dK_x`` and ``dK_r`` (ΔK_x − Ω_Pᵀ is adapted as
    one matrix, so ``Omega_P`` stays 0); ``Lambda_hat`` reads sgnΛ. The
    predictor is still integrated, as a monitor, so ``x_hat`` and ``e_P`` are
    recorded. ``W``, ``Gamma_Omega``, ``Gamma_Lambda``, ``kappa``,
    ``Lambda_hat0`` and ``lambda_bounds`` are accepted (so a case can switch
    controllers) and unused: Λ̂ is the known sign here, never estimated, so it
    cannot change sign.

    Parameters
    ----------
    A, B, M, eps, Am, Bm, Q
        As in :func:`bomac.design`.
    Gamma_x, Gamma_r : array_like or float
        Adaptation rates, the blocks of Γ_Θ.
    gamma : float
        Modification parameter γ ≥ 0.
    sign_Lambda : (m,) or (m, m) array_like, optional
        sgnΛ, the known sign of each diagonal entry of Λ (default all +1):
        a vector of ±1 or a diagonal matrix of them.
    theta_max : float, optional
        Projection bound, as in :class:`Bomac`, on ΔK_x and ΔK_r.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", controller="ocm", t_end=8.0)
    >>> res = bomac.simulate(case.plant, case.controller, case.r, dt=case.dt)
    >>> res.Lambda_hat[-1].tolist(), float(abs(res.Omega_P).max())
    ([[1.0, 0.0], [0.0, 1.0]], 0.0)
    >>> bool(abs(res.dK_x[-1]).max() > 0)
    True
    """

    kind = "ocm"

    _SCALAR_ARGUMENTS = {"gamma": "gamma_"}

    def __init__(
        self,
        A: Any,
        B: Any,
        M: Any,
        eps: Any,
        Am: Any,
        Bm: Any,
        Q: Any,
        Gamma_x: Any,
        Gamma_r: Any,
        gamma: Any,
        sign_Lambda: Any = None,
        theta_max: Any = None,
        **unused: Any,
    ) -> None:
        _unused("Ocm", unused)
        super().__init__(**_arguments(locals()))
        self._projection(theta_max)
        # W only shapes U, which OCM never uses: Q stands in for it.
        self.design = design(A, B, M, eps, Am, Bm, Q, Q)
        n, m = self.design.B.shape
        # Γ_Ω has no role in (24); I keeps the shared rate check satisfied.
        self._rates(Gamma_x, Gamma_r, np.eye(n))
        self.gamma_ = as_nonnegative("gamma", gamma)
        self.sign_Lambda_ = _signs("sign_Lambda", sign_Lambda, m)

    def _build(self) -> _native.LawCore:
        d = self.design
        m = d.B.shape[1]
        return self._law(
            "ocm",
            d.A_P,
            d.B_P,
            d.eps,
            d.P,
            np.zeros_like(d.P),
            np.eye(m),
            self.gamma_,
            0.0,
            self.sign_Lambda_,
        )


def _pair(name: str, value: Any) -> tuple[float, ...] | None:
    """A sequence of numbers as a tuple of floats (None stays None); the Rust
    law checks that it is a pair and its values."""
    if value is None:
        return None
    try:
        raw = np.asarray(value)
        arr = None if raw.dtype.kind not in "iuf" else raw.astype(float)  # no bools, no text
    except (TypeError, ValueError):
        arr = None
    items = value if isinstance(value, (list, tuple)) else ()
    if arr is not None and any(isinstance(v, (bool, np.bool_)) for v in items):
        arr = None  # (True, 2) is not a pair of numbers
    if arr is None or arr.ndim != 1:
        raise invalid(name, f"must be a pair (lam_min, lam_max) of numbers, got {value!r}")
    return tuple(float(v) for v in arr)


def _signs(name: str, value: Any, m: int) -> np.ndarray:
    """A known sign per input, as the diagonal matrix sgnΛ (default I)."""
    if value is None:
        out = np.eye(m)
    else:
        arr = np.asarray(value, dtype=float)
        if arr.shape == (m,):
            arr = np.diag(arr)
        out = as_matrix(name, arr, (m, m))
        if np.any(out != np.diag(np.diag(out))) or not np.all(np.abs(np.diag(out)) == 1.0):
            raise invalid(
                name,
                f"must be a vector of ±1 or a diagonal matrix of them (the "
                f"known sign of each diagonal entry of Λ), got {arr.tolist()}",
            )
    out.setflags(write=False)
    return out


class Mrac(_AdaptiveBase):
    """Conventional MRAC that ignores the slow actuator (docs/theory.md, "Adaptive laws").

    The OCM structure with B in place of B_P, A in place of A_P, no ε factors,
    P from AmᵀP + PAm = −Q and Λ̂ = I. With ``gamma=0`` (the default) it is the
    textbook MRAC; γ > 0 adds the optimal-control modification term. The
    other arguments of :class:`Bomac` are accepted and unused, among them
    ``lambda_bounds``: Λ̂ = I is not estimated.

    Parameters
    ----------
    A, B, Am, Bm, Q
        Nominal model, reference model, Lyapunov weight.
    Gamma_x, Gamma_r, Gamma_Omega : array_like or float
        Adaptation rates.
    gamma : float, default 0
        Modification parameter.
    theta_max : float, optional
        Projection bound, as in :class:`Bomac`.

    Examples
    --------
    >>> import bomac
    >>> case = bomac.presets.turbofan("slc", controller="mrac", t_end=0.5)
    >>> case.controller.kind
    'mrac'
    """

    kind = "mrac"

    _SCALAR_ARGUMENTS = {"gamma": "gamma_"}

    def __init__(
        self,
        A: Any,
        B: Any,
        Am: Any,
        Bm: Any,
        Q: Any,
        Gamma_x: Any,
        Gamma_r: Any,
        Gamma_Omega: Any,
        gamma: Any = 0.0,
        theta_max: Any = None,
        **unused: Any,
    ) -> None:
        _unused("Mrac", unused)
        super().__init__(**_arguments(locals()))
        self._projection(theta_max)
        A_, B_, Am_, Bm_ = check_model(A, B, Am, Bm)
        n = A_.shape[0]
        Q_ = as_matrix("Q", Q, (n, n), identity_size=n)
        require_spd("Q", Q_)
        K_x, K_r, res = matching_gains(A_, B_, Am_, Bm_)
        P = lyapunov(Am_, Q_)
        m = B_.shape[1]
        # Only the fields MRAC uses are meaningful; the reduced model is unused.
        self.design = Design(
            A=A_,
            B=B_,
            M=-np.eye(m),
            eps=1.0,
            Am=Am_,
            Bm=Bm_,
            Q=Q_,
            W=Q_,
            A_P=A_,
            B_P=B_,
            K_x=K_x,
            K_r=K_r,
            P=P,
            U=np.zeros_like(P),
            B_pinv=np.linalg.pinv(B_),
            matching_residual=res,
        )
        for arr in (self.design.M, K_x, K_r, P, self.design.U, self.design.B_pinv):
            arr.setflags(write=False)
        self._rates(Gamma_x, Gamma_r, Gamma_Omega)
        self.gamma_ = as_nonnegative("gamma", gamma)

    def _build(self) -> _native.LawCore:
        d = self.design
        m = d.B.shape[1]
        return self._law("mrac", d.A, d.B, 1.0, d.P, d.U, np.eye(m), self.gamma_, 0.0, np.eye(m))


class StateSpaceController(Controller):
    """An LTI controller with input [r; x] and output v.

    ẋ_c = A_c x_c + B_c [r; x],  v = C_c x_c + D_c [r; x],  x_c(0) = 0.

    Parameters
    ----------
    A_c : (k, k) array_like
        Controller state matrix (k may be 0: pass ``np.zeros((0, 0))``).
    B_c : (k, q + n) array_like
    C_c : (m, k) array_like
    D_c : (m, q + n) array_like
    Am, Bm : array_like
        Reference model, used only to record x_m and e = x_m − x so results are
        comparable with the adaptive controllers.
    name : str, optional
        Label used in reports.

    Examples
    --------
    >>> import numpy as np, bomac
    >>> K = bomac.StateSpaceController(np.zeros((0, 0)), np.zeros((0, 2)), np.zeros((1, 0)),
    ...                                [[1.0, -2.0]], Am=[[-1.0]], Bm=[[1.0]])
    >>> K.sizes
    (1, 1, 1)
    """

    kind = "statespace"

    def __init__(
        self, A_c: Any, B_c: Any, C_c: Any, D_c: Any, Am: Any, Bm: Any, name: str | None = None
    ) -> None:
        super().__init__(A_c=A_c, B_c=B_c, C_c=C_c, D_c=D_c, Am=Am, Bm=Bm, name=name)
        self.Am_ = as_matrix("Am", Am)
        n = self.Am_.shape[0]
        self.Am_ = as_matrix("Am", Am, (n, n))
        require_hurwitz("Am", self.Am_)
        self.Bm_ = as_matrix("Bm", Bm, (n, None))
        q = self.Bm_.shape[1]
        self.A_c_ = as_matrix("A_c", A_c, allow_empty=True)
        k = self.A_c_.shape[0]
        self.A_c_ = as_matrix("A_c", A_c, (k, k), allow_empty=True)
        self.D_c_ = as_matrix("D_c", D_c, (None, q + n))
        m = self.D_c_.shape[0]
        self.B_c_ = as_matrix("B_c", B_c, (k, q + n), allow_empty=True)
        self.C_c_ = as_matrix("C_c", C_c, (m, k), allow_empty=True)
        self.label = name or "statespace"

    def _build(self) -> _native.LawCore:
        return _native.LawCore.state_space(
            self.A_c_, self.B_c_, self.C_c_, self.D_c_, self.Am_, self.Bm_
        )


class Fixed(StateSpaceController):
    """The fixed-gain controller v = K_x x + K_r r of (18)–(19).

    Parameters
    ----------
    A, B, Am, Bm
        Nominal model and reference model; K_x, K_r solve B K_x = Am − A,
        B K_r = Bm (least squares when B is not square).

    Examples
    --------
    >>> import numpy as np, bomac
    >>> K = bomac.Fixed(A=-np.eye(2), B=np.eye(2), Am=-3 * np.eye(2), Bm=3 * np.eye(2))
    >>> K.K_x.tolist()
    [[-2.0, 0.0], [0.0, -2.0]]
    """

    kind = "fixed"

    def __init__(self, A: Any, B: Any, Am: Any, Bm: Any, **unused: Any) -> None:
        _unused("Fixed", unused)
        A_, B_, Am_, Bm_ = check_model(A, B, Am, Bm)
        K_x, K_r, _ = matching_gains(A_, B_, Am_, Bm_)
        m = B_.shape[1]
        n, q = Bm_.shape
        super().__init__(
            np.zeros((0, 0)),
            np.zeros((0, q + n)),
            np.zeros((m, 0)),
            np.hstack([K_r, K_x]),
            Am_,
            Bm_,
            name="fixed",
        )
        self._params = dict(A=A, B=B, Am=Am, Bm=Bm)
        self.K_x, self.K_r = K_x, K_r
