"""Run configuration: TOML presets and user files, validated into frozen dataclasses.

A configuration holds every parameter of the paper's two models (Tables 1–6, PAPER_NOTES.md):
the UAV, the roll-response library of the stochastic model (our Section 3.2 reconstruction), the
target, the cost, the camera, the state grid and the solver. Files are TOML; a user file may start
from a preset with ``preset = "NAME"`` and override any field. Angles are written in degrees in
the files (``*_deg`` names) and exposed in radians through properties; everything else is SI.

**Including a target model.** Instead of a ``[target]`` table, a file (a user file, a preset, or
a dict given to :meth:`Config.from_dict` / :meth:`Config.with_overrides`) may name a TOML file
that holds one, ``target = "target.toml"``, for example the output of ``uavtrack fit-target``
(:mod:`uavtrack.identify`). The path is relative to the including file's folder (the current
folder for dicts). The included file's ``[target]`` table, and nothing else of it, takes the
place of the including file's: with ``preset = "NAME"`` it is merged over the preset's
``[target]`` (keys it does not set keep the preset's values); in a complete file it must set
every key. Includes do not nest (the included ``[target]`` must be a table). An error in the
included table names the including file, the key and the included file, e.g. ``run.toml:
target.accel_std = -1.0: expected a finite number >= 0 (m/s²) (in the [target] table of
/abs/fit.toml, included by target = 'fit.toml')``. The resolved Config is the same as with the
table written inline: :meth:`Config.to_dict` and :meth:`Config.digest` see only the values.

Each field declares its type, range and unit once, as a :mod:`uavtrack._utils.fields` spec in its
dataclass metadata; one parser (:class:`_Table`) applies them table by table, and :func:`_build`
adds only the checks that relate fields (the roll set C and Δ, the grid's circle and speed set W,
the hold period against the roll-response timings, …).
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib.resources
import itertools
import json
import math
import re
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from uavtrack import _core
from uavtrack._utils.checks import SEED_BOUND
from uavtrack._utils.fields import (
    Spec,
    check,
    choice,
    describe,
    integer,
    interval,
    number,
    numbers,
    specs,
    string,
)
from uavtrack._utils.format import fmt_g
from uavtrack.exceptions import ConfigError

__all__ = [
    "DEFAULT_PRESET",
    "PRESETS",
    "SAMPLINGS",
    "Axis",
    "CameraConfig",
    "Config",
    "ConfigError",
    "CostConfig",
    "GridConfig",
    "RollResponseConfig",
    "SolverConfig",
    "TargetConfig",
    "UavConfig",
    "load_config",
    "load_preset",
    "resolve",
    "toml_dumps",
]

PRESETS: tuple[str, ...] = ("paper-game", "paper-stochastic", "quick-game", "quick-stochastic",
                           "road-stochastic", "quick-road", "j3cub-stochastic", "j3cub-paper")
"""Names of the bundled presets (files ``presets/NAME.toml``)."""

DEFAULT_PRESET: str = "quick-stochastic"
"""The preset used when neither a preset nor a config file is given."""

MODELS: tuple[str, ...] = ("stochastic", "game")
"""Accepted values of ``model``."""

SAMPLINGS: tuple[str, ...] = tuple(_core.SAMPLINGS)
"""Accepted values of ``solver.sampling`` (the Rust solver's schemes)."""

ROLL_SOURCES: tuple[str, ...] = ("generated", "csv")
"""Accepted values of ``uav.roll_response.source``."""

_REL_TOL = 1e-9
_MAX_DT = 0.02  # s, the finest-step bound of the Section 3.2 reconstruction

_C_FORM = (
    "a strictly increasing, uniformly spaced list of at least 2 roll commands in (-90, 90) deg "
    "that contains 0"
)
_CSV_EXPECTED = (
    "a non-empty path to an existing roll-response CSV file when source = 'csv' (a relative path "
    "is resolved against the config file's folder)"
)
_NU = "a finite number with 0 < window_nu1 < window_nu2 < 1"


# ------------------------------------------------------------------------------------------------
# Dataclasses (field specs: what each TOML key must hold)


@dataclass(frozen=True)
class Axis:
    """A uniform grid axis: ``count`` values ``start + k·step`` in ``unit``."""

    name: str
    start: float
    step: float
    count: int
    periodic: bool
    unit: str

    @property
    def stop(self) -> float:
        """The last value, in ``unit``."""
        return self.start + (self.count - 1) * self.step

    def values(self) -> np.ndarray:
        """All grid values, in ``unit``."""
        return self.start + np.arange(self.count, dtype=np.float64) * self.step

    def to_dict(self) -> dict[str, float]:
        """The TOML table form ``{start, stop, step}``."""
        return {"start": self.start, "stop": self.stop, "step": self.step}


@dataclass(frozen=True)
class UavConfig:
    """UAV kinematics (Tables 2 and 5): speeds m/s, gravity m/s², roll rate 1/s, altitude m."""

    airspeed: float = field(metadata=number(gt=0, unit="m/s").meta)
    airspeed_std: float = field(metadata=number(ge=0, unit="m/s").meta)
    gravity: float = field(metadata=number(gt=0, unit="m/s²").meta)
    roll_rate: float = field(metadata=number(gt=0, unit="1/s").meta)
    altitude: float = field(metadata=number(gt=0, unit="m").meta)
    roll_commands_deg: tuple[float, ...] = field(metadata=numbers(expected=_C_FORM).meta)
    roll_step_deg: float = field(metadata=number(gt=0, unit="deg").meta)

    @property
    def roll_commands(self) -> np.ndarray:
        """The roll command set C, rad."""
        return np.radians(np.asarray(self.roll_commands_deg, dtype=np.float64))

    @property
    def roll_step(self) -> float:
        """The roll step Δ, rad."""
        return math.radians(self.roll_step_deg)


@dataclass(frozen=True)
class RollResponseConfig:
    """Roll-response library of the stochastic UAV (Section 3.2 reconstruction); times in s."""

    source: str = field(metadata=choice(ROLL_SOURCES).meta)
    csv_path: str = field(metadata=string(note=f"({_CSV_EXPECTED})").meta)
    library_size: int = field(metadata=integer(ge=1).meta)
    natural_frequency: tuple[float, float] = field(metadata=interval(gt=0, unit="rad/s").meta)
    damping: tuple[float, float] = field(metadata=interval(gt=0).meta)
    dead_time: tuple[float, float] = field(
        metadata=interval(ge=0, note="< solver.period", unit="s").meta)
    noise_std_deg: float = field(metadata=number(ge=0, unit="deg").meta)
    noise_tau: float = field(metadata=number(gt=0, unit="s").meta)
    dt: float = field(metadata=number(gt=0, le=_MAX_DT, chain=True, unit="s",
                                      note="and solver.period/dt an integer").meta)

    @property
    def noise_std(self) -> float:
        """Roll noise standard deviation, rad."""
        return math.radians(self.noise_std_deg)

    @property
    def csv_file(self) -> Path | None:
        """The measured roll-response CSV (absolute) when ``source = "csv"``, else None."""
        return Path(self.csv_path) if self.source == "csv" else None


@dataclass(frozen=True)
class TargetConfig:
    """Target motion (Tables 2 and 4): m/s, m/s², deg/s (game) and rad/s (stochastic), m."""

    max_speed: float = field(metadata=number(gt=0, unit="m/s").meta)
    max_accel: float = field(metadata=number(gt=0, unit="m/s²").meta)
    max_turn_rate_deg: float = field(metadata=number(gt=0, unit="deg/s").meta)
    accel_std: float = field(metadata=number(ge=0, unit="m/s²").meta)
    turn_rate_peak_std: float = field(metadata=number(ge=0, unit="rad/s").meta)
    turn_rate_final_std: float = field(
        metadata=number(ge=0, le="turn_rate_peak_std", unit="rad/s").meta)
    window_nu1: float = field(metadata=number(gt=0, lt=1, expected=_NU).meta)
    window_nu2: float = field(
        metadata=number(gt="window_nu1", lt=1, expected=_NU + ", i.e. in ({window_nu1}, 1)").meta)
    min_turn_radius: float = field(metadata=number(gt=0, unit="m").meta)

    @property
    def max_turn_rate(self) -> float:
        """The game target's maximum turn rate ω̄, rad/s."""
        return math.radians(self.max_turn_rate_deg)


@dataclass(frozen=True)
class CostConfig:
    """Cost weights and references of eqs (11)–(12), Table 1; angles in deg."""

    azimuth_lo_deg: float = field(metadata=number(ge=-180, le=180, unit="deg").meta)
    azimuth_hi_deg: float = field(metadata=number(ge="azimuth_lo_deg", le=180, unit="deg").meta)
    lambda1: float = field(metadata=number(ge=0).meta)
    lambda2: float = field(metadata=number(ge=0).meta)
    lambda3: float = field(metadata=number(ge=0).meta)
    elevation_ref_deg: float = field(metadata=number(ge=0, le=90, unit="deg").meta)

    @property
    def azimuth_lo(self) -> float:
        """Lower end ϑ̲ of the zero-cost azimuth band, rad."""
        return math.radians(self.azimuth_lo_deg)

    @property
    def azimuth_hi(self) -> float:
        """Upper end ϑ̄ of the zero-cost azimuth band, rad."""
        return math.radians(self.azimuth_hi_deg)

    @property
    def elevation_ref(self) -> float:
        """Reference elevation of g2, rad."""
        return math.radians(self.elevation_ref_deg)


@dataclass(frozen=True)
class CameraConfig:
    """Gimbal pan limits and azimuth field of regard (Section 4.1), deg."""

    pan_limits_deg: tuple[float, float] = field(
        metadata=interval(ge=-180, le=180, strict=True, unit="deg").meta)
    field_of_regard_deg: tuple[float, float] = field(metadata=interval(
        ge=-180, le=180, strict=True,
        expected="[lo, hi] with -180 <= lo < hi <= 180 (deg) that contains the pan limits "
                 "{pan_limits_deg}",
    ).meta)

    @property
    def pan_limits(self) -> tuple[float, float]:
        """Pan limits (θ_ℓ, θ_u), rad."""
        return (math.radians(self.pan_limits_deg[0]), math.radians(self.pan_limits_deg[1]))

    @property
    def field_of_regard(self) -> tuple[float, float]:
        """Azimuth field of regard (ϑ_ℓ, ϑ_u), rad."""
        lo, hi = self.field_of_regard_deg
        return (math.radians(lo), math.radians(hi))


@dataclass(frozen=True)
class GridConfig:
    """State-grid axes X (m), Ψ (deg, periodic) and W (m/s); the roll axis is C."""

    position: Axis
    heading: Axis
    speed: Axis


@dataclass(frozen=True)
class SolverConfig:
    """Dynamic programming: horizon K (steps), hold period T (s), samples N_p per pair and how
    they are drawn (``sampling``, one of :data:`SAMPLINGS`; stochastic model only: plain Monte
    Carlo ``"mc"``, Latin hypercube ``"lhs"`` or scrambled Sobol' points ``"sobol"``)."""

    horizon: int = field(metadata=integer(ge=1).meta)
    period: float = field(metadata=number(gt=0, unit="s").meta)
    samples: int = field(metadata=integer(ge=1).meta)
    sampling: str = field(default="mc", metadata=choice(SAMPLINGS).meta)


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
    source: str = field(default="<dict>", compare=False)

    def __repr__(self) -> str:
        return (f"Config(name={self.name!r}, model={self.model!r}, states={self.n_states}, "
                f"source={self.source!r})")

    # -- grid ------------------------------------------------------------------------------------

    def axes(self) -> list[Axis]:
        """The five state axes in ζ order, in display units (m, m, deg, deg, m/s)."""
        pos, c = self.grid.position, self.uav.roll_commands_deg
        step = (c[-1] - c[0]) / (len(c) - 1) if len(c) > 1 else self.uav.roll_step_deg
        return [
            dataclasses.replace(pos, name="zeta1"),
            dataclasses.replace(pos, name="zeta2"),
            dataclasses.replace(self.grid.heading, name="zeta3"),
            Axis("zeta4", float(c[0]), float(step), len(c), False, "deg"),
            dataclasses.replace(self.grid.speed, name="zeta5"),
        ]

    def axes_si(self) -> list[tuple[float, float, int, bool]]:
        """The five axes as ``(start, step, count, periodic)`` in SI units (m, rad, rad, m/s)."""
        out = []
        for ax in self.axes():
            scale = math.pi / 180.0 if ax.unit == "deg" else 1.0
            out.append((ax.start * scale, ax.step * scale, ax.count, ax.periodic))
        return out

    @property
    def n_states(self) -> int:
        """Number of grid states N_s = |X|²·|Ψ|·|C|·|W|."""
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
        }

    def to_toml(self) -> str:
        """The configuration as a complete TOML document (loads back to an equal Config)."""
        return toml_dumps(self.to_dict(), inline=_INLINE_TABLES)

    def digest(self) -> str:
        """SHA-256 hex digest of the canonical JSON of :meth:`to_dict`, without the fields added
        after the first release while they hold their default (``solver.sampling = "mc"``), so
        a policy solved before such a field existed keeps matching its config."""
        d = self.to_dict()
        if d["solver"]["sampling"] == "mc":
            del d["solver"]["sampling"]
        text = json.dumps(
            d, sort_keys=True, separators=(",", ":"), ensure_ascii=True,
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
        over, include = _include_target(dict(overrides), f"<{self.name} + overrides>",
                                        Path.cwd())
        over = dict(over)
        alias = over.pop("roll_response", None)
        merged = _deep_merge(self.to_dict(), over)
        if alias is not None and isinstance(merged.get("uav"), Mapping):
            merged["uav"] = _deep_merge(merged["uav"], {"roll_response": alias}, "uav.")
        with include:
            return _build(merged, f"<{self.name} + overrides>", Path.cwd())

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], source: str = "<dict>") -> Config:
        """Validate a complete TOML-shaped dict (or one with ``preset = NAME``) into a Config."""
        return _from_mapping(data, source, Path.cwd())


