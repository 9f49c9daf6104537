"""Export of policies for the aircraft: the compact binary of embedded_export/FORMAT.md
(``--format bin``), or the full-precision ``.npz`` (``--format npz``); opening a binary with the
no_std reader. (The check that a binary decodes to its policy is :mod:`uavtrack.verify`'s.)
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from uavtrack import _core
from uavtrack._utils.io import write_atomic
from uavtrack.exceptions import PolicyFileError, PolicyFormatError

if TYPE_CHECKING:
    from uavtrack.policy.tables import Policy

__all__ = ["FORMATS", "PROB_UNIT", "ExportReport", "encode", "export_policy", "open_binary"]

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
            f"{policy.config.wind.speed:g} m/s, six state axes) has no compact binary yet: the "
            "format (embedded_export/FORMAT.md) holds five axes; export it with --format npz"
        )
    rows = range(len(policy.stages)) if all_stages else [0]
    nc = len(policy.commands)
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
                "actions": np.ascontiguousarray(policy.mu[k]),
                "mixed_states": np.ascontiguousarray(mixed, dtype=np.uint32),
                "mixed_probs": np.ascontiguousarray(probs, dtype=np.float32),
                "values": np.ascontiguousarray(policy.values[k]) if values else None,
            }
        )
    data, report = _core.encode_policy(
        policy.config.axes_si(),
        [float(c) for c in policy.commands],
        stages,
        config_digest=policy.config.digest(),
    )
    return bytes(data), dict(report)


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
    dest = Path(path)
    if dest.is_dir():
        raise ValueError(f"output {dest}: is a directory; expected a file path")
    if not dest.parent.exists():
        raise ValueError(f"output {dest}: folder {dest.parent} does not exist")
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


def open_binary(path: str | os.PathLike[str]) -> _core.PolicyBinary:
    """Opens and validates a policy binary with the no_std reader (magic, version, sizes,
    every section offset, checksum; not the bodies: see ``PolicyBinary.validate``)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as e:
        raise PolicyFileError(f"{p}: cannot read policy binary: {e.strerror or e}") from None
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
