"""mkdocs hook: the pages' figures, computed from the package at build time.

A page asks for a figure with a line ``<!-- figure: NAME -->``, NAME a key of
``amsv_blocks.app.docs_figures.FIGURES``. When the build
starts, the hook runs that module in a process of its own (short runs on
the compiled backend, the shipped tuning data, closed-form results), so the
figures are computed while mkdocs executes the notebooks and renders the
API pages. Each marker becomes the image ``figures/NAME.png`` and a caption
made by the same function as the figure, so the caption's numbers are the
figure's; the captions are filled in once that process has finished
(``on_env``, before any page is written). The PNGs go to
``build/docs_figures/`` and from there into the site: nothing is written
into ``docs/`` and nothing is cached in git. An unknown name, or a figure
that fails, fails the build.
"""

from __future__ import annotations

import html
import json
import logging
import os
import pathlib
import posixpath
import re
import subprocess
import sys
import time

from mkdocs.exceptions import PluginError
from mkdocs.structure.files import File

MARKER = re.compile(r"^<!-- figure: ([a-z0-9_]+) -->[ \t]*$", re.M)
ROOT = pathlib.Path(__file__).resolve().parents[2]
OUT = ROOT / "build" / "docs_figures"  # OUT / "figures" / NAME.png, as in the site
TIMEOUT_S = 900.0
log = logging.getLogger("mkdocs.hooks.figures")
_state: dict = {}


def _placeholder(name: str) -> str:
    return f"AMSV-FIGURE-CAPTION-{name}-END"


def wanted(docs_dir) -> list[str]:
    """The figure names the pages under ``docs_dir`` ask for, in order of first use."""
    names: list[str] = []
    for page in sorted(pathlib.Path(docs_dir).rglob("*.md")):
        for name in MARKER.findall(page.read_text(encoding="utf-8")):
            if name not in names:
                names.append(name)
    return names


def on_config(config):
    """Start computing the figures the pages ask for, in a process of its own."""
    from amsv_blocks.app import docs_figures

    names = wanted(config["docs_dir"])
    unknown = [n for n in names if n not in docs_figures.FIGURES]
    if unknown:
        raise PluginError(f"pages ask for unknown figure(s) {unknown}; known: {', '.join(docs_figures.FIGURES)}")
    # in the module's order: the closed-form figures and the loop structures the notebooks do not
    # compile first, so the two processes compile different kernels at the same time
    names.sort(key=list(docs_figures.FIGURES).index)
    (OUT / "figures").mkdir(parents=True, exist_ok=True)
    for old in [*OUT.glob("*.*"), *(OUT / "figures").glob("*")]:
        old.unlink()
    env = {**os.environ, "MPLBACKEND": "Agg"}
    log_file = open(OUT / "figures.log", "w")  # noqa: SIM115 (closed in on_env)
    proc = subprocess.Popen([sys.executable, "-m", "amsv_blocks.app.docs_figures", "--out",
                             str(OUT / "figures"), *names], stdout=log_file, stderr=subprocess.STDOUT, env=env, cwd=str(ROOT))
    _state.update(names=names, proc=proc, log=log_file, t0=time.perf_counter(),
                  alts={n: (docs_figures.FIGURES[n].__doc__ or n).strip().splitlines()[0] for n in names})
    return config


def on_files(files, config):
    """Put the figures (still being computed) into the site as ``figures/NAME.png``."""
    for name in _state.get("names", []):
        files.append(File(f"figures/{name}.png", str(OUT), config["site_dir"], config["use_directory_urls"]))
    return files


def figure_markdown(name: str, alt: str, page_uri: str) -> str:
    """The Markdown (``md_in_html``) that shows a figure on a page; its caption is filled in later."""
    src = posixpath.relpath(f"figures/{name}.png", posixpath.dirname(page_uri) or ".")
    return (f'<figure class="amsv-figure" markdown="1">\n\n![{html.escape(alt, quote=True)}]({src})\n\n'
            f"<figcaption>{_placeholder(name)}</figcaption>\n\n</figure>")


def on_page_markdown(markdown, page, config, files):
    """Replace each figure marker by its image and a caption placeholder."""
    return MARKER.sub(lambda m: figure_markdown(m.group(1), _state["alts"][m.group(1)], page.file.src_uri), markdown)


def caption_html(caption: str) -> str:
    """A caption as HTML: escaped, with its `code` spans as ``<code>``."""
    return re.sub(r"`([^`]+)`", r"<code>\1</code>", html.escape(caption, quote=False))


def on_env(env, config, files):
    """Wait for the figures, then fill every page's captions in."""
    proc = _state.get("proc")
    if proc is None:
        return env
    try:
        code = proc.wait(timeout=max(1.0, TIMEOUT_S - (time.perf_counter() - _state["t0"])))
    except subprocess.TimeoutExpired:
        proc.kill()
        raise PluginError(f"the figures took over {TIMEOUT_S:.0f} s") from None
    finally:
        _state["log"].close()
    text = (OUT / "figures.log").read_text()
    if code != 0:
        raise PluginError(f"the figures failed (exit {code}):\n{text[-3000:]}")
    data = json.loads((OUT / "figures" / "captions.json").read_text())
    captions = data["captions"]
    for line in text.splitlines():
        if line.startswith("figure "):
            log.info(line)
    log.info("%d figures in %.1f s of their own process (%.1f s after the build started)", len(captions),
             sum(data["seconds"].values()), time.perf_counter() - _state["t0"])
    for file in files.documentation_pages():
        page = file.page
        if page is None or not page.content or "AMSV-FIGURE-CAPTION-" not in page.content:
            continue
        for name, caption in captions.items():
            page.content = page.content.replace(_placeholder(name), caption_html(caption))
        if "AMSV-FIGURE-CAPTION-" in page.content:
            raise PluginError(f"{file.src_uri}: a figure caption was not filled in")
    return env
