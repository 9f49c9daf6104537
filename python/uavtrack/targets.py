"""Ground targets for the closed-loop simulator, and what the controller sees of them.

Four target models, each producing target states (x m, y m, ψ_g rad, v m/s) on the simulator's
sampling grid (every ``log_dt`` seconds), one row per run, every run from its own seeded stream:

- :class:`StochasticTarget`: the paper's stochastic target (Section 3.3): every T seconds an
  acceleration a ~ N(0, σ_a²) and a turn rate ω ~ N(0, h²(v/v̄)) saturated to the minimum turn
  radius, drawn by the same sampler the solver uses (:func:`uavtrack.model.sample_target`), held
  over the period with eq. (4) integrated exactly.
- :class:`EvasiveTarget`: plays κ*_0 of a solved game policy γ* (eqs 17–18) at the relative
  state it sees (the true UAV and target states, eqs 9–10), drawing its action from the mixed
  strategy where the equilibrium is mixed; eq. (4) with the game's (ω, a) held T seconds.
- :class:`RoadTarget`: a casual driver on a seeded, generated road network (straight roads on a
  jittered lattice, intersections, filleted turns, stop signs, speed limits); see the class.
- :class:`ReplayTarget`: a recorded track from a CSV file with the header ``t,x,y`` (seconds,
  metres, strictly increasing t, finite values; other columns are ignored), heading and speed
  by finite differences (:func:`read_track_csv`).

:class:`Observation` adds what the controller sees: the target position with optional Gaussian
noise, and its heading and speed either true or estimated from the observed track.
"""

from __future__ import annotations

import csv
import math
import os
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import _core, model
from uavtrack._io import write_atomic
from uavtrack.config import Config, load_preset

if TYPE_CHECKING:
    from uavtrack.policy import Policy

__all__ = [
    "EvasiveTarget",
    "Observation",
    "ReplayTarget",
    "RoadNetwork",
    "RoadTarget",
    "StochasticTarget",
    "TargetBatch",
    "TargetModel",
    "Track",
    "TrackFileError",
    "drive_route",
    "generate_road_network",
    "read_track_csv",
    "write_track_csv",
    "zoh_states",
]

Array = NDArray[np.float64]

STOPPED_SPEED = 0.1
"""m/s: below this the heading of a replayed track is held at its last value."""


def _rng_list(rngs: Sequence[np.random.Generator]) -> list[np.random.Generator]:
    out = list(rngs)
    if not out or not all(isinstance(r, np.random.Generator) for r in out):
        raise ValueError("rngs: expected a non-empty sequence of numpy Generators")
    return out


def _check_grid(n: int, log_dt: float) -> None:
    if isinstance(n, bool) or not isinstance(n, int | np.integer) or n < 2:
        raise ValueError(f"n = {n!r}: expected an integer number of samples >= 2")
    if not (isinstance(log_dt, int | float) and math.isfinite(log_dt) and log_dt > 0):
        raise ValueError(f"log_dt = {log_dt!r}: expected a positive number of seconds")


def _steps(period: float, log_dt: float, name: str) -> int:
    k = round(period / log_dt)
    if k < 1 or abs(k * log_dt - period) > 1e-9 * max(1.0, period):
        raise ValueError(f"{name} = {period:g} s: expected a whole multiple of the sampling "
                         f"interval log_dt = {log_dt:g} s")
    return int(k)


def zoh_states(
    start: ArrayLike, omega: ArrayLike, accel: ArrayLike, period: float, max_speed: float,
    n_out: int,
) -> Array:
    """Eq. (4) with (ω, a) held from each start state: the states (H, n_out, 4) at
    τ = period·j/n_out, j = 1 … n_out (exact; speed saturated at 0 and ``max_speed``)."""
    s = model.as_rows(start, 4, "start")
    h = s.shape[0]
    w = model.as_vector(omega, "omega", h)
    a = model.as_vector(accel, "accel", h)
    out = np.empty((h, n_out, 4))
    for j in range(1, n_out + 1):
        out[:, j - 1] = _core.target_step(s, w, a, period=period * j / n_out,
                                          max_speed=max_speed)
    return out


