"""The closed loop (Section 4.1): a controller flies the UAV after a ground target.

The receding-horizon loop applies the controller every ``period`` seconds (μ*_0 or γ*_0 every T,
Section 4.1, or every ``replan`` seconds: :class:`uavtrack.sim.controllers.PolicyController`);
between decisions the UAV is integrated in continuous time on a fine step ``dt``
with the scenario's truth model, and a pan-tilt gimbal (:class:`uavtrack.sim.gimbal.Gimbal`)
points the camera. The controller sees the target through the scenario's
:class:`uavtrack.sim.targets.Observation` and the wind through its estimate (the true steady
wind plus a settable error), which a policy uses in eqs (28)–(29). Recorded samples are every
``log_dt`` seconds (:class:`uavtrack.sim.trajectory.Trajectory`).

A batch of runs (:func:`simulate_batch`) is flown in three steps: :func:`_start_states` (each
UAV level at a random range, bearing and heading from its target), :func:`_fly` (the loop:
decisions, then integration to the next one, recording every sample) and :func:`_records`
(the trajectories: the line of sight, the cost g and the gimbal at every sample). The aircraft
comes from the scenario's truth model through the interface of :mod:`uavtrack.sim.aircraft`
(the kinematic :class:`~uavtrack.sim.truth.TruthModel` or JSBSim's
:class:`~uavtrack.sim.jsbsim.JSBSimTruth`): the loop never asks which it is. A truth model may
spread a batch over processes (:meth:`~uavtrack.sim.aircraft.Truth.n_workers`: JSBSim's,
through :mod:`uavtrack.sim._parallel`).

What the controller sees of the target is decided in one place, the seam for a camera and a
tracker: at each decision :func:`_fly` asks the batch's target observer
(:class:`uavtrack.sim.targets.TargetObserver`, made by :meth:`Observation.observer
<uavtrack.sim.targets.Observation.observer>` before the loop) for the target states the
controller gets, given the true target track and the UAV states at that sample, and hands its
answer to the controller as :attr:`ControllerInput.target
<uavtrack.sim.controllers.ControllerInput.target>`. Today the observer returns the truth, or
the truth with GPS-like position errors and a velocity estimated from the observed positions
(``Observation(noise_std=…, velocity="track")``, the CLI's ``--obs-noise`` and ``--velocity``).
With a camera (a ``[sensor]`` of ``model = "camera"``: the scenario's ``sensor``, else the
world config's; the CLI's ``--sensor``) the observer is a
:class:`~uavtrack.sim.vision.CameraObserver`: the camera runs at video rate, so the loop
also hands it every recorded sample as the aircraft flies (the per-sample hook, its
``frames`` method: the first sample, then each stretch the aircraft advanced), and it answers
each decision with the tracker's estimate (or its fallback without a track). The recorded
``target`` stays the truth, and the line of sight and cost stay those of the true target;
the run also records the estimate and the camera's gimbal and detections.

Everything random is seeded: run ``r`` of seed ``s`` draws from its own streams
(:func:`uavtrack.sim.streams.run_streams`), so a run is the same whether simulated alone or in
a batch, and the same (seed, run) gives every controller the same target track, start and
disturbances.

Decided once, here: the world (airspeed, gravity, altitude, cost, camera and the roll set C)
is the scenario's config, else the first controller's that has one (a policy's own), else
the default preset (:data:`uavtrack.config.DEFAULT_PRESET`): :meth:`Scenario.in_world_of`
and :func:`world_config`. A flight's duration is its warm-up plus the minutes of the metrics
window (:meth:`Scenario.flight`, :meth:`Scenario.with_minutes`, :func:`flight_scenario`). A
controller's decision period, in sampling intervals, is :func:`check_decision_period`. A
steady wind of a speed and a direction is :func:`wind_vector`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack._utils.fields import check_arg, check_fields, interval, number
from uavtrack.config import DEFAULT_PRESET, Config, SensorConfig, load_preset
from uavtrack.policy import Policy
from uavtrack.sim._checks import MINUTES, RUNS, SECONDS, WIND, whole_steps
from uavtrack.sim._parallel import simulate_parallel
from uavtrack.sim.aircraft import Aircraft, Truth
from uavtrack.sim.controllers import Controller, ControllerInput, as_controller
from uavtrack.sim.gimbal import Gimbal
from uavtrack.sim.streams import run_streams
from uavtrack.sim.targets.base import Observation, TargetBatch, TargetModel, TargetObserver
from uavtrack.sim.trajectory import Trajectory
from uavtrack.sim.truth import DEFAULT_DT, TruthModel
from uavtrack.sim.vision import CameraObserver

__all__ = [
    "DEFAULT_LOG_DT",
    "DEFAULT_WARMUP",
    "Scenario",
    "check_decision_period",
    "flight_scenario",
    "simulate",
    "simulate_batch",
    "wind_vector",
    "world_config",
]

Array = NDArray[np.float64]

DEFAULT_LOG_DT = 0.1
"""Sampling interval of the recorded trajectory (and of the metrics), s."""
DEFAULT_WARMUP = 60.0
"""Seconds flown before the metrics window (:attr:`Scenario.warmup`)."""


def _duration(warmup: float, minutes: float) -> float:
    """A flight's duration (s): ``warmup`` (s) plus ``minutes`` of metrics window."""
    return warmup + 60.0 * check_arg("minutes", minutes, MINUTES)


