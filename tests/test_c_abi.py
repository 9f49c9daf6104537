"""The reader's C interface (crate ``uavtrack-policy-c``): the static library is built, the C
example ``embedded_export/examples/c/query.c`` is compiled against it with the system ``cc``,
and its answers on the committed fixtures are compared with the Rust reader's (through
``uavtrack._core.PolicyBinary``); damaged files give the stated error codes and messages."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import zlib
from pathlib import Path

import numpy as np
import pytest

from uavtrack import _core

ROOT = Path(__file__).resolve().parents[1]
CRATE = ROOT / "embedded_export" / "c"
EXAMPLE = ROOT / "embedded_export" / "examples" / "c" / "query.c"
FIXTURES = sorted((ROOT / "embedded_export" / "tests" / "fixtures").glob("*.bin"))
MIXED = 255

pytestmark = pytest.mark.skipif(
    shutil.which("cc") is None or shutil.which("cargo") is None,
    reason="needs the system C compiler `cc` and `cargo`",
)


STUB = ROOT / "tests" / "data" / "c" / "rust_eh_personality.c"
BUILDS = ("std", "no_std")
"""The library as the host's release build links it (std for the unwinding panic runtime), and
the pure no_std build (profile ``embedded``, panic = "abort") that a flight computer links."""


def build_library(kind: str) -> Path:
    """The static library of `kind` (cargo's JSON output names it)."""
    env = dict(os.environ)
    env.setdefault("PYO3_PYTHON", str(ROOT / ".venv" / "bin" / "python"))
    profile = ["--release"] if kind == "std" else ["--profile", "embedded"]
    out = subprocess.run(
        [
            "cargo",
            "build",
            "-p",
            "uavtrack-policy-c",
            *profile,
            "--message-format=json-render-diagnostics",
        ],
        cwd=ROOT,
        env=env,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    libs = [
        f
        for line in out.splitlines()
        if line.startswith("{")
        for m in [json.loads(line)]
        if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "uavtrack_policy_c"
        for f in m["filenames"]
        if f.endswith(".a")
    ]
    assert libs, "cargo built no static library"
    return Path(libs[0])


def compile_example(lib: Path, kind: str, exe: Path) -> Path:
    """query.c linked against `lib`; the no_std build gets the host-only personality shim."""
    extra = [str(STUB)] if kind == "no_std" else ["-lpthread", "-ldl", "-lm"]
    subprocess.run(
        [
            "cc",
            "-O2",
            "-Wall",
            "-Wextra",
            "-Werror",
            "-I",
            str(CRATE / "include"),
            str(EXAMPLE),
            *extra,
            str(lib),
            "-Wl,--gc-sections",
            "-o",
            str(exe),
        ],
        check=True,
    )
    return exe


@pytest.fixture(scope="module", params=BUILDS)
def query(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The compiled C example, against each build of the library."""
    kind = request.param
    return compile_example(
        build_library(kind), kind, tmp_path_factory.mktemp(f"c_abi_{kind}") / "query"
    )


def run(exe: Path, path: Path, queries: list[str]) -> list[str]:
    r = subprocess.run(
        [str(exe), str(path)],
        input="".join(q + "\n" for q in queries),
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert r.returncode in (0, 1), r.stderr
    return r.stdout.splitlines()


def f32(x: float) -> str:
    return repr(float(np.float32(x)))


@pytest.mark.parametrize("path", FIXTURES, ids=[p.name for p in FIXTURES])
def test_c_example_agrees_with_the_rust_reader(query: Path, path: Path) -> None:
    b = _core.PolicyBinary(path.read_bytes())
    n, nc = b.n_states, len(b.commands)
    rng = np.random.default_rng(16)
    flat = np.unique(
        np.concatenate([np.arange(min(n, 400)), [n - 1], rng.integers(0, n, 600)])
    ).astype(np.uint32)
    zeta = (
        np.column_stack(
            [
                rng.uniform(-400, 400, 300),
                rng.uniform(-400, 400, 300),
                rng.uniform(-7, 14, 300),
                rng.uniform(-0.7, 0.7, 300),
                rng.uniform(-2, 25, 300),
            ]
        )
        .astype(np.float32)
        .astype(np.float64)
    )
    for slot in range(len(b.stages)):
        queries = ["d", "v"] + [f"f {slot} {i}" for i in flat]
        queries += [f"z {slot} " + " ".join(f32(x) for x in z) for z in zeta]
        lines = run(query, path, queries)
        assert lines.pop(2) == f"ok {b.config_digest or '0' * 64}"
        assert lines[0] == "open 0 success"
        info = lines[1].split()
        assert info[:4] == ["info", str(n), str(len(b.stages)), str(nc)]
        assert np.array_equal(
            np.array(info[4:], dtype=np.float32), np.array(b.commands, dtype=np.float32)
        )
        assert lines[2] == "ok"
        cmd, probs = b.lookup_flat(flat, slot)
        values = b.values(flat, slot)
        got = [ln.split() for ln in lines[3 : 3 + flat.size]]
        assert all(g[0] == "ok" for g in got), got[:3]
        assert np.array_equal(np.array([int(g[1]) for g in got]), cmd)
        c_values = np.array(
            [np.nan if g[2] == "none" else float(g[2]) for g in got], dtype=np.float32
        )
        assert np.array_equal(c_values, values, equal_nan=True)
        c_probs = np.array([[float(x) for x in g[3:]] for g in got], dtype=np.float32)
        assert c_probs.shape == (flat.size, nc)
        assert np.array_equal(c_probs, probs)
        zcmd, _ = b.lookup(zeta, slot)
        zgot = [ln.split() for ln in lines[3 + flat.size :]]
        assert len(zgot) == len(zeta)
        assert np.array_equal(np.array([int(g[1]) for g in zgot]), zcmd)
        if b.has_mixed:
            assert (cmd == MIXED).any() or (zcmd == MIXED).any() or slot > 0


def with_crc(data: bytes) -> bytes:
    body = data[:-4]
    return body + (zlib.crc32(body) & 0xFFFFFFFF).to_bytes(4, "little")


def test_damaged_files_give_the_stated_codes(query: Path, tmp_path: Path) -> None:
    data = (ROOT / "embedded_export" / "tests" / "fixtures" / "stochastic.bin").read_bytes()
    cases = {
        "truncated": (data[: len(data) // 2], "open 1 file truncated"),
        "bad_crc": (data[:-1] + bytes([data[-1] ^ 0xFF]), "open 6 checksum mismatch"),
        "bad_magic": (b"X" + data[1:], "open 2 not a uavtrack policy file (bad magic)"),
        # stochastic.bin has n1 = 40: R <= floor(65535 / 362) = 181.
        "r_beyond_bound": (
            with_crc(data[:25] + bytes([182]) + data[26:]),
            "open 23 checkpoint spacing R outside 1 ... floor(65535 / (9*n1 + 2)) (max 255)",
        ),
        "length_code": (
            with_crc(data[:26] + bytes([5]) + data[27:]),
            "open 22 Exp-Golomb order k of the run lengths above 4",
        ),
        "version_1": (
            (ROOT / "embedded_export" / "tests" / "fixtures" / "v1" / "tiny.bin").read_bytes(),
            "open 3 unsupported format version (this reader reads version 2)",
        ),
    }
    for name, (bad, want) in cases.items():
        p = tmp_path / f"{name}.bin"
        p.write_bytes(bad)
        assert run(query, p, []) == [want], name
    # Out-of-range queries on a good file.
    p = ROOT / "embedded_export" / "tests" / "fixtures" / "tiny.bin"
    lines = run(query, p, ["f 0 36", "f 1 0", "z 0 nan 0 0 0 0", "f 0 26"])
    assert lines[2:5] == [
        "err 19 state index out of range",
        "err 18 stage slot out of range",
        "err 20 state coordinate is not finite",
    ]
    assert lines[5].startswith("ok 255 ")


def test_validate_catches_a_body_damaged_under_a_good_crc(query: Path, tmp_path: Path) -> None:
    """A file whose body is damaged (CRC recomputed) opens, fails some lookups, and fails
    validate, through C as through Rust."""
    src = (ROOT / "embedded_export" / "tests" / "fixtures" / "stochastic.bin").read_bytes()
    b = _core.PolicyBinary(src)
    n = b.n_states
    flat = [str(i) for i in range(0, n, max(1, n // 4000))]
    body = int.from_bytes(src[152 + 4 * len(b.commands) + 16 :][:4], "little")
    found = False
    for k in range(64):
        data = bytearray(src)
        data[body + 3 * k + 1] ^= 0x5A
        p = tmp_path / "damaged.bin"
        p.write_bytes(with_crc(bytes(data)))
        lines = run(query, p, ["v"] + [f"f 0 {i}" for i in flat])
        assert lines[0] == "open 0 success"
        lookup_failed = any(ln.startswith("err") for ln in lines[3:])
        if lines[2] == "ok":
            assert not lookup_failed, f"mutation {k}: validate passed but a lookup failed"
        found |= lookup_failed
    assert found, "no mutation made a lookup fail"


def test_c_lookup_cost(query: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """Prints the C-side cost of a flat lookup (with two clock reads) on the largest fixture."""
    p = max(FIXTURES, key=lambda q: q.stat().st_size)
    lines = run(query, p, ["b 0 200000"])
    ok, per, worst, _ = lines[2].split()
    assert ok == "ok" and float(per) > 0
    with capsys.disabled():
        print(
            f"\n[c_abi] {p.name}: {float(per):.0f} ns per lookup (incl. clock), "
            f"max {float(worst) / 1e3:.1f} µs"
        )


def _imports(exe: Path) -> set[str]:
    out = subprocess.run(
        ["nm", "-D", "--undefined-only", str(exe)], check=True, capture_output=True, text=True
    ).stdout
    return {line.split()[-1].split("@")[0] for line in out.splitlines() if line.strip()}


@pytest.mark.skipif(
    shutil.which("nm") is None or shutil.which("ar") is None, reason="needs binutils `nm` and `ar`"
)
def test_no_std_library_needs_neither_std_nor_an_allocator(tmp_path: Path) -> None:
    """The embedded build contains only core, compiler_builtins and the two crates (no std,
    alloc, unwinder or libc crate), and a C program linked with it imports from the C library
    nothing but what the program itself calls and the mem* functions that core's code uses:
    no allocator, threads, unwinding, TLS or I/O of Rust's. The std build fails both checks
    (so the checks can fail)."""
    members = {}
    for kind in BUILDS:
        names = subprocess.run(
            ["ar", "t", str(build_library(kind))], check=True, capture_output=True, text=True
        ).stdout.split()
        members[kind] = {n.split("-")[0] for n in names if "-" in n}
    forbidden = {"std", "alloc", "panic_unwind", "unwind", "libc", "hashbrown", "std_detect"}
    assert not members["no_std"] & forbidden, members["no_std"]
    assert {"core", "uavtrack_policy", "uavtrack_policy_c"} <= members["no_std"]
    assert {"std", "alloc", "panic_unwind"} <= members["std"]

    # What query.c itself needs from libc: the undefined symbols of its object file.
    obj = tmp_path / "query.o"
    subprocess.run(
        ["cc", "-O2", "-c", "-I", str(CRATE / "include"), str(EXAMPLE), "-o", str(obj)], check=True
    )
    own = subprocess.run(
        ["nm", "--undefined-only", str(obj)], check=True, capture_output=True, text=True
    ).stdout.split()
    own_libc = {s for s in own if s != "U" and not s.startswith("uavtrack_policy_")}
    allowed = own_libc | {
        "memcpy",
        "memmove",
        "memset",
        "memcmp",
        "bcmp",
        "__libc_start_main",
        "__cxa_finalize",
        "__gmon_start__",
        "_ITM_deregisterTMCloneTable",
        "_ITM_registerTMCloneTable",
    }
    no_std = _imports(compile_example(build_library("no_std"), "no_std", tmp_path / "q_nostd"))
    assert no_std <= allowed, sorted(no_std - allowed)
    std = _imports(compile_example(build_library("std"), "std", tmp_path / "q_std"))
    assert std - allowed, "the std build imports nothing more: the check proves nothing"


@pytest.fixture(scope="module")
def wind_library(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A small wind library (3 speeds, 1 + 8 + 8 slices) exported to its binary."""
    import uavtrack
    from uavtrack.policy import export_library

    cfg = uavtrack.load_preset("quick-wind").with_overrides(
        {"solver": {"horizon": 2, "samples": 8}, "wind": {"speeds": [0.0, 3.0, 6.0]}}
    )
    lib = uavtrack.solve_library(cfg, seed=2)
    path = tmp_path_factory.mktemp("c_abi_wind") / "lib.bin"
    export_library(lib, path)
    return path


def test_c_lookup_with_the_wind_estimate_matches_the_rust_reader(
    query: Path, wind_library: Path, tmp_path: Path
) -> None:
    """The C interface's wind-library lookup (``uavtrack_library_lookup``: the member nearest
    the estimate's speed, the slice of ζ6, the slice's lookup) answers what the Rust reader
    does, member and slice included; damaged libraries give the stated codes."""
    b = _core.LibraryBinary(wind_library.read_bytes())
    rng = np.random.default_rng(27)
    n = 400
    wind = np.concatenate([rng.uniform(0, 9, n - 4), [0.0, 1.5, 4.5, 30.0]])
    zeta = (
        np.column_stack(
            [
                rng.uniform(-300, 300, n),
                rng.uniform(-300, 300, n),
                rng.uniform(-7, 14, n),
                rng.uniform(-0.6, 0.6, n),
                rng.uniform(-2, 20, n),
                rng.uniform(-7, 14, n),
            ]
        )
        .astype(np.float32)
        .astype(np.float64)
    )
    wind = wind.astype(np.float32).astype(np.float64)
    queries = ["v", "d"] + [
        f"w 0 {f32(w)} " + " ".join(f32(x) for x in z) for w, z in zip(wind, zeta, strict=True)
    ]
    queries += ["w 0 -1 0 0 0 0 0 0", "w 1 1 0 0 0 0 0 0", "s 1 8 0 0", "s 2 7 0 5"]
    lines = run(query, wind_library, queries)
    assert lines[0] == "open 0 success"
    assert lines[1] == "library 3 0 1 3 8 6 8"
    assert lines[2] == "ok"
    assert lines[3] == f"ok {b.digest}"
    cmd, _ = b.lookup(wind, zeta)
    member, direction = b.select(wind, zeta[:, 5])
    got = [ln.split() for ln in lines[4 : 4 + n]]
    assert all(g[0] == "ok" for g in got), got[:3]
    assert np.array_equal(np.array([int(g[1]) for g in got]), cmd)
    assert np.array_equal(np.array([int(g[2]) for g in got]), member)
    assert np.array_equal(np.array([int(g[3]) for g in got]), direction)
    assert set(member.tolist()) == {0, 1, 2}
    want_slice, _ = b.slice(2, 7).lookup_flat(np.array([5], dtype=np.uint32))
    assert lines[4 + n :] == [
        "err 26 wind-speed estimate is negative or not finite",
        "err 18 stage slot out of range",
        "err 19 state index out of range",
        f"ok {want_slice[0]}",
    ]
    # Damage: the library's CRC, its magic, a speed that breaks the order (CRC fixed).
    data = wind_library.read_bytes()
    speeds = bytearray(data)
    speeds[32 + 40 : 32 + 40 + 4] = np.float32(7.0).tobytes()
    for name, bad, want in [
        ("crc", data[:-1] + bytes([data[-1] ^ 1]), "open 6 checksum mismatch"),
        ("magic", b"Y" + data[1:], "open 2 not a uavtrack policy file (bad magic)"),
        ("order", with_crc(bytes(speeds)), "open 24 bad wind-library member or slice table"),
    ]:
        p = tmp_path / f"{name}.bin"
        p.write_bytes(bad)
        assert run(query, p, [])[0] == want, name
