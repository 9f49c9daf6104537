"""The complete configuration, :class:`Config`: its fields (the tables of :mod:`.tables`),
the state grid it defines, its serialisation (:meth:`Config.to_dict`, :meth:`Config.to_toml`)
and digest (:meth:`Config.digest`, stored in every policy file), and the ways to make one:
:meth:`Config.from_dict`, :meth:`Config.with_overrides`, :func:`load_preset`,
:func:`load_config`, :func:`resolve` (validated by :mod:`.validate`, loaded by :mod:`.load`)."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavtrack._utils.checks import SEED_BOUND
from uavtrack._utils.fields import choice, integer, string
from uavtrack.config.load import (
    _deep_merge,
    _from_mapping,
    _include_target,
    _load_config,
    _load_preset_cached,
)
from uavtrack.config.presets import DEFAULT_PRESET, PRESETS, SENSOR_PRESETS, _read_sensor_preset
from uavtrack.config.tables import (
    _INLINE_TABLES,
    MODELS,
    Axis,
    CameraConfig,
    CostConfig,
    GridConfig,
    RollResponseConfig,
    SensorConfig,
    SolverConfig,
    TargetConfig,
    UavConfig,
    WindConfig,
)
from uavtrack.config.toml import _parse_toml, toml_dumps
from uavtrack.config.validate import _build, _build_sensor
from uavtrack.exceptions import ConfigError

__all__ = ["Config", "load_config", "load_preset", "load_sensor", "resolve"]


_LATER_DEFAULTS = (("sampling", "mc"), ("successor", "nearest"))
"""``[solver]`` fields added after the first release, with the defaults the digest leaves out."""


@dataclass(frozen=True)
class Config:
    """A complete, validated configuration (``source`` is excluded from equality and digest)."""

    name: str = field(metadata=string(nonempty=True).meta)
    description: str = field(metadata=string().meta)
    model: str = field(metadata=choice(MODELS).meta)
    seed: int = field(metadata=integer(ge=0, lt=SEED_BOUND, chain=True).meta)
    uav: UavConfig
    roll_response: RollResponseConfig
    target: TargetConfig
    cost: CostConfig
    camera: CameraConfig
    grid: GridConfig
    solver: SolverConfig
    sensor: SensorConfig = field(default_factory=SensorConfig)
    """What the controller sees of the target (issue 22; default: the truth). Added after the
    first release: :meth:`to_dict` (hence :meth:`to_toml` and :meth:`digest`) leaves the
    table out while it holds its defaults, so every earlier config keeps its digest."""
    wind: WindConfig = field(default_factory=WindConfig)
    """The steady wind of the planning model (issue 27; default: none). Added after the first
    release: left out of :meth:`to_dict` (hence :meth:`digest`) while it holds its defaults."""
    source: str = field(default="<dict>", compare=False)

    def __repr__(self) -> str:
        return (
            f"Config(name={self.name!r}, model={self.model!r}, states={self.n_states}, "
            f"source={self.source!r})"
        )

    # -- grid ------------------------------------------------------------------------------------

    def axes(self) -> list[Axis]:
        """The state axes in ζ order, in display units: the five of the paper (m, m, deg, deg,
        m/s), and in wind (``[wind] speed`` > 0) a sixth, the wind's direction relative to the
        target's heading ζ6 (deg, periodic: :meth:`wind_axis`)."""
        pos, c = self.grid.position, self.uav.roll_commands_deg
        step = (c[-1] - c[0]) / (len(c) - 1) if len(c) > 1 else self.uav.roll_step_deg
        axes = [
            dataclasses.replace(pos, name="zeta1"),
            dataclasses.replace(pos, name="zeta2"),
            dataclasses.replace(self.grid.heading, name="zeta3"),
            Axis("zeta4", float(c[0]), float(step), len(c), False, "deg"),
            dataclasses.replace(self.grid.speed, name="zeta5"),
        ]
        return [*axes, self.wind_axis()] if self.has_wind else axes

    @property
    def has_wind(self) -> bool:
        """Whether the planning model has a wind (``[wind] speed`` > 0): six state axes."""
        return self.wind.speed > 0

    def wind_axis(self) -> Axis:
        """The wind-direction axis ζ6 = ψ_w − ψ_g (deg, periodic, from 0 in steps of
        360/n; one point at W = 0)."""
        n = self.wind.n_directions
        return Axis("zeta6", 0.0, 360.0 / n, n, True, "deg")

    def with_wind_speed(self, speed: float) -> Config:
        """This config with the single wind speed ``speed`` (m/s): a member of a wind library
        (``[wind] speeds``), with the library's ζ6 axis. The speed must be one the library's
        checks accepted (>= 0, below the airspeed)."""
        if not 0 <= speed < self.uav.airspeed:
            raise ConfigError(
                f"wind.speed = {speed!r}: expected a wind speed >= 0 and < uav.airspeed = "
                f"{self.uav.airspeed:g} m/s",
                key="wind.speed",
            )
        wind = WindConfig(speed=float(speed), directions=self.wind.directions)
        return dataclasses.replace(self, wind=wind)

    def axes_si(self) -> list[tuple[float, float, int, bool]]:
        """The axes of :meth:`axes` as ``(start, step, count, periodic)`` in SI units (m, rad,
        rad, m/s, and rad for ζ6)."""
        out = []
        for ax in self.axes():
            scale = math.pi / 180.0 if ax.unit == "deg" else 1.0
            out.append((ax.start * scale, ax.step * scale, ax.count, ax.periodic))
        return out

    @property
    def n_states(self) -> int:
        """Number of grid states N_s = |X|²·|Ψ|·|C|·|W| (times the ζ6 points in wind)."""
        return math.prod(ax.count for ax in self.axes())

    # -- serialisation ---------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """A plain, TOML-shaped dict (axes as ``{start, stop, step}`` tables)."""
        uav = dataclasses.asdict(self.uav)
        uav["roll_commands_deg"] = list(self.uav.roll_commands_deg)
        rr = dataclasses.asdict(self.roll_response)
        for k in ("natural_frequency", "damping", "dead_time"):
            rr[k] = list(rr[k])
        uav["roll_response"] = rr
        camera = {k: list(v) for k, v in dataclasses.asdict(self.camera).items()}
        sensor = {}
        if self.sensor != SensorConfig():
            sensor = {
                "sensor": {
                    k: list(v) if isinstance(v, tuple) else v
                    for k, v in dataclasses.asdict(self.sensor).items()
                    # The default engine is left out: a camera config's digest and TOML stay
                    # what they were before the engine key existed.
                    if not (k == "engine" and v == "python")
                }
            }
        wind = {}
        if self.wind != WindConfig():
            wind = {
                "wind": {
                    k: list(v) if isinstance(v, tuple) else v
                    for k, v in dataclasses.asdict(self.wind).items()
                }
            }
        return {
            "name": self.name,
            "description": self.description,
            "model": self.model,
            "seed": self.seed,
            "uav": uav,
            "target": dataclasses.asdict(self.target),
            "cost": dataclasses.asdict(self.cost),
            "camera": camera,
            "grid": {
                "position": self.grid.position.to_dict(),
                "heading": self.grid.heading.to_dict(),
                "speed": self.grid.speed.to_dict(),
            },
            "solver": dataclasses.asdict(self.solver),
            **sensor,
            **wind,
        }

    def to_toml(self) -> str:
        """The configuration as a complete TOML document (loads back to an equal Config)."""
        return toml_dumps(self.to_dict(), inline=_INLINE_TABLES)

    def digest(self) -> str:
        """SHA-256 hex digest of the canonical JSON of :meth:`to_dict`, without the fields added
        after the first release while they hold their default (``solver.sampling = "mc"``,
        ``solver.successor = "nearest"``), so a policy solved before such a field existed keeps
        matching its config."""
        d = self.to_dict()
        for key, default in _LATER_DEFAULTS:
            if d["solver"][key] == default:
                del d["solver"][key]
        text = json.dumps(
            d,
            sort_keys=True,
            separators=(",", ":"),
            ensure_ascii=True,
            allow_nan=False,
        )
        return hashlib.sha256(text.encode("ascii")).hexdigest()

    def with_overrides(self, overrides: Mapping[str, Any]) -> Config:
        """A new Config: ``overrides`` deep-merged over this one, then validated.

        ``overrides`` is TOML-shaped; as on the Config itself, the roll-response table may also
        be given at top level as ``roll_response`` (merged into ``uav.roll_response``), and
        ``target`` may be the path of a TOML file with a ``[target]`` table (an include, relative
        to the current folder; see the module's docstring).
        """
        over, include = _include_target(dict(overrides), f"<{self.name} + overrides>", Path.cwd())
        over = dict(over)
        alias = over.pop("roll_response", None)
        merged = _deep_merge(self.to_dict(), over)
        if alias is not None and isinstance(merged.get("uav"), Mapping):
            merged["uav"] = _deep_merge(merged["uav"], {"roll_response": alias}, "uav.")
        with include:
            return _build(Config, merged, f"<{self.name} + overrides>", Path.cwd())

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> Config:
        """Validate a complete TOML-shaped dict (or one with ``preset = NAME``) into a Config."""
        return _from_mapping(Config, data, source, Path.cwd())


