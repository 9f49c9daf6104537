"""Grid arithmetic in numpy, independent of the Rust core's src/grid.rs: flat indices, grid
points, the quantization q of eq. (19), the multilinear and trilinear reads of V at a
successor, U(φ) (eq. 3), stratified state draws and the successor ζ' of eqs (9)–(10), in wind
with the drift of the wind triangle and the wind-direction axis ζ6 (issue 27). Every function
takes the config's five axes, or six in wind (ζ6 slowest in the flat order)."""

from __future__ import annotations

import itertools
import math

import numpy as np

from uavtrack.config import Config


def _counts(cfg: Config) -> list[int]:
    return [a.count for a in cfg.axes()]


def _flat(cfg: Config, idx: np.ndarray) -> np.ndarray:
    n = _counts(cfg)
    f = idx[:, len(n) - 1].astype(np.int64)
    for d in reversed(range(len(n) - 1)):
        f = f * n[d] + idx[:, d]
    return f


def _unflat(cfg: Config, flat: np.ndarray) -> np.ndarray:
    out = np.empty((flat.size, len(_counts(cfg))), dtype=np.int64)
    f = flat.astype(np.int64).copy()
    for d, n in enumerate(_counts(cfg)):
        out[:, d] = f % n
        f //= n
    return out


def _point(cfg: Config, idx: np.ndarray) -> np.ndarray:
    si = cfg.axes_si()
    return np.column_stack([si[d][0] + idx[:, d] * si[d][1] for d in range(len(si))])


def _q(cfg: Config, zeta: np.ndarray) -> np.ndarray:
    """Eq. (19) per axis: nearest point, half up; heading wrapped, the rest clamped."""
    idx = np.empty(zeta.shape, dtype=np.int64)
    for d, (start, step, count, periodic) in enumerate(cfg.axes_si()):
        k = np.floor((zeta[..., d] - start) / step + 0.5).astype(np.int64)
        idx[..., d] = np.mod(k, count) if periodic else np.clip(k, 0, count - 1)
    return idx


def _read(cfg: Config, v: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """V (flat, the grid's) at the successors ζ' (M, 5) as the config's ``solver.successor``
    reads it: at q(ζ') (eq. 19); (``"multilinear"``) interpolated bilinearly in (ζ1, ζ2) with
    ζ3, ζ4, ζ5 (and ζ6) at their nearest points, positions clamped to the grid's edges; or
    (``"trilinear"``) also linearly in the periodic heading ζ3, between the heading points
    below and above ζ3' (wrapping past the last). In f64, independent of the solver's
    fixed-point kernel (which places points and heading weights within 2⁻¹⁴ of a step of
    these)."""
    idx = _q(cfg, zeta)
    if cfg.solver.successor == "nearest":
        return v[_flat(cfg, idx)].astype(np.float64)
    axes = cfg.axes_si()
    corners = []
    weights = []
    for d in (0, 1):
        start, step, count, _ = axes[d]
        u = np.clip((zeta[:, d] - start) / step, 0.0, count - 1)
        lo = np.floor(u).astype(np.int64)
        corners.append((lo, np.minimum(lo + 1, count - 1)))
        weights.append(u - lo)
    if cfg.solver.successor == "trilinear":
        start, step, count, _ = axes[2]
        u = (zeta[:, 2] - start) / step
        lo = np.floor(u)
        weights.append(u - lo)
        lo3 = np.mod(lo.astype(np.int64), count)
        corners.append((lo3, np.mod(lo3 + 1, count)))
    out = np.zeros(zeta.shape[0])
    for pick in itertools.product((0, 1), repeat=len(corners)):
        k = idx.copy()
        w = np.ones(zeta.shape[0])
        for d, side in enumerate(pick):
            k[:, d] = corners[d][side]
            w = w * (weights[d] if side else 1.0 - weights[d])
        out += w * v[_flat(cfg, k)].astype(np.float64)
    return out


def _actions(cfg: Config, i4: int) -> list[int]:
    c = cfg.uav.roll_commands
    return [j for j in range(len(c)) if abs(c[j] - c[i4]) <= cfg.uav.roll_step + 1e-9]


def _stratified_states(cfg: Config, n: int, rng: np.random.Generator) -> np.ndarray:
    """n grid multi-indices: the (ζ3, ζ4, ζ5) slices (with ζ6 in wind) in a random order (each
    once before any repeats), each with a uniformly random position."""
    counts = _counts(cfg)
    m = math.prod(counts[2:])
    slices = np.concatenate([rng.permutation(m) for _ in range(math.ceil(n / m))])[:n]
    idx = np.empty((n, len(counts)), dtype=np.int64)
    idx[:, 0] = rng.integers(0, counts[0], n)
    idx[:, 1] = rng.integers(0, counts[1], n)
    for d in range(2, len(counts)):
        idx[:, d] = slices % counts[d]
        slices = slices // counts[d]
    return idx


def _successors(
    cfg: Config, zeta: np.ndarray, u: dict[str, np.ndarray], t: dict[str, np.ndarray]
) -> np.ndarray:
    """ζ' from ζ (5,), or (6,) in wind, and transitions in the agents' own initial frames
    (eqs 9–10). In wind the UAV's ground displacement is its air displacement plus w·T (a
    steady wind over the hold T), which in the target's frame is W·T·(cos ζ6, sin ζ6), and the
    frame turns with the target: ζ6' = ζ6 − Δψ_g."""
    z3 = zeta[2]
    c1 = np.cos(z3) * u["dx"] - np.sin(z3) * u["dy"] - t["dx"]
    c2 = np.sin(z3) * u["dx"] + np.cos(z3) * u["dy"] - t["dy"]
    th = t["dpsi"]
    if cfg.has_wind:
        wt = cfg.wind.speed * cfg.solver.period
        c1 = c1 + wt * math.cos(zeta[5])
        c2 = c2 + wt * math.sin(zeta[5])
    x, y = zeta[0] + c1, zeta[1] + c2
    cols = [
        np.cos(th) * x + np.sin(th) * y,
        -np.sin(th) * x + np.cos(th) * y,
        z3 + u["dpsi"] - th,
        u["roll_end"],
        t["v_next"],
    ]
    if cfg.has_wind:
        cols.append(zeta[5] - th)
    return np.column_stack(cols)
