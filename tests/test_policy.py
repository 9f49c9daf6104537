"""Policy queries and the policy file: lookups through q (eq. 19), world-state commands with
wind (eqs 9, 10, 28, 29), atomic saving, and refusal of bad files and bad queries."""

from __future__ import annotations

import json
import zipfile
from pathlib import Path

import numpy as np
import pytest

import uavtrack
from uavtrack import model
from uavtrack._utils.io import FILE_MODE, _umask

CFG = uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"horizon": 4}})


@pytest.fixture(scope="module")
def policy() -> uavtrack.Policy:
    return uavtrack.solve(CFG, progress=False)


def grid_states(cfg: uavtrack.Config, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """n random grid points as ζ (SI) and their flat indices."""
    rng = np.random.default_rng(seed)
    axes = cfg.axes()
    idx = np.column_stack([rng.integers(0, a.count, n) for a in axes])
    si = cfg.axes_si()
    zeta = np.column_stack([si[d][0] + idx[:, d] * si[d][1] for d in range(5)])
    flat = idx[:, 4]
    for d in (3, 2, 1, 0):
        flat = flat * axes[d].count + idx[:, d]
    return zeta, flat


def test_query_on_grid_points_reads_the_table(policy: uavtrack.Policy) -> None:
    zeta, flat = grid_states(CFG, 500)
    r = policy.query(zeta)
    assert np.array_equal(r, CFG.uav.roll_commands[policy.mu[0, flat]])
    assert np.array_equal(policy.value(zeta), policy.values[0, flat].astype(np.float64))
    assert np.allclose(policy.query_deg(zeta), np.degrees(r))
    # Commands are in U(φ): at most one roll step from the current roll.
    assert np.all(np.abs(r - zeta[:, 3]) <= CFG.uav.roll_step + 1e-9)


def test_query_quantizes_like_eq_19(policy: uavtrack.Policy) -> None:
    zeta, _ = grid_states(CFG, 300, seed=1)
    rng = np.random.default_rng(2)
    si = CFG.axes_si()
    jitter = np.column_stack([rng.uniform(-0.49, 0.49, 300) * si[d][1] for d in range(5)])
    moved = zeta + jitter
    moved[:, 2] += 2 * np.pi * rng.integers(-2, 3, 300)  # whole turns of heading
    assert np.array_equal(policy.query(moved), policy.query(zeta))
    far = zeta.copy()
    far[:, 0] = 1e4
    r, outside = policy.query(far, return_outside=True)
    assert outside.all()
    edge = zeta.copy()
    edge[:, 0] = si[0][0] + (si[0][2] - 1) * si[0][1]
    assert np.array_equal(r, policy.query(edge))
    _, inside = policy.query(zeta, return_outside=True)
    assert not inside.any()


def test_command_from_world_states_applies_eqs_9_10_28_29(policy: uavtrack.Policy) -> None:
    rng = np.random.default_rng(3)
    n = 200
    uav = np.column_stack(
        [
            rng.uniform(-150, 150, n),
            rng.uniform(-150, 150, n),
            rng.uniform(0, 6.3, n),
            rng.choice(CFG.uav.roll_commands, n),
        ]
    )
    tgt = np.column_stack(
        [
            rng.uniform(-20, 20, n),
            rng.uniform(-20, 20, n),
            rng.uniform(0, 6.3, n),
            rng.uniform(0, 10, n),
        ]
    )
    assert np.array_equal(policy.command(uav, tgt), policy.query(model.relative_state(uav, tgt)))
    wind = (2.0, -1.5)
    psi, v = model.apparent_target(tgt[:, 2], tgt[:, 3], wind)
    apparent = tgt.copy()
    apparent[:, 2], apparent[:, 3] = psi, v
    assert np.array_equal(
        policy.command(uav, tgt, wind=wind), policy.query(model.relative_state(uav, apparent))
    )
    one = policy.command(uav[0], tgt[0])
    assert one.shape == (1,)


def test_bad_queries_are_refused(policy: uavtrack.Policy) -> None:
    with pytest.raises(ValueError, match=r"zeta: shape \(4, 3\)"):
        policy.query(np.zeros((4, 3)))
    with pytest.raises(ValueError, match="NaN"):
        policy.query([[0.0, 0.0, np.nan, 0.0, 1.0]])
    with pytest.raises(ValueError, match="infinity"):
        policy.value([[np.inf, 0.0, 0.0, 0.0, 1.0]])
    with pytest.raises(ValueError, match="float array"):
        policy.query([["a", "b", "c", "d", "e"]])
    with pytest.raises(ValueError, match="stage"):
        policy.query(np.zeros((1, 5)), stage=3)


def test_save_and_load_round_trip(policy: uavtrack.Policy, tmp_path: Path) -> None:
    path = policy.save(tmp_path / "mu.npz")
    back = uavtrack.load_policy(path)
    assert back.config == policy.config and back.seed == policy.seed
    assert np.array_equal(back.mu, policy.mu) and np.array_equal(back.values, policy.values)
    assert back.stages == (0, 1)  # V_1 is kept for verify
    assert not list(tmp_path.glob(".*tmp"))  # no temporary file left behind
    with zipfile.ZipFile(path) as z:
        meta = json.loads(np.load(z.open("meta.npy")).tobytes())
    assert meta["package_version"] == uavtrack.__version__
    assert meta["config_digest"] == CFG.digest()


def test_corrupt_truncated_and_foreign_files_are_refused(
    policy: uavtrack.Policy, tmp_path: Path
) -> None:
    good = policy.save(tmp_path / "mu.npz").read_bytes()
    cut = tmp_path / "cut.npz"
    for n in (0, 10, len(good) // 2, len(good) - 7):
        cut.write_bytes(good[:n])
        with pytest.raises(uavtrack.PolicyFileError, match=r"cut\.npz"):
            uavtrack.load_policy(cut)
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"not a zip at all" * 100)
    with pytest.raises(uavtrack.PolicyFileError, match="corrupt"):
        uavtrack.load_policy(junk)
    with pytest.raises(uavtrack.PolicyFileError, match="no such"):
        uavtrack.load_policy(tmp_path / "missing.npz")
    other = tmp_path / "other.npz"
    np.savez(other, x=np.zeros(3))
    with pytest.raises(uavtrack.PolicyFileError, match="not a uavtrack policy"):
        uavtrack.load_policy(other)


def _rewrite(src: Path, dst: Path, edit) -> None:
    with np.load(src) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays["meta"].tobytes())
    edit(meta, arrays)
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    np.savez(dst, **arrays)