_INLINE_TABLES = frozenset({"grid.position", "grid.heading", "grid.speed"})
_AXIS_PATHS = _INLINE_TABLES


# ------------------------------------------------------------------------------------------------
# Loading


def load_preset(name: str) -> Config:
    """The bundled preset ``name`` (one of :data:`PRESETS`)."""
    if not isinstance(name, str) or name not in PRESETS:
        raise ConfigError(
            f"unknown preset {name!r}; available presets: {', '.join(PRESETS)}", key="preset"
        )
    return _load_preset_cached(name)


@cache
def _load_preset_cached(name: str) -> Config:
    res = importlib.resources.files("uavtrack") / "presets" / f"{name}.toml"
    source = f"preset {name}"
    try:
        text = res.read_text(encoding="utf-8")
    except OSError as exc:
        raise ConfigError(f"{source}: cannot read {res}: {exc}", source=source) from exc
    data = _parse_toml(text, source)
    if "preset" in data:
        raise ConfigError(f"{source}: a preset file must be complete", source=source)
    base_dir = Path(str(res)).parent
    resolved, include = _include_target(data, source, base_dir)
    with include:
        return _build(resolved, source, base_dir)


def load_config(path: str | Path) -> Config:
    """Load a user TOML file (complete, or ``preset = "NAME"`` plus overrides)."""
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
    return _from_mapping(data, source, p.resolve().parent)


