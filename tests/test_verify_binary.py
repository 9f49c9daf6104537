"""``uavtrack verify POLICY --bin FILE`` catches every edit of a binary that changes what flies:
one test per header field (changed, CRC recomputed, the named check fails with the field, the
binary's value and the expected one), the four decoder-style edits of issue #20, a state, the
values, stages and digest; a missing ``--bin`` is unusable input (exit 2); and the binding
opens a file once."""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

import uavtrack
from uavtrack.cli import main
from uavtrack.policy import export_policy, open_binary
from uavtrack.verify import check_binary_file
from uavtrack.verify.binary import BINARY_CHECKS, expected_value_quantization

# FORMAT.md offsets: header 0..32, axis records of 24 bytes at 32 (count u32, flags u32,
# start f64, step f64), commands f32 at 152, stage records of 32 bytes after |C| commands.
AXES_AT, COMMANDS_AT = 32, 152


def _axis(d: int, field: str) -> int:
    return AXES_AT + 24 * d + {"count": 0, "flags": 4, "start": 8, "step": 16}[field]


def _stage(b: bytes | bytearray, slot: int, offset: int) -> int:
    return COMMANDS_AT + 4 * b[24] + 32 * slot + offset


def _edit(src: Path, dst: Path, change: Callable[[bytearray], None]) -> Path:
    b = bytearray(src.read_bytes())
    change(b)
    struct.pack_into("<I", b, len(b) - 4, zlib.crc32(bytes(b[:-4])) & 0xFFFFFFFF)
    dst.write_bytes(bytes(b))
    return dst


@pytest.fixture(scope="module")
def stage0(mu: uavtrack.Policy) -> uavtrack.Policy:
    """μ*'s stage 0 alone (what `uavtrack solve` stores by default)."""
    return uavtrack.Policy(
        config=mu.config, seed=mu.seed, mu=mu.mu[:1], values=mu.values[:1], stages=(0,)
    )


@pytest.fixture()
def mu_bin(stage0: uavtrack.Policy, tmp_path: Path) -> Path:
    export_policy(stage0, tmp_path / "mu.bin")
    return tmp_path / "mu.bin"


def _failed(policy: uavtrack.Policy, path: Path) -> dict[str, uavtrack.verify.Check]:
    return {c.name: c for c in check_binary_file(policy, path) if not c.passed}


def _assert_only(policy: uavtrack.Policy, path: Path, name: str, field: str) -> dict:
    """The edit fails check `name` (and possibly `binary`, whose states then differ), naming
    `field`; returns the difference."""
    failed = _failed(policy, path)
    assert name in failed, f"{path.name}: {name} passed; failed: {sorted(failed)}"
    assert set(failed) <= {name, "binary"}, sorted(failed)
    diffs = failed[name].figures["differences"]
    hit = [d for d in diffs if d["field"] == field]
    assert hit, f"{name}: {field} not named in {diffs}"
    assert field in failed[name].summary
    return hit[0]


def test_an_untouched_binary_passes_every_check(stage0: uavtrack.Policy, mu_bin: Path) -> None:
    checks = check_binary_file(stage0, mu_bin)
    assert [c.name for c in checks] == list(BINARY_CHECKS)
    assert all(c.passed for c in checks), [c.summary for c in checks if not c.passed]


@pytest.mark.parametrize("d", range(5))
def test_every_axis_start_and_step(
    stage0: uavtrack.Policy, mu_bin: Path, d: int, tmp_path: Path
) -> None:
    start, step, _, _ = stage0.config.axes_si()[d]
    p = _edit(
        mu_bin,
        tmp_path / "start.bin",
        lambda b: struct.pack_into("<d", b, _axis(d, "start"), start + 0.25 * step),
    )
    diff = _assert_only(stage0, p, "binary_axes", f"axes[{d}] (ζ{d + 1}).start")
    assert diff["binary"] == start + 0.25 * step and diff["expected"] == start
    p = _edit(
        mu_bin,
        tmp_path / "step.bin",
        lambda b: struct.pack_into("<d", b, _axis(d, "step"), step * 1.01),
    )
    _assert_only(stage0, p, "binary_axes", f"axes[{d}] (ζ{d + 1}).step")


@pytest.mark.parametrize("d", [0, 1, 3, 4])
def test_periodic_flag(stage0: uavtrack.Policy, mu_bin: Path, d: int, tmp_path: Path) -> None:
    p = _edit(
        mu_bin, tmp_path / "periodic.bin", lambda b: struct.pack_into("<I", b, _axis(d, "flags"), 1)
    )
    diff = _assert_only(stage0, p, "binary_axes", f"axes[{d}] (ζ{d + 1}).periodic")
    assert diff == {"field": f"axes[{d}] (ζ{d + 1}).periodic", "binary": True, "expected": False}
    # ζ3 (the heading) is periodic: clearing it is caught too.
    p = _edit(
        mu_bin, tmp_path / "clamped.bin", lambda b: struct.pack_into("<I", b, _axis(2, "flags"), 0)
    )
    _assert_only(stage0, p, "binary_axes", "axes[2] (ζ3).periodic")


