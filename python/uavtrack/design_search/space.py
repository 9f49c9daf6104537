"""The search space of ``uavtrack design`` (``space.toml``), read and validated strictly:
:func:`load_space` turns the file into a :class:`Space`, whose :meth:`Space.candidates` are
every combination of the searched values applied to the base config.

The file's tables (every key is optional but ``[search]``; an unknown table or key, or a bad
value, is refused with a :class:`~uavtrack.exceptions.ConfigError` naming the file, the key,
the value and what is accepted):

- ``[search]``: the settings searched, each a list of values or a range
  ``{start, stop, step}`` (``stop`` included). Keys are config paths (:data:`SEARCH_KEYS`),
  written quoted (``"solver.period" = [1.0, 2.0]``) or as TOML dotted keys, plus ``replan``
  (the re-planning period of the flight, s, or ``"hold"``: every T). Every combination is a
  candidate; each candidate's config is validated before anything is solved.
- ``[evaluate]``: how candidates are flown (:class:`EvalSpec`): ``targets``, ``truth_model``,
  ``aircraft``, ``turbulence``, ``winds``, ``wind_direction``, ``runs``, ``minutes``, ``warmup``,
  ``seed``, ``standoff``.
- ``[constraints]``: what a winner must meet (:class:`Constraints`): ``flash_budget``,
  ``node_memory``, ``lost_sight``.
- ``[screen]``: the successive-halving screen (:class:`ScreenSpec`): ``rungs``, ``eta``,
  ``coarsen``, ``runs``, ``minutes``.
- ``[ray]``: ``cpus_per_candidate``, ``max_retries``.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import tomllib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from uavtrack._utils.format import fmt_g
from uavtrack._utils.memory import parse_bytes
from uavtrack.config import Config
from uavtrack.config.tables import SAMPLINGS, SUCCESSORS
from uavtrack.exceptions import ConfigError

__all__ = [
    "SEARCH_KEYS",
    "TARGET_KINDS",
    "TRUTH_MODELS",
    "Candidate",
    "Constraints",
    "EvalSpec",
    "RayOptions",
    "ScreenSpec",
    "Space",
    "TargetSpec",
    "load_space",
]

_NUM = "a finite number"
SEARCH_KEYS: dict[str, str] = {
    "solver.period": f"{_NUM} > 0 (T, s)",
    "solver.horizon": "an integer >= 1 (K)",
    "solver.samples": "an integer >= 1 (N_p)",
    "solver.sampling": f"one of {', '.join(map(repr, SAMPLINGS))}",
    "solver.successor": f"one of {', '.join(map(repr, SUCCESSORS))}",
    "uav.roll_commands_deg": "a list of evenly spaced roll commands, deg (the command set C)",
    "uav.roll_response.library_size": "an integer >= 1",
    "grid.position.step": f"{_NUM} > 0 (m)",
    "grid.position.start": f"{_NUM} (m)",
    "grid.position.stop": f"{_NUM} (m)",
    "grid.heading.step": f"{_NUM} > 0 dividing 360 (deg)",
    "grid.speed.step": f"{_NUM} > 0 (m/s)",
    "grid.speed.stop": f"{_NUM} (m/s)",
    "target.accel_std": f"{_NUM} >= 0 (m/s²)",
    "target.turn_rate_peak_std": f"{_NUM} >= 0 (rad/s)",
    "target.turn_rate_final_std": f"{_NUM} >= 0 (rad/s)",
    "target.window_nu1": f"{_NUM} (ν1)",
    "target.window_nu2": f"{_NUM} (ν2)",
    "target.min_turn_radius": f"{_NUM} > 0 (m)",
    "target.max_speed": f"{_NUM} > 0 (m/s)",
    "replan": "a re-planning period > 0 (s, a multiple of 0.1) or 'hold' (every T)",
}
"""The settings ``[search]`` may name, with what each accepts. Nothing that changes the world
the candidates are scored in (airspeed, altitude, cost, camera) is searchable: every candidate
meets the same world and the same runs."""

TARGET_KINDS = ("stochastic", "sumo", "road", "replay")
"""The ``[evaluate] targets``: the stochastic target of the base config's ``[target]``, a car
in SUMO traffic (the reference road traffic, SUMO's defaults of ``uavtrack evaluate --target
sumo``; the ``sumo`` extra), the home-made road driver, and ``replay:FILE`` (a held-out
recorded track, relative to space.toml)."""
TRUTH_MODELS = ("default", "planning", "jsbsim")
"""The ``[evaluate] truth_model`` choices (as ``uavtrack evaluate --truth-model``)."""

_TABLES = ("search", "evaluate", "constraints", "screen", "ray")


def _fail(source: str, key: str, value: Any, expected: str, why: str = "") -> ConfigError:
    shown = "(missing)" if value is _MISSING else repr(value)
    extra = f" ({why})" if why else ""
    return ConfigError(
        f"{source}: {key} = {shown}: expected {expected}{extra}", source=source, key=key
    )


_MISSING = object()


def _is_num(x: Any) -> bool:
    return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)


def _number(
    source: str, key: str, v: Any, *, gt: float | None = None, ge: float | None = None
) -> float:
    what = _NUM + (
        f" > {fmt_g(gt)}" if gt is not None else f" >= {fmt_g(ge)}" if ge is not None else ""
    )
    if not _is_num(v) or (gt is not None and v <= gt) or (ge is not None and v < ge):
        raise _fail(source, key, v, what)
    return float(v)


def _integer(source: str, key: str, v: Any, *, ge: int) -> int:
    if isinstance(v, bool) or not isinstance(v, int) or v < ge:
        raise _fail(source, key, v, f"an integer >= {ge}")
    return int(v)


def _check_keys(source: str, table: str, got: Mapping[str, Any], known: Sequence[str]) -> None:
    for k in got:
        if k not in known:
            raise ConfigError(
                f"{source}: {table}.{k}: unknown key; expected one of {', '.join(known)}",
                source=source,
                key=f"{table}.{k}",
            )


@dataclass(frozen=True)
class TargetSpec:
    """One target the candidates are flown on: ``kind`` (:data:`TARGET_KINDS`) and, for a
    replay, the track's ``path`` (resolved) and its ``text`` (the CSV, carried to the workers)."""

    kind: str
    path: str = ""
    text: str = field(default="", repr=False, compare=False)

    @property
    def label(self) -> str:
        """``stochastic``, ``sumo``, ``road`` or ``replay:NAME``."""
        return self.kind if self.kind != "replay" else f"replay:{Path(self.path).name}"


