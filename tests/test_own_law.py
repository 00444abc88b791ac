"""docs/own_law.md: its code runs from a temporary directory, the law in a file of its own, the package unchanged."""

from __future__ import annotations

import pathlib
import re

import pytest

PAGE = pathlib.Path(__file__).resolve().parents[1] / "docs" / "own_law.md"


def code_blocks(text: str) -> list[str]:
    """The ```python blocks of a Markdown page."""
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


def test_own_law_page_runs(tmp_path, monkeypatch, capsys):
    from amsv_blocks.guidance import guidance_laws, unregister_law

    blocks = code_blocks(PAGE.read_text())
    assert len(blocks) == 4 and blocks[0].startswith('"""my_law.py')
    (tmp_path / "my_law.py").write_text(blocks[0])
    monkeypatch.chdir(tmp_path)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("OWN_LAW_QUICK", "1")
    namespace: dict = {"__name__": "own_law"}
    try:
        for i, block in enumerate(blocks[1:], start=2):
            try:
                exec(compile(block, f"own_law.md block {i}", "exec"), namespace)
            except Exception as exc:  # name the block that broke
                pytest.fail(f"own_law.md block {i} failed: {exc!r}\n{block}")
    finally:
        if "crab-los" in guidance_laws():
            unregister_law("crab-los")
        import sys

        sys.modules.pop("my_law", None)
    out = capsys.readouterr().out
    assert "'crab-los')" in out  # registered after the shipped laws
    assert "loop_crab-los ['crab_los', 'reference', 'psi_filter'] ['psi_los', 'beta_hat']" in out
    assert "y_e from 30.0 m to -2.56 m in 240 s; crab estimate 4.11 deg" in out  # the number the page quotes
    res = namespace["res"]
    assert abs(res.signals["y_e"][-1]) < 0.2 * abs(res.signals["y_e"][0])  # it captured the path from 30 m
    result = namespace["result"]
    assert result["law"] == "crab-los" and set(result["tuned"]["gains"]) == {"Delta_fx", "T_crab"}
    assert set(result["runs"]["variant"]) == {"ft-eso-los", "crab-los"}
    assert "| crab-los |" in result["table"] and "| ft-eso-los |" in result["table"]