def resolve(preset: str | None = None, config: str | Path | None = None) -> Config:
    """The Config named by a preset or a config file (not both); the default preset if neither."""
    if preset is not None and config is not None:
        raise ConfigError(
            f"give either a preset ({preset!r}) or a config file ({str(config)!r}), not both"
        )
    if config is not None:
        return load_config(config)
    return load_preset(DEFAULT_PRESET if preset is None else preset)


def _parse_toml(text: str, source: str) -> dict[str, Any]:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{source}: TOML syntax error: {exc}", source=source) from exc


def _from_mapping(data: Mapping[str, Any], source: str, base_dir: Path) -> Config:
    """Apply ``preset = NAME`` (if present) and validate."""
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: expected a table at top level", source=source)
    data, include = _include_target(data, source, base_dir)
    if "preset" not in data:
        with include:
            return _build(data, source, base_dir)
    name = data["preset"]
    if not isinstance(name, str) or name not in PRESETS:
        raise ConfigError(
            f"{source}: preset = {name!r}: expected one of {', '.join(PRESETS)}",
            source=source, key="preset",
        )
    rest = {k: v for k, v in data.items() if k != "preset"}
    with include:
        return _build(_deep_merge(load_preset(name).to_dict(), rest), source, base_dir)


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
    expected = ("a table [target], or the path (a string) of a TOML file with a [target] "
                "table (relative to the config file's folder)")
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