@dataclass(frozen=True)
class EvalSpec:
    """How every candidate is flown (``[evaluate]``): paired on common random numbers against
    LGVF at its auto-tuned (or given) standoff, on each target and wind."""

    targets: tuple[TargetSpec, ...] = (TargetSpec("stochastic"),)
    truth_model: str = "default"
    aircraft: str | None = None
    turbulence: float | None = None
    winds: tuple[float, ...] = (0.0,)
    wind_direction: float = 0.0
    runs: int = 8
    minutes: float = 5.0
    warmup: float = 60.0
    seed: int = 1
    standoff: float | None = None
    """LGVF's standoff (m); None: swept per target (``"auto"``, the default)."""


@dataclass(frozen=True)
class Constraints:
    """What the winner must meet (``[constraints]``)."""

    flash_budget: int = 1 << 20
    """Largest binary, bytes (default 1 MiB)."""
    node_memory: int | None = None
    """Memory of one node, bytes: a candidate whose estimated peak solve memory exceeds it is
    never solved; None (``"available"``): the memory available on this machine."""
    lost_sight: str = "baseline"
    """``"baseline"``: no more losses of sight than LGVF on any target and wind; ``"any"``."""


@dataclass(frozen=True)
class ScreenSpec:
    """The successive-halving screen (``[screen]``): ``rungs`` levels (1: none); below the
    top, each candidate is solved with its position step multiplied by ``coarsen`` per level
    (about coarsen² fewer states) and flown on ``runs`` runs × ``minutes``; the best
    ⌈n/``eta``⌉ go up a level. The top level is the candidate's own grid and ``[evaluate]``."""

    rungs: int = 1
    eta: int = 3
    coarsen: float = 2.0
    runs: int | None = None
    """Runs per target and wind on the screen's levels (default: half of ``[evaluate] runs``,
    at least 2)."""
    minutes: float | None = None
    """Minutes per run there (default: ``[evaluate] minutes``)."""


