"""The docs' notebooks: valid, stored without outputs, in the site's navigation, and they run."""

from __future__ import annotations

import pathlib
import time

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
NOTEBOOKS = sorted((ROOT / "docs" / "notebooks").glob("*.ipynb"))
#: The topics the site's notebooks cover.
TOPICS = {"quick_start", "own_ship", "own_guidance", "avoidance", "linearise_bode", "campaign_table"}


def _read(path):
    nbformat = pytest.importorskip("nbformat", reason="the docs extra (pip install -e '.[docs]') runs notebooks")

    return nbformat.read(path, as_version=4)


def test_the_notebooks_are_there():
    assert {p.stem for p in NOTEBOOKS} >= TOPICS
    assert len(NOTEBOOKS) >= 5


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_is_valid_with_code_and_no_stored_output(path):
    """Valid nbformat, a title, code cells, and nothing executed in git (the build executes them)."""
    nb = _read(path)
    import nbformat

    nbformat.validate(nb)
    assert nb.cells[0].cell_type == "markdown" and nb.cells[0].source.startswith("# ")
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert len(code) >= 3
    assert all(not c.outputs and c.execution_count is None for c in code), "store notebooks without outputs"
    for cell in code:  # every cell at least compiles
        compile("\n".join(l for l in cell.source.splitlines() if not l.startswith("%")), path.name, "exec")


def test_every_notebook_is_in_the_navigation_and_executed_by_the_build():
    yaml = pytest.importorskip("yaml")

    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    text = (ROOT / "mkdocs.yml").read_text()
    for path in NOTEBOOKS:
        assert f"notebooks/{path.name}" in text, f"{path.name} is not in mkdocs.yml's nav"
    (jupyter,) = [p["mkdocs-jupyter"] for p in config["plugins"] if isinstance(p, dict) and "mkdocs-jupyter" in p]
    assert jupyter["execute"] is True and jupyter["allow_errors"] is False


@pytest.mark.slow
@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(path, tmp_path):
    """Executed as the site build does (nbclient, a fresh kernel): no cell raises, in well under a minute."""
    nb = _read(path)
    from nbclient import NotebookClient

    t0 = time.perf_counter()
    NotebookClient(nb, timeout=240, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}).execute()
    wall = time.perf_counter() - t0
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert any(o.output_type in ("display_data", "execute_result") and "image/png" in o.get("data", {})
               for o in outputs), "a notebook shows at least one figure"
    assert wall < 120.0, f"{path.name} took {wall:.0f} s"