@dataclass(frozen=True)
class Scenario:
    """One simulated situation.

    ``duration`` (s, warm-up included) and ``warmup`` (s, left out of the metrics); ``wind``
    (w1, w2) m/s, the steady wind (the direction it blows to); the controller's wind estimate is
    ``wind + wind_error`` plus, per run, independent N(0, ``wind_error_std``²) errors per axis;
    ``observation``: what the controller sees of the target; ``truth``: the aircraft, a truth
    model (:class:`~uavtrack.sim.aircraft.Truth`: the kinematic
    :class:`~uavtrack.sim.truth.TruthModel` or JSBSim's
    :class:`~uavtrack.sim.jsbsim.JSBSimTruth`);
    ``dt`` and ``log_dt``: integration and sampling steps (s); the UAV starts level at a distance
    uniform on ``initial_range`` (m) from the target, at a uniform bearing and heading.
    ``config`` supplies the airspeed, gravity, altitude, cost, camera and roll set C (default:
    the controller's config, else the default preset; :func:`world_config`). ``sensor``: what
    the controller sees of the target (a :class:`uavtrack.config.SensorConfig`; default None:
    the world config's ``[sensor]``, by default the truth; with ``model = "camera"`` the
    camera and the tracker of :mod:`uavtrack.sim.vision`, and ``observation`` must be left at
    its default). Every field but
    ``duration`` is keyword-only; :meth:`flight` gives the duration in minutes after the
    warm-up.
    """

    duration: float = field(metadata=SECONDS.meta)
    _: KW_ONLY
    warmup: float = field(default=DEFAULT_WARMUP, metadata=number(ge=0, unit="s").meta)
    wind: tuple[float, float] = field(default=(0.0, 0.0), metadata=WIND.meta)
    wind_error: tuple[float, float] = field(default=(0.0, 0.0), metadata=WIND.meta)
    wind_error_std: float = field(default=0.0, metadata=number(ge=0, unit="m/s").meta)
    observation: Observation = field(default_factory=Observation)
    truth: Truth = field(default_factory=TruthModel)
    dt: float = field(default=DEFAULT_DT, metadata=SECONDS.meta)
    log_dt: float = field(default=DEFAULT_LOG_DT, metadata=SECONDS.meta)
    initial_range: tuple[float, float] = field(
        default=(80.0, 200.0), metadata=interval(ge=0, unit="m").meta
    )
    config: Config | None = None
    sensor: SensorConfig | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.warmup >= self.duration:
            raise ValueError(
                f"warmup = {self.warmup:g} s: expected less than the duration {self.duration:g} s"
            )
        whole_steps(self.log_dt, self.dt, "log_dt")
        whole_steps(self.duration, self.log_dt, "duration")
        if not isinstance(self.observation, Observation):
            raise ValueError("observation: expected a uavtrack.sim.targets.Observation")
        if self.sensor is not None and not isinstance(self.sensor, SensorConfig):
            raise ValueError(
                f"sensor: {type(self.sensor).__name__}; expected a uavtrack.config.SensorConfig "
                "(uavtrack.config.load_sensor) or None"
            )
        if self.sensor is not None and self.sensor.camera and self.observation != Observation():
            raise ValueError(
                "observation: position noise or a velocity estimate with a camera sensor; the "
                "camera and its tracker are the observation (leave observation at its default)"
            )
        if not isinstance(self.truth, Truth):
            raise ValueError(
                "truth: expected a uavtrack.sim.TruthModel or a "
                "uavtrack.sim.JSBSimTruth (a uavtrack.sim.aircraft.Truth)"
            )

    @classmethod
    def flight(cls, minutes: float, **fields: Any) -> Scenario:
        """A scenario of ``warmup`` (default :data:`DEFAULT_WARMUP`) plus ``minutes`` of
        metrics window; ``fields``: the other fields."""
        return cls(_duration(fields.get("warmup", DEFAULT_WARMUP), minutes), **fields)

    @property
    def minutes(self) -> float:
        """The metrics window after the warm-up, min."""
        return (self.duration - self.warmup) / 60.0

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)

    def with_minutes(self, minutes: float) -> Scenario:
        """A copy lasting its warm-up plus ``minutes`` of metrics window."""
        return self.with_(duration=_duration(self.warmup, minutes))

    def sensor_of(self, config: Config) -> SensorConfig:
        """The sensor flown in the world of ``config``: :attr:`sensor`, else the config's."""
        return config.sensor if self.sensor is None else self.sensor

    def in_world_of(
        self, controllers: Controller | Policy | Sequence[Controller | Policy]
    ) -> Scenario:
        """This scenario in its world (:func:`world_config`): itself when it has a config,
        else a copy with the config of the first of ``controllers`` that has one; itself when
        none has (its world is then the default preset)."""
        own = _world(controllers, self)
        return self if own is None or own is self.config else self.with_(config=own)


