"""Export of policies for the aircraft: the compact binary of embedded_export/FORMAT.md
(``--format bin``), or the full-precision ``.npz`` (``--format npz``); opening a binary with the
no_std reader. (The check that a binary decodes to its policy is :mod:`uavtrack.verify`'s.)

A policy planned in wind, and a wind library (:class:`~uavtrack.policy.PolicyLibrary`), go to a
**wind library** binary (FORMAT.md, "Wind libraries", version 3): per member (wind speed), one
version-2 policy file per point of its wind-direction axis ζ6, each holding the member's states
at that ζ6 index over ζ1 … ζ5 (ζ6 is the slowest axis, so a slice is a contiguous block of the
member's table). A single wind policy is a library of one member.
"""

from __future__ import annotations

import hashlib
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavtrack import _core
from uavtrack._utils.io import write_atomic
from uavtrack.exceptions import PolicyFileError, PolicyFormatError

if TYPE_CHECKING:
    from uavtrack.config import Config
    from uavtrack.policy.library import PolicyLibrary
    from uavtrack.policy.tables import Policy

__all__ = [
    "FORMATS",
    "PROB_UNIT",
    "ExportReport",
    "encode",
    "encode_library",
    "export_library",
    "export_policy",
    "is_library_binary",
    "library_digest",
    "open_binary",
    "open_library_binary",
    "slice_axis",
]

FORMATS = ("bin", "npz")
"""Accepted export formats."""
PROB_UNIT = 2.0**-_core.PROB_BITS
"""Quantization unit of mixed probabilities in the binary (the error bound per entry)."""


@dataclass(frozen=True)
class ExportReport:
    """What an export wrote."""

    path: Path
    format: str
    bytes: int
    n_states: int
    n_stages: int
    bits_per_state: float
    ratio: float
    """Size of one byte per state per stage over the file's size."""

    def summary(self) -> str:
        """One line for people."""
        versus = (
            f"{self.ratio:.1f}× smaller than"
            if self.ratio >= 1.0
            else f"{1.0 / self.ratio:.1f}× larger than"
        )
        return (
            f"wrote {self.path} ({self.format}): {self.bytes:,} bytes, "
            f"{self.bits_per_state:.4f} bits/state, {versus} one byte per state "
            f"({self.n_states:,} states × {self.n_stages} stage(s))"
        )


def encode(
    policy: Policy, *, all_stages: bool = False, values: bool = False
) -> tuple[bytes, dict[str, Any]]:
    """The binary encoding of ``policy`` (stage 0, or every stored stage) and its size report."""
    if policy.config.has_wind:
        raise ValueError(
            f"{policy.config.name}: a policy planned in wind ([wind] speed = "
            f"{policy.config.wind.speed:g} m/s) has six state axes, and a policy binary holds "
            "five: encode it as a wind library (encode_library, or export_policy, which does)"
        )
    return _encode_slice(policy, None, all_stages=all_stages, values=values)


def _encode_slice(
    policy: Policy, direction: int | None, *, all_stages: bool, values: bool
) -> tuple[bytes, dict[str, Any]]:
    """The binary of ``policy`` over ζ1 … ζ5: the whole table (``direction`` None, a windless
    policy), or the states at ζ6 index ``direction`` of a policy planned in wind."""
    rows = range(len(policy.stages)) if all_stages else [0]
    nc = len(policy.commands)
    n5 = math.prod(a[2] for a in policy.config.axes_si()[:5])
    part = slice(None) if direction is None else slice(direction * n5, (direction + 1) * n5)
    stages: list[Any] = []
    for k in rows:
        if policy.game is not None:
            t = policy.game[k]
            mixed, probs = t.mixed_states, t.uav_mixed
        else:
            mixed = np.zeros(0, dtype=np.uint32)
            probs = np.zeros((0, nc), dtype=np.float32)
        stages.append(
            {
                "stage": int(policy.stages[k]),
                "actions": np.ascontiguousarray(policy.mu[k][part]),
                "mixed_states": np.ascontiguousarray(mixed, dtype=np.uint32),
                "mixed_probs": np.ascontiguousarray(probs, dtype=np.float32),
                "values": np.ascontiguousarray(policy.values[k][part]) if values else None,
            }
        )
    data, report = _core.encode_policy(
        policy.config.axes_si()[:5],
        [float(c) for c in policy.commands],
        stages,
        config_digest=policy.config.digest(),
    )
    return bytes(data), dict(report)


