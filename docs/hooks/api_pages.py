"""mkdocs hook: one API reference page per public module, grouped by area.

Every module of the installed package whose dotted name has no part
starting with ``_`` gets a page ``api/<dotted name>.md`` with a
mkdocstrings directive; mkdocs.yml's ``filters: public`` keeps to the names
in the module's ``__all__``. Each area (``AREAS``) gets an overview page
``api/<area>.md`` listing its modules with the first line of their
docstrings, and the navigation's "API reference" entry is rebuilt from
these. A module that no area claims goes under "Other", so a new module
is documented without editing this file. The tree is read from the sources
(``docs/hooks/package_tree.py`` lays out the installed layout); nothing is
imported.
"""

from __future__ import annotations

import ast
import os
import pathlib

ROOT = pathlib.Path(__file__).resolve().parents[2]
SOURCES = {"amsv_blocks": ROOT / "amsv_blocks", "amsv_blocks.systems": ROOT / "systems",
           "amsv_blocks.analysis": ROOT / "analysis"}
NAV_TITLE = "API reference"

#: Area page stem -> (title, test on a dotted module name, one-line description).
AREAS = [
    ("blocks", "Blocks", "The blocks: each a `control.NonlinearIOSystem` from the one factory."),
    ("planning", "Planning", "Spiral path planning (Algorithm 1) and the reference path."),
    ("avoidance", "Avoidance", "Obstacles, maps, the lattice A*, the OSQP smoother, local replanning."),
    ("simulation", "Simulation and metrics", "The fixed-step simulator (compiled and Python backends) and the metrics."),
    ("systems", "Systems", "The closed loops, the scenario, the runner, campaigns and online replanning."),
    ("analysis", "Analysis", "Trim, linearisation, loop opening, stability, Lyapunov and frequency functions."),
    ("studies", "Studies", "The studies behind `amsv report`: they compute through the functions above and write files."),
    ("files", "Scenario files and results", "TOML scenario files and the results folder."),
    ("pictures", "Pictures", "Figures and animations of runs."),
    ("cli", "Command line", "The `amsv` command."),
    ("other", "Other", "Modules not yet placed in an area."),
]
_TOP = {
    "simulation": {"simulate", "metrics", "utils", "checks"},
    "files": {"scenario_file", "scenario_schema", "scenario_toml", "results"},
    "pictures": {"plotting", "animation"},
    "cli": {"cli"},
}
_PACKAGES = {"planning": "amsv_blocks.planning", "avoidance": "amsv_blocks.avoidance",
             "systems": "amsv_blocks.systems", "studies": "amsv_blocks.analysis.studies",
             "analysis": "amsv_blocks.analysis"}


def area_of(module: str) -> str:
    """The area stem of a dotted module name (``"other"`` if none claims it)."""
    for stem in ("studies", "planning", "avoidance", "systems", "analysis"):
        package = _PACKAGES[stem]
        if module == package or module.startswith(package + "."):
            return stem
    parts = module.split(".")
    if len(parts) == 2:
        for stem, names in _TOP.items():
            if parts[1] in names:
                return stem
        return "blocks"
    return "other"


def public_modules() -> dict[str, pathlib.Path]:
    """Dotted name -> source file of every public module (no part starting with ``_``), sorted."""
    found = {}
    for package, folder in SOURCES.items():
        for dirpath, dirnames, filenames in os.walk(folder):
            dirnames[:] = [d for d in dirnames if not d.startswith(("_", ".")) and
                           (pathlib.Path(dirpath, d) / "__init__.py").exists()]
            rel = pathlib.Path(dirpath).relative_to(folder).parts
            if package == "amsv_blocks" and rel and rel[0] in ("systems", "analysis"):
                continue
            for name in filenames:
                if not name.endswith(".py"):
                    continue
                stem = name[:-3]
                parts = [package, *rel] + ([] if stem == "__init__" else [stem])
                dotted = ".".join(parts)
                if any(p.startswith("_") for p in dotted.split(".")):
                    continue
                found[dotted] = pathlib.Path(dirpath, name)
    return dict(sorted(found.items()))


def summary(path: pathlib.Path) -> str:
    """The first line of a module's docstring."""
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def module_page(module: str, path: pathlib.Path) -> str:
    """The Markdown of a module's page."""
    is_package = path.name == "__init__.py"
    lines = [f"::: {module}", "    options:", "      heading_level: 1"]
    if is_package:  # the package's names are documented on their modules' pages
        lines += ["      members: false", "      docstring_style: null"]  # free-form package overviews
    return "\n".join(lines) + "\n"


def area_page(stem: str, title: str, text: str, modules: dict[str, pathlib.Path]) -> str:
    """The Markdown of an area's overview page."""
    rows = [f"| [`{m}`]({m}.md) | {summary(p).replace('|', '/')} |" for m, p in modules.items()]
    return "\n".join([f"# {title}", "", text, "", "| module | what it holds |", "|---|---|", *rows, ""])


def _grouped() -> dict[str, dict[str, pathlib.Path]]:
    groups: dict[str, dict[str, pathlib.Path]] = {stem: {} for stem, _, _ in AREAS}
    for module, path in public_modules().items():
        if module != "amsv_blocks":  # the package itself: the overview page
            groups[area_of(module)][module] = path
    return groups


def on_config(config):
    """Rebuild the navigation's API section: overview, then one section per area."""
    groups = _grouped()
    section = [{"Overview": "api/index.md"}]
    for stem, title, _ in AREAS:
        if not groups[stem]:
            continue
        entries = [{"Overview": f"api/{stem}.md"}]
        entries += [{m.removeprefix("amsv_blocks.") if m != "amsv_blocks" else m: f"api/{m}.md"}
                    for m in groups[stem]]
        section.append({title: entries})
    nav = config["nav"] or []
    for i, entry in enumerate(nav):
        if isinstance(entry, dict) and NAV_TITLE in entry:
            nav[i] = {NAV_TITLE: section}
            break
    else:
        nav.append({NAV_TITLE: section})
    config["nav"] = nav
    return config


def on_files(files, config):
    """Add the generated area and module pages."""
    from mkdocs.structure.files import File

    groups = _grouped()
    for stem, title, text in AREAS:
        modules = groups[stem]
        if not modules:
            continue
        files.append(File.generated(config, f"api/{stem}.md", content=area_page(stem, title, text, modules)))
        for module, path in modules.items():
            files.append(File.generated(config, f"api/{module}.md", content=module_page(module, path)))
    return files
