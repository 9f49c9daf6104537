"""The self-describing ``.npz`` policy file: written by :meth:`Policy.save`, read (and every
table checked) by :func:`load_policy`. Its layout and writer live below the tables, in
:mod:`._npz` (so that :meth:`Policy.save` imports downwards), and are importable from here."""

from __future__ import annotations

import json
import os
import zipfile
from pathlib import Path
from typing import Any

import numpy as np

from uavtrack import _core
from uavtrack.config import Config
from uavtrack.config.schema import _stored_config
from uavtrack.exceptions import ConfigError, PolicyFileError
from uavtrack.policy._npz import FORMAT_NAME, FORMAT_VERSION, write_policy
from uavtrack.policy.tables import MAX_TARGET_ACTIONS, MIXED, GameTables, Policy

__all__ = ["FORMAT_NAME", "FORMAT_VERSION", "load_policy", "read_policy", "write_policy"]

_RUN_META = ("simd", "wall_seconds", "package_version", "lookups", "max_value_gap")
"""The solve's figures a file's metadata carries back into :attr:`Policy.meta`."""


def load_policy(path: str | os.PathLike[str]) -> Policy:
    """Reads a policy file written by :meth:`Policy.save`, refusing corrupt or foreign files."""
    return read_policy(path)[0]


def read_policy(
    path: str | os.PathLike[str], *, check_digest: bool = True
) -> tuple[Policy, dict[str, Any]]:
    """The policy of a file and its metadata. With ``check_digest=False`` a config edited after
    solving is accepted (``uavtrack verify`` reports it as a failed check instead)."""
    p = Path(path)
    if not p.is_file():
        raise PolicyFileError(f"{p}: no such policy file")
    try:
        with np.load(p, allow_pickle=False) as z:
            names = set(z.files)
            missing = {"meta", "mu", "values"} - names
            if missing:
                raise PolicyFileError(
                    f"{p}: not a uavtrack policy file (missing {sorted(missing)})"
                )
            meta = json.loads(bytes(z["meta"]).decode())
            mu, values = z["mu"], z["values"]
            extra_arrays = {k: z[k] for k in names - {"meta", "mu", "values"}}
    except PolicyFileError:
        raise
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as e:
        raise PolicyFileError(f"{p}: corrupt or truncated policy file ({e})") from None
    if not isinstance(meta, dict) or meta.get("format") != FORMAT_NAME:
        raise PolicyFileError(f"{p}: not a uavtrack policy file (format {meta.get('format')!r})")
    if meta.get("format_version") != FORMAT_VERSION:
        raise PolicyFileError(
            f"{p}: policy file format version {meta.get('format_version')!r}; this uavtrack "
            f"({_core.__version__}) reads version {FORMAT_VERSION}"
        )
    try:
        config = _stored_config(meta["config"], source=f"{p} (stored config)")
    except (ConfigError, KeyError) as e:
        raise PolicyFileError(f"{p}: the stored config is invalid: {e}") from None
    if check_digest and config.digest() != meta.get("config_digest"):
        raise PolicyFileError(f"{p}: the stored config does not match its digest")
    stages = tuple(int(s) for s in meta.get("stages", [0]))
    n = config.n_states
    if mu.dtype != np.uint8 or values.dtype != np.float32:
        raise PolicyFileError(
            f"{p}: table dtypes {mu.dtype}, {values.dtype}; expected uint8, float32"
        )
    if mu.shape != (len(stages), n) or values.shape != (len(stages), n):
        raise PolicyFileError(
            f"{p}: tables of shape {mu.shape} and {values.shape}; the stored grid needs "
            f"({len(stages)}, {n})"
        )
    game = _load_game_tables(p, config, stages, mu, extra_arrays)
    valid = mu < len(config.uav.roll_commands)
    if game is not None:
        valid |= mu == MIXED
    if not valid.all():
        bad = int(mu[~valid][0])
        raise PolicyFileError(f"{p}: command index {bad} outside the roll set C")
    if not np.all(np.isfinite(values)):
        raise PolicyFileError(f"{p}: non-finite values in V")
    extra = {k: v for k, v in meta.items() if k in _RUN_META}
    policy = Policy(
        config=config,
        seed=int(meta["seed"]),
        mu=mu,
        values=values,
        stages=stages,
        meta=extra,
        game=game,
    )
    return policy, meta


def _load_game_tables(
    p: Path,
    config: Config,
    stages: tuple[int, ...],
    mu: np.ndarray,
    arrays: dict[str, np.ndarray],
) -> tuple[GameTables, ...] | None:
    if config.model != "game":
        return None
    n, nc = config.n_states, len(config.uav.roll_commands)
    tp = arrays.get("target_pure")
    if tp is None or tp.dtype != np.uint8 or tp.shape != (len(stages), n):
        raise PolicyFileError(f"{p}: game policy without a valid target_pure table")
    out = []
    for k in range(len(stages)):
        try:
            ms, um, tm = (
                arrays[f"{name}_{k}"] for name in ("mixed_states", "uav_mixed", "target_mixed")
            )
        except KeyError as e:
            raise PolicyFileError(f"{p}: game policy without its mixed tables ({e})") from None
        m = ms.shape[0] if ms.ndim == 1 else -1
        if (
            ms.dtype != np.uint32
            or um.dtype != np.float32
            or tm.dtype != np.float32
            or um.shape != (m, nc)
            or tm.shape != (m, MAX_TARGET_ACTIONS)
        ):
            raise PolicyFileError(f"{p}: malformed mixed tables of stage {stages[k]}")
        if m and (np.any(np.diff(ms.astype(np.int64)) <= 0) or int(ms[-1]) >= n):
            raise PolicyFileError(f"{p}: mixed state indices not increasing within the grid")
        uav_mixed_at = np.flatnonzero(mu[k] == MIXED)
        target_mixed_at = np.flatnonzero(tp[k] == MIXED)
        if not (np.array_equal(uav_mixed_at, ms) and np.array_equal(target_mixed_at, ms)):
            raise PolicyFileError(f"{p}: mixed states disagree with the pure tables")
        for name, t in (("uav", um), ("target", tm)):
            if m and (np.any(t < 0) or np.any(np.abs(t.sum(axis=1) - 1) > 1e-4)):
                raise PolicyFileError(f"{p}: {name} mixed strategies are not distributions")
        out.append(GameTables(tp[k], ms, um, tm))
    return tuple(out)