@dataclass(frozen=True)
class RayOptions:
    """How the candidates run on Ray (``[ray]``)."""

    cpus_per_candidate: int = 1
    max_retries: int = 3
    """Times Ray reruns a unit whose worker or node died (system failures only)."""


@dataclass(frozen=True)
class Candidate:
    """One point of the space: ``settings`` (search key → value, in the file's order), its
    validated ``config`` and ``replan`` (s; None: every T). ``key`` is a digest of the settings
    (not of the order it was scheduled in)."""

    settings: tuple[tuple[str, Any], ...]
    config: Config = field(repr=False)
    replan: float | None = None

    @property
    def key(self) -> str:
        """A short digest of the candidate's settings and config: its name on disk."""
        text = json.dumps(
            [list(map(list, self.settings)), self.config.digest(), self.replan],
            sort_keys=True,
            default=str,
        )
        return hashlib.sha256(text.encode()).hexdigest()[:12]

    @property
    def label(self) -> str:
        """``key=value`` pairs for people."""
        return " ".join(f"{k.rsplit('.', 1)[-1]}={_show(v)}" for k, v in self.settings) or "base"


def _show(v: Any) -> str:
    if isinstance(v, list | tuple):
        return "[" + ",".join(_show(x) for x in v) + "]"
    return fmt_g(v) if _is_num(v) else str(v)


@dataclass(frozen=True)
class Space:
    """A validated space.toml: the searched ``values`` per key, and how to fly, constrain,
    screen and spread the candidates."""

    source: str
    base: Config = field(repr=False)
    values: tuple[tuple[str, tuple[Any, ...]], ...]
    evaluate: EvalSpec = EvalSpec()
    constraints: Constraints = Constraints()
    screen: ScreenSpec = ScreenSpec()
    ray: RayOptions = RayOptions()
    text: str = field(default="", repr=False)

    def candidates(self) -> list[Candidate]:
        """Every combination of the searched values, in the file's order (the last key varies
        fastest), each config validated."""
        keys = [k for k, _ in self.values]
        out = []
        for combo in itertools.product(*(v for _, v in self.values)):
            out.append(_candidate(self.source, self.base, list(zip(keys, combo, strict=True))))
        return out


def _candidate(source: str, base: Config, settings: list[tuple[str, Any]]) -> Candidate:
    over: dict[str, Any] = {}
    replan: float | None = None
    for key, value in settings:
        if key == "replan":
            replan = None if value == "hold" else float(value)
            continue
        node = over
        parts = key.split(".")
        for p in parts[:-1]:
            node = node.setdefault(p, {})
        node[parts[-1]] = value
        if key == "uav.roll_commands_deg":
            # The roll step Δ is the command set's spacing: it goes with the set (the config
            # checks that the set is evenly spaced at Δ).
            over["uav"]["roll_step_deg"] = abs(value[1] - value[0])
    # An axis is replaced whole by an override: complete it from the base.
    for name in ("position", "heading", "speed"):
        ax = over.get("grid", {}).get(name)
        if ax is not None:
            b = getattr(base.grid, name)
            over["grid"][name] = {"start": b.start, "stop": b.stop, "step": b.step} | ax
    try:
        config = base.with_overrides(over) if over else base
    except ConfigError as e:
        # Name the searched setting the config refused (its key, or the axis it is part of).
        culprit = [
            (k, v)
            for k, v in settings
            if e.key and (k == e.key or k.startswith(e.key + ".") or e.key.startswith(k))
        ] or settings
        shown = ", ".join(f"search.{k} = {_show(v)}" for k, v in culprit)
        raise ConfigError(
            f"{source}: {shown}: not a valid config: {e}",
            source=source,
            key=f"search.{culprit[0][0]}",
        ) from None
    return Candidate(tuple((k, v) for k, v in settings), config, replan)