class TargetBatch:
    """States of N targets on the sampling grid: ``track`` (N, n, 4) = (x, y, ψ_g, v).

    An open-loop target fills ``track`` at once; a reactive one (the evasive target) fills it
    hold by hold from :meth:`advance`, called by the simulator at every multiple of
    ``hold_steps`` with the UAV states at that sample.
    """

    def __init__(self, track: Array, hold_steps: int | None = None) -> None:
        self.track = track
        self.hold_steps = hold_steps

    @property
    def reactive(self) -> bool:
        """Whether the target's motion depends on the UAV (then :meth:`advance` must be called)."""
        return self.hold_steps is not None

    def advance(self, i: int, uav: Array) -> None:
        """Fill the samples after ``i`` up to the next decision, given the UAV states (N, 4) at
        sample ``i`` (no-op for an open-loop target)."""


class TargetModel(ABC):
    """A target model: :meth:`prepare` returns the states of one run per generator."""

    name: str = "target"
    hold: float | None = None
    """The target's decision period (s) when it reacts to the UAV, else None."""

    @abstractmethod
    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        """Targets for ``len(rngs)`` runs sampled at t = 0, log_dt, …, (n − 1)·log_dt."""

    def describe(self) -> str:
        """A one-line description for tables and files."""
        return self.name


# ------------------------------------------------------------------------------------------------
# (a) The stochastic target of Section 3.3


