"""The house's floors (``docs/layout.md``): every import, function-level ones too, points down or sideways.

Read from the source with ``ast`` (nothing is imported): the folders map to the installed packages as
``pyproject.toml``'s ``package-dir`` says, and each module's imports of the project's own modules are
checked against the floors and for circles.
"""

import ast
import pathlib
import tomllib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
#: The floors, bottom first: a module may import its own floor and the ones below.
FLOORS = ("amsv_blocks", "amsv_blocks.systems", "amsv_blocks.analysis", "amsv_blocks.app")


def _folders() -> dict[str, pathlib.Path]:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    out = {"amsv_blocks": ROOT / "amsv_blocks"}
    out.update({pkg: ROOT / folder for pkg, folder in cfg["package-dir"].items()})
    return out


def _modules() -> dict[str, pathlib.Path]:
    mods = {}
    for pkg, folder in _folders().items():
        for f in folder.rglob("*.py"):
            parts = [p for p in f.relative_to(folder).with_suffix("").parts if p != "__init__"]
            mods[".".join([pkg, *parts])] = f
    return mods


MODULES = _modules()


def _targets(name: str, f: pathlib.Path, node) -> list[str]:
    if isinstance(node, ast.ImportFrom):
        if node.level:
            base = name.split(".")[: None if f.name == "__init__.py" else -1]
            base = base[: len(base) - (node.level - 1)]
            mod = ".".join(base + ([node.module] if node.module else []))
        else:
            mod = node.module or ""
        subs = [f"{mod}.{a.name}" for a in node.names if f"{mod}.{a.name}" in MODULES]
        # `from pkg import submodule` depends on the submodule; any other name, on `pkg` itself
        names = subs + ([mod] if len(subs) < len(node.names) else [])
    else:
        names = [a.name for a in node.names]
    return [n for n in names if n in MODULES and n != name]


def imports() -> dict[str, set[tuple[str, int]]]:
    """``module -> {(imported module, line)}`` over every import statement of the project's modules."""
    out = {}
    for name, f in MODULES.items():
        out[name] = {(t, node.lineno) for node in ast.walk(ast.parse(f.read_text()))
                     if isinstance(node, (ast.Import, ast.ImportFrom)) for t in _targets(name, f, node)}
    return out


def floor(module: str) -> int:
    """Index in ``FLOORS`` of the highest floor that holds ``module``."""
    return max(i for i, p in enumerate(FLOORS) if module == p or module.startswith(p + "."))


def test_the_walker_sees_every_floor_and_function_level_imports():
    assert {floor(m) for m in MODULES} == set(range(len(FLOORS)))
    # a known function-level import (the CLI imports the report's study inside a function)
    edges = imports()
    assert any(t.startswith("amsv_blocks.app.") for t, _ in edges["amsv_blocks.app.cli"])
    assert any(t == "amsv_blocks.systems.loops" for t, _ in edges["amsv_blocks.systems.run"])
    # relative imports resolve (`from . import fair_protocol as fp`)
    assert any(t.endswith("studies.fair_protocol") for t, _ in edges["amsv_blocks.analysis.studies.fair_scoring"])


def test_no_import_points_up_a_floor():
    up = sorted(f"{MODULES[a].relative_to(ROOT)}:{line} imports {b}"
                for a, targets in imports().items() for b, line in targets if floor(b) > floor(a))
    assert not up, "imports up a floor:\n" + "\n".join(up)


def _packages(module: str) -> str:
    # a module's package: the folder it lives in (a package's __init__ is its own package)
    return module if MODULES[module].name == "__init__.py" else module.rsplit(".", 1)[0]


@pytest.mark.parametrize("level", ["module", "package"])
def test_no_circle(level):
    """No import circle between modules, nor between packages (folders), function-level imports included."""
    key = (lambda m: m) if level == "module" else _packages
    graph: dict[str, set[str]] = {}
    for a, targets in imports().items():
        for b, _ in targets:
            ka, kb = key(a), key(b)
            # a package's __init__ re-exporting its own modules is not a circle between folders
            if ka != kb and not (level == "package" and kb.startswith(ka + ".")):
                graph.setdefault(ka, set()).add(kb)
    circles = []
    state: dict[str, int] = {}

    def visit(n, stack):
        state[n] = 1
        stack.append(n)
        for m in sorted(graph.get(n, ())):
            if state.get(m) == 1:
                circles.append(stack[stack.index(m):] + [m])
            elif m not in state:
                visit(m, stack)
        stack.pop()
        state[n] = 2

    for n in sorted(graph):
        if n not in state:
            visit(n, [])
    assert not circles, "import circles:\n" + "\n".join(" -> ".join(c) for c in circles)
