"""``[solver] successor``: "nearest" (eq. 19, the default) is bit-identical to the solver before
the option existed; "multilinear" solves, is the same on every SIMD path and thread count,
passes ``verify`` (whose V_1 read is its own numpy interpolation), and bad values are refused
with the accepted ones listed. (The kernel's exactness on affine V, the periodic and clamped
edges and the per-path identity are tested in Rust: src/solve/kernel.rs.)"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest

import uavtrack
from uavtrack import _core
from uavtrack.exceptions import ConfigError
from uavtrack.verify.grid import _read

# quick-stochastic solved (seed 1, stages 0 and 1) by the solver before `successor` existed.
QUICK_STOCHASTIC_SHA256 = {
    "mu": "643d2473e4f901f83f94b30e84fe110663fc77b54f591cb84c3f67537f28c8cc",
    "values": "60fa0d24b6f4348ce9d2f3744cb33d83388b27357a8c3ec684dd474b48bae921",
}


def _sha(a: np.ndarray) -> str:
    return hashlib.sha256(np.ascontiguousarray(a).tobytes()).hexdigest()


def _multilinear(horizon: int = 4) -> uavtrack.Config:
    return uavtrack.load_preset("quick-stochastic").with_overrides(
        {"solver": {"successor": "multilinear", "horizon": horizon}}
    )


def test_nearest_is_bit_identical_to_before() -> None:
    cfg = uavtrack.load_preset("quick-stochastic")
    assert cfg.solver.successor == "nearest"
    assert cfg.digest().startswith("e034d9050ba8")  # the digest binaries of it carry
    p = uavtrack.solve(cfg, seed=1)
    assert {"mu": _sha(p.mu), "values": _sha(p.values)} == QUICK_STOCHASTIC_SHA256


def test_multilinear_is_the_same_on_every_path_and_thread_count() -> None:
    cfg = _multilinear()
    ref = uavtrack.solve(cfg, simd="scalar", threads=1)
    for simd in _core.simd_paths():
        p = uavtrack.solve(cfg, simd=simd, threads=2)
        assert np.array_equal(p.mu, ref.mu), simd
        assert p.values.tobytes() == ref.values.tobytes(), simd


def test_multilinear_changes_the_policy_and_verifies() -> None:
    cfg = _multilinear(horizon=6)
    lin = uavtrack.solve(cfg)
    near = uavtrack.solve(cfg.with_overrides({"solver": {"successor": "nearest"}}))
    assert not np.array_equal(lin.values, near.values)
    assert abs(float(lin.values.mean()) / float(near.values.mean()) - 1) < 0.1
    report = uavtrack.verify.verify(lin, states=150)
    assert report.passed, report.table()
    # Judged with the nearest read instead, the multilinear policy's values do not hold: the
    # check reads V_1 the way the config says.
    wrong = uavtrack.Policy(
        config=cfg.with_overrides({"solver": {"successor": "nearest"}}),
        seed=lin.seed,
        mu=lin.mu,
        values=lin.values,
        stages=lin.stages,
    )
    bad = uavtrack.verify.verify(wrong, states=150)
    assert "value" in bad.failed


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


def test_bad_successors_are_refused_with_the_accepted_ones() -> None:
    with pytest.raises(
        ConfigError,
        match=r"solver\.successor = 'cubic': expected one of "
        r"'nearest', 'multilinear'",
    ):
        uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"successor": "cubic"}})
    with pytest.raises(ConfigError, match=r"solver\.successor = 'multilinear'.*model = 'game'"):
        uavtrack.load_preset("quick-game").with_overrides({"solver": {"successor": "multilinear"}})