class StochasticTarget(TargetModel):
    """The paper's stochastic target (Section 3.3), drawn by the solver's own sampler.

    ``config`` supplies σ_a, v̄, h (σ̄, σ_f, ν1, ν2), ϱ and the hold T; the default is the
    ``paper-stochastic`` preset (Table 4: v̄ = 18 m/s). Each run starts at the origin with a
    uniform heading and a speed uniform on ``initial_speed`` (m/s).
    """

    name = "stochastic"

    def __init__(
        self, config: Config | None = None, initial_speed: tuple[float, float] = (4.0, 12.0)
    ) -> None:
        self.config = load_preset("paper-stochastic") if config is None else config
        lo, hi = (float(initial_speed[0]), float(initial_speed[1]))
        vmax = self.config.target.max_speed
        if not (0.0 <= lo <= hi <= vmax):
            raise ValueError(f"initial_speed = {initial_speed!r}: expected 0 <= lo <= hi <= "
                             f"v̄ = {vmax:g} m/s")
        self.initial_speed = (lo, hi)

    def describe(self) -> str:
        t = self.config.target
        return (f"stochastic (Section 3.3: σ_a {t.accel_std:g} m/s², v̄ {t.max_speed:g} m/s, "
                f"ϱ {t.min_turn_radius:g} m, T {self.config.solver.period:g} s)")

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = _rng_list(rngs)
        _check_grid(n, log_dt)
        period = self.config.solver.period
        h = _steps(period, log_dt, "target hold T")
        holds = -(-(n - 1) // h)
        vmax = self.config.target.max_speed
        track = np.empty((len(rngs), n, 4))
        for r, rng in enumerate(rngs):
            start = np.empty((holds, 4))
            omega = np.empty(holds)
            accel = np.empty(holds)
            x, y = 0.0, 0.0
            psi = float(rng.uniform(0.0, 2 * math.pi))
            v = float(rng.uniform(*self.initial_speed))
            for k in range(holds):
                start[k] = (x, y, psi, v)
                d = model.sample_target([v], self.config, seed=int(rng.integers(0, 2**63)))
                omega[k], accel[k] = d["turn_rate"][0], d["accel"][0]
                c, s = math.cos(psi), math.sin(psi)
                dx, dy = float(d["dx"][0]), float(d["dy"][0])
                x, y = x + c * dx - s * dy, y + s * dx + c * dy
                psi, v = psi + float(d["dpsi"][0]), float(d["v_next"][0])
            inner = zoh_states(start, omega, accel, period, vmax, h).reshape(holds * h, 4)
            track[r, 0] = start[0]
            track[r, 1:] = inner[: n - 1]
        return TargetBatch(track)


# ------------------------------------------------------------------------------------------------
# (b) The evasive target: κ* of a solved game


class _EvasiveBatch(TargetBatch):
    def __init__(self, track: Array, hold_steps: int, policy: Policy, period: float,
                 rngs: list[np.random.Generator]) -> None:
        super().__init__(track, hold_steps)
        self.policy, self.period, self.rngs = policy, period, rngs
        self.actions_taken: list[Array] = []

    def advance(self, i: int, uav: Array) -> None:
        h = self.hold_steps
        assert h is not None
        n = self.track.shape[1]
        if i >= n - 1:
            return
        now = self.track[:, i]
        zeta = model.relative_state(uav, now)
        actions, probs = self.policy.target_strategy(zeta)
        pick = np.empty(len(self.rngs), dtype=np.int64)
        for r, rng in enumerate(self.rngs):
            cdf = np.cumsum(probs[r])
            pick[r] = min(int(np.searchsorted(cdf, rng.random() * cdf[-1], side="right")),
                          probs.shape[1] - 1)
        chosen = actions[np.arange(len(pick)), pick]
        self.actions_taken.append(chosen)
        cfg = self.policy.config
        inner = zoh_states(now, chosen[:, 0], chosen[:, 1], self.period, cfg.target.max_speed, h)
        m = min(h, n - 1 - i)
        self.track[:, i + 1 : i + 1 + m] = inner[:, :m]


class EvasiveTarget(TargetModel):
    """A target that plays κ*_0 of the game policy ``policy`` (γ*, Section 2).

    Every T seconds it looks up κ*_0 at q(ζ) for the true relative state (no wind transform:
    the target drives on the ground) and draws its action (ω, a) from D(v) with the
    equilibrium probabilities; eq. (4) holds it for T seconds, the speed stays in the game's W.
    Each run starts at the origin with a uniform heading and a speed drawn from the grid speeds
    in ``initial_speed`` (m/s).
    """

    name = "evasive"

    def __init__(self, policy: Policy, initial_speed: tuple[float, float] = (4.0, 10.0)) -> None:
        if not getattr(policy, "is_game", False):
            raise ValueError("EvasiveTarget: policy must be a game policy γ* (model = 'game'); "
                             "a stochastic policy has no target strategy")
        self.policy = policy
        self.hold = policy.config.solver.period
        speeds = policy.config.grid.speed.values()
        lo, hi = initial_speed
        self.speeds = speeds[(speeds >= lo - 1e-9) & (speeds <= hi + 1e-9)]
        if self.speeds.size == 0:
            raise ValueError(f"initial_speed = {initial_speed!r}: no grid speed of W "
                             f"{list(speeds)} lies in it")

    def describe(self) -> str:
        c = self.policy.config
        return (f"evasive (κ* of {c.name}, v̄ {c.target.max_speed:g} m/s, "
                f"ω̄ {c.target.max_turn_rate_deg:g} deg/s)")

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = _rng_list(rngs)
        _check_grid(n, log_dt)
        assert self.hold is not None
        h = _steps(self.hold, log_dt, "target hold T")
        track = np.full((len(rngs), n, 4), np.nan)
        for r, rng in enumerate(rngs):
            psi = float(rng.uniform(0.0, 2 * math.pi))
            track[r, 0] = (0.0, 0.0, psi, float(rng.choice(self.speeds)))
        return _EvasiveBatch(track, h, self.policy, self.hold, rngs)


# ------------------------------------------------------------------------------------------------
# (c) A casual driver on a generated road network


@dataclass(frozen=True, eq=False)
class RoadNetwork:
    """Straight roads between intersections: ``nodes`` (M, 2) m, ``edges`` (E, 2) node pairs,
    ``speed_limits`` (E,) m/s. Every node has at least two roads (no dead ends) and the network
    is connected."""

    nodes: Array
    edges: NDArray[np.int64]
    speed_limits: Array

    @cached_property
    def adjacency(self) -> list[list[tuple[int, int]]]:
        """For each node, its (edge index, neighbour node) pairs."""
        adj: list[list[tuple[int, int]]] = [[] for _ in range(len(self.nodes))]
        for e, (a, b) in enumerate(self.edges):
            adj[int(a)].append((e, int(b)))
            adj[int(b)].append((e, int(a)))
        return adj


def _connected(n_nodes: int, edges: list[tuple[int, int]]) -> bool:
    adj: list[list[int]] = [[] for _ in range(n_nodes)]
    for a, b in edges:
        adj[a].append(b)
        adj[b].append(a)
    seen = {0}
    stack = [0]
    while stack:
        for m in adj[stack.pop()]:
            if m not in seen:
                seen.add(m)
                stack.append(m)
    return len(seen) == n_nodes


def generate_road_network(
    rng: np.random.Generator,
    *,
    size: tuple[int, int] = (8, 8),
    spacing: float = 400.0,
    jitter: float = 0.2,
    removal: float = 0.25,
    speed_limits: Sequence[float] = (8.0, 11.0, 14.0),
) -> RoadNetwork:
    """A seeded road network: intersections on a ``size`` lattice ``spacing`` m apart, each
    moved by up to ``jitter``·spacing in x and y; lattice roads, each removed with probability
    ``removal`` when both its ends keep three or more roads and the network stays connected;
    every road gets a speed limit drawn from ``speed_limits`` (m/s). Centred on the origin."""
    nx, ny = size
    if nx < 2 or ny < 2:
        raise ValueError(f"size = {size!r}: expected at least 2 × 2 intersections")
    if not (spacing > 0 and 0 <= jitter < 0.5 and 0 <= removal <= 1):
        raise ValueError("generate_road_network: expected spacing > 0, 0 <= jitter < 0.5, "
                         f"0 <= removal <= 1 (got {spacing!r}, {jitter!r}, {removal!r})")
    limits = np.asarray(speed_limits, dtype=np.float64)
    if limits.ndim != 1 or limits.size == 0 or np.any(limits <= 0):
        raise ValueError(f"speed_limits = {speed_limits!r}: expected positive speeds (m/s)")
    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    nodes = np.column_stack([gx.ravel(), gy.ravel()]).astype(np.float64)
    nodes = (nodes - [(nx - 1) / 2, (ny - 1) / 2]) * spacing
    nodes += rng.uniform(-jitter, jitter, nodes.shape) * spacing
    index = gx * ny + gy
    edges = [(int(index[i, j]), int(index[i + 1, j])) for i in range(nx - 1) for j in range(ny)]
    edges += [(int(index[i, j]), int(index[i, j + 1])) for i in range(nx) for j in range(ny - 1)]
    degree = np.zeros(len(nodes), dtype=np.int64)
    for a, b in edges:
        degree[a] += 1
        degree[b] += 1
    kept = list(edges)
    for k in rng.permutation(len(edges)):
        a, b = edges[int(k)]
        if rng.random() >= removal or degree[a] < 3 or degree[b] < 3:
            continue
        trial = [e for e in kept if e != (a, b)]
        if _connected(len(nodes), trial):
            kept = trial
            degree[a] -= 1
            degree[b] -= 1
    return RoadNetwork(nodes, np.array(kept, dtype=np.int64),
                       rng.choice(limits, size=len(kept)))


def _wrap(a: ArrayLike) -> Array:
    return (np.asarray(a, dtype=np.float64) + math.pi) % (2 * math.pi) - math.pi


def drive_route(
    network: RoadNetwork,
    rng: np.random.Generator,
    length: float,
    *,
    turn_radius: float = 12.0,
    gentle_radius: float = 150.0,
    lateral_accel: float = 2.0,
    accel: float = 1.2,
    decel: float = 2.0,
    stop_probability: float = 0.35,
    stop_time: tuple[float, float] = (2.0, 8.0),
    cruise: tuple[float, float] = (0.8, 1.0),
    ds: float = 1.0,
) -> tuple[Array, Array, Array, Array, Array]:
    """A random drive of at least ``length`` m over ``network``: the times (s), positions x, y
    (m), headings (rad, unwrapped) and speeds (m/s) of points ``ds`` apart along the path.

    From a random intersection the driver takes a random road and, at each intersection, a
    random road other than the one it came on. Turns are arcs of ``turn_radius`` (turns over 30°)
    or ``gentle_radius`` (kinks), taken at most at √(lateral_accel·R); on each road it cruises at
    a share of the speed limit uniform on ``cruise``; at intersections of three or more roads it
    stops with probability ``stop_probability`` for a time uniform on ``stop_time`` (s). The
    speed profile accelerates at ``accel`` and brakes at ``decel`` (m/s²).
    """
    adj = network.adjacency
    node = int(rng.integers(len(network.nodes)))
    e, nxt = adj[node][int(rng.integers(len(adj[node])))]
    route, limits = [node, nxt], [float(network.speed_limits[e])]
    total = float(np.linalg.norm(network.nodes[nxt] - network.nodes[node]))
    while total < length + 500.0:
        here, prev = route[-1], route[-2]
        options = [(ed, m) for ed, m in adj[here] if m != prev] or adj[here]
        ed, m = options[int(rng.integers(len(options)))]
        route.append(m)
        limits.append(float(network.speed_limits[ed]))
        total += float(np.linalg.norm(network.nodes[m] - network.nodes[here]))
    pts = network.nodes[route]
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    heading = np.arctan2(seg[:, 1], seg[:, 0])
    speed = np.asarray(limits) * rng.uniform(cruise[0], cruise[1], len(limits))
    n_corner = len(pts) - 2
    turn = _wrap(heading[1:] - heading[:-1])
    radius = np.where(np.abs(turn) >= math.radians(30), turn_radius, gentle_radius)
    half = np.abs(turn) / 2
    tangent = radius * np.tan(half)
    limit_len = 0.45 * np.minimum(seg_len[:-1], seg_len[1:])
    radius = np.where(tangent > limit_len, limit_len / np.maximum(np.tan(half), 1e-12), radius)
    tangent = np.minimum(tangent, limit_len)
    stops = np.array([len(adj[route[k + 1]]) >= 3 and rng.random() < stop_probability
                      for k in range(n_corner)])
    dwell = rng.uniform(stop_time[0], stop_time[1], n_corner)
    xs: list[Array] = []
    ys: list[Array] = []
    hs: list[Array] = []
    vl: list[Array] = []
    stop_at: list[tuple[int, float]] = []
    count = 0
    for k in range(len(seg)):
        a = tangent[k - 1] if k > 0 else 0.0
        b = tangent[k] if k < n_corner else 0.0
        u = seg[k] / seg_len[k]
        m = max(math.ceil((seg_len[k] - a - b) / ds), 1)
        f = np.linspace(a, seg_len[k] - b, m + 1)[:-1] if k < n_corner else \
            np.linspace(a, seg_len[k] - b, m + 1)
        xs.append(pts[k, 0] + u[0] * f)
        ys.append(pts[k, 1] + u[1] * f)
        hs.append(np.full(f.size, heading[k]))
        vl.append(np.full(f.size, speed[k]))
        count += f.size
        if k < n_corner:
            if stops[k]:
                stop_at.append((count, float(dwell[k])))
            r, d = radius[k], turn[k]
            sign = 1.0 if d >= 0 else -1.0
            start = pts[k + 1] - u * tangent[k]
            h0 = heading[k]
            centre = start + sign * r * np.array([-math.sin(h0), math.cos(h0)])
            m = max(math.ceil(r * abs(d) / ds), 1)
            ang = h0 + sign * np.linspace(0.0, abs(d), m + 1)[:-1]
            xs.append(centre[0] + sign * r * np.sin(ang))
            ys.append(centre[1] - sign * r * np.cos(ang))
            hs.append(ang)
            v_arc = min(speed[k], speed[k + 1], math.sqrt(lateral_accel * r))
            vl.append(np.full(ang.size, v_arc))
            count += ang.size
    x, y = np.concatenate(xs), np.concatenate(ys)
    psi = np.unwrap(np.concatenate(hs))
    vmax = np.concatenate(vl)
    for idx, _ in stop_at:
        vmax[idx] = 0.0
    step = np.hypot(np.diff(x), np.diff(y))
    v = vmax.copy()
    for k in range(len(v) - 1):
        v[k + 1] = min(v[k + 1], math.sqrt(v[k] ** 2 + 2 * accel * step[k]))
    for k in range(len(v) - 2, -1, -1):
        v[k] = min(v[k], math.sqrt(v[k + 1] ** 2 + 2 * decel * step[k]))
    dt = 2 * step / np.maximum(v[:-1] + v[1:], 1e-9)
    t = np.concatenate([[0.0], np.cumsum(dt)])
    # A stop: the point is reached, then left again `wait` seconds later (a second sample).
    shift = np.zeros(t.size)
    for idx, wait in stop_at:
        shift[idx + 1 :] += wait
    times = t + shift
    where = np.array([idx + 1 for idx, _ in stop_at], dtype=np.int64)
    out_t = np.insert(times, where, [times[idx] + wait for idx, wait in stop_at])
    take = np.insert(np.arange(t.size), where, [idx for idx, _ in stop_at])
    return out_t, x[take], y[take], psi[take], v[take]


class RoadTarget(TargetModel):
    """A casual driver on a road network generated per run (:func:`generate_road_network`
    with ``network`` options, then :func:`drive_route` with ``driver`` options). The run starts
    at the start of the drive, at the cruise speed of the first road."""

    name = "road"

    def __init__(self, network: dict | None = None, driver: dict | None = None) -> None:
        self.network_options = dict(network or {})
        self.driver_options = dict(driver or {})

    def describe(self) -> str:
        return "road (casual driver on a generated road network)"

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = _rng_list(rngs)
        _check_grid(n, log_dt)
        duration = (n - 1) * log_dt
        track = np.empty((len(rngs), n, 4))
        times = np.arange(n) * log_dt
        for r, rng in enumerate(rngs):
            net = generate_road_network(rng, **self.network_options)
            vmax = float(np.max(net.speed_limits))
            t, x, y, psi, v = drive_route(net, rng, vmax * duration, **self.driver_options)
            while t[-1] < duration:  # slow drives (many stops): drive further
                t, x, y, psi, v = drive_route(net, rng, 2 * vmax * duration,
                                              **self.driver_options)
            track[r] = _resample_drive(t, x, y, psi, v, times)
        return TargetBatch(track)


def _resample_drive(t: Array, x: Array, y: Array, psi: Array, v: Array, times: Array) -> Array:
    # Between two points of the drive the acceleration is constant: the distance travelled is
    # v_k·τ + a·τ²/2, and the position follows the path at that distance.
    dist = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x), np.diff(y)))])
    k = np.clip(np.searchsorted(t, times, side="right") - 1, 0, t.size - 2)
    span = t[k + 1] - t[k]
    tau = np.clip(times - t[k], 0.0, span)
    acc = np.where(span > 0, (v[k + 1] - v[k]) / np.where(span > 0, span, 1.0), 0.0)
    s = np.minimum(dist[k] + v[k] * tau + 0.5 * acc * tau**2, dist[k + 1])
    speed = v[k] + acc * tau
    d = np.maximum.accumulate(dist + np.arange(dist.size) * 1e-12)
    return np.column_stack([np.interp(s, d, x), np.interp(s, d, y), np.interp(s, d, psi), speed])