def test_incompatible_or_edited_files_are_refused(policy: uavtrack.Policy, tmp_path: Path) -> None:
    src = policy.save(tmp_path / "mu.npz")
    bad = tmp_path / "bad.npz"

    def version(meta, _a):
        meta["format_version"] = 99

    _rewrite(src, bad, version)
    with pytest.raises(uavtrack.PolicyFileError, match="format version 99"):
        uavtrack.load_policy(bad)

    def edited(meta, _a):
        meta["config"]["solver"]["samples"] = 41

    _rewrite(src, bad, edited)
    with pytest.raises(uavtrack.PolicyFileError, match="digest"):
        uavtrack.load_policy(bad)

    def invalid(meta, _a):
        meta["config"]["uav"]["airspeed"] = -1.0

    _rewrite(src, bad, invalid)
    with pytest.raises(uavtrack.PolicyFileError, match=r"uav\.airspeed"):
        uavtrack.load_policy(bad)

    def shape(_m, arrays):
        arrays["mu"] = arrays["mu"][:, :-1]

    _rewrite(src, bad, shape)
    with pytest.raises(uavtrack.PolicyFileError, match="shape"):
        uavtrack.load_policy(bad)

    def command(_m, arrays):
        arrays["mu"] = arrays["mu"].copy()
        arrays["mu"][0, 5] = 9

    _rewrite(src, bad, command)
    with pytest.raises(uavtrack.PolicyFileError, match="command index 9"):
        uavtrack.load_policy(bad)