def slice_axis(config: Config) -> tuple[float, float, int, bool]:
    """The wind-direction axis ζ6 of a library member solved with ``config``, as the library
    stores it: the config's for a policy planned in wind; one point (start 0, step 2π,
    periodic) for a windless one."""
    if config.has_wind:
        start, step, count, periodic = config.axes_si()[5]
        return (start, step, count, periodic)
    return (0.0, 2.0 * math.pi, 1, True)


def library_digest(members: Sequence[Policy]) -> str:
    """The digest a wind library's trailer holds: the SHA-256 of its members' config digests
    (32 bytes each, in member order), as 64 hex digits."""
    h = hashlib.sha256()
    for p in members:
        h.update(bytes.fromhex(p.config.digest()))
    return h.hexdigest()


def encode_library(
    library: PolicyLibrary, *, all_stages: bool = False, values: bool = False
) -> tuple[bytes, dict[str, Any]]:
    """The wind-library binary of ``library`` (FORMAT.md, "Wind libraries") and its size
    report: per member its speed, its ζ6 axis and one policy file per ζ6 point."""
    return _encode_members(library.speeds, library.members, all_stages=all_stages, values=values)


def _encode_members(
    speeds: Sequence[float], policies: Sequence[Policy], *, all_stages: bool, values: bool
) -> tuple[bytes, dict[str, Any]]:
    """:func:`encode_library` of the members ``policies`` planned at ``speeds``."""
    members = []
    n_states = n_stages = 0
    for w, p in zip(speeds, policies, strict=True):
        axis = slice_axis(p.config)
        slices = [
            _encode_slice(p, j if p.config.has_wind else None, all_stages=all_stages, values=values)
            for j in range(axis[2])
        ]
        members.append((float(w), axis, [data for data, _ in slices]))
        n_states += p.config.n_states
        n_stages = int(slices[0][1]["n_stages"])
    data = bytes(_core.encode_library(members, digest=library_digest(policies)))
    total = n_states * n_stages
    report = {
        "bytes": len(data),
        "n_states": n_states,
        "n_stages": n_stages,
        "bits_per_state": 8 * len(data) / total,
        "ratio": total / len(data),
        "members": len(members),
        "slices": sum(m[1][2] for m in members),
    }
    return data, report


def export_library(
    library: PolicyLibrary,
    path: str | os.PathLike[str],
    *,
    format: str = "bin",
    all_stages: bool = False,
    values: bool = False,
) -> ExportReport:
    """Writes a wind library to ``path`` atomically: one wind-library binary (``bin``) or the
    library's ``.npz`` (``npz``, every member in full precision)."""
    if format not in FORMATS:
        raise ValueError(f"format = {format!r}: expected one of {', '.join(FORMATS)}")
    dest = _output(path)
    if format == "npz":
        library.save(dest)
        size = dest.stat().st_size
        n = sum(p.config.n_states for p in library.members)
        s = len(library.members[0].stages)
        return ExportReport(dest, "npz", size, n, s, 8 * size / (n * s), n * s / size)
    return _write_library(library.speeds, library.members, dest, all_stages, values)


def _write_library(
    speeds: Sequence[float],
    policies: Sequence[Policy],
    dest: Path,
    all_stages: bool,
    values: bool,
) -> ExportReport:
    """The wind-library binary of ``policies`` written to ``dest`` atomically."""
    data, r = _encode_members(speeds, policies, all_stages=all_stages, values=values)
    write_atomic(dest, data)
    return ExportReport(
        dest,
        "bin (wind library)",
        int(r["bytes"]),
        int(r["n_states"]),
        int(r["n_stages"]),
        float(r["bits_per_state"]),
        float(r["ratio"]),
    )