# ------------------------------------------------------------------------------------------------
# Validation: one parser applies the field specs; _build adds the checks across fields


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


class _Table:
    """One TOML table being validated: its keys against the fields' specs (``fields``, in order)
    plus the sub-tables ``extra``; every ConfigError names source and dotted key."""

    def __init__(
        self, data: Any, source: str, path: str, fields: Mapping[str, Spec],
        extra: Sequence[str] = (),
    ):
        self.source, self.path = source, path
        if not isinstance(data, Mapping):
            what = f"a table [{path}]" if path else "a table at top level"
            raise ConfigError(
                f"{source}: {path or '<top>'} = {data!r}: expected {what}", source=source, key=path
            )
        keys = (*fields, *extra)
        where = f"in [{path}]" if path else "at top level"
        for k in data:
            if k not in keys:
                key = self.key(k)
                raise ConfigError(
                    f"{source}: unknown key {key!r}; accepted keys {where}: {', '.join(keys)}",
                    source=source, key=key,
                )
        self.data, self.specs = data, dict(fields)
        self.defaults: dict[str, Any] = {}
        self.values: dict[str, Any] = {}

    def key(self, k: str) -> str:
        """The dotted key of field ``k``."""
        return f"{self.path}.{k}" if self.path else k

    def fail(self, k: str, value: Any, expected: str, why: str = "") -> ConfigError:
        """A ConfigError for field ``k`` holding ``value``."""
        return _error(self.source, self.key(k), value, expected, why)

    def get(self, k: str, expected: str) -> Any:
        """The raw value of field ``k``; a missing field is an error."""
        if k not in self.data:
            key = self.key(k)
            raise ConfigError(
                f"{self.source}: missing key {key!r} (expected {expected}); a config file without "
                f'`preset = "NAME"` must set every field',
                source=self.source, key=key,
            )
        return self.data[k]

    def expected(self, k: str, spec: Spec | None = None) -> str:
        """The text of ``spec`` (default: field ``k``'s), bounds shown with the values so far."""
        return describe(self.specs[k] if spec is None else spec, k, self.values)

    def parse(self, through: str | None = None) -> dict[str, Any]:
        """Check the fields not checked yet, in order (up to ``through`` if given): the checked
        values so far (a bound naming a field refers to its value here)."""
        for k, spec in self.specs.items():
            if k not in self.values:
                if k not in self.data and k in self.defaults:
                    self.values[k] = self.defaults[k]
                    continue
                raw = self.get(k, self.expected(k))
                self.values[k] = check(raw, spec, name=k, refs=self.values, source=self.source,
                                       key=self.key(k))
            if k == through:
                break
        return self.values

    def reject(self, k: str, why: str = "", spec: Spec | None = None) -> ConfigError:
        """A ConfigError for field ``k`` (raw value) with its spec's text (or ``spec``'s)."""
        return self.fail(k, self.data[k], self.expected(k, spec), why)

    def table(self, k: str, cls: type | None = None, extra: Sequence[str] = ()) -> _Table:
        """Sub-table ``k``, its fields declared by dataclass ``cls``."""
        path = self.key(k)
        t = _Table(self.get(k, f"a table [{path}]"), self.source, path,
                   {} if cls is None else specs(cls), extra)
        if cls is not None:
            # Fields added after the first release carry a default: files written before them
            # stay valid (and keep their digest, see Config.digest).
            t.defaults = {f.name: f.default for f in dataclasses.fields(cls)
                          if f.default is not dataclasses.MISSING}
        return t


