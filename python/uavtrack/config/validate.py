"""Validation: a complete TOML-shaped mapping into a Config. One parser (:class:`_Table`)
applies the fields' specs (:mod:`.tables`) table by table; :func:`_build` adds only the checks
that relate fields (the roll set C and Δ, the grid's circle and speed set W, the hold period
against the roll-response timings, …). Every error is a
:class:`~uavtrack.exceptions.ConfigError` naming the source, the dotted key, the value and what
is accepted.

:func:`_build` is given the Config class (:mod:`.schema`, above this module, whose
constructors call it)."""

from __future__ import annotations

import dataclasses
import itertools
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from uavtrack._utils.fields import Spec, check, describe, number, specs
from uavtrack._utils.format import fmt_g
from uavtrack.config.tables import (
    _CSV_EXPECTED,
    _MAX_DT,
    _REL_TOL,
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
from uavtrack.exceptions import ConfigError

if TYPE_CHECKING:
    from uavtrack.config.schema import Config


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


class _Table:
    """One TOML table being validated: its keys against the fields' specs (``fields``, in order)
    plus the sub-tables ``extra``; every ConfigError names source and dotted key."""

    def __init__(
        self,
        data: Any,
        source: str,
        path: str,
        fields: Mapping[str, Spec],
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
                    source=source,
                    key=key,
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
                source=self.source,
                key=key,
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
                self.values[k] = check(
                    raw, spec, name=k, refs=self.values, source=self.source, key=self.key(k)
                )
            if k == through:
                break
        return self.values

    def reject(self, k: str, why: str = "", spec: Spec | None = None) -> ConfigError:
        """A ConfigError for field ``k`` (raw value) with its spec's text (or ``spec``'s)."""
        return self.fail(k, self.data[k], self.expected(k, spec), why)

    def table(self, k: str, cls: type | None = None, extra: Sequence[str] = ()) -> _Table:
        """Sub-table ``k``, its fields declared by dataclass ``cls``."""
        path = self.key(k)
        t = _Table(
            self.get(k, f"a table [{path}]"),
            self.source,
            path,
            {} if cls is None else specs(cls),
            extra,
        )
        if cls is not None:
            # Fields added after the first release carry a default: files written before them
            # stay valid (and keep their digest, see Config.digest).
            t.defaults = {
                f.name: f.default
                for f in dataclasses.fields(cls)
                if f.default is not dataclasses.MISSING
            }
        return t


def _error(source: str, key: str, value: Any, expected: str, why: str = "") -> ConfigError:
    reason = f"{why}; expected {expected}" if why else f"expected {expected}"
    return ConfigError(f"{source}: {key} = {value!r}: {reason}", source=source, key=key)


def _fields(cls: type) -> tuple[str, ...]:
    return tuple(f.name for f in dataclasses.fields(cls))


_TABLES = ("uav", "target", "cost", "camera", "grid", "solver", "sensor", "wind")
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
            raise t.fail(
                k,
                raw,
                f"a step that divides stop - start exactly ({unit})",
                f"(stop - start)/step = {fmt_g(n)} is not an integer",
            )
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


def _build(
    cls: type[Config],
    data: Mapping[str, Any],
    source: str,
    base_dir: Path,
    *,
    stored: bool = False,
) -> Config:
    """Validate a complete TOML-shaped mapping into a Config (``cls``; first error raised): the
    field specs table by table, in file order, and the checks across fields where they
    belong. ``stored``: the config a policy file stores, whose roll-response CSV (an absolute
    path) may be gone: it is kept by its path (:func:`uavtrack.model.roll_library` refuses it
    when a solve or a check needs it; ``uavtrack.config.schema._stored_config``)."""
    top = _Table(data, source, "", specs(cls), _TABLES)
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
        raise u.fail(
            "roll_step_deg",
            u.data["roll_step_deg"],
            f"the spacing of uav.roll_commands_deg, {fmt_g(c_step)} deg",
            "the roll step Δ does not fit the roll set C",
        )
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
        if not file.is_file() and not (stored and Path(csv_path).is_absolute()):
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
        raise gr.fail(
            "heading",
            h_raw,
            h_form,
            f"values from {fmt_g(heading.start)} to {fmt_g(heading.stop)} deg",
        )
    if not _close(heading.count * heading.step, 360.0):
        raise gr.fail(
            "heading",
            h_raw,
            h_form,
            f"count·step = {heading.count} × {fmt_g(heading.step)} = "
            f"{fmt_g(heading.count * heading.step)} deg does not cover the circle",
        )
    speed, s_raw = _axis(gr, "speed", "m/s")
    if speed.start < 0:
        raise gr.fail("speed", s_raw, "a speed axis with start >= 0 (m/s)")
    grid = GridConfig(position, heading, speed)

    st = top.table("solver", SolverConfig)
    solver = SolverConfig(**st.parse())

    # [sensor] (optional; every key has a default): the latency is a whole number of frames.
    sensor = _sensor(top.table("sensor", SensorConfig)) if "sensor" in data else SensorConfig()

    # [wind] (optional; every key has a default): issue 27.
    wind = _wind(top.table("wind", WindConfig), uav.airspeed) if "wind" in data else WindConfig()
    if head["model"] == "game" and wind != WindConfig():
        wt = top.table("wind", WindConfig)
        k = next(k for k in ("speed", "speeds", "directions") if k in wt.data)
        raise wt.fail(
            k,
            wt.data[k],
            "no [wind] table with model = 'game' (the game solver is windless: it plans with "
            "eqs 28-29's apparent target; wind in the planning model is for model = "
            "'stochastic')",
        )

    # Checks across tables.
    period, dt, airspeed = solver.period, roll_response.dt, uav.airspeed
    if not roll_response.dead_time[1] < period:
        at_period = dataclasses.replace(
            r.specs["dead_time"], note=f"< solver.period = {fmt_g(period)}"
        )
        raise r.reject("dead_time", spec=at_period)
    if not _near_int(period / dt):
        raise r.fail(
            "dt",
            r.data["dt"],
            f"a step that divides solver.period = {fmt_g(period)} s, with 0 < dt <= {_MAX_DT} (s)",
            f"period/dt = {fmt_g(period / dt)} is not an integer",
        )
    max_speed = target.max_speed
    if head["model"] == "game":
        if solver.sampling != "mc":
            raise st.fail(
                "sampling",
                solver.sampling,
                "'mc' with model = 'game' (the game solve is deterministic: it draws no samples)",
            )
        if solver.successor != "nearest":
            raise st.fail(
                "successor",
                solver.successor,
                "'nearest' with model = 'game' (the game solve reads V_{k+1} at the "
                "nearest grid point of eq. 19)",
            )
        if not max_speed < airspeed:
            raise g.fail(
                "max_speed",
                g.data["max_speed"],
                f"a finite number < uav.airspeed = {fmt_g(airspeed)} (m/s)",
                "target max speed not below the airspeed",
            )
        a_t = target.max_accel * period
        n_w = max_speed / a_t
        if not _near_int(n_w) or round(n_w) < 1:
            raise g.fail(
                "max_speed",
                g.data["max_speed"],
                f"a multiple of āT = {fmt_g(a_t)} m/s (eq. 5: the game's speed set "
                "W = {0, āT, 2āT, …, v̄} must be invariant under the target's actions)",
                f"v̄/(āT) = {fmt_g(n_w)} is not a positive integer",
            )
        if not (speed.start == 0 and _close(speed.step, a_t) and speed.count == round(n_w) + 1):
            raise gr.fail(
                "speed",
                s_raw,
                f"exactly W = {{0, āT, 2āT, …, v̄}} = {{start = 0, stop = {fmt_g(max_speed)}, "
                f"step = {fmt_g(a_t)}}} m/s with ā = target.max_accel, T = solver.period, "
                "v̄ = target.max_speed (eq. 5: W must be invariant under the target's "
                "accelerations)",
                "the game model's speed axis is not W",
            )
    if not speed.stop < airspeed:
        raise gr.fail(
            "speed",
            s_raw,
            f"a largest value < uav.airspeed = {fmt_g(airspeed)} m/s",
            f"top speed {fmt_g(speed.stop)} m/s: target max speed not below the airspeed",
        )
    if head["model"] == "stochastic" and not speed.stop <= max_speed * (1 + _REL_TOL):
        raise gr.fail(
            "speed",
            s_raw,
            f"a largest value <= target.max_speed = {fmt_g(max_speed)} m/s",
            f"top speed {fmt_g(speed.stop)} m/s is above the target's max speed",
        )

    return cls(
        **head,
        uav=uav,
        roll_response=roll_response,
        target=target,
        cost=cost,
        camera=camera,
        grid=grid,
        solver=solver,
        sensor=sensor,
        wind=wind,
        source=source,
    )


def _wind(t: _Table, airspeed: float) -> WindConfig:
    """The ``[wind]`` table ``t``: speeds below the airspeed (the UAV must make headway), a
    library's speeds strictly increasing."""
    w = WindConfig(**t.parse())
    below = f"a wind speed >= 0 and < uav.airspeed = {fmt_g(airspeed)} m/s"
    if not w.speed < airspeed:
        raise t.fail("speed", t.data["speed"], below, "the UAV could not make headway")
    if w.speeds:
        # A library's canonical form (to_dict) writes speed = 0 beside its speeds.
        if w.speed != 0:
            raise t.fail(
                "speed",
                t.data["speed"],
                "either speed (one policy) or speeds (a library), not both",
            )
        form = (
            "a strictly increasing list of wind speeds, each >= 0 and < uav.airspeed = "
            f"{fmt_g(airspeed)} m/s"
        )
        if any(b <= a for a, b in zip(w.speeds, w.speeds[1:], strict=False)):
            raise t.fail("speeds", t.data["speeds"], form, "not strictly increasing")
        if not w.speeds[-1] < airspeed:
            raise t.fail("speeds", t.data["speeds"], form, "the UAV could not make headway")
    return w


def _sensor(t: _Table) -> SensorConfig:
    """The ``[sensor]`` table ``t`` (keys it does not set keep their defaults)."""
    v = t.parse()
    frames = v["latency_s"] * v["frame_rate_hz"]
    if not _near_int(frames):
        raise t.fail(
            "latency_s",
            v["latency_s"],
            f"a whole number of frames: a multiple of 1/frame_rate_hz = "
            f"{fmt_g(1.0 / v['frame_rate_hz'])} s",
            f"latency_s·frame_rate_hz = {fmt_g(frames)} is not an integer",
        )
    if v["engine"] == "rust" and v["tracker"] == "stonesoup":
        raise t.fail(
            "engine",
            v["engine"],
            "'python' with tracker = 'stonesoup' (Stone Soup's tracker runs in Python only; "
            "the compiled frame step has the vectorized tracker's rules)",
            "tracker = 'stonesoup' has no compiled engine",
        )
    return SensorConfig(**v)


def _build_sensor(data: Any, source: str) -> SensorConfig:
    """A ``[sensor]`` table alone (a sensor file or preset, ``--sensor FILE``), validated."""
    t = _Table({"sensor": data}, source, "", {}, ("sensor",)).table("sensor", SensorConfig)
    return _sensor(t)
