"""Solved policies: lookups from Python, and the self-describing ``.npz`` policy file.

A :class:`Policy` holds the grid, the stage-0 tables the receding-horizon controller uses (μ_0 as
command indices into the roll set C, and V_0), optionally every stage, and the config and seed
that produced it. States off the grid are mapped by the quantization q of eq. (19): heading
wrapped, positions, roll and speed clamped to the grid's edge.
"""

from __future__ import annotations

import io
import json
import os
import tempfile
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import _core
from uavtrack.config import Config, ConfigError
from uavtrack.model import apparent_target, as_rows, as_vector, relative_state

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "Policy",
    "PolicyFileError",
    "SolveReport",
    "load_policy",
]

FORMAT_NAME = "uavtrack-policy"
"""The ``format`` field of every policy file."""
FORMAT_VERSION = 1
"""Version of the policy file layout; files of another version are refused."""


class PolicyFileError(ValueError):
    """A policy file that is missing, corrupt, truncated or from an incompatible version."""


@dataclass(frozen=True)
class SolveReport:
    """Figures of one solve."""

    wall_seconds: float
    lookups: int
    simd: str
    peak_rss_mb: float

    @property
    def lookups_per_second(self) -> float:
        """State-samples (sample lookups) per second of wall time."""
        return self.lookups / self.wall_seconds if self.wall_seconds > 0 else float("nan")


@dataclass(frozen=True, eq=False)
class Policy:
    """A solved policy on the grid of ``config``.

    ``mu`` is (S, N_s) uint8: command indices into C for the stored stages ``stages`` (stage 0
    first); ``values`` is (S, N_s) float32: V_k at those stages. Flat state order: ζ1 fastest.
    """

    config: Config
    seed: int
    mu: NDArray[np.uint8]
    values: NDArray[np.float32]
    stages: tuple[int, ...] = (0,)
    meta: dict[str, Any] = field(default_factory=dict)
    report: SolveReport | None = None

    def __post_init__(self) -> None:
        n = self.config.n_states
        s = len(self.stages)
        if self.mu.shape != (s, n) or self.values.shape != (s, n):
            raise ValueError(
                f"policy tables: mu {self.mu.shape}, values {self.values.shape}; expected "
                f"({s}, {n}) for {s} stage(s) of the config's {n:,} states"
            )
        if self.stages[0] != 0:
            raise ValueError(f"stages = {self.stages}: the first stored stage must be 0")

    # -- lookups -------------------------------------------------------------------------------

    @property
    def commands(self) -> NDArray[np.float64]:
        """The roll set C (rad), indexed by the entries of ``mu``."""
        return self.config.uav.roll_commands

    def flat_index(self, zeta: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Eq. (19): flat grid indices of ζ (N, 5), and which rows lay outside the grid."""
        z = as_rows(zeta, 5, "zeta")
        idx, outside = _core.quantize(z, self.config.axes_si())
        counts = [a.count for a in self.config.axes()]
        flat = idx[:, 4]
        for d in (3, 2, 1, 0):
            flat = flat * counts[d] + idx[:, d]
        return flat, outside

    def _stage_row(self, stage: int) -> int:
        if stage not in self.stages:
            raise ValueError(f"stage = {stage}: this policy stores stages {list(self.stages)}")
        return self.stages.index(stage)

    def query(
        self, zeta: ArrayLike, *, stage: int = 0, return_outside: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """Roll commands μ_k(q(ζ)) (rad) for ζ (N, 5) = (m, m, rad, rad, m/s)."""
        flat, outside = self.flat_index(zeta)
        r = self.commands[self.mu[self._stage_row(stage), flat]]
        return (r, outside) if return_outside else r

    def query_deg(self, zeta: ArrayLike, *, stage: int = 0) -> NDArray[np.float64]:
        """Roll commands in degrees (ζ in the SI units of :meth:`query`)."""
        return np.degrees(self.query(zeta, stage=stage))

    def value(self, zeta: ArrayLike, *, stage: int = 0) -> NDArray[np.float64]:
        """V_k(q(ζ)): the expected cost-to-go of eq. (25) at the quantized states."""
        flat, _ = self.flat_index(zeta)
        return self.values[self._stage_row(stage), flat].astype(np.float64)

    def command(
        self,
        uav_state: ArrayLike,
        target_state: ArrayLike,
        wind: tuple[float, float] = (0.0, 0.0),
    ) -> NDArray[np.float64]:
        """Roll commands (rad) from world states: UAV (x, y, ψ_a, φ), target (x, y, ψ_g, v).

        With a wind estimate (w1, w2) m/s (the direction it blows to), the target's heading and
        speed are replaced by their apparent values (eqs 28–29) before eqs (9)–(10).
        """
        u = as_rows(uav_state, 4, "uav_state")
        t = as_rows(target_state, 4, "target_state").copy()
        if u.shape[0] != t.shape[0]:
            raise ValueError(f"uav_state has {u.shape[0]} rows, target_state {t.shape[0]}")
        w = as_vector(wind, "wind", 2)
        t[:, 2], t[:, 3] = apparent_target(t[:, 2], t[:, 3], (float(w[0]), float(w[1])))
        return self.query(relative_state(u, t))

    def command_shares(self, stage: int = 0) -> dict[float, float]:
        """Share of grid states per roll command (deg → fraction) at ``stage``."""
        counts = np.bincount(self.mu[self._stage_row(stage)], minlength=len(self.commands))
        total = counts.sum()
        return {float(np.degrees(c)): float(k / total) for c, k in zip(self.commands, counts,
                                                                       strict=True)}

    # -- files ---------------------------------------------------------------------------------

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the policy to ``path`` (.npz) atomically: a temporary file, then a rename."""
        dest = Path(path)
        meta = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "package_version": _core.__version__,
            "model": self.config.model,
            "seed": self.seed,
            "stages": list(self.stages),
            "config": self.config.to_dict(),
            "config_digest": self.config.digest(),
            "commands_rad": [float(c) for c in self.commands],
            "axes": [list(a) for a in self.config.axes_si()],
            **{k: v for k, v in self.meta.items() if k not in ("config",)},
        }
        buf = io.BytesIO()
        np.savez_compressed(
            buf,
            meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8),
            mu=self.mu,
            values=self.values,
        )
        dest.parent.mkdir(parents=True, exist_ok=True) if dest.parent != Path() else None
        fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=dest.parent or ".")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(buf.getbuffer())
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, dest)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        return dest