def _error(source: str, key: str, value: Any, expected: str, why: str = "") -> ConfigError:
    reason = f"{why}; expected {expected}" if why else f"expected {expected}"
    return ConfigError(f"{source}: {key} = {value!r}: {reason}", source=source, key=key)


def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


_TABLES = ("uav", "target", "cost", "camera", "grid", "solver")
_AXIS_SPECS = {"start": number(), "stop": number(ge="start"), "step": number(gt=0)}


def _close(a: float, b: float) -> bool:
    return abs(a - b) <= _REL_TOL * max(abs(a), abs(b), 1e-300)


def _near_int(x: float) -> bool:
    return abs(x - round(x)) <= _REL_TOL * max(1.0, abs(x))


def _uniform_step(values: Sequence[float]) -> float | None:
    """The common spacing of strictly increasing, uniformly spaced values, else None."""
    if len(values) < 2:
        return None
    step = (values[-1] - values[0]) / (len(values) - 1)
    diffs = [b - a for a, b in itertools.pairwise(values)]
    if step <= 0 or any(d <= 0 or abs(d - step) > _REL_TOL * step for d in diffs):
        return None
    return step


def _axis(
    t: _Table, k: str, unit: str, *, periodic: bool = False, min_count: int = 1
) -> tuple[Axis, Any]:
    """Grid axis ``k`` of table ``t`` (table or list form) and the raw value, for messages."""
    form = (
        f"a table {{start, stop, step}} (step > 0, stop >= start, (stop - start)/step an "
        f"integer) or a non-empty, strictly increasing, uniformly spaced list of numbers ({unit})"
    )
    raw = t.get(k, form)
    if isinstance(raw, Mapping):
        axis_specs = {n: dataclasses.replace(s, unit=unit) for n, s in _AXIS_SPECS.items()}
        v = _Table(raw, t.source, t.key(k), axis_specs).parse()
        start, stop, step = v["start"], v["stop"], v["step"]
        n = (stop - start) / step
        if not _near_int(n):
            raise t.fail(k, raw, f"a step that divides stop - start exactly ({unit})",
                         f"(stop - start)/step = {fmt_g(n)} is not an integer")
        count = round(n) + 1
    elif isinstance(raw, list):
        if not raw:
            raise t.fail(k, raw, form, "empty axis")
        bad = [i for i, x in enumerate(raw) if not (_is_number(x) and math.isfinite(x))]
        if bad:
            raise t.fail(k, raw, form, f"item {bad[0]} ({raw[bad[0]]!r}) is not a finite number")
        vals = [float(x) for x in raw]
        start, count = vals[0], len(vals)
        if count == 1:
            step = 360.0 if periodic else 1.0
        else:
            got = _uniform_step(vals)
            if got is None:
                raise t.fail(k, raw, form, "not strictly increasing and uniformly spaced")
            step = got
    else:
        raise t.fail(k, raw, form)
    if count < min_count:
        raise t.fail(k, raw, f"at least {min_count} grid points", f"{count} grid point(s)")
    return Axis(k, start, step, count, periodic, unit), raw


