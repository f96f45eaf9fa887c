"""The disk cache of baseline designs (bomac.baselines.design_cache)."""

import numpy as np
import pytest

from bomac.baselines import LtiController, design_cache
from bomac.turbofan import baselines as turbofan


def _controller(gain):
    return LtiController(
        A_c=[[-1.0]],
        B_c=[[1.0, 0.0, 0.0, 0.0]],
        C_c=[[gain], [0.0]],
        D_c=np.zeros((2, 4)),
        name="mu-synthesis",
        info={"k": gain},
    )


def test_a_cached_mu_design_is_read_back_without_redoing_it(tmp_path, monkeypatch):
    monkeypatch.setenv("BOMAC_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(turbofan, "_CACHE", {})
    A, B = turbofan_inputs()
    first = design_cache.cached_design(
        "mu-synthesis", lambda: _controller(2.5), [A, B], turbofan._NEEDS["mu-synthesis"]
    )
    assert first.info == {"k": 2.5}

    def no_design(*args, **kwargs):
        raise AssertionError("the design was redone")

    import bomac.baselines.mu as mu

    monkeypatch.setattr(mu, "design_mu", no_design)
    got = turbofan.turbofan_design("mu-synthesis")
    np.testing.assert_array_equal(got.C_c, [[2.5], [0.0]])
    assert got.info["cached"] is True and got.name == "mu-synthesis"


def turbofan_inputs():
    from bomac.turbofan.presets import TURBOFAN

    return TURBOFAN["A"], TURBOFAN["B"]


def test_other_inputs_miss_and_a_corrupt_entry_is_recomputed(tmp_path, monkeypatch):
    monkeypatch.setenv("BOMAC_CACHE_DIR", str(tmp_path))
    calls = []

    def design(g):
        calls.append(g)
        return _controller(g)

    design_cache.cached_design("x", lambda: design(1.0), [np.eye(2)])
    design_cache.cached_design("x", lambda: design(2.0), [2 * np.eye(2)])
    assert calls == [1.0, 2.0]
    for f in tmp_path.glob("x-*.npz"):
        f.write_bytes(b"not an npz")
    again = design_cache.cached_design("x", lambda: design(3.0), [np.eye(2)])
    assert calls == [1.0, 2.0, 3.0] and again.C_c[0, 0] == 3.0


@pytest.mark.parametrize("damage", ["empty", "truncated"])
def test_an_empty_or_truncated_entry_is_a_miss_and_is_rewritten(tmp_path, monkeypatch, damage):
    # An interrupted write or a full disk leaves such an entry; it used to
    # make every later design raise (BadZipFile, EOFError) until cleared.
    monkeypatch.setenv("BOMAC_CACHE_DIR", str(tmp_path))
    calls = []

    def design():
        calls.append(1)
        return _controller(1.0)

    design_cache.cached_design("x", design, [np.eye(2)])
    (entry,) = tmp_path.glob("x-*.npz")
    good = entry.read_bytes()
    entry.write_bytes(b"" if damage == "empty" else good[: len(good) // 2])
    again = design_cache.cached_design("x", design, [np.eye(2)])
    assert len(calls) == 2 and again.C_c[0, 0] == 1.0
    assert entry.read_bytes() == good  # rewritten whole
    design_cache.cached_design("x", design, [np.eye(2)])
    assert len(calls) == 2  # and read back from then on


def test_an_empty_cache_dir_turns_the_cache_off(tmp_path, monkeypatch):
    monkeypatch.setenv("BOMAC_CACHE_DIR", "")
    assert design_cache.cache_dir() is None
    calls = []
    for _ in range(2):
        design_cache.cached_design("x", lambda: calls.append(1) or _controller(1.0), [np.eye(2)])
    assert len(calls) == 2