def _resample(t: Array, x: Array, y: Array, psi: Array, v: Array, times: Array) -> Array:
    # np.interp needs increasing abscissae; a stop repeats a point at two times (fine), and
    # coincident times (zero-length pieces) are nudged apart.
    tt = np.maximum.accumulate(t + np.arange(t.size) * 1e-12)
    return np.column_stack([np.interp(times, tt, x), np.interp(times, tt, y),
                            np.interp(times, tt, psi), np.interp(times, tt, v)])


# ------------------------------------------------------------------------------------------------
# (d) Replay of a recorded track


class TrackFileError(ValueError):
    """A target-track CSV that cannot be used; the message names the file, line and column."""


@dataclass(frozen=True, eq=False)
class Track:
    """A recorded target track: times ``t`` (s, strictly increasing), positions ``x``, ``y``
    (m), and the heading ``psi`` (rad, unwrapped) and speed ``v`` (m/s) derived from them by
    finite differences (second-order, ``numpy.gradient``; the heading is held while the
    speed is below :data:`STOPPED_SPEED`)."""

    t: Array
    x: Array
    y: Array
    psi: Array
    v: Array
    source: str = "<array>"

    @property
    def duration(self) -> float:
        """Seconds covered by the track."""
        return float(self.t[-1] - self.t[0])

    @classmethod
    def from_positions(cls, t: ArrayLike, x: ArrayLike, y: ArrayLike,
                       source: str = "<array>") -> Track:
        """A track from times and positions (validated like the CSV reader)."""
        tt = model.as_vector(t, "t")
        xx = model.as_vector(x, "x", tt.shape[0])
        yy = model.as_vector(y, "y", tt.shape[0])
        if tt.size < 2:
            raise ValueError(f"{source}: {tt.size} sample(s); a track needs at least 2")
        bad = np.flatnonzero(np.diff(tt) <= 0)
        if bad.size:
            k = int(bad[0]) + 1
            raise ValueError(f"{source}: t[{k}] = {tt[k]:g} is not after t[{k - 1}] = "
                             f"{tt[k - 1]:g}; expected strictly increasing times")
        vx, vy = np.gradient(xx, tt), np.gradient(yy, tt)
        v = np.hypot(vx, vy)
        moving = v >= STOPPED_SPEED
        raw = np.arctan2(vy, vx)
        if moving.any():
            idx = np.where(moving, np.arange(tt.size), -1)
            idx = np.maximum.accumulate(idx)
            first = int(np.flatnonzero(moving)[0])
            idx[idx < 0] = first
            psi = np.unwrap(raw[idx])
        else:
            psi = np.zeros(tt.size)
        return cls(tt, xx, yy, psi, v, source)


