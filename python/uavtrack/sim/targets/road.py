"""A casual driver on a seeded, generated road network: straight roads on a jittered lattice,
intersections, filleted turns, stop signs and speed limits (:func:`generate_road_network`,
:func:`drive_route`, :class:`RoadTarget`)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.angles import wrap_angle
from uavtrack._utils.fields import check_arg, integer, interval, number, numbers
from uavtrack.sim._checks import check_grid, rng_list
from uavtrack.sim.targets.base import TargetBatch, TargetModel

__all__ = ["RoadNetwork", "RoadTarget", "drive_route", "generate_road_network"]

Array = NDArray[np.float64]

# generate_road_network (the size is checked side by side: fields has no list-of-integers kind)
_SIDE = integer(ge=2, unit="intersections")
_SPACING = number(gt=0, unit="m")
_JITTER = number(ge=0, lt=0.5, note="of the spacing")
_SHARE = number(ge=0, le=1)  # a probability
_SPEED_LIMITS = numbers(gt=0, min_length=1, unit="m/s")
# drive_route
_LENGTH = number(ge=0, unit="m")
_RADIUS = number(gt=0, unit="m")
_ACCEL = number(gt=0, unit="m/s²")
_STOP_TIME = interval(ge=0, unit="s")
_CRUISE = interval(gt=0, note="of the speed limit")
_DS = number(gt=0, unit="m")


@dataclass(frozen=True, eq=False, repr=False)
class RoadNetwork:
    """Straight roads between intersections: ``nodes`` (M, 2) m, ``edges`` (E, 2) node pairs,
    ``speed_limits`` (E,) m/s. Every node has at least two roads (no dead ends) and the network
    is connected."""

    nodes: Array
    edges: NDArray[np.int64]
    speed_limits: Array

    def __repr__(self) -> str:
        lim = self.speed_limits
        speeds = f"{lim.min():g}…{lim.max():g} m/s" if lim.size else "none"
        return (
            f"RoadNetwork(nodes={len(self.nodes)}, edges={len(self.edges)}, speed_limits={speeds})"
        )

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
    nx, ny = (check_arg(f"size[{k}]", side, _SIDE) for k, side in enumerate(size))
    spacing = check_arg("spacing", spacing, _SPACING)
    jitter = check_arg("jitter", jitter, _JITTER)
    removal = check_arg("removal", removal, _SHARE)
    limits = np.asarray(check_arg("speed_limits", speed_limits, _SPEED_LIMITS))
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
    return RoadNetwork(nodes, np.array(kept, dtype=np.int64), rng.choice(limits, size=len(kept)))


def drive_route(
    network: RoadNetwork,
    rng: np.random.Generator,
    *,
    length: float,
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
    length = check_arg("length", length, _LENGTH)
    turn_radius = check_arg("turn_radius", turn_radius, _RADIUS)
    gentle_radius = check_arg("gentle_radius", gentle_radius, _RADIUS)
    lateral_accel = check_arg("lateral_accel", lateral_accel, _ACCEL)
    accel = check_arg("accel", accel, _ACCEL)
    decel = check_arg("decel", decel, _ACCEL)
    stop_probability = check_arg("stop_probability", stop_probability, _SHARE)
    stop_time = check_arg("stop_time", stop_time, _STOP_TIME)
    cruise = check_arg("cruise", cruise, _CRUISE)
    ds = check_arg("ds", ds, _DS)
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
    turn = wrap_angle(heading[1:] - heading[:-1])
    radius = np.where(np.abs(turn) >= math.radians(30), turn_radius, gentle_radius)
    half = np.abs(turn) / 2
    tangent = radius * np.tan(half)
    limit_len = 0.45 * np.minimum(seg_len[:-1], seg_len[1:])
    radius = np.where(tangent > limit_len, limit_len / np.maximum(np.tan(half), 1e-12), radius)
    tangent = np.minimum(tangent, limit_len)
    stops = np.array(
        [len(adj[route[k + 1]]) >= 3 and rng.random() < stop_probability for k in range(n_corner)]
    )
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
        f = (
            np.linspace(a, seg_len[k] - b, m + 1)[:-1]
            if k < n_corner
            else np.linspace(a, seg_len[k] - b, m + 1)
        )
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

    def __init__(self, *, network: dict | None = None, driver: dict | None = None) -> None:
        self.network_options = dict(network or {})
        self.driver_options = dict(driver or {})

    def describe(self) -> str:
        return "road (casual driver on a generated road network)"

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = rng_list(rngs)
        check_grid(n, log_dt)
        duration = (n - 1) * log_dt
        track = np.empty((len(rngs), n, 4))
        times = np.arange(n, dtype=np.float64) * log_dt
        for r, rng in enumerate(rngs):
            net = generate_road_network(rng, **self.network_options)
            vmax = float(np.max(net.speed_limits))
            t, x, y, psi, v = drive_route(net, rng, length=vmax * duration, **self.driver_options)
            while t[-1] < duration:  # slow drives (many stops): drive further
                t, x, y, psi, v = drive_route(
                    net, rng, length=2 * vmax * duration, **self.driver_options
                )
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
