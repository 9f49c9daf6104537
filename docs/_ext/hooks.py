"""MkDocs hooks of the docs build (``hooks:`` in mkdocs.yml).

- **Subscripts.** The pages and docstrings write the paper's notation as plain text, as the
  README always did and as GitHub shows it: ``μ_0``, ``V_{k+1}``, ``N_p^−0.5``. On the site,
  a single-letter symbol's ``_x`` / ``_xy`` / ``_{...}`` becomes a subscript and a ``^−0.5``
  after it a superscript, in the text of a page only (never in code or in the API reference's
  headings, so identifiers such as ``uav_step`` or ``n_states`` and every code block stay as
  written).
- **Included documents.** Pages that include a document written for the repository rather
  than for the site (``docs/format.md`` includes ``embedded_export/FORMAT.md`` whole) may hold
  text such as ``L[b][j]`` (segment j of block b), which Markdown reads as a reference link
  ``[b][j]`` and mkdocs-autorefs then reports as a cross-reference it cannot resolve. On those
  pages, before autorefs resolves anything, such references are put back as the text they
  were, so the included file renders as it reads on GitHub and stays unedited.
"""

from __future__ import annotations

import re
from typing import Any

INCLUDED = {"format.md"}
"""Pages (paths under docs/) whose text comes whole from a file outside the site."""

_AUTOREF = re.compile(r"<autoref\b([^>]*)>(.*?)</autoref>", re.S)
_IDENTIFIER = re.compile(r'\bidentifier="([^"]*)"')
_TAG = re.compile(r"(<[^>]*>)")
_VERBATIM = {"code", "pre", "script", "style", "kbd", "samp"}
_LETTER = "A-Za-zα-ωΑ-Ωϑϱϕℓ"
_SUBSCRIPT = re.compile(
    rf"(?<![A-Za-z0-9_'])([{_LETTER}][\u0300-\u036f]?'?)_(\{{([^{{}}<>]+)\}}|[{_LETTER}0-9]{{1,2}})"
    rf"(?![_{_LETTER}0-9])"
    r"(?:\^([−-]?[0-9.]*[0-9]))?"
)


def math_text(text: str) -> str:
    """``text`` (HTML text outside tags) with the notation's sub- and superscripts marked up."""

    def sub(m: re.Match[str]) -> str:
        low = m.group(3) if m.group(3) is not None else m.group(2)
        sup = f"<sup>{m.group(4)}</sup>" if m.group(4) else ""
        return f"{m.group(1)}<sub>{low}</sub>{sup}"

    return _SUBSCRIPT.sub(sub, text)


def math_html(html: str) -> str:
    """:func:`math_text` over the text of ``html`` outside code, preformatted and script."""
    out, verbatim, heading = [], 0, ""
    for part in _TAG.split(html):
        if part.startswith("<"):
            m = re.match(r"</?\s*([a-zA-Z0-9]+)", part)
            name = m.group(1).lower() if m else ""
            closing = part.startswith("</")
            if name in _VERBATIM and not part.endswith("/>"):
                verbatim = max(verbatim + (-1 if closing else 1), 0)
            elif not heading and not closing and "doc-heading" in part:
                heading = name  # an API object's heading: its name is an identifier
            elif heading and closing and name == heading:
                heading = ""
            out.append(part)
        else:
            out.append(part if verbatim or heading else math_text(part))
    return "".join(out)


def on_page_content(html: str, page: Any, **kwargs: Any) -> str:
    if page.file.src_uri in INCLUDED:

        def text(m: re.Match[str]) -> str:
            ident = _IDENTIFIER.search(m.group(1))
            return f"[{m.group(2)}][{ident.group(1)}]" if ident else m.group(2)

        html = _AUTOREF.sub(text, html)
    return math_html(html)
