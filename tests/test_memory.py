"""Memory known before it is spent (issue #25, item 3): the estimate of a solve's peak against
the peak RSS of real solves (never more than 20 % above it; see the test for the low side); an
oversized config refused before it allocates, with the estimate, the limit and how to shrink the
grid; and an allocation that still fails raises MemoryError (the CLI exits 2 with a message),
never an abort."""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import uavtrack
from uavtrack._utils.memory import format_bytes, parse_bytes, solve_bytes_per_state
from uavtrack.cli import main
from uavtrack.exceptions import MemoryLimitError
from uavtrack.solver import check_memory, estimate_memory

MEASURE = textwrap.dedent(
    """
    import json, resource, sys
    import uavtrack
    from uavtrack.solver import estimate_memory
    preset, step, keep = sys.argv[1], float(sys.argv[2]), json.loads(sys.argv[3])
    cfg = uavtrack.load_preset(preset)
    over = {"grid": {"position": {"start": -240.0, "stop": 240.0, "step": step}},
            "solver": {"horizon": 3}}
    if cfg.model == "stochastic":
        over["solver"]["samples"] = 2
    cfg = cfg.with_overrides(over)
    est = estimate_memory(cfg, **keep)
    uavtrack.solve(cfg, **keep)
    from uavtrack._utils.memory import peak_rss
    peak = peak_rss()
    print(json.dumps({"estimate": est.peak_bytes, "peak": peak, "states": cfg.n_states}))
    """
)


@pytest.mark.parametrize(
    ("preset", "keep"),
    [
        ("quick-stochastic", {}),
        ("quick-stochastic", {"keep_v1": False}),
        ("quick-stochastic", {"all_stages": True}),
        ("quick-game", {}),
    ],
)
def test_the_estimate_holds_within_20_percent(preset: str, keep: dict) -> None:
    # 3-m positions over ±240 m: 9.3 million states (quick-game: more), so that the solve's
    # arrays, not the interpreter, dominate the peak, and each f32 array (4·N bytes) is above
    # glibc's largest mmap threshold (32 MiB): smaller arrays come from the heap, whose
    # fragmentation can add up to ~40 % to the peak of a small grid (where memory is no concern).
    out = subprocess.run(
        [sys.executable, "-c", MEASURE, preset, "3.0", json.dumps(keep)],
        capture_output=True,
        text=True,
        check=True,
        timeout=600,
    )
    r = json.loads(out.stdout.strip().splitlines()[-1])
    assert 4 * r["states"] > 32 << 20
    ratio = r["estimate"] / r["peak"]
    # The peak is the child's own (VmHWM): getrusage's ru_maxrss survives exec on Linux, so
    # late in a test session it reported the pytest process's peak (344.7 MB against the
    # solve's 166 MB), which is what once made this bound look unreliable. Within 20 % of the
    # estimate both ways, as issue #25 asks.
    assert 0.8 <= ratio <= 1.2, (preset, keep, r, ratio)


def test_bytes_per_state_by_stages() -> None:
    assert solve_bytes_per_state("stochastic", 1) == 14
    assert solve_bytes_per_state("stochastic", 2) == 24
    assert solve_bytes_per_state("game", 2) == 41
    cfg = uavtrack.load_preset("paper-stochastic")
    est = estimate_memory(cfg)
    assert est.stages == 2 and est.arrays_bytes == 24 * 34_838_640
    assert estimate_memory(cfg, all_stages=True).stages == cfg.solver.horizon


def _oversized() -> uavtrack.Config:
    # The paper grid at 1-m positions: 550,854,000 states.
    return uavtrack.load_preset("paper-stochastic").with_overrides(
        {"grid": {"position": {"start": -252.0, "stop": 252.0, "step": 1.0}}}
    )


