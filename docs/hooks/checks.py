"""mkdocs hook: no page of the built site shows an unrendered Sphinx role or a tracker's number.

mkdocstrings renders Markdown, not reStructuredText roles: a docstring's
``:func:`x``` would reach the page as literal text. The docs speak of the
software and its users, so a tracker's numbers have no place on a page
either. Every page's visible text (scripts and styles left out) is checked
as it is written; a hit fails the build, naming the page and the text.
"""

from __future__ import annotations

import html
import re

from mkdocs.exceptions import PluginError

#: A Sphinx role as it would appear, unrendered.
ROLE = re.compile(r":(?:py:)?(?:func|data|class|mod|meth|attr|obj|exc|const):`")
#: A tracker's numbers.
PROCESS = re.compile(r"\b(?:issues?|tickets?|PR|pull request)\s*#?\d+\b|\bissue\s+#", re.I)


def visible_text(page_html: str) -> str:
    """The text a reader sees: tags, scripts and styles removed, entities decoded."""
    body = re.sub(r"<(script|style)\b.*?</\1>", " ", page_html, flags=re.S | re.I)
    return html.unescape(re.sub(r"<[^>]+>", " ", body))


def problems(page_html: str) -> list[str]:
    """What a page must not show: each hit with a little context."""
    text = visible_text(page_html)
    found = []
    for pattern, what in ((ROLE, "an unrendered Sphinx role"), (PROCESS, "a tracker's number")):
        for m in pattern.finditer(text):
            found.append(f"{what}: ...{text[max(0, m.start() - 40):m.end() + 40].strip()}...")
    return found


def on_post_page(output, page, config):
    """Fail the build on a page that shows a role or a tracker's number."""
    found = problems(output)
    if found:
        raise PluginError(f"{page.file.src_uri}: " + "; ".join(found[:5]))
    return output