def read_track_csv(path: str | os.PathLike[str]) -> Track:
    """Reads a target track: a CSV file whose header names the columns ``t`` (s), ``x`` and
    ``y`` (m); other columns are ignored. Times must be strictly increasing and every value
    finite; errors (:class:`TrackFileError`) name the file, the line and the column."""
    p = Path(path)
    try:
        f = p.open(newline="", encoding="utf-8")
    except OSError as e:
        raise TrackFileError(f"{p}: cannot open the track file ({e.strerror or e})") from None
    with f:
        reader = csv.reader(f)
        try:
            header = next(reader)
        except StopIteration:
            raise TrackFileError(f"{p}: empty file; expected a header line 't,x,y'") from None
        except (csv.Error, UnicodeDecodeError) as e:
            raise TrackFileError(f"{p}: line 1: unreadable CSV ({e})") from None
        names = [h.strip() for h in header]
        missing = [c for c in ("t", "x", "y") if c not in names]
        if missing:
            raise TrackFileError(
                f"{p}: line 1: missing column(s) {', '.join(repr(c) for c in missing)}; the "
                f"header is {','.join(names)!r}, expected 't,x,y' (s, m, m)")
        cols = {c: names.index(c) for c in ("t", "x", "y")}
        rows: dict[str, list[float]] = {"t": [], "x": [], "y": []}
        try:
            for rec in reader:
                line = reader.line_num
                if not rec or all(not c.strip() for c in rec):
                    continue
                for c, k in cols.items():
                    if k >= len(rec):
                        raise TrackFileError(f"{p}: line {line}: column {c!r} is missing "
                                             f"({len(rec)} fields, header has {len(names)})")
                    text = rec[k].strip()
                    try:
                        value = float(text)
                    except ValueError:
                        raise TrackFileError(f"{p}: line {line}, column {c!r}: {text!r} is "
                                             "not a number") from None
                    if not math.isfinite(value):
                        raise TrackFileError(f"{p}: line {line}, column {c!r}: {text!r}; "
                                             "expected a finite value")
                    if c == "t" and rows["t"] and value <= rows["t"][-1]:
                        raise TrackFileError(
                            f"{p}: line {line}, column 't': {value:g} is not after the previous "
                            f"time {rows['t'][-1]:g}; expected strictly increasing times")
                    rows[c].append(value)
        except (csv.Error, UnicodeDecodeError) as e:
            raise TrackFileError(f"{p}: line {reader.line_num}: unreadable CSV ({e})") from None
    if len(rows["t"]) < 2:
        raise TrackFileError(f"{p}: {len(rows['t'])} data row(s); a track needs at least 2")
    return Track.from_positions(rows["t"], rows["x"], rows["y"], source=str(p))