def _world(
    controllers: Controller | Policy | Sequence[Controller | Policy], scenario: Scenario | None
) -> Config | None:
    """The world's config where one is given: the scenario's, else that of the first of
    ``controllers`` that has one; None when neither has."""
    if scenario is not None and scenario.config is not None:
        return scenario.config
    ctrls = controllers if isinstance(controllers, Sequence) else [controllers]
    return next((c.config for c in map(as_controller, ctrls) if c.config is not None), None)


def flight_scenario(minutes: float, scenario: Scenario | None = None) -> Scenario:
    """``scenario`` (default: :class:`Scenario`'s defaults) lasting its warm-up plus
    ``minutes`` of metrics window."""
    return Scenario.flight(minutes) if scenario is None else scenario.with_minutes(minutes)


def world_config(
    controllers: Controller | Policy | Sequence[Controller | Policy],
    scenario: Scenario | None = None,
) -> Config:
    """The config of the simulated world: the scenario's, else that of the first of
    ``controllers`` that has one (a policy's own), else the default preset
    (:data:`uavtrack.config.DEFAULT_PRESET`)."""
    own = _world(controllers, scenario)
    return load_preset(DEFAULT_PRESET) if own is None else own


def wind_vector(speed: float, direction_deg: float) -> tuple[float, float]:
    """The steady wind (w1, w2), m/s, of ``speed`` m/s blowing towards ``direction_deg``,
    counter-clockwise from +x (the paper's Tables 8–9 blow east, +x)."""
    a = math.radians(direction_deg)
    return (speed * math.cos(a), speed * math.sin(a))