def test_axis_counts_swapped_with_the_same_state_count(
    stage0: uavtrack.Policy, mu_bin: Path, tmp_path: Path
) -> None:
    counts = [a[2] for a in stage0.config.axes_si()]
    # ζ3 and ζ5 counts swapped: N and the block layout (n1·n2 states a block) unchanged, so
    # the reader opens it; most cells move.
    assert counts[2] != counts[4]

    def swap(b: bytearray) -> None:
        struct.pack_into("<I", b, _axis(2, "count"), counts[4])
        struct.pack_into("<I", b, _axis(4, "count"), counts[2])

    p = _edit(mu_bin, tmp_path / "counts.bin", swap)
    failed = _failed(stage0, p)
    assert "binary_axes" in failed
    fields = {d["field"] for d in failed["binary_axes"].figures["differences"]}
    assert {"axes[2] (ζ3).count", "axes[4] (ζ5).count"} <= fields


@pytest.mark.parametrize("i", range(5))
def test_every_command(stage0: uavtrack.Policy, mu_bin: Path, i: int, tmp_path: Path) -> None:
    want = float(np.float32(stage0.commands[i]))
    # The smallest change there is: one unit in the last place of the f32.
    new = float(np.nextafter(np.float32(want), np.float32(np.inf)))
    p = _edit(
        mu_bin, tmp_path / "cmd.bin", lambda b: struct.pack_into("<f", b, COMMANDS_AT + 4 * i, new)
    )
    diff = _assert_only(stage0, p, "binary_commands", f"commands[{i}]")
    assert diff["binary"] == new and diff["expected"] == want