def test_cli_solve_writes_a_loadable_policy(tmp_path: Path, capsys: pytest.CaptureFixture) -> None:
    from uavtrack.cli import main

    cfg = tmp_path / "c.toml"
    cfg.write_text('preset = "quick-stochastic"\n[solver]\nhorizon = 3\n')
    out = tmp_path / "mu.npz"
    assert (
        main(
            [
                "solve",
                "--config",
                str(cfg),
                "--seed",
                "3",
                "-o",
                str(out),
                "--threads",
                "1",
                "--no-progress",
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    for word in ("wall time", "state-samples/s", "peak RSS", "SIMD path", "command shares"):
        assert word in text
    p = uavtrack.load_policy(out)
    assert p.seed == 3 and p.config.solver.horizon == 3
    assert (
        main(
            ["solve", "--preset", "quick-stochastic", "-o", str(tmp_path / "no" / "dir" / "x.npz")]
        )
        == 2
    )
    assert "does not exist" in capsys.readouterr().err
    assert (
        main(
            [
                "solve",
                "--preset",
                "quick-stochastic",
                "--config",
                str(cfg),
                "-o",
                str(tmp_path / "g.npz"),
            ]
        )
        == 2
    )
    assert not (tmp_path / "g.npz").exists()


def test_short_repr_and_game_meta_survive_a_file(gamma: uavtrack.Policy, tmp_path: Path) -> None:
    text = repr(gamma)
    assert text.startswith("Policy(γ*, config='quick-game'") and len(text) < 200
    assert "states=138,720" in text and "array" not in text
    gap = gamma.meta["max_value_gap"]
    assert isinstance(gap, float) and 0.0 <= gap < 1e-6
    back = uavtrack.load_policy(gamma.save(tmp_path / "g.npz"))
    assert back.meta["max_value_gap"] == gap
    assert (tmp_path / "g.npz").stat().st_mode & 0o777 == FILE_MODE & ~_umask()


def test_policy_outlives_its_roll_csv(tmp_path: Path) -> None:
    # A policy solved from a measured roll library (an aircraft's identify-roll CSV) is copied to
    # another machine without that CSV: it loads, answers queries and exports; what needs the
    # CSV (solving, verify's recomputation) refuses by key and path, and a config read from a
    # file still refuses the missing CSV.
    csv = tmp_path / "roll.csv"
    presets = Path(uavtrack.__file__).parent / "presets"
    csv.write_bytes((presets / "j3cub-roll.csv").read_bytes())
    cfg = uavtrack.load_preset("j3cub-stochastic").with_overrides(
        {"uav": {"roll_response": {"csv_path": str(csv)}}, "solver": {"horizon": 1, "samples": 8}}
    )
    pol = uavtrack.solve(cfg, progress=False)
    path = pol.save(tmp_path / "cub.npz")
    csv.unlink()
    back = uavtrack.load_policy(path)
    assert back.config.digest() == pol.config.digest()
    assert back.config.roll_response.csv_path == str(csv)
    assert np.array_equal(back.mu, pol.mu)
    zeta, _ = grid_states(cfg, 50)
    assert np.array_equal(back.query(zeta), pol.query(zeta))
    assert back.export(tmp_path / "cub.bin").path.stat().st_size > 0
    with pytest.raises(uavtrack.ConfigError, match=r"csv_path = '.*roll\.csv': no such file"):
        model.roll_library(back.config)
    with pytest.raises(uavtrack.ConfigError, match=r"csv_path.*no such file"):
        uavtrack.Config.from_dict(back.config.to_dict())