def check_decision_period(controller: Controller | Policy, scenario: Scenario) -> int:
    """The controller's decision period (``period``: a policy's replan period, default T; a
    baseline's own) in sampling intervals of ``scenario``: a whole multiple of ``log_dt``, and
    not below the truth model's dead time, else a ValueError naming both."""
    ctrl = as_controller(controller)
    replan = ctrl.period_name != Controller.period_name
    what = ctrl.period_name if replan else f"controller period of {ctrl.name}"
    steps = whole_steps(ctrl.period, scenario.log_dt, what)
    dead = scenario.truth.dead_time
    if dead > ctrl.period + 1e-12:
        if replan:
            raise ValueError(
                f"{what} = {ctrl.period:g} s: expected at least the truth model's "
                f"dead_time = {dead:g} s (a command takes effect only after it)"
            )
        raise ValueError(
            f"truth dead_time = {dead:g} s: expected at most the "
            f"controller period {ctrl.period:g} s"
        )
    return steps


def simulate_batch(
    controller: Controller | Policy,
    target: TargetModel,
    *,
    scenario: Scenario,
    seed: int = 0,
    runs: Sequence[int] | int = 1,
    winds: ArrayLike | None = None,
    progress: Callable[[float], None] | None = None,
    parallel: bool = True,
) -> list[Trajectory]:
    """Simulates the runs ``runs`` (indices, or a count: 0 … n − 1) of ``seed`` together,
    vectorized across runs. ``winds`` (len(runs), 2), m/s, gives each run its own steady wind
    in place of the scenario's (the estimate errors apply to each). ``progress(fraction)`` is
    called as simulated time passes. A truth model that spreads a batch over processes (the
    JSBSim model's ``workers``) does so unless ``parallel`` is False; a run's result does not
    depend on how the runs are split."""
    ctrl = as_controller(controller)
    if not isinstance(target, TargetModel):
        raise ValueError(f"target: {type(target).__name__}; expected a uavtrack.sim.targets model")
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: {type(scenario).__name__}; expected a Scenario")
    if isinstance(runs, int | np.integer):
        run_ids = list(range(check_arg("runs", runs, RUNS)))
    else:
        run_ids = [int(r) for r in runs]
        if not run_ids:
            raise ValueError(f"runs = {runs!r}: expected at least one run")
    streams = [run_streams(seed, r) for r in run_ids]
    cfg = world_config(ctrl, scenario)
    sc = scenario
    n_runs = len(run_ids)
    n = round(sc.duration / sc.log_dt) + 1
    c_steps = check_decision_period(ctrl, sc)
    batch = target.prepare([s["target"] for s in streams], n, sc.log_dt)
    start = _start_states(streams, batch.track[:, 0], sc.initial_range)
    wind = _steady_winds(sc, winds, n_runs)
    workers = sc.truth.n_workers(n_runs) if parallel else 1
    if workers > 1:
        return simulate_parallel(
            simulate_batch,
            ctrl,
            target,
            scenario=sc,
            seed=seed,
            runs=run_ids,
            winds=wind,
            workers=workers,
            progress=progress,
        )
    ac = sc.truth.make_aircraft(cfg, sc.dt, start, [s["truth"] for s in streams], wind)
    est = wind + np.asarray(sc.wind_error)
    if sc.wind_error_std > 0:
        est = est + np.stack([s["wind"].normal(0.0, sc.wind_error_std, 2) for s in streams])
    sensor = sc.sensor_of(cfg)
    if sensor.camera:
        if sc.observation != Observation():
            raise ValueError(
                "observation: position noise or a velocity estimate with the world's camera "
                "sensor; the camera and its tracker are the observation"
            )
        observer: TargetObserver = CameraObserver(
            sensor,
            cfg,
            [s["observation"] for s in streams],
            n,
            sc.log_dt,
            batch.track[:, 0],
            start,
        )
    else:
        observer = sc.observation.observer([s["observation"] for s in streams], n, sc.log_dt)
    ctrl.reset([s["controller"] for s in streams])
    recorded, held = _fly(
        ctrl,
        ac,
        batch,
        observer,
        sc,
        cfg,
        n=n,
        c_steps=c_steps,
        wind=wind,
        est=est,
        progress=progress,
    )
    if not np.all(np.isfinite(batch.track)):
        raise ValueError(f"target {target.name}: produced non-finite states")
    seen = observer.record() if isinstance(observer, CameraObserver) else None
    return _records(recorded, held, batch.track, sc, cfg, ctrl, target, seed, run_ids, seen)


