"""MkDocs hooks of the docs build (``hooks:`` in mkdocs.yml).

Pages that include a document written for the repository rather than for the site
(``docs/format.md`` includes ``embedded_export/FORMAT.md`` whole) may hold text such as
``L[b][j]`` (segment j of block b), which Markdown reads as a reference link ``[b][j]`` and
mkdocs-autorefs then reports as a cross-reference it cannot resolve. On those pages, before
autorefs resolves anything, such references are put back as the text they were, so the
included file renders as it reads on GitHub and stays unedited.
"""

from __future__ import annotations

import re
from typing import Any

INCLUDED = {"format.md"}
"""Pages (paths under docs/) whose text comes whole from a file outside the site."""

_AUTOREF = re.compile(r"<autoref\b([^>]*)>(.*?)</autoref>", re.S)
_IDENTIFIER = re.compile(r'\bidentifier="([^"]*)"')


def on_page_content(html: str, page: Any, **kwargs: Any) -> str:
    if page.file.src_uri not in INCLUDED:
        return html

    def text(m: re.Match[str]) -> str:
        ident = _IDENTIFIER.search(m.group(1))
        return f"[{m.group(2)}][{ident.group(1)}]" if ident else m.group(2)

    return _AUTOREF.sub(text, html)
