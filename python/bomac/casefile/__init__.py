"""Case files: a whole run (plant, controller, command) in one TOML file.

``bomac run --config case.toml`` and :func:`load_case` read them; the result
is a :class:`Case`, which behaves like :class:`bomac.presets.TurbofanCase`
(``case.plant``, ``case.controller``, ``case.dt``, ``case.t``, ``case.r``,
``case.simulate()``, ...) for any plant and controller.

Schema
------
Five tables; ``[output]`` is optional, the others are required. Matrices are
nested lists, one inner list per row; integers are accepted wherever numbers
are. Where the Python API accepts a scalar for a matrix (M, Q, W, every Γ,
Lambda, Lambda_hat0) the file may give one too, meaning scalar·I.

``[case]``
    ``dt`` (s, > 0) and ``t_end`` (s, a whole number of steps ``dt``) are
    required. Optional: ``name`` (default: the file's stem; it becomes
    ``case.condition``), ``hold`` (``"linear"``, the default, or ``"zero"``:
    the command inside a step, as in :func:`bomac.simulate`) and ``x0``
    (initial state, default 0).
``[plant]``
    The *true* plant, :class:`bomac.Plant`: ``A``, ``B``, ``M``, ``eps``
    required; ``Omega`` (matched uncertainty Ω*, default 0) and ``Lambda``
    (input effectiveness, default I) optional, and so is ``C`` (the output
    matrix, one row per command; default I, which needs as many commands as
    states), and so are the plant's extension keywords (actuator limits ``u_min``,
    ``u_max``, ``u_rate``, where TOML's ``inf`` / ``-inf`` mean no limit; sensor noise
    ``noise_std``, ``noise_seed``).
``[controller]``
    ``kind`` selects the class; the other keys are that class's constructor
    arguments, with the names of the Python API (required unless a default is shown;
    the adaptive kinds also take the optional projection bound ``theta_max``, and
    ``"bomac"`` the optional bound on Λ̂, ``lambda_bounds = [lam_min, lam_max]``):

    ================  ========================================================
    ``"bomac"``       A, B, M, eps, Am, Bm, Q, W, Gamma_x, Gamma_r, Gamma_Omega,
                      Gamma_Lambda, gamma, kappa, Lambda_hat0 (default I)
    ``"ocm"``         A, B, M, eps, Am, Bm, Q, Gamma_x, Gamma_r, gamma,
                      sign_Lambda (default all +1)
    ``"mrac"``        A, B, Am, Bm, Q, Gamma_x, Gamma_r, Gamma_Omega,
                      gamma (default 0)
    ``"fixed"``       A, B, Am, Bm
    ``"statespace"``  D_c, Am, Bm; A_c, B_c, C_c (omit them, or write ``[]``,
                      for a static controller v = D_c [r; x], which TOML cannot
                      write as 0×k matrices); name (default "statespace")
    ================  ========================================================

    A, B, M, eps here are the controller's *design model*; they may differ
    from ``[plant]`` (that is the point of adaptive control).
``[command]``
    Either the turbofan mission of :func:`bomac.presets.mission`,
    ``mission = "turbofan"`` with optional ``idle`` (the idle command, one
    value per command; default the plant's own idle, its steady state with
    the first output at −0.30 and the second input at trim,
    :func:`bomac.presets.idle_command`) and ``breakpoints`` (the
    four times of the ramps, s; default 5, 10, 20, 25, scaled by t_end/30 when
    t_end < 30);
    or explicit knots ``t = [...]`` (s, strictly increasing, from 0 to
    ``t_end``) and ``r = [[...], ...]`` (one row per knot, one column per
    command; a flat list when there is one command), linearly interpolated
    onto the grid 0, dt, ..., t_end. For a step, use a ramp one ``dt`` long.
``[output]``
    Optional, for indices and plots in physical units: ``names`` (one string
    per tracked output y = C x, default y1, y2, ...), ``units`` (default
    normalised), ``design_values`` (output scale, > 0, default 1),
    ``trim_values`` (each output's physical value at the trim, default 0:
    physical value = trim + scale·y), ``reference_values`` (what
    percentages are of, > 0, default the scale), ``input_names`` (default
    u1, u2, ...), ``input_units``, ``input_design_values`` (default 1),
    ``input_trim_values`` (default 0) and ``input_reference_values``.

The allowed keys are read from the constructors' signatures, so a keyword
added to :class:`bomac.Plant` or a controller class is a case-file key too.
Any other key or table is an error. Every error is a
:class:`bomac.InvalidInputError` (a ``ValueError``) whose message starts with
the file, the line of the offending key (or of its table, for a missing key)
and the dotted key, then says what is wrong, e.g.::

    case.toml:27: controller.Gamma_x: must be positive definite; smallest eigenvalue is -1

Full example (the paper's case, its section IV, as in ``examples/turbofan_slc.toml``
of the repository)::

    [case]
    name = "turbofan-slc"
    dt = 0.001                  # s
    t_end = 30.0                # s
    hold = "linear"
    x0 = [0.0, 0.0]

    [plant]                     # the true plant
    A = [[-6.5499, 5.5686],
         [0.1298, -3.7204]]
    B = [[0.4829, 1.9816],
         [0.6643, -0.01428]]
    M = [[-20.0, 0.0], [0.0, -20.0]]
    eps = 0.1
    # Omega = [[0.0, 0.0], [0.0, 0.0]]
    # Lambda = [[1.0, 0.0], [0.0, 1.0]]

    [controller]
    kind = "bomac"
    A = [[-6.5499, 5.5686], [0.1298, -3.7204]]
    B = [[0.4829, 1.9816], [0.6643, -0.01428]]
    M = [[-20.0, 0.0], [0.0, -20.0]]
    eps = 0.1
    Am = [[-10.0, 0.0], [0.0, -10.0]]
    Bm = [[10.0, 0.0], [0.0, 10.0]]
    Q = [[10.0, 0.0], [0.0, 10.0]]
    W = [[1850.0, 0.0], [0.0, 1850.0]]
    Gamma_x = [[100.0, 0.0], [0.0, 100.0]]
    Gamma_r = 100.0             # scalar = 100·I
    Gamma_Omega = [[1000.0, 0.0], [0.0, 50.0]]
    Gamma_Lambda = [[45.0, 0.0], [0.0, 673.0]]
    gamma = 0.005
    kappa = 0.005

    [command]
    mission = "turbofan"
    # idle = [-0.30, -0.2409]   # default: the plant's own idle, computed
    breakpoints = [5.0, 10.0, 20.0, 25.0]
    # or instead: t = [0.0, 5.0, 10.0, 30.0]
    #             r = [[0.0, 0.0], [0.0, 0.0], [-0.3, -0.2409], [-0.3, -0.2409]]

    [output]
    names = ["N_f", "N_c"]
    design_values = [10065.0, 12832.0]      # rpm
    trim_values = [10065.0, 12832.0]        # trim = full thrust: design·(1 + y)
    units = ["rpm", "rpm"]
    input_names = ["W_f", "A_8"]
    input_units = ["kg/s", "m²"]
    input_design_values = [1.144, 0.298058]
    input_trim_values = [1.144, 0.298058]

``tomllib`` (Python ≥ 3.11) reads the file; on Python 3.10 the ``tomli``
package stands in for it.
"""