def _output(path: str | os.PathLike[str]) -> Path:
    dest = Path(path)
    if dest.is_dir():
        raise ValueError(f"output {dest}: is a directory; expected a file path")
    if not dest.parent.exists():
        raise ValueError(f"output {dest}: folder {dest.parent} does not exist")
    return dest


def export_policy(
    policy: Policy,
    path: str | os.PathLike[str],
    *,
    format: str = "bin",
    all_stages: bool = False,
    values: bool = False,
) -> ExportReport:
    """Writes ``policy`` to ``path`` atomically in ``format`` ("bin" or "npz")."""
    if format not in FORMATS:
        raise ValueError(f"format = {format!r}: expected one of {', '.join(FORMATS)}")
    dest = _output(path)
    if format == "bin" and policy.config.has_wind:
        # A wind library of one member (FORMAT.md, "Wind libraries").
        return _write_library((policy.config.wind.speed,), (policy,), dest, all_stages, values)
    n = policy.config.n_states
    if format == "npz":
        if not all_stages and len(policy.stages) > 1:
            policy = type(policy)(
                config=policy.config,
                seed=policy.seed,
                mu=policy.mu[:1],
                values=policy.values[:1],
                stages=(0,),
                meta=policy.meta,
                game=None if policy.game is None else policy.game[:1],
            )
        policy.save(dest)
        size = dest.stat().st_size
        s = len(policy.stages)
        return ExportReport(dest, "npz", size, n, s, 8 * size / (n * s), n * s / size)
    data, r = encode(policy, all_stages=all_stages, values=values)
    write_atomic(dest, data)
    return ExportReport(
        dest,
        "bin",
        int(r["bytes"]),
        n,
        int(r["n_stages"]),
        float(r["bits_per_state"]),
        float(r["ratio"]),
    )


def open_library_binary(path: str | os.PathLike[str]) -> _core.LibraryBinary:
    """Opens and checks a wind-library binary with the no_std reader (header, checksum,
    member and slice tables, every slice opened with its own checksum)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise PolicyFileError(f"{p}: cannot read wind library: {e.strerror or e}") from None
    if data[:8] == bytes(_core.BINARY_MAGIC):
        raise PolicyFormatError(
            f"{p}: a policy binary, not a wind library (open it with open_binary)", "BadMagic"
        )
    try:
        return _core.LibraryBinary(data)
    except PolicyFormatError as e:
        raise PolicyFormatError(f"{p}: {e}", e.kind) from None


def is_library_binary(path: str | os.PathLike[str]) -> bool:
    """Whether the file at ``path`` starts with the wind library's magic."""
    try:
        with open(path, "rb") as f:
            return f.read(8) == bytes(_core.LIBRARY_MAGIC)
    except OSError:
        return False


def open_binary(path: str | os.PathLike[str]) -> _core.PolicyBinary:
    """Opens and validates a policy binary with the no_std reader (magic, version, sizes,
    every section offset, checksum; not the bodies: see ``PolicyBinary.validate``)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise PolicyFileError(f"{p}: cannot read policy binary: {e.strerror or e}") from None
    if data[:8] == bytes(_core.LIBRARY_MAGIC):
        raise PolicyFormatError(
            f'{p}: a wind library (FORMAT.md, "Wind libraries"), not a policy binary: open it '
            "with open_library_binary",
            "BadMagic",
        )
    try:
        return _core.PolicyBinary(data)
    except PolicyFormatError as e:
        detail = ""
        if e.kind == "UnsupportedVersion" and len(data) >= 10:
            found = int.from_bytes(data[8:10], "little")
            detail = (
                f"; the file says version {found}: export the policy again with this "
                f"uavtrack (`uavtrack export POLICY.npz --format bin`)"
            )
        raise PolicyFormatError(f"{p}: {e}{detail}", e.kind) from None
