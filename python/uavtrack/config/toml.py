"""TOML in and out: reading a config's text (:func:`_parse_toml`, syntax errors as
:class:`~uavtrack.exceptions.ConfigError` naming the source) and a small writer
(:func:`toml_dumps`, behind :meth:`Config.to_toml <uavtrack.config.Config.to_toml>`)."""

from __future__ import annotations

import math
import re
import tomllib
from collections.abc import Mapping
from typing import Any

from uavtrack.exceptions import ConfigError

__all__ = ["toml_dumps"]


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: TOML syntax error: {exc}", source=source) from exc


_BARE_KEY = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(key: str) -> str:
    return key if _BARE_KEY.match(key) else _toml_str(key)


def _toml_str(s: str) -> str:
    out = ['"']
    for ch in s:
        if ch == '"':
            out.append('\\"')
        elif ch == "\\":
            out.append("\\\\")
        elif ch == "\n":
            out.append("\\n")
        elif ch == "\t":
            out.append("\\t")
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return _toml_str(v)
    if isinstance(v, list | tuple):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    if isinstance(v, Mapping):
        if not v:
            return "{}"
        return "{ " + ", ".join(f"{_toml_key(k)} = {_toml_value(x)}" for k, x in v.items()) + " }"
    raise TypeError(f"cannot write {type(v).__name__} as TOML")


def toml_dumps(data: Mapping[str, Any], inline: frozenset[str] = frozenset()) -> str:
    """A TOML document for ``data``; sub-tables whose dotted paths are in ``inline`` stay inline."""
    lines: list[str] = []

    def emit(table: Mapping[str, Any], path: tuple[str, ...]) -> None:
        subs = []
        for k, v in table.items():
            p = (*path, k)
            if isinstance(v, Mapping) and ".".join(p) not in inline:
                subs.append((v, p))
            else:
                lines.append(f"{_toml_key(k)} = {_toml_value(v)}")
        for v, p in subs:
            if lines:
                lines.append("")
            lines.append("[" + ".".join(_toml_key(x) for x in p) + "]")
            emit(v, p)

    emit(data, ())
    return "\n".join(lines) + "\n"
