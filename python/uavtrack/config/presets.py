"""The bundled presets: their names (:data:`PRESETS`, files ``presets/NAME.toml`` in the
package), the default one, and reading one's TOML (:func:`_read_preset`). A preset is loaded
into a Config by :func:`uavtrack.config.load_preset`."""

from __future__ import annotations

import importlib.resources
from pathlib import Path
from typing import Any

from uavtrack.config.toml import _parse_toml
from uavtrack.exceptions import ConfigError

__all__ = ["DEFAULT_PRESET", "PRESETS", "SENSOR_PRESETS"]

PRESETS: tuple[str, ...] = (
    "paper-game",
    "paper-stochastic",
    "quick-game",
    "quick-stochastic",
    "road-stochastic",
    "quick-road",
    "road-generator",
    "quick-road-generator",
    "wing-road-generator",
    "j3cub-stochastic",
    "j3cub-paper",
    "wing-stochastic",
    "wing-road",
    "paper-multilinear",
    "paper-fast",
    "quick-wind",
    "paper-wind",
    "wing-wind",
    "road-wind",
    "j3cub-wind",
    "wing-road-wind",
    "sumo-road",
)
"""Names of the bundled presets (files ``presets/NAME.toml``)."""

DEFAULT_PRESET: str = "quick-stochastic"
"""The preset used when neither a preset nor a config file is given."""


SENSOR_PRESETS: tuple[str, ...] = ("camera", "camera-noisy", "camera-short")
"""Names of the bundled sensor presets (files ``presets/sensors/NAME.toml``, each a
``[sensor]`` table): ``uavtrack simulate|evaluate --sensor NAME``; docs/vision.md."""


def _read_sensor_preset(name: str) -> tuple[Any, str]:
    """The ``[sensor]`` table of the bundled sensor preset ``name`` and its source."""
    res = importlib.resources.files("uavtrack") / "presets" / "sensors" / f"{name}.toml"
    source = f"sensor preset {name}"
    try:
        text = res.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read {res}: {exc}", source=source) from exc
    data = _parse_toml(text, source)
    if set(data) != {"sensor"}:
        raise ConfigError(f"{source}: expected exactly one table [sensor]", source=source)
    return data["sensor"], source


def _read_preset(name: str) -> tuple[dict[str, Any], str, Path]:
    """The TOML data of the bundled preset ``name``, its source (for messages) and its folder
    (for relative paths in it); a preset file must be complete."""
    res = importlib.resources.files("uavtrack") / "presets" / f"{name}.toml"
    source = f"preset {name}"
    try:
        text = res.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read {res}: {exc}", source=source) from exc
    data = _parse_toml(text, source)
    if "preset" in data:
        raise ConfigError(f"{source}: a preset file must be complete", source=source)
    return data, source, Path(str(res)).parent