def _flatten(table: Mapping[str, Any], prefix: str = "") -> list[tuple[str, Any]]:
    out: list[tuple[str, Any]] = []
    for k, v in table.items():
        path = f"{prefix}{k}"
        if isinstance(v, Mapping) and not _is_range(v):
            out.extend(_flatten(v, path + "."))
        else:
            out.append((path, v))
    return out


def _is_range(v: Mapping[str, Any]) -> bool:
    return set(v) <= {"start", "stop", "step"} and bool(v)


def _range(source: str, key: str, v: Mapping[str, Any]) -> tuple[float, ...]:
    what = "a range {start, stop, step} of finite numbers with step > 0 and stop >= start"
    if set(v) != {"start", "stop", "step"} or not all(_is_num(x) for x in v.values()):
        raise _fail(source, f"search.{key}", dict(v), what)
    start, stop, step = v["start"], v["stop"], v["step"]
    if step <= 0 or stop < start:
        raise _fail(source, f"search.{key}", dict(v), what)
    n = math.floor((stop - start) / step + 1e-9) + 1
    if n > 1000:
        raise _fail(source, f"search.{key}", dict(v), what, f"{n} values; at most 1000")
    ints = all(isinstance(x, int) for x in (start, stop, step))
    return tuple((start + i * step) if ints else round(start + i * step, 12) for i in range(n))


def _search_value(source: str, key: str, v: Any) -> Any:
    """One searched value, checked for its type (the config checks the rest)."""
    name = f"search.{key}"
    expected = SEARCH_KEYS[key]
    if key == "replan":
        if v == "hold":
            return v
        if not _is_num(v) or v <= 0 or abs(v * 10 - round(v * 10)) > 1e-9:
            raise _fail(source, name, v, expected)
        return float(v)
    if key in ("solver.sampling", "solver.successor"):
        choices = SAMPLINGS if key == "solver.sampling" else SUCCESSORS
        if v not in choices:
            raise _fail(source, name, v, expected)
        return v
    if key == "uav.roll_commands_deg":
        if not isinstance(v, list) or len(v) < 2 or not all(_is_num(x) for x in v):
            raise _fail(source, name, v, expected)
        return [float(x) for x in v]
    if key in ("solver.horizon", "solver.samples", "uav.roll_response.library_size"):
        if isinstance(v, bool) or not isinstance(v, int) or v < 1:
            if _is_num(v) and float(v).is_integer() and v >= 1:
                return int(v)
            raise _fail(source, name, v, expected)
        return v
    if not _is_num(v):
        raise _fail(source, name, v, expected)
    return float(v)


def _parse_search(source: str, table: Any) -> tuple[tuple[str, tuple[Any, ...]], ...]:
    if not isinstance(table, Mapping) or not table:
        raise _fail(source, "search", table, "a table naming at least one setting to search", "")
    out = []
    for key, raw in _flatten(table):
        if key not in SEARCH_KEYS:
            raise ConfigError(
                f"{source}: search.{key}: unknown setting; expected one of "
                f"{', '.join(SEARCH_KEYS)}",
                source=source,
                key=f"search.{key}",
            )
        if isinstance(raw, Mapping):
            vals: Sequence[Any] = _range(source, key, raw)
        elif (
            isinstance(raw, list)
            and raw
            and not (key == "uav.roll_commands_deg" and all(_is_num(x) for x in raw))
        ):
            vals = raw
        else:
            raise _fail(
                source,
                f"search.{key}",
                raw,
                f"a non-empty list of values ({SEARCH_KEYS[key]}) or a range {{start, stop, step}}",
            )
        checked = tuple(_search_value(source, key, v) for v in vals)
        if len({json.dumps(v) for v in checked}) != len(checked):
            raise _fail(source, f"search.{key}", raw, "distinct values", "a value is repeated")
        out.append((key, checked))
    return tuple(out)


