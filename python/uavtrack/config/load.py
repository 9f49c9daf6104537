"""Loading: from a config file, a preset or a dict to a validated Config. A file's bytes and
TOML (:func:`_load_config`), ``preset = "NAME"`` merged under a file's or a dict's keys
(:func:`_from_mapping`, :func:`_deep_merge`), the ``target = "FILE"`` include
(:func:`_include_target`, see :mod:`uavtrack.config`) and the bundled presets, loaded once
(:func:`_load_preset_cached`).

These functions are given the Config class (:mod:`.schema`, above this module, whose
constructors and loaders call them)."""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from functools import cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavtrack.config.presets import PRESETS, _read_preset
from uavtrack.config.tables import _AXIS_PATHS
from uavtrack.config.toml import _parse_toml
from uavtrack.config.validate import _build, _error
from uavtrack.exceptions import ConfigError

if TYPE_CHECKING:
    from uavtrack.config.schema import Config


@cache
def _load_preset_cached(cls: type[Config], name: str) -> Config:
    """The bundled preset ``name`` (a valid name) as a ``cls``, loaded once."""
    data, source, base_dir = _read_preset(name)
    resolved, include = _include_target(data, source, base_dir)
    with include:
        return _build(cls, resolved, source, base_dir)


def _load_config(cls: type[Config], path: str | Path) -> Config:
    """Load a user TOML file (complete, or ``preset = "NAME"`` plus overrides) as a ``cls``."""
    p = Path(path)
    source = str(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError as exc:
        raise ConfigError(f"{source}: no such config file", source=source) from exc
    except OSError as exc:
        reason = exc.strerror or str(exc)
        raise ConfigError(f"{source}: cannot read config file: {reason}", source=source) from exc
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{source}: not UTF-8 text: {exc}", source=source) from exc
    data = _parse_toml(text, source)
    return _from_mapping(cls, data, source, p.resolve().parent)


def _from_mapping(
    cls: type[Config],
    data: Mapping[str, Any],
    source: str,
    base_dir: Path,
    *,
    stored: bool = False,
) -> Config:
    """Apply ``preset = NAME`` (if present) and validate into a ``cls`` (``stored``: see
    :func:`uavtrack.config.validate._build`)."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a table at top level", source=source)
    data, include = _include_target(data, source, base_dir)
    if "preset" not in data:
        with include:
            return _build(cls, data, source, base_dir, stored=stored)
    name = data["preset"]
    if not isinstance(name, str) or name not in PRESETS:
        raise ConfigError(
            f"{source}: preset = {name!r}: expected one of {', '.join(PRESETS)}",
            source=source,
            key="preset",
        )
    rest = {k: v for k, v in data.items() if k != "preset"}
    with include:
        base = _load_preset_cached(cls, name).to_dict()
        return _build(cls, _deep_merge(base, rest), source, base_dir, stored=stored)


class _Included:
    """Where an included ``[target]`` table came from; as a context manager it adds that to a
    ConfigError about a ``target.*`` key (``file`` None: nothing was included)."""

    def __init__(self, file: Path | None = None, written: str = "") -> None:
        self.file, self.written = file, written

    def note(self) -> str:
        return f"in the [target] table of {self.file}, included by target = {self.written!r}"

    def __enter__(self) -> None:
        return None

    def __exit__(self, kind: Any, exc: BaseException | None, tb: Any) -> None:
        if self.file is None or not isinstance(exc, ConfigError):
            return
        key = exc.key or ""
        if key == "target" or key.startswith("target."):
            raise ConfigError(f"{exc} ({self.note()})", source=exc.source, key=exc.key) from exc


def _include_target(
    data: Mapping[str, Any], source: str, base_dir: Path
) -> tuple[Mapping[str, Any], _Included]:
    """``data`` with ``target = "FILE"`` replaced by the ``[target]`` table of FILE (relative
    to ``base_dir``), and the context that names FILE in errors about ``target.*`` keys."""
    written = data.get("target") if isinstance(data, Mapping) else None
    if written is None or isinstance(written, Mapping):
        return data, _Included()
    expected = (
        "a table [target], or the path (a string) of a TOML file with a [target] "
        "table (relative to the config file's folder)"
    )
    if not isinstance(written, str) or not written.strip():
        raise _error(source, "target", written, expected)
    file = Path(written).expanduser()
    if not file.is_absolute():
        file = base_dir / file
    file = file.resolve()

    def fail(why: str) -> ConfigError:
        return _error(source, "target", written, expected, f"included file {file}: {why}")

    try:
        raw = file.read_bytes()
    except FileNotFoundError:
        raise fail("no such file") from None
    except OSError as exc:
        raise fail(f"cannot read it ({exc.strerror or exc})") from None
    try:
        included = tomllib.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise fail(f"not UTF-8 text ({exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise fail(f"TOML syntax error: {exc}") from None
    table = included.get("target")
    if table is None:
        raise fail("no [target] table in it")
    if not isinstance(table, Mapping):
        raise fail(f"its target = {table!r} is not a table (includes do not nest)")
    out = dict(data)
    out["target"] = dict(table)
    return out, _Included(file, written)


def _deep_merge(base: Mapping[str, Any], over: Mapping[str, Any], prefix: str = "") -> dict:
    """``over`` merged into a copy of ``base``: tables recurse, anything else (and axes) replace."""
    out: dict[str, Any] = dict(base)
    for key, value in over.items():
        path = f"{prefix}{key}"
        old = out.get(key)
        if isinstance(value, Mapping) and isinstance(old, Mapping) and path not in _AXIS_PATHS:
            out[key] = _deep_merge(old, value, path + ".")
        else:
            out[key] = value
    return out
