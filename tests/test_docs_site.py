"""The docs site: figures on the results pages, the public API only, no Sphinx roles, no tracker words."""

from __future__ import annotations

import ast
import importlib
import importlib.util
import json
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
SOURCES = [ROOT / "amsv_blocks", ROOT / "systems", ROOT / "analysis"]

#: A Sphinx role as it would appear, unrendered, on a page, and a tracker's numbers
#: (the same patterns as the build's check, docs/hooks/checks.py).
ROLE = re.compile(r":(?:py:)?(?:func|data|class|mod|meth|attr|obj|exc|const):`")
PROCESS = re.compile(r"\b(?:issues?|tickets?|PR|pull request)\s*#?\d+\b|\bissue\s+#", re.I)

#: Pages that discuss a result: each shows at least one figure.
RESULT_PAGES = ["actuators", "analysis", "avoidance", "fair_comparison", "low_sideslip", "monte_carlo",
                "navigation", "path_following", "planning", "simulation", "step_check", "steady_turn",
                "wave_filter", "waves", "wear"]


def _hook(name: str):
    pytest.importorskip("mkdocs", reason="the docs extra (pip install -e '.[docs]') builds the site")
    spec = importlib.util.spec_from_file_location(f"docs_hook_{name}", DOCS / "hooks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _docstrings(path: pathlib.Path):
    """``(line, text)`` of every docstring and ``#:`` comment of a module."""
    source = path.read_text()
    tree = ast.parse(source)
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc:
                yield (node.body[0].lineno, doc)
    for i, line in enumerate(source.splitlines(), start=1):
        if line.lstrip().startswith("#:"):
            yield (i, line)


def _package_files():
    for folder in SOURCES:
        yield from sorted(folder.rglob("*.py"))


def _docs_texts():
    """``(name, text)`` of every page source, notebook and the README."""
    for path in sorted(DOCS.rglob("*.md")):
        yield str(path.relative_to(ROOT)), path.read_text()
    for path in sorted(DOCS.rglob("*.ipynb")):
        nb = json.loads(path.read_text())
        yield str(path.relative_to(ROOT)), "\n".join("".join(c["source"]) for c in nb["cells"])
    yield "README.md", (ROOT / "README.md").read_text()


def test_no_sphinx_role_in_docstrings():
    """mkdocstrings does not render ``:func:`x``` and the like: docstrings use code spans."""
    found = [f"{p.relative_to(ROOT)}:{line}" for p in _package_files() for line, text in _docstrings(p)
             if ROLE.search(text)]
    assert not found, "Sphinx roles left in docstrings (write ``name`` instead):\n" + "\n".join(found)


def test_no_sphinx_role_in_pages():
    found = [name for name, text in _docs_texts() if ROLE.search(text)]
    assert not found, found


def test_no_process_words():
    """The docs and the docstrings speak of the software and its users, not of a tracker."""
    found = [f"{name}: {m.group(0)!r}" for name, text in _docs_texts() for m in PROCESS.finditer(text)]
    found += [f"{p.relative_to(ROOT)}:{line}: {m.group(0)!r}" for p in _package_files()
              for line, text in _docstrings(p) for m in PROCESS.finditer(text)]
    assert not found, "\n".join(found)


def test_process_and_role_patterns_catch_what_they_should():
    assert PROCESS.search("as issue 13 showed") and PROCESS.search("(issue #4)") and PROCESS.search("PR 12")
    assert not PROCESS.search("the tissue 3 layer") and not PROCESS.search("an issue of scale")
    assert ROLE.search("see :func:`plan_path`") and ROLE.search(":data:`X`") and not ROLE.search("``plan_path``")


def test_the_build_check_uses_the_same_patterns_and_fails_a_bad_page():
    checks = _hook("checks")
    assert checks.ROLE.pattern == ROLE.pattern and checks.PROCESS.pattern == PROCESS.pattern
    good = "<p>see <code>plan_path</code></p><script>var x = ':func:`y`';</script>"
    assert checks.problems(good) == []
    assert len(checks.problems("<p>see :func:`plan_path`, as issue 11 said</p>")) == 2

    class Page:
        class file:
            src_uri = "x.md"

    with pytest.raises(Exception, match="x.md: an unrendered Sphinx role"):
        checks.on_post_page("<p>:data:`X`</p>", Page(), {})


def test_every_results_page_asks_for_a_known_figure():
    from amsv_blocks.app.docs_figures import FIGURES

    marker = _hook("figures").MARKER
    used = {}
    for page in RESULT_PAGES:
        names = marker.findall((DOCS / f"{page}.md").read_text())
        assert names, f"docs/{page}.md shows no figure"
        used.update(dict.fromkeys(names, page))
    for path in DOCS.rglob("*.md"):
        for name in marker.findall(path.read_text()):
            assert name in FIGURES, f"{path.name} asks for unknown figure {name!r}"
            used[name] = path.name
    assert set(FIGURES) <= set(used), f"figures no page shows: {sorted(set(FIGURES) - set(used))}"


def test_figure_markdown_points_at_the_site_s_figure():
    hook = _hook("figures")
    assert "](figures/waves.png)" in hook.figure_markdown("waves", "alt", "waves.md")
    assert "](../figures/waves.png)" in hook.figure_markdown("waves", "alt", "api/index.md")
    assert hook.caption_html("a `b` <c>") == "a <code>b</code> &lt;c&gt;"


def test_closed_form_figures_render_with_captions_from_the_code():
    """Two figures made here (no simulation): a PNG, and a caption that carries the computed numbers."""
    from amsv_blocks.app.docs_figures import make_figure, render
    from amsv_blocks.planning import PAPER_POSES, plan_path
    from amsv_blocks.waves import fit_wave_filter

    png, caption = render("waves", dpi=30)
    assert png[:8] == b"\x89PNG\r\n\x1a\n"
    assert f"{fit_wave_filter(3.8)[1]:.4f}" in caption
    _, caption = render("planning", dpi=30)
    assert f"({plan_path(PAPER_POSES).length:.0f} m)" in caption
    with pytest.raises(KeyError, match="unknown figure 'nope'"):
        make_figure("nope")


@pytest.mark.parametrize("name", ["avoidance", "low_sideslip", "steady_turn", "wave_filter", "analysis",
                                  "fair_comparison"])
def test_figures_without_simulation_render(name):
    """The figures that need no simulation render here, so a change of the API they use fails a test, not
    only the site build (the simulated ones are made by every build)."""
    from amsv_blocks.app.docs_figures import render

    png, caption = render(name, dpi=20)
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(caption) > 80


def test_api_pages_cover_every_public_module():
    hook = _hook("api_pages")
    modules = hook.public_modules()
    for name in ("amsv_blocks.vessel", "amsv_blocks.systems.loops", "amsv_blocks.analysis.studies.tables",
                 "amsv_blocks.planning.spiral", "amsv_blocks.avoidance.replan"):
        assert name in modules
    assert not [m for m in modules if any(part.startswith("_") for part in m.split("."))]
    assert "amsv_blocks._factory" not in modules and "amsv_blocks._compiled" not in modules
    for module in modules:  # every one of them imports (the pages document real modules)
        importlib.import_module(module)
    placed = {m: hook.area_of(m) for m in modules if m != "amsv_blocks"}
    assert placed["amsv_blocks.vessel"] == "blocks" and placed["amsv_blocks.app.case"] == "files"
    assert placed["amsv_blocks.analysis.studies.monte_carlo"] == "studies"
    assert placed["amsv_blocks.app.results"] == "files" and placed["amsv_blocks.app.cli"] == "cli"


@pytest.fixture(scope="module")
def api_site(tmp_path_factory):
    """The API reference alone, built with the site's own settings and hooks (about 20 s)."""
    pytest.importorskip("mkdocstrings", reason="the docs extra (pip install -e '.[docs]') builds the site")
    yaml = pytest.importorskip("yaml")

    tmp = tmp_path_factory.mktemp("api_site")
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    (tmp / "docs" / "api").mkdir(parents=True)
    (tmp / "docs" / "api" / "index.md").write_text((DOCS / "api" / "index.md").read_text())
    (tmp / "docs" / "index.md").write_text("# Home\n")
    config.update(docs_dir=str(tmp / "docs"), site_dir=str(tmp / "site"),
                  hooks=[str(DOCS / "hooks" / "package_tree.py"), str(DOCS / "hooks" / "api_pages.py")],
                  nav=[{"Home": "index.md"}, {"API reference": [{"Overview": "api/index.md"}]}])
    config["plugins"] = [p for p in config["plugins"] if not (isinstance(p, dict) and "mkdocs-jupyter" in p)]
    config["plugins"][-1]["mkdocstrings"]["handlers"]["python"]["paths"] = [str(ROOT / "build" / "docs_pkgs")]
    (tmp / "mkdocs.yml").write_text(yaml.safe_dump(config))
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-f", str(tmp / "mkdocs.yml")],
                          capture_output=True, text=True, cwd=ROOT, env={**__import__("os").environ,
                                                                          "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stderr[-3000:]
    return tmp / "site"


def _text(page: pathlib.Path) -> str:
    return _hook("checks").visible_text(page.read_text())


def test_built_api_pages_show_no_role_and_no_tracker_words(api_site):
    pages = sorted(api_site.joinpath("api").rglob("index.html"))
    assert len(pages) > 80
    bad = [str(p.relative_to(api_site)) for p in pages if ROLE.search(_text(p)) or PROCESS.search(_text(p))]
    assert not bad, bad


def test_built_api_pages_document_the_public_names_only(api_site):
    """A module's page has a heading for each name of its ``__all__`` and for no other module-level name."""
    hidden = 0
    for module in ("amsv_blocks.app.campaign", "amsv_blocks.systems.loops", "amsv_blocks.metrics",
                   "amsv_blocks.planning.spiral", "amsv_blocks.analysis.studies.fair_comparison"):
        mod = importlib.import_module(module)
        # public-looking functions defined here but left out of __all__ (planning.spiral has some)
        hidden += sum(1 for n, v in vars(mod).items() if not n.startswith("_") and n not in mod.__all__
                      and callable(v) and getattr(v, "__module__", None) == module)
        page = (api_site / "api" / module / "index.html").read_text()
        ids = set(re.findall(rf'id="{re.escape(module)}\.([A-Za-z_][A-Za-z0-9_]*)"', page))
        public = set(importlib.import_module(module).__all__)
        assert ids <= public, f"{module}: documents {sorted(ids - public)}, not in __all__"
        documented = {n for n in public if callable(getattr(importlib.import_module(module), n))}
        assert documented <= ids, f"{module}: misses {sorted(documented - ids)}"
    assert hidden >= 2  # so the check above has names to leave out
