"""The embedded binary from Python: exact round trip on quick policies through the no_std
reader crate, continuous queries, mixed strategies within the stated bound, corrupt files
refused, and the CLI's bad-input handling."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import uavtrack
from quick import QUICK, QUICK_GAME
from uavtrack import _core
from uavtrack.cli import main
from uavtrack.exceptions import PolicyFileError, PolicyFormatError
from uavtrack.policy import MIXED, PROB_UNIT, export_policy, open_binary
from uavtrack.verify import check_binary


def test_every_grid_state_round_trips(mu: uavtrack.Policy, tmp_path: Path) -> None:
    r = export_policy(mu, tmp_path / "mu.bin")
    assert r.bytes == (tmp_path / "mu.bin").stat().st_size
    assert r.ratio == pytest.approx(QUICK.n_states / r.bytes)
    b = open_binary(tmp_path / "mu.bin")
    flat = np.arange(QUICK.n_states, dtype=np.uint32)
    cmd, probs = b.lookup_flat(flat)
    assert np.array_equal(cmd, mu.mu[0])
    assert np.array_equal(probs.argmax(axis=1), mu.mu[0])
    assert check_binary(mu, tmp_path / "mu.bin").passed


def test_continuous_states_agree_with_query(mu: uavtrack.Policy, tmp_path: Path) -> None:
    export_policy(mu, tmp_path / "mu.bin")
    b = open_binary(tmp_path / "mu.bin")
    rng = np.random.default_rng(4)
    n = 5000
    zeta = np.column_stack(
        [
            rng.uniform(-300, 300, n),
            rng.uniform(-300, 300, n),
            rng.uniform(-7, 14, n),
            rng.uniform(-0.6, 0.6, n),
            rng.uniform(-1, 20, n),
        ]
    )
    cmd, _ = b.lookup(zeta)
    got = np.asarray(b.commands, dtype=np.float64)[cmd]
    want = mu.query(zeta)
    # The reader quantizes in f32: it may differ only within ~1e-4 steps of a rounding boundary.
    si = QUICK.axes_si()
    near = np.zeros(n, dtype=bool)
    for d, (start, step, _, _) in enumerate(si):
        frac = ((zeta[:, d] - start) / step + 0.5) % 1.0
        near |= (frac < 1e-4) | (frac > 1 - 1e-4)
    assert np.all(np.isclose(got, want, atol=1e-6) | near)
    assert np.mean(np.isclose(got, want, atol=1e-6)) > 0.999


def test_all_stages_and_values(mu: uavtrack.Policy, tmp_path: Path) -> None:
    r = export_policy(mu, tmp_path / "all.bin", all_stages=True, values=True)
    assert r.n_stages == 4
    b = open_binary(tmp_path / "all.bin")
    assert b.stages == [0, 1, 2, 3]
    flat = np.arange(QUICK.n_states, dtype=np.uint32)
    for slot in range(4):
        cmd, _ = b.lookup_flat(flat, slot)
        assert np.array_equal(cmd, mu.mu[slot])
        v = b.values(flat, slot)
        span = mu.values[slot].max() - mu.values[slot].min()
        assert np.max(np.abs(v - mu.values[slot])) <= span / 65535 / 2 * 1.01 + 1e-4


def test_game_policy_mixed_within_bound(gamma: uavtrack.Policy, tmp_path: Path) -> None:
    r = gamma.export(tmp_path / "g.bin")
    assert r.format == "bin"
    b = open_binary(tmp_path / "g.bin")
    assert b.has_mixed
    flat = np.arange(QUICK_GAME.n_states, dtype=np.uint32)
    cmd, probs = b.lookup_flat(flat)
    assert np.array_equal(cmd, gamma.mu[0])
    mixed = gamma.mu[0] == MIXED
    t = gamma.game[0]
    assert np.array_equal(np.flatnonzero(mixed), t.mixed_states)
    assert np.max(np.abs(probs[mixed] - t.uav_mixed)) <= PROB_UNIT
    # Quantized probabilities sum exactly to one in units of 2^-15.
    units = np.round(probs[mixed] / PROB_UNIT)
    assert np.all(units.sum(axis=1) == 2**15)
    assert check_binary(gamma, tmp_path / "g.bin").passed


def test_damaged_binaries_are_refused_or_detected(mu: uavtrack.Policy, tmp_path: Path) -> None:
    export_policy(mu, tmp_path / "mu.bin")
    good = (tmp_path / "mu.bin").read_bytes()
    for n in (0, 7, 40, len(good) // 2, len(good) - 1):
        with pytest.raises(ValueError, match="policy binary"):
            _core.PolicyBinary(good[:n])
    # The reader's errors arrive as PolicyFormatError (a PolicyFileError, a ValueError) that
    # names the reader's error kind; open_binary adds the file's path.
    with pytest.raises(PolicyFormatError, match="policy binary: file truncated") as e:
        _core.PolicyBinary(good[:7])
    assert e.value.kind == "Truncated" and isinstance(e.value, PolicyFileError)
    (tmp_path / "cut.bin").write_bytes(good[:-1])
    with pytest.raises(PolicyFormatError, match=r"cut\.bin: policy binary") as e:
        open_binary(tmp_path / "cut.bin")
    assert e.value.kind in ("Truncated", "Checksum")
    with pytest.raises(PolicyFileError, match="cannot read policy binary"):
        open_binary(tmp_path / "missing.bin")
    rng = np.random.default_rng(0)
    for pos in rng.integers(0, len(good), 40):
        bad = bytearray(good)
        bad[pos] ^= 1 << int(rng.integers(0, 8))
        with pytest.raises(ValueError, match="policy binary"):
            _core.PolicyBinary(bytes(bad))
    # A binary of another policy (one state changed) opens but fails the verify check.
    other = mu.mu.copy()
    i4 = 0
    other[0, 5] = 1 if other[0, 5] != 1 else i4
    changed = uavtrack.Policy(
        config=mu.config, seed=mu.seed, mu=other, values=mu.values, stages=mu.stages
    )
    export_policy(changed, tmp_path / "changed.bin")
    c = check_binary(mu, tmp_path / "changed.bin")
    assert not c.passed and c.figures["mismatches"] == 1
    r = uavtrack.verify.verify(mu, bin=tmp_path / "changed.bin", states=50)
    assert "binary" in r.failed


def test_cli_export_and_bad_input(
    mu: uavtrack.Policy, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    src = mu.save(tmp_path / "mu.npz")
    out = tmp_path / "mu.bin"
    assert main(["export", str(src), "--format", "bin", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "bits/state" in text and "smaller than one byte per state" in text
    assert main(["export", str(src), "--format", "npz", "-o", str(tmp_path / "full.npz")]) == 0
    assert uavtrack.load_policy(tmp_path / "full.npz").stages == (0,)
    assert main(["export", str(src), "--format", "zip", "-o", str(tmp_path / "x.zip")]) == 2
    assert "--format" in capsys.readouterr().err
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"junk")
    assert main(["export", str(junk), "-o", str(tmp_path / "j.bin")]) == 2
    assert main(["export", str(src), "-o", str(tmp_path / "nodir" / "x.bin")]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "full.npz",
        "junk.npz",
        "mu.bin",
        "mu.npz",
    ]
    assert main(["verify", str(src), "--bin", str(out), "--states", "200"]) == 0


def test_size_summary_says_larger_when_the_file_is_larger() -> None:
    from uavtrack.policy import ExportReport

    rep = ExportReport(
        path=Path("g.bin"),
        format="bin",
        bytes=2000,
        n_states=1000,
        n_stages=1,
        bits_per_state=16.0,
        ratio=0.5,
    )
    assert "2.0× larger than one byte per state" in rep.summary()
    small = ExportReport(
        path=Path("m.bin"),
        format="bin",
        bytes=10,
        n_states=1000,
        n_stages=1,
        bits_per_state=0.08,
        ratio=100.0,
    )
    assert "100.0× smaller than one byte per state" in small.summary()


def test_verify_reports_a_binary_that_opens_but_fails_lookups(
    mu: uavtrack.Policy, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """The MIXED flag (byte 12, bit 0) set on a stochastic binary, CRC recomputed: the file
    opens, its lookups fail, and `verify --bin` reports a failed `binary` check (exit 1)."""
    import zlib

    src = mu.save(tmp_path / "mu.npz")
    export_policy(mu, tmp_path / "mu.bin")
    bad = bytearray((tmp_path / "mu.bin").read_bytes())
    bad[12] |= 1
    bad[-4:] = (zlib.crc32(bytes(bad[:-4])) & 0xFFFFFFFF).to_bytes(4, "little")
    (tmp_path / "flag.bin").write_bytes(bytes(bad))
    b = open_binary(tmp_path / "flag.bin")
    with pytest.raises(PolicyFormatError):
        b.lookup_flat(np.arange(QUICK.n_states, dtype=np.uint32))
    with pytest.raises(PolicyFormatError):
        b.validate()
    c = check_binary(mu, tmp_path / "flag.bin")
    assert not c.passed and c.name == "binary" and "validate_error" in c.figures
    assert main(["verify", str(src), "--bin", str(tmp_path / "flag.bin"), "--states", "50"]) == 1
    assert "binary" in capsys.readouterr().out


def _with_crc(data: bytes | bytearray) -> bytes:
    import zlib

    body = bytes(data[:-4])
    return body + (zlib.crc32(body) & 0xFFFFFFFF).to_bytes(4, "little")


def test_binary_carries_the_config_digest(
    mu: uavtrack.Policy, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    """The binary's trailer holds the npz's config digest; `verify --bin` checks it (a named
    check, exit 1 when it differs or is missing)."""
    src = mu.save(tmp_path / "mu.npz")
    export_policy(mu, tmp_path / "mu.bin")
    data = (tmp_path / "mu.bin").read_bytes()
    b = open_binary(tmp_path / "mu.bin")
    assert b.format_version == _core.BINARY_FORMAT_VERSION == 2
    assert b.config_digest == mu.config.digest()
    assert data[-36:-4] == bytes.fromhex(mu.config.digest())
    b.validate()
    r = uavtrack.verify.verify(src, bin=tmp_path / "mu.bin", states=50)
    assert "binary_digest" not in r.failed
    assert any(c.name == "binary_digest" and c.passed for c in r.checks)
    # Another configuration's digest (same tables): the named check fails, exit 1.
    other = bytearray(data)
    other[-36] ^= 0xFF
    (tmp_path / "other.bin").write_bytes(_with_crc(other))
    r = uavtrack.verify.verify(src, bin=tmp_path / "other.bin", states=50)
    assert r.failed == ["binary_digest"]
    assert main(["verify", str(src), "--bin", str(tmp_path / "other.bin"), "--states", "50"]) == 1
    assert "binary_digest" in capsys.readouterr().out
    # No digest recorded (all zeros).
    none = bytearray(data)
    none[-36:-4] = bytes(32)
    (tmp_path / "none.bin").write_bytes(_with_crc(none))
    assert open_binary(tmp_path / "none.bin").config_digest is None
    r = uavtrack.verify.verify(src, bin=tmp_path / "none.bin", states=50)
    assert r.failed == ["binary_digest"]
    # The encoder refuses a digest that is not 64 hex digits.
    with pytest.raises(ValueError, match='config_digest = "abc": expected 64 hexadecimal'):
        _core.encode_policy(
            mu.config.axes_si(), [float(c) for c in mu.commands], [], config_digest="abc"
        )


def test_version_1_binaries_are_refused_with_the_versions(tmp_path: Path) -> None:
    v1 = Path(__file__).resolve().parents[1] / "embedded_export/tests/fixtures/v1/tiny.bin"
    (tmp_path / "old.bin").write_bytes(v1.read_bytes())
    with pytest.raises(
        PolicyFormatError,
        match=r"old\.bin: .*reads version 2.*says version 1"
        r".*export the policy again",
    ) as e:
        open_binary(tmp_path / "old.bin")
    assert e.value.kind == "UnsupportedVersion"


def test_huge_headings_quantize_exactly(mu: uavtrack.Policy, tmp_path: Path) -> None:
    """FORMAT.md: a periodic axis takes the exact floor of u = (x − x0)/Δ + 0.5 in f32, modulo
    n, for every finite heading (the reader once saturated to i64 at ζ3 = 1e19)."""
    export_policy(mu, tmp_path / "mu.bin")
    b = open_binary(tmp_path / "mu.bin")
    axes = mu.config.axes_si()
    start, step, n, periodic = axes[2]
    assert periodic
    f32 = np.float32
    checked = 0
    for x in [1e19, -1e19, 3.0e38, -3.0e38, 7.7e25, 123456789.0]:
        with np.errstate(over="ignore"):
            u = (f32(x) - f32(start)) / f32(step) + f32(0.5)
        # Exact: a float this large is an integer; an overflowed u (3e38 / 0.26) gives 0.
        i3 = int(np.floor(float(u))) % n if np.isfinite(u) else 0
        if x == 1e19:
            assert (n, i3) == (12, 8)  # FORMAT.md's example (i64 saturation gave 7)
        zeta = np.array([[axes[0][0], axes[1][0], x, axes[3][0], axes[4][0]]])
        flat = i3 * axes[0][2] * axes[1][2]
        assert b.flat_index(zeta)[0] == flat, x
        cmd, _ = b.lookup(zeta)
        assert cmd[0] == mu.mu[0, flat], x
        checked += 1
    assert checked == 6