def write_track_csv(path: str | os.PathLike[str], t: ArrayLike, x: ArrayLike,
                    y: ArrayLike) -> Path:
    """Writes a track CSV (``t,x,y``) that :func:`read_track_csv` reads back; atomic."""
    track = Track.from_positions(t, x, y)
    lines = ["t,x,y"] + [f"{a!r},{b!r},{c!r}" for a, b, c in
                         zip(track.t.tolist(), track.x.tolist(), track.y.tolist(), strict=True)]
    return write_text_atomic(path, "\n".join(lines) + "\n")


def write_text_atomic(path: str | os.PathLike[str], text: str) -> Path:
    """Writes ``text`` to ``path``: a temporary file in the same folder, then a rename."""
    return write_atomic(path, text)


class ReplayTarget(TargetModel):
    """Replays a recorded track (a :class:`Track` or the path of a track CSV) from its first
    sample, shifted to t = 0; positions, heading and speed are interpolated linearly onto the
    sampling grid. Every run replays the same track; the runs differ in the UAV's start and
    the truth model's noise. The run must not be longer than the track."""

    name = "replay"

    def __init__(self, track: Track | str | os.PathLike[str]) -> None:
        self.track = track if isinstance(track, Track) else read_track_csv(track)

    def describe(self) -> str:
        return f"replay of {self.track.source} ({self.track.duration:g} s)"

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = _rng_list(rngs)
        _check_grid(n, log_dt)
        tr = self.track
        need = (n - 1) * log_dt
        if need > tr.duration + 1e-9:
            raise ValueError(f"{tr.source}: the track covers {tr.duration:g} s; the run needs "
                             f"{need:g} s (warm-up included)")
        times = tr.t[0] + np.arange(n) * log_dt
        one = _resample(tr.t, tr.x, tr.y, tr.psi, tr.v, times)
        return TargetBatch(np.repeat(one[None], len(rngs), axis=0))