def load_policy(path: str | os.PathLike[str]) -> Policy:
    """Reads a policy file written by :meth:`Policy.save`, refusing corrupt or foreign files."""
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
        config = Config.from_dict(meta["config"], source=f"{p} (stored config)")
    except (ConfigError, KeyError) as e:
        raise PolicyFileError(f"{p}: the stored config is invalid: {e}") from None
    if config.digest() != meta.get("config_digest"):
        raise PolicyFileError(f"{p}: the stored config does not match its digest")
    stages = tuple(int(s) for s in meta.get("stages", [0]))
    n = config.n_states
    if mu.dtype != np.uint8 or values.dtype != np.float32:
        raise PolicyFileError(f"{p}: table dtypes {mu.dtype}, {values.dtype}; expected uint8, "
                              "float32")
    if mu.shape != (len(stages), n) or values.shape != (len(stages), n):
        raise PolicyFileError(
            f"{p}: tables of shape {mu.shape} and {values.shape}; the stored grid needs "
            f"({len(stages)}, {n})"
        )
    if mu.size and int(mu.max()) >= len(config.uav.roll_commands):
        raise PolicyFileError(f"{p}: command index {int(mu.max())} outside the roll set C")
    if not np.all(np.isfinite(values)):
        raise PolicyFileError(f"{p}: non-finite values in V")
    extra = {k: v for k, v in meta.items()
             if k in ("simd", "wall_seconds", "package_version", "lookups")}
    return Policy(config=config, seed=int(meta["seed"]), mu=mu, values=values, stages=stages,
                  meta=extra)