def _stored_config(data: Mapping[str, Any], source: str) -> Config:
    """:meth:`Config.from_dict` for the config a policy file stores: a roll-response CSV it
    names by an absolute path that no longer exists (the policy was copied to another machine)
    is kept by its path, since flying, querying and exporting the policy do not read it;
    solving again and ``uavtrack verify`` do, and :func:`uavtrack.model.roll_library` then
    refuses it by name."""
    return _from_mapping(Config, data, source, Path.cwd(), stored=True)


def load_preset(name: str) -> Config:
    """The bundled preset ``name`` (one of :data:`PRESETS`)."""
    if not isinstance(name, str) or name not in PRESETS:
        raise ConfigError(
            f"unknown preset {name!r}; available presets: {', '.join(PRESETS)}", key="preset"
        )
    return _load_preset_cached(Config, name)


def load_sensor(spec: str | Path | SensorConfig | None) -> SensorConfig:
    """The sensor of ``spec``: ``"truth"`` (or None: the default, perfect knowledge), the name
    of a bundled sensor preset (:data:`SENSOR_PRESETS`; ``"camera"`` is the documented
    default camera), or the path of a TOML file holding a ``[sensor]`` table (keys it does not
    set keep their defaults); a :class:`SensorConfig` is returned as it is."""
    if isinstance(spec, SensorConfig):
        return spec
    if spec is None or spec == "truth":
        return SensorConfig()
    name = str(spec)
    if name in SENSOR_PRESETS:
        table, source = _read_sensor_preset(name)
        return _build_sensor(table, source)
    p = Path(name)
    if not p.suffix.lower() == ".toml" and not p.is_file():
        raise ConfigError(
            f"sensor = {name!r}: expected 'truth', a sensor preset "
            f"({', '.join(SENSOR_PRESETS)}) or a TOML file with a [sensor] table",
            key="sensor",
        )
    try:
        text = p.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(
            f"{name}: cannot read the sensor file ({exc.strerror or exc})", source=name
        ) from None
    data = _parse_toml(text, name)
    if "sensor" not in data or set(data) != {"sensor"}:
        raise ConfigError(
            f"{name}: expected a file with exactly one table [sensor] (keys: "
            f"{', '.join(data) or 'none'})",
            source=name,
        )
    return _build_sensor(data["sensor"], name)


def load_config(path: str | Path) -> Config:
    """Load a user TOML file (complete, or ``preset = "NAME"`` plus overrides)."""
    return _load_config(Config, path)


def resolve(preset: str | None = None, config: str | Path | None = None) -> Config:
    """The Config named by a preset or a config file (not both); the default preset if neither."""
    if preset is not None and config is not None:
        raise ConfigError(
            f"give either a preset ({preset!r}) or a config file ({str(config)!r}), not both"
        )
    if config is not None:
        return load_config(config)
    return load_preset(DEFAULT_PRESET if preset is None else preset)