# ------------------------------------------------------------------------------------------------
# What the controller sees

VELOCITY_ESTIMATES: tuple[str, ...] = ("truth", "track")
"""Accepted values of :attr:`Observation.velocity`."""


@dataclass(frozen=True)
class Observation:
    """The controller's view of the target.

    ``noise_std`` (m): standard deviation of independent Gaussian errors on each coordinate of
    the target position at every sample (GPS-like). ``velocity``: ``"truth"`` gives the
    controller the true heading and speed; ``"track"`` estimates them from the observed
    positions ``window`` seconds apart (a finite difference; the heading is held while the
    estimated speed is below ``0.5`` m/s).
    """

    noise_std: float = 0.0
    velocity: str = "truth"
    window: float = 2.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.noise_std) and self.noise_std >= 0):
            raise ValueError(f"noise_std = {self.noise_std!r}: expected a finite value >= 0 m")
        if self.velocity not in VELOCITY_ESTIMATES:
            raise ValueError(f"velocity = {self.velocity!r}: expected one of "
                             f"{', '.join(VELOCITY_ESTIMATES)}")
        if not (math.isfinite(self.window) and self.window > 0):
            raise ValueError(f"window = {self.window!r}: expected a positive number of seconds")

    def noise(self, rngs: Sequence[np.random.Generator], n: int) -> Array:
        """Position errors (N, n, 2) for every run and sample."""
        if self.noise_std == 0.0:
            return np.zeros((len(rngs), n, 2))
        return np.stack([rng.normal(0.0, self.noise_std, (n, 2)) for rng in rngs])

    def observe(self, track: Array, noise: Array, i: int, log_dt: float,
                last: Array | None) -> Array:
        """The target states (N, 4) the controller sees at sample ``i``; ``last`` is the
        previous estimate (for holding the heading when stopped)."""
        true = track[:, i]
        seen = true.copy()
        seen[:, :2] += noise[:, i]
        if self.velocity == "truth":
            return seen
        m = max(1, round(self.window / log_dt))
        j = max(0, i - m)
        if j == i:
            return seen
        back = track[:, j, :2] + noise[:, j]
        d = (seen[:, :2] - back) / ((i - j) * log_dt)
        speed = np.hypot(d[:, 0], d[:, 1])
        heading = np.arctan2(d[:, 1], d[:, 0])
        prev = true[:, 2] if last is None else last[:, 2]
        seen[:, 2] = np.where(speed >= 0.5, heading, prev)
        seen[:, 3] = speed
        return seen