def _parse_targets(source: str, raw: Any, folder: Path) -> tuple[TargetSpec, ...]:
    key = "evaluate.targets"
    expected = "a non-empty list of 'stochastic', 'sumo', 'road' or 'replay:FILE' (a t,x,y CSV)"
    if not isinstance(raw, list) or not raw:
        raise _fail(source, key, raw, expected)
    out = []
    for t in raw:
        if not isinstance(t, str):
            raise _fail(source, key, t, expected)
        kind, _, rest = t.partition(":")
        if kind not in TARGET_KINDS or (kind == "replay") != bool(rest):
            raise _fail(source, key, t, expected)
        if kind == "sumo":
            from uavtrack.sim.targets import require_sumo

            try:
                require_sumo(f"{source}: {key} = 'sumo'")
            except ImportError as e:  # the extra is missing: refused before anything is solved
                raise ConfigError(str(e), source=source, key=key) from None
        if kind != "replay":
            out.append(TargetSpec(kind))
            continue
        path = Path(rest).expanduser()
        path = (path if path.is_absolute() else folder / path).resolve()
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as e:
            why = f"cannot read {path}: {e.strerror or e}"
            raise _fail(source, key, t, expected, why) from None
        from uavtrack.sim.trajectory import read_track_csv

        try:
            read_track_csv(path)
        except ValueError as e:
            raise _fail(source, key, t, expected, str(e)) from None
        out.append(TargetSpec("replay", str(path), text))
    if len({t.label for t in out}) != len(out):
        raise _fail(source, key, raw, expected, "a target is repeated")
    return tuple(out)


def _check_aircraft(source: str, written: Any, aircraft: str | None) -> None:
    """With ``truth_model = "jsbsim"``: the jsbsim package is there and ``aircraft`` (None:
    the default aircraft) is one it can load, checked now rather than when the first unit
    flies (on a Ray worker, after the design started)."""
    try:
        import jsbsim  # noqa: F401

        from uavtrack.sim.jsbsim import DEFAULT_AIRCRAFT, resolve_aircraft
    except ImportError as e:  # the jsbsim package is missing or broken
        raise _fail(
            source,
            "evaluate.truth_model",
            "jsbsim",
            "one of default, planning (jsbsim needs the jsbsim package: pip install jsbsim)",
            str(e),
        ) from None
    try:
        resolve_aircraft(DEFAULT_AIRCRAFT if aircraft is None else aircraft)
    except ValueError as e:
        # resolve_aircraft's message: "aircraft = 'X': why; expected ..."; keep what follows.
        why = str(e).split(": ", 1)[-1]
        raise ConfigError(
            f"{source}: evaluate.aircraft = {written!r}: {why} (a folder or file relative to "
            "the space file's folder)",
            source=source,
            key="evaluate.aircraft",
        ) from None


