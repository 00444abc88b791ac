"""mkdocs hook: the pages' figures, computed from the package at build time.

A page asks for a figure with a line ``<!-- figure: NAME -->``, NAME a key of
``amsv_blocks.analysis.studies.docs_figures.FIGURES``. The hook renders each
figure asked for once (short runs on the compiled backend, the shipped
tuning data, closed-form results), adds the PNG to the site as
``figures/NAME.png`` and replaces the line by the image and its caption,
both made by the same function, so the caption's numbers are the figure's.
Nothing is written into ``docs/`` and nothing is cached in git. An unknown
name fails the build.
"""

from __future__ import annotations

import html
import logging
import posixpath
import re
import time

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

MARKER = re.compile(r"^<!-- figure: ([a-z0-9_]+) -->[ \t]*$", re.M)
log = logging.getLogger("mkdocs.hooks.figures")
_captions: dict[str, str] = {}


def _wanted(files) -> list[str]:
    names: list[str] = []
    for page in files.documentation_pages():
        if not page.src_uri.endswith(".md") or page.abs_src_path is None:
            continue
        with open(page.abs_src_path, encoding="utf-8") as fh:
            for name in MARKER.findall(fh.read()):
                if name not in names:
                    names.append(name)
    return names


def on_files(files, config):
    """Render every figure a page asks for and add it to the site."""
    from amsv_blocks.analysis.studies import docs_figures

    _captions.clear()
    t0 = time.perf_counter()
    for name in _wanted(files):
        if name not in docs_figures.FIGURES:
            raise PluginError(f"a page asks for figure {name!r}; known: {', '.join(docs_figures.FIGURES)}")
        t1 = time.perf_counter()
        png, caption = docs_figures.render(name)
        _captions[name] = caption
        files.append(File.generated(config, f"figures/{name}.png", content=png))
        log.info("figure %s: %.1f s", name, time.perf_counter() - t1)
    log.info("%d figures in %.1f s", len(_captions), time.perf_counter() - t0)
    return files


def figure_markdown(name: str, caption: str, page_uri: str) -> str:
    """The Markdown (``md_in_html``) that shows a figure and its caption on a page."""
    src = posixpath.relpath(f"figures/{name}.png", posixpath.dirname(page_uri) or ".")
    alt = html.escape(caption.split(":")[0].split(". ")[0], quote=True)
    return (f'<figure class="amsv-figure" markdown="1">\n\n![{alt}]({src})\n\n'
            f'<figcaption markdown="span">{caption}</figcaption>\n\n</figure>')


def on_page_markdown(markdown, page, config, files):
    """Replace each figure marker by its image and caption."""

    def sub(match):
        name = match.group(1)
        if name not in _captions:
            raise PluginError(f"{page.file.src_uri}: figure {name!r} was not rendered")
        return figure_markdown(name, _captions[name], page.file.src_uri)

    return MARKER.sub(sub, markdown)
