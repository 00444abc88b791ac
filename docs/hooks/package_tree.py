"""mkdocs hook: the installed package's tree for the API reference.

``systems/`` and ``analysis/`` install as ``amsv_blocks.systems`` and
``amsv_blocks.analysis`` through a setuptools ``package-dir`` mapping
(docs/layout.md). mkdocstrings reads sources statically and does not follow
that mapping, so this hook lays out the tree a regular install has, as
symbolic links under ``build/docs_pkgs/amsv_blocks``, and mkdocs.yml points
the handler there. It runs when mkdocs loads the hook, before the handler
reads its search paths (which must exist by then).
"""

from __future__ import annotations

import pathlib
import shutil

ROOT = pathlib.Path(__file__).resolve().parents[2]
MAPPED = {"systems": "systems", "analysis": "analysis", "app": "app"}  # package name -> folder


def stage_package(root: pathlib.Path = ROOT) -> pathlib.Path:
    """Lay out ``build/docs_pkgs/amsv_blocks`` as a regular install has it; return that folder."""
    stage = root / "build" / "docs_pkgs" / "amsv_blocks"
    if stage.exists():
        shutil.rmtree(stage)
    stage.mkdir(parents=True)
    for entry in (root / "amsv_blocks").iterdir():
        if entry.name != "__pycache__":
            (stage / entry.name).symlink_to(entry.resolve())
    for name, folder in MAPPED.items():
        (stage / name).symlink_to((root / folder).resolve())
    return stage


stage_package()
