"""Griffe extension of the docs build: the package's docstrings cross-reference with Sphinx
roles (``:class:`Policy```, ``:func:`~uavtrack.solve```, ``:mod:`.tables```), which Markdown
would print as they stand. After the package is loaded, each role becomes an optional
cross-reference of mkdocs-autorefs around the name as code: a link where the name resolves to
an object the API reference renders, plain code where it does not (no warning either way, so
``mkdocs build --strict`` stays green when a docstring names a private helper).

Loaded by mkdocstrings-python (``extensions:`` in mkdocs.yml); it reads nothing but the
docstrings griffe parsed from the sources, so the build needs no compiled extension.
"""

from __future__ import annotations

import html
import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(class|func|meth|mod|data|attr|exc|obj|const):`(~?)([^`]+)`")


def _absolute(obj: griffe.Object, target: str) -> str | None:
    """The full path of ``target`` as written in a docstring of ``obj``, or None."""
    if target.startswith("."):  # relative to the docstring's package: .tables, ..config
        mod = obj if obj.is_module else obj.module
        base = mod.path if mod.is_package else mod.path.rpartition(".")[0]
        level = len(target) - len(target.lstrip("."))
        parts = base.split(".")
        if level > 1:
            parts = parts[: -(level - 1)]
        return ".".join([*parts, target.lstrip(".")])
    head, _, rest = target.partition(".")
    scope: griffe.Object | None = obj
    while scope is not None:  # the name in scope of the object, its class, its module, ...
        try:
            found = scope.resolve(head)
        except (griffe.NameResolutionError, ValueError, KeyError, AttributeError):
            scope = scope.parent
            continue
        return f"{found}.{rest}" if rest else found
    return target if target.startswith("uavtrack") else None


def _rewrite(obj: griffe.Object) -> None:
    doc = obj.docstring
    if doc is None or ":" not in doc.value:
        return

    def sub(m: re.Match[str]) -> str:
        tilde, target = m.group(2), m.group(3).strip()
        shown = target.rsplit(".", 1)[-1] if tilde else target.lstrip(".")
        code = f"<code>{html.escape(shown)}</code>"
        path = _absolute(obj, target)
        if path is None:
            return code
        return f'<autoref identifier="{html.escape(path)}" optional>{code}</autoref>'

    doc.value = ROLE.sub(sub, doc.value)


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring once the whole package is loaded."""

    def _walk(self, obj: griffe.Object) -> None:
        _rewrite(obj)
        for member in obj.members.values():
            if not member.is_alias and member.parent is obj:
                self._walk(member)  # type: ignore[arg-type]

    def on_package(self, *, pkg: griffe.Module, **kwargs: Any) -> None:  # griffe >= 2
        self._walk(pkg)

    def on_package_loaded(self, *, pkg: griffe.Module, **kwargs: Any) -> None:  # griffe 1
        self._walk(pkg)