def _start_states(
    streams: Sequence[dict[str, np.random.Generator]],
    target: Array,
    initial_range: tuple[float, float],
) -> Array:
    """The UAVs' start states (N, 4) = (x, y, ψ, φ): level, at a range uniform on
    ``initial_range`` (m) and a uniform bearing from the targets' start positions ``target``
    (N, ≥ 2), with a uniform heading; drawn from each run's ``start`` stream."""
    start = np.empty((len(streams), 4))
    for k, s in enumerate(streams):
        rng = s["start"]
        rng_r = rng.uniform(*initial_range)
        bearing = rng.uniform(0.0, 2 * math.pi)
        start[k] = (
            target[k, 0] + rng_r * math.cos(bearing),
            target[k, 1] + rng_r * math.sin(bearing),
            rng.uniform(0.0, 2 * math.pi),
            0.0,
        )
    return start


def _steady_winds(scenario: Scenario, winds: ArrayLike | None, n_runs: int) -> Array:
    """The runs' steady winds (N, 2), m/s: ``winds``, else the scenario's for every run."""
    if winds is None:
        return np.tile(np.asarray(scenario.wind), (n_runs, 1))
    wind = np.array(winds, dtype=np.float64)
    if wind.shape != (n_runs, 2) or not np.all(np.isfinite(wind)):
        raise ValueError(f"winds: shape {wind.shape}; expected finite ({n_runs}, 2) m/s")
    return wind


def _fly(
    ctrl: Controller,
    ac: Aircraft,
    batch: TargetBatch,
    observer: TargetObserver,
    sc: Scenario,
    cfg: Config,
    *,
    n: int,
    c_steps: int,
    wind: Array,
    est: Array,
    progress: Callable[[float], None] | None,
) -> tuple[dict[str, Array], Array]:
    """The loop: every ``c_steps`` samples the controller decides on what ``observer`` sees,
    and the aircraft ``ac`` flies on to the next decision or target hold (a reactive target
    advances at each of its holds). Returns every field the aircraft records (N, n, ...) and
    the roll command held at every sample (N, n), rad."""
    n_runs = wind.shape[0]
    sub = whole_steps(sc.log_dt, sc.dt, "log_dt")
    h_steps = batch.hold_steps
    chunk = math.gcd(c_steps, h_steps) if h_steps else c_steps
    first = ac.sample(wind)
    frames = getattr(observer, "frames", None)  # the per-sample hook of a camera
    if frames is not None:
        frames(0, first, batch.track)
    recorded = {k: np.empty((n_runs, n, *v.shape[2:])) for k, v in first.items()}
    for k, arr in recorded.items():
        arr[:, 0] = first[k][:, 0]
    held = np.empty((n_runs, n))
    last_cmd = np.zeros(n_runs)
    for i in range(0, n - 1, chunk):
        now = ac.state()
        if batch.reactive and i % (h_steps or 1) == 0:
            batch.advance(i, now)
        if i % c_steps == 0:
            seen = observer.observe(i, batch.track, now)  # the one view of the target
            cmd = np.asarray(
                ctrl(
                    ControllerInput(
                        i * sc.log_dt,
                        now,
                        last_cmd.copy(),
                        seen,
                        est.copy(),
                        cfg.uav.airspeed,
                        cfg.uav.gravity,
                    )
                ),
                dtype=np.float64,
            )
            if cmd.shape != (n_runs,) or not np.all(np.isfinite(cmd)):
                raise ValueError(
                    f"controller {ctrl.name}: returned {cmd.shape} commands "
                    f"(finite: {bool(np.all(np.isfinite(cmd)))}); expected "
                    f"({n_runs},) finite roll commands"
                )
            ac.command(cmd)
            last_cmd = cmd
        m = min(chunk, n - 1 - i)
        held[:, i] = last_cmd
        got = ac.advance(m * sub, wind, sub)
        if frames is not None:
            frames(i + 1, got, batch.track)
        for k, arr in recorded.items():
            arr[:, i + 1 : i + 1 + m] = got[k]
        held[:, i + 1 : i + 1 + m] = last_cmd[:, None]
        if progress is not None:
            progress((i + m) / (n - 1))
    return recorded, held


