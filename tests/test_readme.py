"""The README's "Use" section runs as written, in order, from a fresh namespace."""

import re
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"


def use_blocks():
    text = README.read_text(encoding="utf-8")
    section = text.split("## Use\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"```python\n(.*?)```", section, flags=re.S)


def test_use_section_runs(tmp_path, monkeypatch):
    blocks = use_blocks()
    assert len(blocks) >= 3
    monkeypatch.chdir(tmp_path)
    # The case file path in the README is relative to the repository root.
    (tmp_path / "examples").mkdir()
    example = README.parent / "examples" / "turbofan_slc.toml"
    (tmp_path / "examples" / "turbofan_slc.toml").write_text(
        example.read_text("utf-8"), encoding="utf-8"
    )
    ns: dict = {}
    for block in blocks:
        exec(compile(block, "README.md", "exec"), ns)
    # What the blocks promise, checked on what they left behind.
    assert ns["back"].outputs.names == ("level", "temperature")
    assert list(ns["idx"]) == ["level", "temperature"]
    assert ns["res1"].y.shape == (1001, 1)
    assert ns["fig"].axes[0].get_ylabel() == "level (mm)"
