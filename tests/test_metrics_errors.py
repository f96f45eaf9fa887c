"""Every refusal of bomac.metrics: the error class, the argument it names
(``err.name``) and what its message says, so a wrong name or a lost message
is a test failure rather than a silent change."""

import numpy as np
import pytest

import bomac
import bomac.metrics as metrics

T = np.linspace(0.0, 1.0, 11)
R = np.zeros((11, 2))
Y = R + 0.01
DV = [10065.0, 12832.0]


def _indices(**kw):
    args = dict(t=T, y=Y, r=R, design_values=DV)
    args.update(kw)
    return lambda: metrics.tracking_indices(**args)


CASES = [
    # (call, argument named, how the message goes on after "name: ")
    (_indices(t=T[:, None]), "t", "must be 1-D with shape (N+1,), got shape (11, 1)"),
    (
        _indices(t=T[:1], y=Y[:1], r=R[:1]),
        "t",
        "must have at least 2 samples, got 1",
    ),
    (_indices(t=np.r_[T[:-1], np.inf]), "t", "must contain only finite values"),
    (_indices(t=T[::-1].copy()), "t", "must be strictly increasing"),
    (
        _indices(r=np.zeros((11, 2, 1))),
        "r",
        "must have shape (N+1, q) or (N+1,), got shape (11, 2, 1)",
    ),
    (_indices(r=R[:-1]), "r", "must have 11 rows (one per sample of t), got shape (10, 2)"),
    (
        _indices(y=np.zeros((11, 0)), r=np.zeros((11, 0)), design_values=[]),
        "r",
        "must have at least one channel, got shape (11, 0)",
    ),
    (_indices(y=np.full((11, 2), np.nan)), "y", "must contain only finite values"),
    (
        _indices(y=Y[:, :1]),
        "y",
        "must have the same shape as r (11, 2) (one tracked output per command: "
        "pass res.y, not res.x), got shape (11, 1)",
    ),
    (
        _indices(design_values=[1.0]),
        "design_values",
        "must have shape (2,) (one per output), got shape (1,)",
    ),
    (
        _indices(design_values=[1.0, 0.0]),
        "design_values",
        "must be finite and > 0, got [1.0, 0.0]",
    ),
    (_indices(tol="close"), "tol", "must be a real number, got 'close'"),
    (_indices(tol=-1.0), "tol", "must be finite and >= 0, got -1.0"),
    (_indices(steady_window=[1.0, 2.0]), "steady_window", "must be a real number, got [1.0, 2.0]"),
    (_indices(steady_window=0.0), "steady_window", "must be finite and > 0, got 0.0"),
    (_indices(output_names="ab"), "output_names", "must be a sequence of strings, not a str"),
    (_indices(output_names=["a"]), "output_names", "must have 2 entries (one per output), got 1"),
    (_indices(output_names=["a", 2]), "output_names", "must contain only strings"),
    (_indices(output_names=["a", "a"]), "output_names", "must be unique"),
    (lambda: metrics.at_rate(T, 0.0), "rate_hz", "must be finite and > 0, got 0.0"),
    (
        lambda: metrics.at_rate(T, 3.0),
        "rate_hz",
        "must divide the sample rate 10 Hz into whole steps, got 3 Hz",
    ),
    (
        lambda: metrics.at_rate(T, 5.0, np.zeros(11), np.zeros(10)),
        "signals[1]",
        "must have 11 samples, got shape (10,)",
    ),
    (lambda: metrics.hold_segments(T, R, tol=np.nan), "tol", "must be finite and >= 0, got nan"),
    (lambda: metrics.ramp_ends(T, np.zeros((11, 1, 1))), "r", "must have shape (N+1, q)"),
    (
        lambda: metrics.hold_steady_state_errors(T, Y, R, steady_window=np.inf),
        "steady_window",
        "must be finite and > 0, got inf",
    ),
]


@pytest.mark.parametrize(
    "call, name, text", CASES, ids=[f"{c[1]}-{i}" for i, c in enumerate(CASES)]
)
def test_each_refusal_names_its_argument_and_says_why(call, name, text):
    with pytest.raises(bomac.InvalidInputError) as info:
        call()
    assert info.value.name == name
    assert str(info.value).startswith(f"{name}: {text}")


def test_a_window_given_as_text_is_refused_as_in_sweeps():
    # From an adversarial pass: result_indices(steady_window="1") was accepted.
    t = np.linspace(0.0, 2.0, 21)
    with pytest.raises(bomac.InvalidInputError, match="^steady_window: must be a real number"):
        metrics.tracking_indices(t, np.zeros(21), np.zeros(21), [1.0], steady_window="1")
