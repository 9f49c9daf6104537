"""Wind libraries in one binary (issue 27, item 2; embedded_export/FORMAT.md, "Wind
libraries"): a library exports to one file that the no_std reader opens and validates; its
lookups with a wind estimate answer what the library's members answer; ``verify --bin`` passes
it and catches every edit that changes what flies (a speed, a ζ6 axis, a slice, the digest); the
C interface's lookup with the wind estimate matches the Rust reader; the library flies from its
binary as from its ``.npz``."""

from __future__ import annotations

import math
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

import uavtrack
from uavtrack import _core
from uavtrack.exceptions import PolicyFormatError
from uavtrack.policy import (
    PolicyLibrary,
    export_library,
    library_digest,
    open_binary,
    open_library_binary,
)
from uavtrack.verify import verify

SPEEDS = [0.0, 3.0, 6.0]
MEMBERS_AT, MEMBER = 32, 40


@pytest.fixture(scope="module")
def library() -> PolicyLibrary:
    cfg = uavtrack.load_preset("quick-wind").with_overrides(
        {"solver": {"horizon": 2}, "wind": {"speeds": SPEEDS}}
    )
    return uavtrack.solve_library(cfg, seed=2)


@pytest.fixture(scope="module")
def files(library: PolicyLibrary, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    d = tmp_path_factory.mktemp("wind_bin")
    npz = library.save(d / "lib.npz")
    report = export_library(library, d / "lib.bin")
    assert report.bytes == (d / "lib.bin").stat().st_size
    return npz, d / "lib.bin"


def _with_crc(data: bytes | bytearray) -> bytes:
    body = bytes(data[:-4])
    return body + (zlib.crc32(body) & 0xFFFFFFFF).to_bytes(4, "little")


def _states(library: PolicyLibrary, n: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Wind speeds and ζ (n, 6) inside grid cells (0.4 of a step off their centres)."""
    rng = np.random.default_rng(seed)
    axes = library.members[-1].config.axes_si()
    idx = np.column_stack([rng.integers(0, a[2], n) for a in axes])
    off = rng.uniform(-0.4, 0.4, idx.shape)
    zeta = np.column_stack([a[0] + (idx[:, d] + off[:, d]) * a[1] for d, a in enumerate(axes)])
    wind = rng.uniform(0.0, 8.0, n)
    return wind, zeta


def test_the_library_round_trips_and_validates(library: PolicyLibrary, files) -> None:
    _, path = files
    b = open_library_binary(path)
    b.validate()
    assert b.format_version == _core.LIBRARY_FORMAT_VERSION == 3
    assert b.speeds == SPEEDS
    assert b.directions[0] == (0.0, 2 * math.pi, 1, True)
    assert b.directions[1] == tuple(library.members[1].config.axes_si()[5])
    assert b.digest == library_digest(library.members)
    # Every slice holds its member's states at that ζ6 index, state for state.
    for k, member in enumerate(library.members):
        n5 = math.prod(a[2] for a in member.config.axes_si()[:5])
        for j in range(b.directions[k][2]):
            s = b.slice(k, j)
            assert s.config_digest == member.config.digest()
            got, _ = s.lookup_flat(np.arange(n5, dtype=np.uint32))
            assert np.array_equal(got, member.mu[0, j * n5 : (j + 1) * n5])


def test_lookups_with_a_wind_estimate_answer_what_the_members_do(
    library: PolicyLibrary, files
) -> None:
    _, path = files
    b = open_library_binary(path)
    wind, zeta = _states(library, 3000, 4)
    got, _ = b.lookup(wind, zeta)
    pick = library.select(wind)
    member, direction = b.select(wind, zeta[:, 5])
    assert np.array_equal(member, pick)
    for k, m in enumerate(library.members):
        rows = np.flatnonzero(pick == k)
        z = zeta[rows] if m.config.has_wind else zeta[rows, :5]
        want = np.searchsorted(m.commands, m.query(z))
        assert np.array_equal(got[rows], want), f"member {k}"
        if m.config.has_wind:
            step = m.config.axes_si()[5][1]
            assert np.array_equal(
                direction[rows], np.mod(np.floor(zeta[rows, 5] / step + 0.5), 8).astype(int)
            )
    with pytest.raises(PolicyFormatError, match="wind-speed estimate"):
        b.lookup(np.array([-1.0]), zeta[:1])


def test_verify_passes_the_library_and_its_binary(files) -> None:
    npz, path = files
    report = verify(npz, bin=path, states=100)
    assert report.passed, report.table()
    names = [c.name for c in report.checks]
    assert "W=6: bellman" in names
    assert names[-10:] == [
        "library_members",
        "library_select",
        "library_digest",
        "binary_header",
        "binary_axes",
        "binary_commands",
        "binary_stages",
        "binary_values",
        "binary_digest",
        "binary",
    ]


def _fails(npz: Path, path: Path, data: bytes, tmp_path: Path, name: str) -> list[str]:
    bad = tmp_path / f"{name}.bin"
    bad.write_bytes(data)
    report = verify(npz, bin=bad, states=5, seed=1)
    # The members' own checks (named "W=...") are not about the binary.
    return [c.name for c in report.checks if not c.passed and not c.name.startswith("W=")]


def test_verify_bin_catches_every_edit_that_changes_what_flies(files, tmp_path: Path) -> None:
    npz, path = files
    good = path.read_bytes()
    b = _core.LibraryBinary(good)
    slices_at = MEMBERS_AT + MEMBER * len(b.speeds)

    def edit(at: int, raw: bytes) -> bytes:
        data = bytearray(good)
        data[at : at + len(raw)] = raw
        return _with_crc(data)

    # A member's speed (still increasing: the reader accepts it; it flies another member).
    speed = edit(MEMBERS_AT + MEMBER + 0, np.float32(2.5).tobytes())
    assert {"library_members", "library_select"} <= set(_fails(npz, path, speed, tmp_path, "w"))
    # A ζ6 axis start (the slices are the member's, but at other directions).
    start = edit(MEMBERS_AT + 2 * MEMBER + 16, np.float64(0.3).tobytes())
    assert {"library_members", "library_select"} <= set(_fails(npz, path, start, tmp_path, "z"))
    # Two slices of one member swapped (their records): every field still valid.
    r1, r2 = slices_at + 8 * 1, slices_at + 8 * 2
    data = bytearray(good)
    data[r1 : r1 + 8], data[r2 : r2 + 8] = good[r2 : r2 + 8], good[r1 : r1 + 8]
    swapped = _with_crc(data)
    _core.LibraryBinary(swapped).validate()
    assert _fails(npz, path, swapped, tmp_path, "swap") == ["binary"]
    # The library digest.
    digest = edit(len(good) - 36, bytes(32))
    assert _fails(npz, path, digest, tmp_path, "d") == ["library_digest"]
    # A slice's command table, with both CRCs fixed: the reader refuses the library (its
    # slices disagree), and verify reports that.
    s0 = int.from_bytes(good[slices_at : slices_at + 4], "little")
    n0 = int.from_bytes(good[slices_at + 4 : slices_at + 8], "little")
    data = bytearray(good)
    data[s0 + 152 : s0 + 156] = np.float32(0.1).tobytes()
    data[s0 : s0 + n0] = _with_crc(data[s0 : s0 + n0])
    assert _fails(npz, path, _with_crc(data), tmp_path, "cmd") == ["binary"]
    # A policy binary is not a library, and the messages say which is which.
    with pytest.raises(PolicyFormatError, match="a wind library"):
        open_binary(path)


def test_one_wind_policy_exports_to_a_library_of_one(library: PolicyLibrary, tmp_path) -> None:
    member = library.members[1]
    out = member.export(tmp_path / "w3.bin")
    assert out.format == "bin (wind library)"
    b = open_library_binary(tmp_path / "w3.bin")
    assert b.speeds == [3.0] and b.directions[0][2] == 8
    member.save(tmp_path / "w3.npz")
    report = verify(tmp_path / "w3.npz", bin=tmp_path / "w3.bin", states=20)
    binary = [c for c in report.checks if c.name.startswith(("binary", "library"))]
    assert len(binary) == 10 and all(c.passed for c in binary), report.table()
    # A windless policy still exports to a plain policy binary.
    calm = library.members[0].export(tmp_path / "calm.bin")
    assert calm.format == "bin" and open_binary(tmp_path / "calm.bin").n_states == (
        library.members[0].config.n_states
    )


def test_the_cli_exports_and_flies_the_library_binary(files, tmp_path: Path) -> None:
    npz, _ = files
    out = tmp_path / "cli.bin"
    run = [sys.executable, "-m", "uavtrack"]
    r = subprocess.run(
        [*run, "export", str(npz), "--format", "bin", "-o", str(out)],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "wind library" in r.stdout and out.read_bytes() == files[1].read_bytes()
    r = subprocess.run(
        [*run, "verify", str(npz), "--bin", str(out), "--states", "100"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stdout + r.stderr
    assert "PASS  library_select" in r.stdout


def test_the_library_flies_from_its_binary_as_from_its_npz(library: PolicyLibrary, files) -> None:
    from uavtrack.sim import BinaryLibraryController, LibraryController, Scenario, simulate_batch
    from uavtrack.sim.targets import StochasticTarget

    _, path = files
    cfg = uavtrack.load_preset("quick-wind").with_overrides(
        {"solver": {"horizon": 2}, "wind": {"speeds": SPEEDS}}
    )
    sc = Scenario(duration=40.0, warmup=0.0)
    winds = np.array([[6.0, 0.0], [0.0, 3.1], [0.5, 0.2], [1.6, -0.4]])
    target = StochasticTarget(library.members[2].config)
    a = simulate_batch(LibraryController(library), target, scenario=sc, seed=1, runs=4, winds=winds)
    c = BinaryLibraryController(path, cfg)
    b = simulate_batch(c, target, scenario=sc, seed=1, runs=4, winds=winds)
    for x, y in zip(a, b, strict=True):
        assert np.array_equal(x.roll_command, y.roll_command)
    # A config whose members differ is refused, naming both.
    other = cfg.with_overrides({"wind": {"speeds": [0.0, 3.0, 7.0]}})
    with pytest.raises(ValueError, match=r"members at \[0.0, 3.0, 6.0\] m/s"):
        BinaryLibraryController(path, other)


def test_info_lists_a_librarys_members_and_their_memory() -> None:
    r = subprocess.run(
        [sys.executable, "-m", "uavtrack", "info", "--preset", "quick-wind"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    out = r.stdout
    assert "member W = 0 m/s: 104,040 states" in out
    assert "member W = 9 m/s: 832,320 states" in out
    assert "states: 2,601,000 in 4 members" in out
    assert "ζ6" in out and "the largest member" in out
    # The library's tables: 2,601,000 states × 5 bytes × 2 stages.
    assert f"= {2_601_000 * 10 / 2**20:,.0f} MiB" in out
