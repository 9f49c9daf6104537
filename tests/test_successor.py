"""``[solver] successor``: "nearest" (eq. 19, the default) is bit-identical to the solver before
the option existed; "multilinear" and "trilinear" solve, are the same on every SIMD path and
thread count, pass ``verify`` (whose V_1 read is its own numpy interpolation), and bad values
are refused with the accepted ones listed. A trilinear stage equals an independent numpy stage
(the raw transitions, the successor of eqs 9–10 and an f64 interpolation). (The kernel's
exactness on affine V, the periodic and clamped edges and the per-path identity are tested in
Rust: src/solve/kernel.rs and src/solve/transition.rs.)"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

import uavtrack
from uavtrack import _core
from uavtrack.config.presets import PRESETS
from uavtrack.exceptions import ConfigError
from uavtrack.solver import stochastic_solver
from uavtrack.verify.grid import _actions, _flat, _point, _read, _successors

# quick-stochastic solved (seed 1, stages 0 and 1) by the solver before `successor` existed.
QUICK_STOCHASTIC_SHA256 = {
    "mu": "643d2473e4f901f83f94b30e84fe110663fc77b54f591cb84c3f67537f28c8cc",
    "values": "60fa0d24b6f4348ce9d2f3744cb33d83388b27357a8c3ec684dd474b48bae921",
}


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def _multilinear(horizon: int = 4, successor: str = "multilinear") -> uavtrack.Config:
    return uavtrack.load_preset("quick-stochastic").with_overrides(
        {"solver": {"successor": successor, "horizon": horizon}}
    )


def test_nearest_is_bit_identical_to_before() -> None:
    cfg = uavtrack.load_preset("quick-stochastic")
    assert cfg.solver.successor == "nearest"
    assert cfg.digest().startswith("e034d9050ba8")  # the digest binaries of it carry
    p = uavtrack.solve(cfg, seed=1)
    assert {"mu": _sha(p.mu), "values": _sha(p.values)} == QUICK_STOCHASTIC_SHA256


@pytest.mark.parametrize("successor", ["multilinear", "trilinear"])
def test_interpolated_reads_are_the_same_on_every_path_and_thread_count(successor: str) -> None:
    cfg = _multilinear(successor=successor)
    ref = uavtrack.solve(cfg, simd="scalar", threads=1)
    for simd in _core.simd_paths():
        p = uavtrack.solve(cfg, simd=simd, threads=2)
        assert np.array_equal(p.mu, ref.mu), simd
        assert p.values.tobytes() == ref.values.tobytes(), simd


@pytest.mark.parametrize(
    ("successor", "other"), [("multilinear", "nearest"), ("trilinear", "multilinear")]
)
def test_interpolated_reads_change_the_policy_and_verify(successor: str, other: str) -> None:
    cfg = _multilinear(horizon=6, successor=successor)
    lin = uavtrack.solve(cfg)
    near = uavtrack.solve(cfg.with_overrides({"solver": {"successor": other}}))
    assert not np.array_equal(lin.values, near.values)
    assert abs(float(lin.values.mean()) / float(near.values.mean()) - 1) < 0.1
    report = uavtrack.verify.verify(lin, states=150)
    assert report.passed, report.table()
    # Judged with the other read instead, the policy's values do not hold: the check reads
    # V_1 the way the config says.
    wrong = uavtrack.Policy(
        config=cfg.with_overrides({"solver": {"successor": other}}),
        seed=lin.seed,
        mu=lin.mu,
        values=lin.values,
        stages=lin.stages,
    )
    bad = uavtrack.verify.verify(wrong, states=150)
    assert "value" in bad.failed


def test_a_trilinear_stage_is_the_independent_numpy_stage() -> None:
    """One stage (K = 1: V_0 from V_1 = g) of a small trilinear problem, recomputed in numpy
    from the solver's own raw transitions: each grid state's successor by eqs (9)–(10)
    (verify.grid._successors) and V read there by the f64 trilinear interpolation (_read);
    the solver's fixed-point warp and 14-bit heading weights agree to 1e-4 of V."""
    cfg = uavtrack.load_preset("quick-stochastic").with_overrides(
        {
            "grid": {
                "position": {"start": -120.0, "stop": 120.0, "step": 30.0},
                "heading": {"start": 0.0, "stop": 300.0, "step": 60.0},
                "speed": {"start": 0.0, "stop": 12.0, "step": 6.0},
            },
            "solver": {"samples": 16, "horizon": 1, "successor": "trilinear"},
            "roll_response": {"library_size": 8},
        }
    )
    policy = uavtrack.solve(cfg, progress=False)
    solver = stochastic_solver(cfg)
    g = np.asarray(solver.costs(None), dtype=np.float64)
    n1, n2, n3 = (a.count for a in cfg.axes()[:3])
    j2, j1 = np.meshgrid(np.arange(n2), np.arange(n1), indexing="ij")
    worst, wraps = 0.0, 0
    for i3, i4, i5 in [(0, 2, 1), (5, 0, 2), (2, 4, 0), (5, 3, 1)]:
        idx = np.column_stack(
            [j1.ravel(), j2.ravel(), *(np.full(n1 * n2, i) for i in (i3, i4, i5))]
        )
        flat = _flat(cfg, idx)
        zeta = _point(cfg, idx)
        best = np.full(flat.size, np.inf)
        for cmd in _actions(cfg, i4):
            item = solver.item_samples(0, i3, i4, i5, cmd)
            lo, hi = item["next_slice"].astype(np.int64), item["next_hi"].astype(np.int64)
            assert np.array_equal(hi % n3, (lo % n3 + 1) % n3)
            assert np.array_equal(hi // n3, lo // n3)  # same roll and speed
            wraps += int(np.sum(lo % n3 == n3 - 1))
            u = {k: item[f"uav_{k}"] for k in ("dx", "dy", "dpsi", "roll_end")}
            t = {k: item[f"target_{k}"] for k in ("dx", "dy", "dpsi", "v_next")}
            q = np.array(
                [
                    g[f] + _read(cfg, g, _successors(cfg, z, u, t)).mean()
                    for f, z in zip(flat, zeta, strict=True)
                ]
            )
            best = np.minimum(best, q)
        got = policy.values[0, flat].astype(np.float64)
        worst = max(worst, float(np.max(np.abs(got - best) / best)))
    assert wraps > 0  # some successors lie between the last heading point and the first
    assert worst < 1e-4, worst


def test_the_verify_read_is_bilinear_and_clamps() -> None:
    cfg = _multilinear()
    start, step, n1, _ = cfg.axes_si()[0]
    counts = [a.count for a in cfg.axes()]
    # V affine in (ζ1, ζ2) on the grid: read back exactly between points, clamped outside.
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in counts], indexing="ij"), -1).reshape(-1, 5)
    flat = uavtrack.verify.grid._flat(cfg, idx)
    v = np.empty(cfg.n_states)
    v[flat] = 3.0 + 2.0 * idx[:, 0] - 5.0 * idx[:, 1]
    zeta = np.array(
        [
            [start + 2.25 * step, start + 7.5 * step, 0.0, 0.0, 0.0],
            [start - 10 * step, start + 1.0 * step, 0.0, 0.0, 0.0],
            [start + (n1 + 3) * step, start + 0.5 * step, 0.0, 0.0, 0.0],
        ]
    )
    got = _read(cfg, v, zeta)
    assert got == pytest.approx([3 + 4.5 - 37.5, 3 + 0 - 5, 3 + 2 * (n1 - 1) - 2.5])


