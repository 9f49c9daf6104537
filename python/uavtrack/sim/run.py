"""The closed loop (Section 4.1): a controller flies the UAV after a ground target.

The receding-horizon loop applies the controller every ``period`` seconds (μ*_0 or γ*_0 every T,
Section 4.1, or every ``replan`` seconds: :class:`uavtrack.sim.controllers.PolicyController`);
between decisions the UAV is integrated in continuous time on a fine step ``dt``
with the truth model (:class:`uavtrack.sim.truth.TruthModel`), and a pan-tilt gimbal
(:class:`uavtrack.sim.gimbal.Gimbal`) points the camera. The controller sees the target
through :class:`uavtrack.sim.targets.Observation` and the wind through its estimate (the true
steady wind plus a settable error), which a policy uses in eqs (28)–(29). Recorded samples are
every ``log_dt`` seconds (:class:`uavtrack.sim.trajectory.Trajectory`).

Everything random is seeded: run ``r`` of seed ``s`` draws from its own streams
(:func:`uavtrack.sim.streams.run_streams`), so a run is the same whether simulated alone or in
a batch, and the same (seed, run) gives every controller the same target track, start and
disturbances.

The world (airspeed, gravity, altitude, cost, camera and the roll set C) comes from the
scenario's config, else the controller's, else the default preset
(:data:`uavtrack.config.DEFAULT_PRESET`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import KW_ONLY, dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import model
from uavtrack._utils.fields import check_arg, check_fields, interval, number
from uavtrack.config import DEFAULT_PRESET, Config, load_preset
from uavtrack.policy import Policy
from uavtrack.sim._checks import MINUTES, RUNS, SECONDS, WIND, whole_steps
from uavtrack.sim.controllers import Controller, ControllerInput, as_controller
from uavtrack.sim.gimbal import Gimbal
from uavtrack.sim.jsbsim import JSBSimAircraft, JSBSimTruth, attitude_cost, attitude_line_of_sight
from uavtrack.sim.streams import run_streams
from uavtrack.sim.targets.base import Observation, TargetModel
from uavtrack.sim.trajectory import Trajectory
from uavtrack.sim.truth import DEFAULT_DT, TruthModel, _Aircraft

__all__ = ["DEFAULT_LOG_DT", "Scenario", "check_decision_period", "simulate", "simulate_batch",
           "world_config"]

Array = NDArray[np.float64]

DEFAULT_LOG_DT = 0.1
"""Sampling interval of the recorded trajectory (and of the metrics), s."""


@dataclass(frozen=True)
class Scenario:
    """One simulated situation.

    ``duration`` (s, warm-up included) and ``warmup`` (s, left out of the metrics); ``wind``
    (w1, w2) m/s, the steady wind (the direction it blows to); the controller's wind estimate is
    ``wind + wind_error`` plus, per run, independent N(0, ``wind_error_std``²) errors per axis;
    ``observation``: what the controller sees of the target; ``truth``: the aircraft (the
    kinematic :class:`~uavtrack.sim.truth.TruthModel` or JSBSim's
    :class:`~uavtrack.sim.jsbsim.JSBSimTruth`);
    ``dt`` and ``log_dt``: integration and sampling steps (s); the UAV starts level at a distance
    uniform on ``initial_range`` (m) from the target, at a uniform bearing and heading.
    ``config`` supplies the airspeed, gravity, altitude, cost, camera and roll set C (default:
    the controller's config, else the default preset; :func:`world_config`). Every field but
    ``duration`` is keyword-only.
    """

    duration: float = field(metadata=SECONDS.meta)
    _: KW_ONLY
    warmup: float = field(default=60.0, metadata=number(ge=0, unit="s").meta)
    wind: tuple[float, float] = field(default=(0.0, 0.0), metadata=WIND.meta)
    wind_error: tuple[float, float] = field(default=(0.0, 0.0), metadata=WIND.meta)
    wind_error_std: float = field(default=0.0, metadata=number(ge=0, unit="m/s").meta)
    observation: Observation = field(default_factory=Observation)
    truth: TruthModel | JSBSimTruth = field(default_factory=TruthModel)
    dt: float = field(default=DEFAULT_DT, metadata=SECONDS.meta)
    log_dt: float = field(default=DEFAULT_LOG_DT, metadata=SECONDS.meta)
    initial_range: tuple[float, float] = field(default=(80.0, 200.0),
                                               metadata=interval(ge=0, unit="m").meta)
    config: Config | None = None

    def __post_init__(self) -> None:
        check_fields(self)
        if self.warmup >= self.duration:
            raise ValueError(f"warmup = {self.warmup:g} s: expected less than the duration "
                             f"{self.duration:g} s")
        whole_steps(self.log_dt, self.dt, "log_dt")
        whole_steps(self.duration, self.log_dt, "duration")
        if not isinstance(self.observation, Observation):
            raise ValueError("observation: expected a uavtrack.sim.targets.Observation")
        if not isinstance(self.truth, TruthModel | JSBSimTruth):
            raise ValueError("truth: expected a uavtrack.sim.TruthModel or a "
                             "uavtrack.sim.JSBSimTruth")

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)


def world_config(controller: Controller | Policy, scenario: Scenario | None = None) -> Config:
    """The config of the simulated world: the scenario's, else the controller's (a policy's
    own), else the default preset (:data:`uavtrack.config.DEFAULT_PRESET`)."""
    if scenario is not None and scenario.config is not None:
        return scenario.config
    config = as_controller(controller).config
    return load_preset(DEFAULT_PRESET) if config is None else config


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
            raise ValueError(f"{what} = {ctrl.period:g} s: expected at least the truth model's "
                             f"dead_time = {dead:g} s (a command takes effect only after it)")
        raise ValueError(f"truth dead_time = {dead:g} s: expected at most the "
                         f"controller period {ctrl.period:g} s")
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
    called as simulated time passes. With the JSBSim truth model the runs are spread over
    its ``workers`` processes (unless ``parallel`` is False); a run's result does not depend
    on how the runs are split."""
    ctrl = as_controller(controller)
    if not isinstance(target, TargetModel):
        raise ValueError(f"target: {type(target).__name__}; expected a uavtrack.sim.targets "
                         "model")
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
    sc, tr = scenario, scenario.truth
    n_runs = len(run_ids)
    n = round(sc.duration / sc.log_dt) + 1
    sub = whole_steps(sc.log_dt, sc.dt, "log_dt")
    c_steps = check_decision_period(ctrl, sc)
    batch = target.prepare([s["target"] for s in streams], n, sc.log_dt)
    h_steps = batch.hold_steps
    chunk = math.gcd(c_steps, h_steps) if h_steps else c_steps

    # Start: the UAV level, at a random range and bearing from the target, random heading.
    tgt0 = batch.track[:, 0]
    start = np.empty((n_runs, 4))
    for k, s in enumerate(streams):
        rng = s["start"]
        rng_r = rng.uniform(*sc.initial_range)
        bearing = rng.uniform(0.0, 2 * math.pi)
        start[k] = (tgt0[k, 0] + rng_r * math.cos(bearing),
                    tgt0[k, 1] + rng_r * math.sin(bearing), rng.uniform(0.0, 2 * math.pi), 0.0)
    if winds is None:
        wind = np.tile(np.asarray(sc.wind), (n_runs, 1))
    else:
        wind = np.array(winds, dtype=np.float64)
        if wind.shape != (n_runs, 2) or not np.all(np.isfinite(wind)):
            raise ValueError(f"winds: shape {wind.shape}; expected finite ({n_runs}, 2) m/s")
    if isinstance(tr, JSBSimTruth):
        workers = tr.n_workers(n_runs) if parallel else 1
        if workers > 1:
            from uavtrack.sim._parallel import simulate_parallel

            return simulate_parallel(ctrl, target, scenario=sc, seed=seed, runs=run_ids,
                                     winds=wind, workers=workers, progress=progress)
        ac: _Aircraft | JSBSimAircraft = JSBSimAircraft(tr, cfg, sc.dt, start,
                                                         [s["truth"] for s in streams], wind)
    else:
        ac = _Aircraft(tr, cfg, sc.dt, start, [s["truth"] for s in streams])
    est = wind + np.asarray(sc.wind_error)
    if sc.wind_error_std > 0:
        est = est + np.stack([s["wind"].normal(0.0, sc.wind_error_std, 2) for s in streams])
    noise = sc.observation.noise([s["observation"] for s in streams], n)
    ctrl.reset([s["controller"] for s in streams])

    uav = np.empty((n_runs, n, 4))
    rate = np.empty((n_runs, n))
    speed = np.empty((n_runs, n))
    gust_wind = np.empty((n_runs, n, 2))
    held = np.empty((n_runs, n))
    uav[:, 0], rate[:, 0] = ac.state(), ac.p
    first = ac.first_sample(wind)
    speed[:, 0], gust_wind[:, 0] = first["airspeed"][:, 0], first["wind"][:, 0]
    extra = {k: np.empty((n_runs, n, *v.shape[2:])) for k, v in first.items()
             if k in ("attitude", "altitude")}
    for k, arr in extra.items():
        arr[:, 0] = first[k][:, 0]
    last_cmd = np.zeros(n_runs)
    seen: Array | None = None
    for i in range(0, n - 1, chunk):
        now = ac.state()
        if batch.reactive and i % (h_steps or 1) == 0:
            batch.advance(i, now)
        if i % c_steps == 0:
            seen = sc.observation.observe(batch.track, noise, i, sc.log_dt, seen)
            cmd = np.asarray(ctrl(ControllerInput(i * sc.log_dt, now, last_cmd.copy(), seen,
                                                  est.copy(), cfg.uav.airspeed,
                                                  cfg.uav.gravity)), dtype=np.float64)
            if cmd.shape != (n_runs,) or not np.all(np.isfinite(cmd)):
                raise ValueError(f"controller {ctrl.name}: returned {cmd.shape} commands "
                                 f"(finite: {bool(np.all(np.isfinite(cmd)))}); expected "
                                 f"({n_runs},) finite roll commands")
            ac.command(cmd)
            last_cmd = cmd
        m = min(chunk, n - 1 - i)
        held[:, i] = last_cmd
        got = ac.advance(m * sub, wind, sub)
        uav[:, i + 1 : i + 1 + m] = got["uav"]
        rate[:, i + 1 : i + 1 + m] = got["roll_rate"]
        speed[:, i + 1 : i + 1 + m] = got["airspeed"]
        gust_wind[:, i + 1 : i + 1 + m] = got["wind"]
        for k, arr in extra.items():
            arr[:, i + 1 : i + 1 + m] = got[k]
        held[:, i + 1 : i + 1 + m] = last_cmd[:, None]
        if progress is not None:
            progress((i + m) / (n - 1))
    track = batch.track
    if not np.all(np.isfinite(track)):
        raise ValueError(f"target {target.name}: produced non-finite states")
    if extra:
        # JSBSim: the line of sight in the body frame of the aircraft's attitude and height.
        att = extra["attitude"].reshape(-1, 3)
        az, el, rho = attitude_line_of_sight(uav.reshape(-1, 4)[:, :2], track.reshape(-1, 4)[:, :2],
                                             att[:, 0], att[:, 1], uav.reshape(-1, 4)[:, 3],
                                             extra["altitude"].reshape(-1))
        g = attitude_cost(az, el, rho, cfg)
    else:
        zeta = model.relative_state(uav.reshape(-1, 4), track.reshape(-1, 4))
        az, el, rho = model.line_of_sight(zeta, cfg.uav.altitude)
        g = model.cost(zeta, cfg)
    gim = Gimbal.from_config(cfg)
    pan, tilt = gim.pan(az), gim.tilt(el)
    in_for, in_fov = gim.in_field_of_regard(az), gim.in_field_of_view(az, el)
    t = np.arange(n, dtype=np.float64) * sc.log_dt
    shape = (n_runs, n)
    out = []
    for k, r in enumerate(run_ids):
        out.append(Trajectory(
            t=t, uav=uav[k], roll_rate=rate[k], target=track[k], roll_command=held[k],
            airspeed=speed[k], wind=gust_wind[k],
            azimuth=az.reshape(shape)[k], elevation=el.reshape(shape)[k],
            rho=rho.reshape(shape)[k], g=g.reshape(shape)[k], pan=pan.reshape(shape)[k],
            tilt=tilt.reshape(shape)[k], in_for=in_for.reshape(shape)[k],
            in_fov=in_fov.reshape(shape)[k], controller=ctrl.name, target_name=target.name,
            seed=int(seed), run=r, warmup=sc.warmup,
            commands_deg=tuple(float(c) for c in cfg.uav.roll_commands_deg),
            decision_period=float(ctrl.period),
            pitch=extra["attitude"][k, :, 1] if extra else None,
            sideslip=extra["attitude"][k, :, 2] if extra else None,
            altitude=extra["altitude"][k] if extra else None,
        ))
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
    that many minutes. See :func:`simulate_batch`."""
    if scenario is None:
        if minutes is None:
            raise ValueError("simulate: give a scenario or minutes")
        minutes = check_arg("minutes", minutes, MINUTES)
        scenario = Scenario(duration=60.0 + 60.0 * minutes)
    elif minutes is not None:
        raise ValueError("simulate: give a scenario or minutes, not both")
    return simulate_batch(controller, target, scenario=scenario, seed=seed, runs=[run],
                          progress=progress)[0]
