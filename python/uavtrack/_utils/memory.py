"""Memory known before it is spent: the peak memory of a solve, estimated from the grid, and the
memory this process may still take (the machine's available memory and the cgroup's limit).

The estimate counts the arrays that grow with the number of states N, in bytes per state, as
:func:`uavtrack.solve` holds them at its peak (measured: ``tests/test_memory.py`` checks it
against the peak RSS of real solves within 20 %):

- μ* keeping S stages: g and the V_{k+1} being read (4 + 4), the stage's new V_k and μ_k (4 + 1),
  the previous stage's μ (1), and at the end the stacked tables of the S stored stages beside
  the kept ones: 14 + 10·(S − 1) bytes per state (S = 2 by default: 24);
- γ* keeping S stages: the same, plus the per-slice tables the Rust stage concatenates (its
  values and both players' pure actions, twice while they are joined) and the target's pure
  actions: 31 + 10·(S − 1) bytes per state.

Per-thread scratch (a slice's accumulators) and the sample pools are small beside these; the
process's own memory at the start of the solve (the interpreter, numpy) is measured, not
estimated. The estimate holds for grids whose f32 arrays exceed glibc's largest mmap threshold
(32 MiB, about 8 million states): smaller arrays come from the heap, whose fragmentation can
add up to ~40 % to the peak of such a small solve (measured: 229 MB against 162 MB estimated at
5.3 million states), where memory is no concern.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path

__all__ = [
    "MemoryEstimate",
    "available_memory",
    "format_bytes",
    "parse_bytes",
    "peak_rss",
    "process_rss",
    "solve_bytes_per_state",
]

_UNITS = {"": 1, "B": 1, "K": 1 << 10, "M": 1 << 20, "G": 1 << 30, "T": 1 << 40}


def solve_bytes_per_state(model: str, stages: int) -> int:
    """Bytes per grid state at the peak of a solve that keeps ``stages`` stages."""
    base = 31 if model == "game" else 14
    return base + 10 * (max(stages, 1) - 1)


def process_rss() -> int:
    """This process's resident memory now, in bytes (0 where /proc is not there)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        return 0


def peak_rss() -> int:
    """This process's peak resident memory so far, in bytes: ``VmHWM`` of /proc/self/status,
    which belongs to the process's own address space. Not ``getrusage``'s ``ru_maxrss``: on
    Linux that survives ``exec``, so a process started from a large parent (a solve run by a
    long test session, a worker forked from a big driver) reports the parent's peak as its
    own. Falls back to ``ru_maxrss`` where /proc is not there (kB on Linux, bytes on macOS)."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmHWM:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    import resource
    import sys

    r = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return r if sys.platform == "darwin" else r * 1024


def _cgroup_room() -> int | None:
    """What the cgroup (v2) of this process still allows, in bytes, or None without a limit."""
    try:
        rel = Path("/proc/self/cgroup").read_text().strip().splitlines()[0].split(":", 2)[2]
        base = Path("/sys/fs/cgroup") / rel.lstrip("/")
        limit = (base / "memory.max").read_text().strip()
        if limit == "max":
            return None
        used = int((base / "memory.current").read_text().strip())
        return max(int(limit) - used, 0)
    except (OSError, ValueError, IndexError):
        return None


def available_memory() -> int | None:
    """Bytes this process may still allocate: the smaller of the kernel's MemAvailable and the
    cgroup's remaining limit, plus what the process already holds (its RSS, which the solve's
    estimate includes); None where neither can be read."""
    room: list[int] = []
    try:
        text = Path("/proc/meminfo").read_text()
        m = re.search(r"^MemAvailable:\s+(\d+) kB", text, re.M)
        if m:
            room.append(int(m.group(1)) * 1024)
    except OSError:
        pass
    cg = _cgroup_room()
    if cg is not None:
        room.append(cg)
    return min(room) + process_rss() if room else None


def parse_bytes(text: str) -> int:
    """A size like ``6G``, ``500M``, ``1.5GiB`` or ``123456`` (bytes; K, M, G, T are powers of
    1024) as bytes; ValueError naming the text otherwise."""
    m = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(i?B)?\s*", text, re.I)
    if not m:
        raise ValueError(f"{text!r}: expected a size such as 6G, 500M, 1.5GiB or a number of bytes")
    value = float(m.group(1)) * _UNITS[m.group(2).upper()]
    if not math.isfinite(value) or value <= 0:
        raise ValueError(f"{text!r}: expected a positive size")
    return int(value)


def format_bytes(n: float) -> str:
    """``n`` bytes for people (MiB below 1 GiB, else GiB)."""
    if n < 1 << 30:
        return f"{n / (1 << 20):.0f} MiB"
    return f"{n / (1 << 30):.2f} GiB"


@dataclass(frozen=True)
class MemoryEstimate:
    """The estimated peak memory of one solve."""

    n_states: int
    stages: int
    bytes_per_state: int
    process_bytes: int
    """The process's own memory when the estimate was made (measured)."""

    @property
    def arrays_bytes(self) -> int:
        """The solve's arrays: N × bytes per state."""
        return self.n_states * self.bytes_per_state

    @property
    def peak_bytes(self) -> int:
        """The process's estimated peak: its memory now plus the solve's arrays."""
        return self.process_bytes + self.arrays_bytes

    def summary(self) -> str:
        """One line for people."""
        return (
            f"~{format_bytes(self.peak_bytes)} at peak ({self.n_states:,} states × "
            f"{self.bytes_per_state} bytes for {self.stages} stored stage(s) = "
            f"{format_bytes(self.arrays_bytes)}, plus {format_bytes(self.process_bytes)} "
            "the process holds)"
        )