def test_the_verify_read_is_trilinear_and_wraps_the_heading() -> None:
    cfg = _multilinear(successor="trilinear")
    (start, step, _, _), _, (h0, dh, n3, periodic) = cfg.axes_si()[:3]
    assert periodic and h0 == 0.0
    counts = [a.count for a in cfg.axes()]
    idx = np.stack(np.meshgrid(*[np.arange(n) for n in counts], indexing="ij"), -1).reshape(-1, 5)
    flat = uavtrack.verify.grid._flat(cfg, idx)
    v = np.empty(cfg.n_states)
    v[flat] = 3.0 + 2.0 * idx[:, 0] - 5.0 * idx[:, 1] + 4.0 * idx[:, 2]
    zeta = np.array(
        [
            # Between heading points 1 and 2 (a quarter of the way): linear in i3.
            [start + 2.25 * step, start + 7.5 * step, 1.25 * dh, 0.0, 0.0],
            # Past the last heading point: between n3 − 1 and 0 (the wrap), and the same
            # from below the first point and one turn further.
            [start + 2.0 * step, start, (n3 - 0.5) * dh, 0.0, 0.0],
            [start + 2.0 * step, start, -0.5 * dh, 0.0, 0.0],
            [start + 2.0 * step, start, (2 * n3 - 0.5) * dh, 0.0, 0.0],
            # Position clamped at the edge, heading on a point.
            [start - 10 * step, start + 1.0 * step, 3 * dh, 0.0, 0.0],
        ]
    )
    got = _read(cfg, v, zeta)
    wrap = 3 + 4 + 0.5 * 4 * (n3 - 1)
    assert got == pytest.approx([3 + 4.5 - 37.5 + 5, wrap, wrap, wrap, 3 - 5 + 12])


STOCHASTIC_PRESETS = [n for n in PRESETS if uavtrack.load_preset(n).model == "stochastic"]


@pytest.mark.parametrize("name", STOCHASTIC_PRESETS)
def test_every_stochastic_preset_solves_and_verifies_with_interpolated_successors(
    name: str,
) -> None:
    """Each stochastic preset's model (its roll library, measured ones included, its target
    model, road models and in wind its windiest library member) with each interpolated read,
    on a coarse grid of the preset's own extent (9 × 9 positions) and two stages, so that the
    test stays quick: it solves, and verify passes."""
    cfg = uavtrack.load_preset(name)
    if cfg.wind.is_library:
        cfg = cfg.with_wind_speed(max(cfg.wind.speeds))
    pos = cfg.to_dict()["grid"]["position"]
    span = pos["stop"] - pos["start"]
    for successor in ("multilinear", "trilinear"):
        small = cfg.with_overrides(
            {
                "grid": {"position": {**pos, "step": span / 8}},
                "solver": {"successor": successor, "horizon": 2, "samples": 16},
            }
        )
        policy = uavtrack.solve(small, progress=False)
        assert np.isfinite(policy.values).all(), (name, successor)
        report = uavtrack.verify.verify(policy, states=60)
        assert report.passed, (name, successor, report.table())


def test_bad_successors_are_refused_with_the_accepted_ones() -> None:
    with pytest.raises(
        ConfigError,
        match=r"solver\.successor = 'cubic': expected one of "
        r"'nearest', 'multilinear', 'trilinear'",
    ):
        uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"successor": "cubic"}})
    with pytest.raises(ConfigError, match=r"solver\.successor = 'multilinear'.*model = 'game'"):
        uavtrack.load_preset("quick-game").with_overrides({"solver": {"successor": "multilinear"}})