def _parse_evaluate(source: str, t: Mapping[str, Any], folder: Path) -> EvalSpec:
    d = EvalSpec()
    known = (
        "targets",
        "truth_model",
        "aircraft",
        "turbulence",
        "winds",
        "wind_direction",
        "runs",
        "minutes",
        "warmup",
        "seed",
        "standoff",
    )
    _check_keys(source, "evaluate", t, known)
    k = "evaluate."
    targets = _parse_targets(source, t["targets"], folder) if "targets" in t else d.targets
    truth = t.get("truth_model", d.truth_model)
    if truth not in TRUTH_MODELS:
        raise _fail(source, k + "truth_model", truth, f"one of {', '.join(TRUTH_MODELS)}")
    aircraft = t.get("aircraft")
    if aircraft is not None:
        if truth != "jsbsim":
            raise _fail(source, k + "aircraft", aircraft, "only with truth_model = 'jsbsim'")
        if not isinstance(aircraft, str) or not aircraft:
            raise _fail(source, k + "aircraft", aircraft, "an aircraft name or folder")
        p = Path(aircraft).expanduser()
        if not p.is_absolute() and (folder / p).exists():
            aircraft = str((folder / p).resolve())
    if truth == "jsbsim":
        _check_aircraft(source, t.get("aircraft"), aircraft)
    turb = t.get("turbulence")
    if turb is not None:
        if truth != "jsbsim":
            raise _fail(source, k + "turbulence", turb, "only with truth_model = 'jsbsim'")
        turb = _number(source, k + "turbulence", turb, ge=0)
    winds = t.get("winds", list(d.winds))
    if (
        not isinstance(winds, list)
        or not winds
        or not all(_is_num(w) and w >= 0 for w in winds)
        or len(set(winds)) != len(winds)
    ):
        raise _fail(source, k + "winds", winds, "a non-empty list of distinct speeds >= 0 (m/s)")
    standoff = t.get("standoff", "auto")
    if standoff != "auto":
        standoff = _number(source, k + "standoff", standoff, gt=0)
    seed = t.get("seed", d.seed)
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise _fail(source, k + "seed", seed, "an integer with 0 <= seed < 2**63")
    return EvalSpec(
        targets=targets,
        truth_model=truth,
        aircraft=aircraft,
        turbulence=turb,
        winds=tuple(float(w) for w in winds),
        wind_direction=_number(source, k + "wind_direction", t.get("wind_direction", 0.0)),
        runs=_integer(source, k + "runs", t.get("runs", d.runs), ge=2),
        minutes=_number(source, k + "minutes", t.get("minutes", d.minutes), gt=0),
        warmup=_number(source, k + "warmup", t.get("warmup", d.warmup), ge=0),
        seed=seed,
        standoff=None if standoff == "auto" else standoff,
    )


def _size(source: str, key: str, v: Any, *, allow_available: bool) -> int | None:
    if allow_available and v == "available":
        return None
    expected = "a size such as 64K, 8G or a number of bytes" + (
        ", or 'available'" if allow_available else ""
    )
    if _is_num(v) and v > 0 and float(v).is_integer():
        return int(v)
    if isinstance(v, str):
        try:
            return parse_bytes(v)
        except ValueError:
            pass
    raise _fail(source, key, v, expected)


def _parse_constraints(source: str, t: Mapping[str, Any]) -> Constraints:
    _check_keys(source, "constraints", t, ("flash_budget", "node_memory", "lost_sight"))
    d = Constraints()
    lost = t.get("lost_sight", d.lost_sight)
    if lost not in ("baseline", "any"):
        raise _fail(source, "constraints.lost_sight", lost, "'baseline' or 'any'")
    flash = _size(
        source,
        "constraints.flash_budget",
        t.get("flash_budget", d.flash_budget),
        allow_available=False,
    )
    assert flash is not None
    return Constraints(
        flash_budget=flash,
        node_memory=_size(
            source,
            "constraints.node_memory",
            t.get("node_memory", "available"),
            allow_available=True,
        ),
        lost_sight=lost,
    )


def _parse_screen(source: str, t: Mapping[str, Any]) -> ScreenSpec:
    _check_keys(source, "screen", t, ("rungs", "eta", "coarsen", "runs", "minutes"))
    d = ScreenSpec()
    runs = t.get("runs")
    minutes = t.get("minutes")
    return ScreenSpec(
        rungs=_integer(source, "screen.rungs", t.get("rungs", d.rungs), ge=1),
        eta=_integer(source, "screen.eta", t.get("eta", d.eta), ge=2),
        coarsen=_number(source, "screen.coarsen", t.get("coarsen", d.coarsen), gt=1),
        runs=None if runs is None else _integer(source, "screen.runs", runs, ge=2),
        minutes=None if minutes is None else _number(source, "screen.minutes", minutes, gt=0),
    )


def _parse_ray(source: str, t: Mapping[str, Any]) -> RayOptions:
    _check_keys(source, "ray", t, ("cpus_per_candidate", "max_retries"))
    d = RayOptions()
    return RayOptions(
        cpus_per_candidate=_integer(
            source,
            "ray.cpus_per_candidate",
            t.get("cpus_per_candidate", d.cpus_per_candidate),
            ge=1,
        ),
        max_retries=_integer(source, "ray.max_retries", t.get("max_retries", d.max_retries), ge=0),
    )


