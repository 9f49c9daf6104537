"""The ``.npz`` policy file's layout and its writer (:func:`write_policy`, behind
:meth:`Policy.save`). Below :mod:`.tables`, which it needs only as the type of what it writes;
:mod:`.file` reads the files back (and re-exports these names)."""

from __future__ import annotations

import io
import json
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from uavtrack import _core
from uavtrack._utils.io import write_atomic

if TYPE_CHECKING:
    from uavtrack.policy.tables import Policy

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "write_policy"]

FORMAT_NAME = "uavtrack-policy"
"""The ``format`` field of every policy file."""
FORMAT_VERSION = 1
"""Version of the policy file layout; files of another version are refused."""


def write_policy(policy: Policy, path: str | os.PathLike[str]) -> Path:
    """Writes ``policy`` to ``path`` (.npz) atomically: a temporary file, then a rename."""
    dest = Path(path)
    meta = {
        "format": FORMAT_NAME,
        "format_version": FORMAT_VERSION,
        "package_version": _core.__version__,
        "model": policy.config.model,
        "seed": policy.seed,
        "stages": list(policy.stages),
        "config": policy.config.to_dict(),
        "config_digest": policy.config.digest(),
        "commands_rad": [float(c) for c in policy.commands],
        "axes": [list(a) for a in policy.config.axes_si()],
        **{k: v for k, v in policy.meta.items() if k not in ("config",)},
    }
    arrays: dict[str, np.ndarray] = {"mu": policy.mu, "values": policy.values}
    if policy.game is not None:
        arrays["target_pure"] = np.stack([t.target_pure for t in policy.game])
        for k, t in enumerate(policy.game):
            arrays[f"mixed_states_{k}"] = t.mixed_states
            arrays[f"uav_mixed_{k}"] = t.uav_mixed
            arrays[f"target_mixed_{k}"] = t.target_mixed
    buf = io.BytesIO()
    np.savez_compressed(
        buf, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays
    )
    return write_atomic(dest, buf.getvalue())