_SEEN = ("estimate", "estimate_sd", "nees", "track_status", "detections", "false_detections")
"""The fields a :class:`~uavtrack.sim.vision.CameraObserver` adds to a run's trajectory."""


def _records(
    recorded: dict[str, Array],
    held: Array,
    track: Array,
    sc: Scenario,
    cfg: Config,
    ctrl: Controller,
    target: TargetModel,
    seed: int,
    run_ids: Sequence[int],
    seen: dict[str, Array] | None = None,
) -> list[Trajectory]:
    """The runs' trajectories from the recorded fields (N, n, ...), the held commands (N, n)
    and the true target ``track`` (N, n, 4): the line of sight and cost of the truth model
    (:meth:`~uavtrack.sim.aircraft.Truth.view`) and the gimbal at every sample; with a camera,
    ``seen`` (:meth:`CameraObserver.record <uavtrack.sim.vision.CameraObserver.record>`): its
    gimbal and image in place of the geometric ones, and the estimate."""
    n_runs, n = held.shape
    flat = {k: v.reshape(n_runs * n, *v.shape[2:]) for k, v in recorded.items()}
    az, el, rho, g = sc.truth.view(track.reshape(-1, 4), flat, cfg)
    gim = Gimbal.from_config(cfg)
    pan, tilt = gim.pan(az), gim.tilt(el)
    in_for, in_fov = gim.in_field_of_regard(az), gim.in_field_of_view(az, el)
    extra = sc.truth.trajectory_fields(recorded)
    if seen is not None:
        pan, tilt, in_fov = seen["pan"], seen["tilt"], seen["in_fov"]
        extra |= {k: seen[k] for k in _SEEN}
    t = np.arange(n, dtype=np.float64) * sc.log_dt
    shape = (n_runs, n)
    out = []
    for k, r in enumerate(run_ids):
        out.append(
            Trajectory(
                t=t,
                uav=recorded["uav"][k],
                roll_rate=recorded["roll_rate"][k],
                target=track[k],
                roll_command=held[k],
                airspeed=recorded["airspeed"][k],
                wind=recorded["wind"][k],
                azimuth=az.reshape(shape)[k],
                elevation=el.reshape(shape)[k],
                rho=rho.reshape(shape)[k],
                g=g.reshape(shape)[k],
                pan=pan.reshape(shape)[k],
                tilt=tilt.reshape(shape)[k],
                in_for=in_for.reshape(shape)[k],
                in_fov=in_fov.reshape(shape)[k],
                controller=ctrl.name,
                target_name=target.name,
                seed=int(seed),
                run=r,
                warmup=sc.warmup,
                commands_deg=tuple(float(c) for c in cfg.uav.roll_commands_deg),
                decision_period=float(ctrl.period),
                **{name: v[k] for name, v in extra.items()},
            )
        )
    return out


def simulate(
    controller: Controller | Policy,
    target: TargetModel,
    *,
    scenario: Scenario | None = None,
    minutes: float | None = None,
    seed: int = 0,
    run: int = 0,
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """One run: ``scenario`` or, with ``minutes``, a default scenario of a 60-s warm-up plus
    that many minutes (:meth:`Scenario.flight`). See :func:`simulate_batch`."""
    if scenario is None:
        if minutes is None:
            raise ValueError("simulate: give a scenario or minutes")
        scenario = Scenario.flight(minutes)
    elif minutes is not None:
        raise ValueError("simulate: give a scenario or minutes, not both")
    return simulate_batch(
        controller, target, scenario=scenario, seed=seed, runs=[run], progress=progress
    )[0]
