"""Grid arithmetic in numpy, independent of the Rust core's src/grid.rs: flat indices, grid
points, the quantization q of eq. (19), the multilinear read of V at a successor, U(φ)
(eq. 3), stratified state draws and the successor ζ' of eqs (9)–(10)."""

from __future__ import annotations

import math

import numpy as np

from uavtrack.config import Config


def _counts(cfg: Config) -> list[int]:
    return [a.count for a in cfg.axes()]


def _flat(cfg: Config, idx: np.ndarray) -> np.ndarray:
    n = _counts(cfg)
    f = idx[:, 4].astype(np.int64)
    for d in (3, 2, 1, 0):
        f = f * n[d] + idx[:, d]
    return f


def _unflat(cfg: Config, flat: np.ndarray) -> np.ndarray:
    out = np.empty((flat.size, 5), dtype=np.int64)
    f = flat.astype(np.int64).copy()
    for d, n in enumerate(_counts(cfg)):
        out[:, d] = f % n
        f //= n
    return out


def _point(cfg: Config, idx: np.ndarray) -> np.ndarray:
    si = cfg.axes_si()
    return np.column_stack([si[d][0] + idx[:, d] * si[d][1] for d in range(5)])


def _q(cfg: Config, zeta: np.ndarray) -> np.ndarray:
    """Eq. (19) per axis: nearest point, half up; heading wrapped, the rest clamped."""
    idx = np.empty(zeta.shape, dtype=np.int64)
    for d, (start, step, count, periodic) in enumerate(cfg.axes_si()):
        k = np.floor((zeta[..., d] - start) / step + 0.5).astype(np.int64)
        idx[..., d] = np.mod(k, count) if periodic else np.clip(k, 0, count - 1)
    return idx


def _read(cfg: Config, v: np.ndarray, zeta: np.ndarray) -> np.ndarray:
    """V (flat, the grid's) at the successors ζ' (M, 5) as the config's ``solver.successor``
    reads it: at q(ζ') (eq. 19), or (``"multilinear"``) interpolated bilinearly in (ζ1, ζ2)
    with ζ3, ζ4, ζ5 at their nearest points, positions clamped to the grid's edges. In f64,
    independent of the solver's fixed-point kernel (which places points within 2⁻¹⁴ of a step
    of these)."""
    idx = _q(cfg, zeta)
    if cfg.solver.successor == "nearest":
        return v[_flat(cfg, idx)].astype(np.float64)
    corners = []
    weights = []
    for d in (0, 1):
        start, step, count, _ = cfg.axes_si()[d]
        u = np.clip((zeta[:, d] - start) / step, 0.0, count - 1)
        lo = np.floor(u).astype(np.int64)
        corners.append((lo, np.minimum(lo + 1, count - 1)))
        weights.append(u - lo)
    out = np.zeros(zeta.shape[0])
    for a in (0, 1):
        for b in (0, 1):
            k = idx.copy()
            k[:, 0], k[:, 1] = corners[0][a], corners[1][b]
            w = (weights[0] if a else 1.0 - weights[0]) * (weights[1] if b else 1.0 - weights[1])
            out += w * v[_flat(cfg, k)].astype(np.float64)
    return out


def _actions(cfg: Config, i4: int) -> list[int]:
    c = cfg.uav.roll_commands
    return [j for j in range(len(c)) if abs(c[j] - c[i4]) <= cfg.uav.roll_step + 1e-9]


def _stratified_states(cfg: Config, n: int, rng: np.random.Generator) -> np.ndarray:
    """n grid multi-indices: the (ζ3, ζ4, ζ5) slices in a random order (each once before any
    repeats), each with a uniformly random position."""
    n3, n4, n5 = _counts(cfg)[2:]
    slices = np.concatenate(
        [rng.permutation(n3 * n4 * n5) for _ in range(math.ceil(n / (n3 * n4 * n5)))]
    )[:n]
    idx = np.empty((n, 5), dtype=np.int64)
    idx[:, 0] = rng.integers(0, cfg.axes()[0].count, n)
    idx[:, 1] = rng.integers(0, cfg.axes()[1].count, n)
    idx[:, 2] = slices % n3
    idx[:, 3] = (slices // n3) % n4
    idx[:, 4] = slices // (n3 * n4)
    return idx


def _successors(zeta: np.ndarray, u: dict[str, np.ndarray], t: dict[str, np.ndarray]) -> np.ndarray:
    """ζ' from ζ (5,) and transitions in the agents' own initial frames (eqs 9–10)."""
    z3 = zeta[2]
    c1 = np.cos(z3) * u["dx"] - np.sin(z3) * u["dy"] - t["dx"]
    c2 = np.sin(z3) * u["dx"] + np.cos(z3) * u["dy"] - t["dy"]
    th = t["dpsi"]
    x, y = zeta[0] + c1, zeta[1] + c2
    return np.column_stack(
        [
            np.cos(th) * x + np.sin(th) * y,
            -np.sin(th) * x + np.cos(th) * y,
            z3 + u["dpsi"] - th,
            u["roll_end"],
            t["v_next"],
        ]
    )