def test_an_oversized_config_is_refused_with_the_numbers(
    tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    cfg = _oversized()
    assert cfg.n_states == 550_854_000
    with pytest.raises(MemoryLimitError) as e:
        check_memory(cfg, max_memory=6 << 30)
    msg = str(e.value)
    est = estimate_memory(cfg)
    assert e.value.limit == 6 << 30 and e.value.estimate >= est.arrays_bytes
    for part in (
        "550,854,000 states",
        "24 bytes",
        "6.00 GiB",
        "shrink the grid",
        "505 × 505 points",
        "1 m apart",
    ):
        assert part in msg, (part, msg)
    # The solve itself refuses before it allocates (no array of 4·N bytes is made).
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    with pytest.raises(MemoryLimitError):
        uavtrack.solve(cfg, max_memory=6 << 30)
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 100_000  # KiB
    # The CLI: exit 2, the message, no traceback.
    path = tmp_path / "big.toml"
    path.write_text(
        'preset = "paper-stochastic"\n[grid]\n'
        "position = { start = -252.0, stop = 252.0, step = 1.0 }\n"
    )
    code = main(
        ["solve", "--config", str(path), "-o", str(tmp_path / "x.npz"), "--max-memory", "6G"]
    )
    err = capsys.readouterr().err
    assert code == 2 and "big.toml" in err and "6.00 GiB" in err and "Traceback" not in err
    assert not (tmp_path / "x.npz").exists()
    assert (
        main(
            [
                "solve",
                "--preset",
                "quick-stochastic",
                "-o",
                str(tmp_path / "y.npz"),
                "--max-memory",
                "lots",
            ]
        )
        == 2
    )
    assert "--max-memory" in capsys.readouterr().err


def test_info_prints_the_estimates(capsys: pytest.CaptureFixture) -> None:
    assert main(["info", "--preset", "paper-stochastic"]) == 0
    out = capsys.readouterr().out
    assert "memory (uavtrack solve): ~" in out and "34,838,640 states × 24 bytes" in out
    assert "memory (solve --all-stages)" in out


def test_sizes_parse() -> None:
    assert parse_bytes("6G") == 6 << 30
    assert parse_bytes("500M") == 500 << 20
    assert parse_bytes("1.5GiB") == int(1.5 * (1 << 30))
    assert parse_bytes("1234") == 1234
    for bad in ("", "-1G", "6X", "G"):
        with pytest.raises(ValueError, match="expected"):
            parse_bytes(bad)
    assert format_bytes(6 << 30) == "6.00 GiB"


@pytest.mark.skipif(not hasattr(resource, "RLIMIT_AS"), reason="needs RLIMIT_AS")
def test_an_allocation_that_fails_raises_memory_error_not_an_abort(tmp_path: Path) -> None:
    """Under an address-space limit that leaves room for the interpreter but not for g (4·N
    bytes), with the estimate's check lifted, the core's allocation fails: MemoryError in
    Python, exit 2 from the CLI, never SIGABRT (exit 134)."""
    script = textwrap.dedent(
        """
        import resource, sys
        import uavtrack
        cfg = uavtrack.load_preset("paper-stochastic").with_overrides(
            {"grid": {"position": {"start": -252.0, "stop": 252.0, "step": 2.0}}})
        with open("/proc/self/status") as f:
            vm = next(int(l.split()[1]) * 1024 for l in f if l.startswith("VmSize:"))
        # Room for threads and one speed block of g (4·N/18 bytes), not for g itself.
        room = 4 * cfg.n_states // 2
        resource.setrlimit(resource.RLIMIT_AS, (vm + room, vm + room))
        try:
            uavtrack.solve(cfg, max_memory=1 << 50, threads=1)
        except MemoryError as e:
            print("MemoryError:", e)
            sys.exit(3)
        """
    )
    out = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "RAYON_NUM_THREADS": "1"},
    )
    assert out.returncode == 3, (out.returncode, out.stdout[-2000:], out.stderr[-2000:])
    assert "out of memory" in out.stdout or "MemoryError" in out.stdout