def _table(source: str, data: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    t = data.get(name, {})
    if not isinstance(t, Mapping):
        raise _fail(source, name, t, f"a table [{name}]")
    return t


def _check_replays(space: Space) -> None:
    """A replayed track must last the warm-up plus the longest run of the design."""
    from uavtrack.sim.trajectory import read_track_csv

    ev, scr = space.evaluate, space.screen
    minutes = max(ev.minutes, scr.minutes or 0.0) if scr.rungs > 1 else ev.minutes
    need = ev.warmup + 60.0 * minutes
    for t in ev.targets:
        if t.kind == "replay":
            have = read_track_csv(t.path).duration
            if have + 1e-9 < need:
                raise _fail(
                    space.source,
                    "evaluate.targets",
                    f"replay:{t.path}",
                    f"a track of at least warmup + minutes = {need:g} s",
                    f"it covers {have:g} s",
                )


def _check_roll_libraries(source: str, cands: Sequence[Candidate]) -> None:
    """A measured roll library (``source = "csv"``) holds responses for one command set: a
    candidate whose command set or hold it does not cover is refused now, not when its unit
    is solved on a worker."""
    from uavtrack import model

    checked: set[tuple[Any, ...]] = set()
    for c in cands:
        cfg = c.config
        rr = cfg.roll_response
        key = (rr, cfg.uav.roll_commands_deg, cfg.solver.period)
        if rr.source != "csv" or key in checked:
            continue
        checked.add(key)
        try:
            model.roll_library(cfg)
        except ValueError as e:
            shown = ", ".join(f"search.{k} = {_show(v)}" for k, v in c.settings)
            raise ConfigError(
                f"{source}: {shown}: the measured roll library does not fit this candidate: "
                f"{e}; search only the command sets and holds the library was identified for, "
                "or identify one for them (uavtrack identify-roll)",
                source=source,
                key="search",
            ) from None


def load_space(path: str | Path, base: Config) -> Space:
    """Reads and validates ``path`` (a space.toml) against the ``base`` config: every key,
    every value and every candidate's config, before anything is solved."""
    p = Path(path)
    source = str(path)
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{source}: no such space file", source=source) from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{source}: cannot read the space file: {e}", source=source) from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{source}: TOML syntax error: {e}", source=source) from None
    return space_from_dict(data, base, source=source, folder=p.resolve().parent, text=text)


def space_from_dict(
    data: Mapping[str, Any],
    base: Config,
    *,
    source: str = "<space>",
    folder: Path | None = None,
    text: str = "",
) -> Space:
    """A :class:`Space` from a TOML-shaped dict (what :func:`load_space` reads)."""
    for k in data:
        if k not in _TABLES:
            raise ConfigError(
                f"{source}: {k}: unknown table; expected {', '.join(f'[{t}]' for t in _TABLES)}",
                source=source,
                key=k,
            )
    if base.model != "stochastic":
        raise ConfigError(
            f"{source}: the base config {base.name} is a {base.model} model; a design searches "
            "stochastic policies (μ*)",
            source=source,
        )
    if "search" not in data:
        raise _fail(source, "search", _MISSING, "a table naming at least one setting to search")
    where = Path.cwd() if folder is None else folder
    space = Space(
        source=source,
        base=base,
        values=_parse_search(source, data["search"]),
        evaluate=_parse_evaluate(source, _table(source, data, "evaluate"), where),
        constraints=_parse_constraints(source, _table(source, data, "constraints")),
        screen=_parse_screen(source, _table(source, data, "screen")),
        ray=_parse_ray(source, _table(source, data, "ray")),
        text=text,
    )
    _check_replays(space)
    cands = space.candidates()  # validates every candidate's config now
    _check_roll_libraries(source, cands)
    if len({c.key for c in cands}) != len(cands):
        raise ConfigError(f"{source}: two candidates are the same config", source=source)
    return space