def test_the_four_decoder_edits_of_issue_20(
    stage0: uavtrack.Policy, mu_bin: Path, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    src = stage0.save(tmp_path / "mu.npz")
    edits = {
        "binary_commands": lambda b: struct.pack_into("<f", b, 156, -0.001),
        "binary_axes": lambda b: struct.pack_into("<d", b, 40, -230.0),
        "binary_axes ": lambda b: b.__setitem__(36, 1),
        "binary_commands ": lambda b: struct.pack_into("<f", b, 152, 3.4e38),
    }
    assert struct.unpack_from("<d", mu_bin.read_bytes(), 40)[0] == -240.0
    for k, (name, change) in enumerate(edits.items()):
        p = _edit(mu_bin, tmp_path / f"e{k}.bin", change)
        assert main(["verify", str(src), "--bin", str(p), "--states", "20"]) == 1
        out = capsys.readouterr().out
        assert f"FAIL  {name.strip()}" in out and "all checks passed" not in out


def test_stage_numbers(
    mu: uavtrack.Policy, stage0: uavtrack.Policy, mu_bin: Path, tmp_path: Path
) -> None:
    p = _edit(
        mu_bin, tmp_path / "stage.bin", lambda b: struct.pack_into("<I", b, _stage(b, 0, 0), 1)
    )
    diff = _assert_only(stage0, p, "binary_stages", "stages[0]")
    assert (diff["binary"], diff["expected"]) == (1, 0)
    # An all-stages binary passes; against stage 0 alone its stage list is wrong; its last
    # stage renumbered (still increasing) is caught.
    export_policy(mu, tmp_path / "all.bin", all_stages=True)
    assert all(c.passed for c in check_binary_file(mu, tmp_path / "all.bin"))
    assert _failed(stage0, tmp_path / "all.bin").keys() == {"binary_stages"}
    assert len(mu.stages) == 4
    p = _edit(
        tmp_path / "all.bin",
        tmp_path / "swap.bin",
        lambda b: struct.pack_into("<I", b, _stage(b, 3, 0), 5),
    )
    _assert_only(mu, p, "binary_stages", "stages[3]")


def test_a_stage_body_of_another_stage_is_caught(mu: uavtrack.Policy, tmp_path: Path) -> None:
    """All stages: stage 1's record pointing at stage 2's sections (a valid file)."""
    export_policy(mu, tmp_path / "all.bin", all_stages=True)

    def point(b: bytearray) -> None:
        for f in range(4, 28, 4):
            v = struct.unpack_from("<I", b, _stage(b, 2, f))[0]
            struct.pack_into("<I", b, _stage(b, 1, f), v)

    assert not np.array_equal(mu.mu[1], mu.mu[2])
    p = _edit(tmp_path / "all.bin", tmp_path / "moved.bin", point)
    failed = _failed(mu, p)
    assert set(failed) == {"binary"} and failed["binary"].figures["mismatches"] > 0


def test_values_offset_scale_and_every_value(stage0: uavtrack.Policy, tmp_path: Path) -> None:
    export_policy(stage0, tmp_path / "v.bin", values=True)
    assert all(c.passed for c in check_binary_file(stage0, tmp_path / "v.bin"))
    b = open_binary(tmp_path / "v.bin")
    info = b.stage_info[0]
    o, h = expected_value_quantization(stage0.values[0])
    assert (info["value_offset"], info["value_scale"]) == (o, h)
    raw = (tmp_path / "v.bin").read_bytes()
    at = struct.unpack_from("<I", raw, _stage(raw, 0, 24))[0]
    p = _edit(
        tmp_path / "v.bin", tmp_path / "o.bin", lambda b: struct.pack_into("<f", b, at, o - 1.0)
    )
    _assert_only(stage0, p, "binary_values", "stage 0.value_offset")
    p = _edit(
        tmp_path / "v.bin", tmp_path / "h.bin", lambda b: struct.pack_into("<f", b, at + 4, h * 1.5)
    )
    _assert_only(stage0, p, "binary_values", "stage 0.value_scale")
    p = _edit(
        tmp_path / "v.bin",
        tmp_path / "q.bin",
        lambda b: struct.pack_into(
            "<H", b, at + 8 + 2 * 17, struct.unpack_from("<H", b, at + 8 + 34)[0] ^ 0x100
        ),
    )
    _assert_only(stage0, p, "binary_values", "stage 0.values")


def test_digest_and_mixed_flag(stage0: uavtrack.Policy, mu_bin: Path, tmp_path: Path) -> None:
    p = _edit(
        mu_bin, tmp_path / "digest.bin", lambda b: b.__setitem__(len(b) - 36, b[len(b) - 36] ^ 1)
    )
    assert set(_failed(stage0, p)) == {"binary_digest"}
    p = _edit(mu_bin, tmp_path / "mixed.bin", lambda b: b.__setitem__(12, b[12] | 1))
    failed = _failed(stage0, p)
    assert "binary_header" in failed
    assert failed["binary_header"].figures["differences"][0]["field"] == "flags.MIXED"


def test_one_state_changed(stage0: uavtrack.Policy, tmp_path: Path) -> None:
    other = stage0.mu.copy()
    other[0, 5] = 1 if other[0, 5] != 1 else 0
    changed = uavtrack.Policy(
        config=stage0.config, seed=stage0.seed, mu=other, values=stage0.values, stages=stage0.stages
    )
    export_policy(changed, tmp_path / "changed.bin")
    failed = _failed(stage0, tmp_path / "changed.bin")
    assert set(failed) == {"binary"} and failed["binary"].figures["mismatches"] == 1


def test_version_edit_is_refused(stage0: uavtrack.Policy, mu_bin: Path, tmp_path: Path) -> None:
    p = _edit(mu_bin, tmp_path / "v3.bin", lambda b: struct.pack_into("<H", b, 8, 3))
    failed = _failed(stage0, p)
    assert (
        set(failed) == {"binary"} and failed["binary"].figures["open_error"] == "UnsupportedVersion"
    )


def test_missing_or_unreadable_bin_is_unusable_input(
    stage0: uavtrack.Policy, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    src = stage0.save(tmp_path / "mu.npz")
    assert main(["verify", str(src), "--bin", str(tmp_path / "missing.bin")]) == 2
    err = capsys.readouterr().err
    assert "missing.bin" in err and "cannot read" in err
    assert main(["verify", str(src), "--bin", str(tmp_path)]) == 2


def test_the_binding_keeps_the_parsed_reader(mu_bin: Path) -> None:
    """Lookups after open do not re-open: a PolicyBinary answers from its parsed reader (the
    per-call cost is the lookup; benches/binary_lookup.py measures it against file size)."""
    b = open_binary(mu_bin)
    flat = np.arange(100, dtype=np.uint32)
    first = b.lookup_flat(flat)[0]
    for _ in range(3):
        assert np.array_equal(b.lookup_flat(flat)[0], first)
    assert b.axes[2][3] is True and b.flags == 0 and b.checkpoint_rows >= 1


def test_the_binary_magic_comes_from_the_reader(mu_bin: Path) -> None:
    from uavtrack import _core
    from uavtrack.cli._sim import BINARY_MAGIC, is_binary

    assert BINARY_MAGIC is _core.BINARY_MAGIC
    assert mu_bin.read_bytes()[:8] == _core.BINARY_MAGIC == b"\x89UAVPOL\x1a"
    renamed = mu_bin.with_suffix(".policy")
    renamed.write_bytes(mu_bin.read_bytes())
    assert is_binary(str(renamed))
