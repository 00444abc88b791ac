"""docs/tutorial.md: its Python code blocks run, in order, in an empty folder."""

from __future__ import annotations

import pathlib
import re

import pytest

TUTORIAL = pathlib.Path(__file__).resolve().parents[1] / "docs" / "tutorial.md"


def code_blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown page."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_tutorial_runs(tmp_path, monkeypatch, capsys):
    blocks = code_blocks(TUTORIAL.read_text())
    assert len(blocks) >= 6
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "tutorial"}
    for i, block in enumerate(blocks):
        try:
            exec(compile(block, f"tutorial.md block {i + 1}", "exec"), namespace)
        except Exception as exc:  # name the block that broke
            pytest.fail(f"tutorial block {i + 1} failed: {exc!r}\n{block}")
    out = capsys.readouterr().out
    # the refused file names its key, as the page says
    assert "route.toml: [sea] hs = -2.0: out of range, must lie in (0, 14] m" in out
    for name in ("route.toml", "out/timeseries.parquet", "out/metrics.json", "out/track.png",
                 "out/timeseries.png", "out/animation.gif"):
        assert (tmp_path / name).exists(), name
    from PIL import Image

    with Image.open(tmp_path / "out" / "animation.gif") as im:
        assert im.n_frames == 12