def _build(data: Mapping[str, Any], source: str, base_dir: Path) -> Config:
    """Validate a complete TOML-shaped mapping into a Config (first error raised): the field
    specs table by table, in file order, and the checks across fields where they belong."""
    top = _Table(data, source, "", specs(Config), _TABLES)
    head = top.parse()

    # [uav]: C strictly increasing, uniform, within (-90, 90), containing 0; Δ its spacing.
    u = top.table("uav", UavConfig, ("roll_response",))
    commands = u.parse(through="roll_commands_deg")["roll_commands_deg"]
    if len(commands) < 2:
        raise u.reject("roll_commands_deg", "fewer than 2 commands")
    c_step = _uniform_step(commands)
    if c_step is None:
        raise u.reject("roll_commands_deg", "not strictly increasing and uniformly spaced")
    if not all(-90 < x < 90 for x in commands):
        raise u.reject("roll_commands_deg", "a command outside (-90, 90) deg")
    if 0.0 not in commands:
        raise u.reject("roll_commands_deg", "C does not contain 0")
    if not _close(u.parse()["roll_step_deg"], c_step):
        raise u.fail("roll_step_deg", u.data["roll_step_deg"],
                     f"the spacing of uav.roll_commands_deg, {fmt_g(c_step)} deg",
                     "the roll step Δ does not fit the roll set C")
    uav = UavConfig(**u.values)

    # [uav.roll_response]: the CSV file exists (resolved against the config file's folder).
    r = u.table("roll_response", RollResponseConfig)
    rr = r.parse(through="csv_path")
    if rr["source"] == "csv":
        csv_path = rr["csv_path"]
        if not csv_path.strip():
            raise r.fail("csv_path", csv_path, _CSV_EXPECTED, "empty path with source = 'csv'")
        file = Path(csv_path).expanduser()
        if not file.is_absolute():
            file = base_dir / file
        file = file.resolve()
        if not file.is_file():
            raise r.fail("csv_path", csv_path, _CSV_EXPECTED, f"no such file {str(file)!r}")
        rr["csv_path"] = str(file)
    roll_response = RollResponseConfig(**r.parse())

    g = top.table("target", TargetConfig)
    target = TargetConfig(**g.parse())
    cost = CostConfig(**top.table("cost", CostConfig).parse())

    # [camera]: the field of regard contains the pan limits.
    m = top.table("camera", CameraConfig)
    camera = CameraConfig(**m.parse())
    (pan_lo, pan_hi), (fov_lo, fov_hi) = camera.pan_limits_deg, camera.field_of_regard_deg
    if not (fov_lo <= pan_lo and pan_hi <= fov_hi):
        raise m.reject("field_of_regard_deg")

    # [grid]: Ψ covers the circle once; W starts at 0.
    gr = top.table("grid", extra=_fields(GridConfig))
    position, _ = _axis(gr, "position", "m")
    heading, h_raw = _axis(gr, "heading", "deg", periodic=True, min_count=2)
    h_form = "a heading axis with values in [0, 360) and count·step = 360 deg (the whole circle)"
    if heading.start < 0 or heading.stop >= 360:
        raise gr.fail("heading", h_raw, h_form,
                      f"values from {fmt_g(heading.start)} to {fmt_g(heading.stop)} deg")
    if not _close(heading.count * heading.step, 360.0):
        raise gr.fail("heading", h_raw, h_form,
                      f"count·step = {heading.count} × {fmt_g(heading.step)} = "
                      f"{fmt_g(heading.count * heading.step)} deg does not cover the circle")
    speed, s_raw = _axis(gr, "speed", "m/s")
    if speed.start < 0:
        raise gr.fail("speed", s_raw, "a speed axis with start >= 0 (m/s)")
    grid = GridConfig(position, heading, speed)

    st = top.table("solver", SolverConfig)
    solver = SolverConfig(**st.parse())

    # Checks across tables.
    period, dt, airspeed = solver.period, roll_response.dt, uav.airspeed
    if not roll_response.dead_time[1] < period:
        at_period = dataclasses.replace(r.specs["dead_time"],
                                        note=f"< solver.period = {fmt_g(period)}")
        raise r.reject("dead_time", spec=at_period)
    if not _near_int(period / dt):
        raise r.fail("dt", r.data["dt"],
                     f"a step that divides solver.period = {fmt_g(period)} s, with 0 < dt <= "
                     f"{_MAX_DT} (s)", f"period/dt = {fmt_g(period / dt)} is not an integer")
    max_speed = target.max_speed
    if head["model"] == "game":
        if solver.sampling != "mc":
            raise st.fail("sampling", solver.sampling,
                          "'mc' with model = 'game' (the game solve is deterministic: it draws "
                          "no samples)")
        if not max_speed < airspeed:
            raise g.fail("max_speed", g.data["max_speed"],
                         f"a finite number < uav.airspeed = {fmt_g(airspeed)} (m/s)",
                         "target max speed not below the airspeed")
        a_t = target.max_accel * period
        n_w = max_speed / a_t
        if not _near_int(n_w) or round(n_w) < 1:
            raise g.fail("max_speed", g.data["max_speed"],
                         f"a multiple of āT = {fmt_g(a_t)} m/s (eq. 5: the game's speed set "
                         "W = {0, āT, 2āT, …, v̄} must be invariant under the target's actions)",
                         f"v̄/(āT) = {fmt_g(n_w)} is not a positive integer")
        if not (speed.start == 0 and _close(speed.step, a_t) and speed.count == round(n_w) + 1):
            raise gr.fail(
                "speed", s_raw,
                f"exactly W = {{0, āT, 2āT, …, v̄}} = {{start = 0, stop = {fmt_g(max_speed)}, "
                f"step = {fmt_g(a_t)}}} m/s with ā = target.max_accel, T = solver.period, "
                "v̄ = target.max_speed (eq. 5: W must be invariant under the target's "
                "accelerations)",
                "the game model's speed axis is not W",
            )
    if not speed.stop < airspeed:
        raise gr.fail("speed", s_raw, f"a largest value < uav.airspeed = {fmt_g(airspeed)} m/s",
                      f"top speed {fmt_g(speed.stop)} m/s: target max speed not below the "
                      "airspeed")
    if head["model"] == "stochastic" and not speed.stop <= max_speed * (1 + _REL_TOL):
        raise gr.fail("speed", s_raw,
                      f"a largest value <= target.max_speed = {fmt_g(max_speed)} m/s",
                      f"top speed {fmt_g(speed.stop)} m/s is above the target's max speed")

    return Config(**head, uav=uav, roll_response=roll_response, target=target, cost=cost,
                  camera=camera, grid=grid, solver=solver, source=source)


# ------------------------------------------------------------------------------------------------
# A small TOML writer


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