from __future__ import annotations

from pathlib import Path

from ..case import Case
from ..errors import InvalidInputError
from .build import _build_case
from .scanner import MAX_CASE_FILE_BYTES, parse
from .schema import CONTROLLER_KINDS, _Context, _located

__all__ = ["Case", "load_case", "loads_case", "CONTROLLER_KINDS"]


def load_case(path: str | Path) -> Case:
    """Read a case file (TOML; schema in :mod:`bomac.casefile`).

    Parameters
    ----------
    path : str or path-like
        The file. Its stem is the case's name unless ``[case] name`` is given.

    Returns
    -------
    Case
        Plant, controller, time grid and command, ready for ``case.simulate()``.

    Raises
    ------
    InvalidInputError
        The file cannot be read, is not valid TOML, or a value is wrong; the
        message gives the file, the line and the dotted key.

    Examples
    --------
    From the repository's root:

    >>> import bomac.casefile
    >>> case = bomac.casefile.load_case("examples/turbofan_slc.toml")  # doctest: +SKIP
    >>> case.controller.kind, case.r.shape  # doctest: +SKIP
    ('bomac', (30001, 2))
    """
    source = str(path)
    try:
        with open(path, "rb") as fh:  # at most one byte past the cap: /dev/zero ends too
            data = fh.read(MAX_CASE_FILE_BYTES + 1)
    except OSError as exc:
        raise _located(
            InvalidInputError(f"{source}: cannot read case file: {exc.strerror or exc}"),
            source,
            None,
            None,
        ) from exc
    try:
        # utf-8-sig: a byte-order mark (as some Windows editors write) is not TOML syntax.
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise _located(
            InvalidInputError(f"{source}: case file is not UTF-8 text ({exc})"), source, None, None
        ) from None
    return loads_case(text, source=source)


def loads_case(text: str, source: str = "<string>") -> Case:
    """Read a case from TOML text (schema in :mod:`bomac.casefile`).

    Parameters
    ----------
    text : str
        The case file's contents.
    source : str, optional
        Name used in error messages (and, unless it is ``"<...>"``, its stem
        is the default case name).

    Returns
    -------
    Case

    Raises
    ------
    InvalidInputError
        Not valid TOML, unknown or missing key, or a bad value; the message
        starts with ``source:line: dotted.key:``, and the error's ``source``,
        ``line`` (int, or None when no line applies) and ``key`` (dotted, or
        None) attributes say the same.

    Examples
    --------
    >>> import bomac.casefile
    >>> text = '''
    ... [case]
    ... name = "first-order"
    ... dt = 0.01
    ... t_end = 2.0
    ...
    ... [plant]
    ... A = [[-1.0]]
    ... B = [[1.0]]
    ... M = -20.0
    ... eps = 0.1
    ...
    ... [controller]
    ... kind = "bomac"
    ... A = [[-1.0]]
    ... B = [[1.0]]
    ... M = -20.0
    ... eps = 0.1
    ... Am = [[-2.0]]
    ... Bm = [[2.0]]
    ... Q = 1.0
    ... W = 1.0
    ... Gamma_x = 1.0
    ... Gamma_r = 1.0
    ... Gamma_Omega = 1.0
    ... Gamma_Lambda = 1.0
    ... gamma = 0.0
    ... kappa = 0.0
    ...
    ... [command]
    ... t = [0.0, 1.0, 2.0]
    ... r = [0.0, 0.1, 0.1]
    ... '''
    >>> case = bomac.casefile.loads_case(text)
    >>> case.condition, case.r.shape, float(case.r[50, 0])
    ('first-order', (201, 1), 0.05)
    >>> try:
    ...     bomac.casefile.loads_case(text.replace("Gamma_x = 1.0", "Gamma_x = -1.0"))
    ... except bomac.InvalidInputError as exc:
    ...     print(exc)
    <string>:23: controller.Gamma_x: must be positive definite; smallest eigenvalue is -1
    """
    doc, lines = parse(text, source)
    return _build_case(_Context(source, lines), doc)
