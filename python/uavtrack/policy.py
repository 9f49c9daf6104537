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
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import _core
from uavtrack._io import write_atomic
from uavtrack.config import Config, ConfigError
from uavtrack.model import apparent_target, as_rows, as_vector, relative_state

__all__ = [
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "MIXED",
    "GameTables",
    "Policy",
    "PolicyFileError",
    "SolveReport",
    "load_policy",
    "read_policy",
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


MIXED = 255
"""Entry of the pure-action tables of a game policy where the equilibrium is mixed."""
MAX_TARGET_ACTIONS = 9
"""Slots of the target's action set D(v) (eqs 5–7): at most 9 pairs."""


@dataclass(frozen=True, eq=False)
class GameTables:
    """The mixed-strategy part of one stage of a game policy (eqs 17–18, 22–23).

    ``target_pure`` (N_s,) uint8: κ's action slot in D(v) where pure, :data:`MIXED` where mixed;
    ``mixed_states`` (M,) uint32: increasing flat indices of the states without a pure saddle;
    ``uav_mixed`` (M, |C|) float32: γ over C there; ``target_mixed`` (M, 9) float32: κ over the
    slots of D(v) there.
    """

    target_pure: NDArray[np.uint8]
    mixed_states: NDArray[np.uint32]
    uav_mixed: NDArray[np.float32]
    target_mixed: NDArray[np.float32]

    @property
    def pure_share(self) -> float:
        """Share of states where eq. (21) holds (a pure saddle point)."""
        n = self.target_pure.size
        return 1.0 - self.mixed_states.size / n if n else 1.0

    def mixed_rows(self, flat: NDArray[np.int64]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """Which flat states are mixed, and their rows in the mixed tables (0 where pure)."""
        pos = np.searchsorted(self.mixed_states, flat)
        pos = np.minimum(pos, max(self.mixed_states.size - 1, 0))
        hit = (self.mixed_states.size > 0) & (self.mixed_states[pos] == flat) if \
            self.mixed_states.size else np.zeros(flat.shape, dtype=bool)
        return hit, np.where(hit, pos, 0)


@dataclass(frozen=True, eq=False)
class Policy:
    """A solved policy on the grid of ``config``.

    ``mu`` is (S, N_s) uint8: command indices into C for the stored stages ``stages`` (stage 0
    first), :data:`MIXED` where a game policy's equilibrium is mixed; ``values`` is (S, N_s)
    float32: V_k at those stages; ``game`` holds, for a game policy, the mixed strategies and the
    target's strategy of each stored stage. Flat state order: ζ1 fastest.
    """

    config: Config
    seed: int
    mu: NDArray[np.uint8]
    values: NDArray[np.float32]
    stages: tuple[int, ...] = (0,)
    meta: dict[str, Any] = field(default_factory=dict)
    report: SolveReport | None = None
    game: tuple[GameTables, ...] | None = None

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
        if (self.game is not None) != (self.config.model == "game"):
            need = "needs" if self.game is None else "has no"
            raise ValueError(f"a {self.config.model} policy {need} game tables")
        if self.game is not None and len(self.game) != s:
            raise ValueError(f"game tables for {len(self.game)} stages; expected {s}")

    @property
    def is_game(self) -> bool:
        """Whether this is a game-theoretic policy γ* (mixed strategies possible)."""
        return self.game is not None

    def pure_share(self, stage: int = 0) -> float:
        """Share of states with a deterministic command (all of them for μ*)."""
        if self.game is None:
            return 1.0
        return self.game[self._stage_row(stage)].pure_share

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
        """The policy at q(ζ) for ζ (N, 5) = (m, m, rad, rad, m/s).

        μ*: roll commands μ_k (rad), shape (N,). γ*: the UAV's distribution γ_k over the roll
        set C (``commands``), shape (N, |C|), zero outside U(φ).
        """
        flat, outside = self.flat_index(zeta)
        row = self._stage_row(stage)
        if self.game is None:
            out = self.commands[self.mu[row, flat]]
        else:
            out = self._uav_distribution(row, flat)
        return (out, outside) if return_outside else out

    def _uav_distribution(self, row: int, flat: NDArray[np.int64]) -> NDArray[np.float64]:
        assert self.game is not None
        t = self.game[row]
        dist = np.zeros((flat.size, len(self.commands)))
        pure = self.mu[row, flat]
        is_pure = pure != MIXED
        dist[np.flatnonzero(is_pure), pure[is_pure]] = 1.0
        hit, pos = t.mixed_rows(flat)
        dist[hit] = t.uav_mixed[pos[hit]]
        return dist

    def query_deg(self, zeta: ArrayLike, *, stage: int = 0) -> NDArray[np.float64]:
        """Roll commands in degrees (μ*; ζ in the SI units of :meth:`query`)."""
        if self.game is not None:
            raise ValueError("query_deg: a game policy has distributions; use query or sample")
        return np.degrees(self.query(zeta, stage=stage))

    def sample(
        self, zeta: ArrayLike, rng: np.random.Generator, *, stage: int = 0
    ) -> NDArray[np.float64]:
        """Roll commands (rad) drawn from the policy at q(ζ) (μ*: its deterministic command)."""
        if self.game is None:
            return self.query(zeta, stage=stage)
        dist = self.query(zeta, stage=stage)
        cdf = np.cumsum(dist, axis=1)
        u = rng.random(dist.shape[0]) * cdf[:, -1]
        pick = np.minimum((cdf <= u[:, None]).sum(axis=1), dist.shape[1] - 1)
        return self.commands[pick]

    def target_strategy(
        self, zeta: ArrayLike, *, stage: int = 0
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """κ_k at q(ζ): the target's actions (N, 9, 2) as (ω rad/s, a m/s²), NaN-padded past
        |D(v)|, and their probabilities (N, 9), zero-padded. Game policies only."""
        if self.game is None:
            raise ValueError("target_strategy: only a game policy has a target strategy")
        flat, _ = self.flat_index(zeta)
        row = self._stage_row(stage)
        t = self.game[row]
        n = flat.size
        probs = np.zeros((n, MAX_TARGET_ACTIONS))
        pure = t.target_pure[flat]
        is_pure = pure != MIXED
        probs[np.flatnonzero(is_pure), pure[is_pure]] = 1.0
        hit, pos = t.mixed_rows(flat)
        probs[hit] = t.target_mixed[pos[hit]]
        speeds = self.config.axes_si()[4]
        i5 = flat // (self.config.n_states // speeds[2])
        actions = np.full((n, MAX_TARGET_ACTIONS, 2), np.nan)
        for k in np.unique(i5):
            d = _core.target_action_set(
                speeds[0] + k * speeds[1],
                max_speed=self.config.target.max_speed,
                max_accel=self.config.target.max_accel,
                max_turn_rate=self.config.target.max_turn_rate,
            )
            actions[i5 == k, : d.shape[0]] = d
        return actions, probs

    def value(self, zeta: ArrayLike, *, stage: int = 0) -> NDArray[np.float64]:
        """V_k(q(ζ)): the expected cost-to-go of eq. (25) at the quantized states."""
        flat, _ = self.flat_index(zeta)
        return self.values[self._stage_row(stage), flat].astype(np.float64)

    def command(
        self,
        uav_state: ArrayLike,
        target_state: ArrayLike,
        wind: tuple[float, float] = (0.0, 0.0),
        rng: np.random.Generator | None = None,
    ) -> NDArray[np.float64]:
        """Roll commands (rad) from world states: UAV (x, y, ψ_a, φ), target (x, y, ψ_g, v).

        With a wind estimate (w1, w2) m/s (the direction it blows to), the target's heading and
        speed are replaced by their apparent values (eqs 28–29) before eqs (9)–(10). A game
        policy draws its command from γ with ``rng``.
        """
        u = as_rows(uav_state, 4, "uav_state")
        t = as_rows(target_state, 4, "target_state").copy()
        if u.shape[0] != t.shape[0]:
            raise ValueError(f"uav_state has {u.shape[0]} rows, target_state {t.shape[0]}")
        w = as_vector(wind, "wind", 2)
        t[:, 2], t[:, 3] = apparent_target(t[:, 2], t[:, 3], (float(w[0]), float(w[1])))
        zeta = relative_state(u, t)
        if self.game is None:
            return self.query(zeta)
        return self.sample(zeta, np.random.default_rng() if rng is None else rng)

    def command_shares(self, stage: int = 0) -> dict[str, float]:
        """Share of grid states per deterministic roll command ('-15' deg → fraction) at
        ``stage``; a game policy adds 'mixed'."""
        mu = self.mu[self._stage_row(stage)]
        counts = np.bincount(mu, minlength=256)
        total = mu.size
        out = {f"{np.degrees(c):+.0f}": float(counts[k] / total)
               for k, c in enumerate(self.commands)}
        if self.game is not None:
            out["mixed"] = float(counts[MIXED] / total)
        return out

    # -- files ---------------------------------------------------------------------------------

    def export(self, path: str | os.PathLike[str], format: str = "bin", *,
               all_stages: bool = False, values: bool = False) -> Any:
        """Writes the policy for the aircraft (see :func:`uavtrack.export.export_policy`)."""
        from uavtrack.export import export_policy

        return export_policy(self, path, format, all_stages=all_stages, values=values)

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
        arrays: dict[str, np.ndarray] = {"mu": self.mu, "values": self.values}
        if self.game is not None:
            arrays["target_pure"] = np.stack([t.target_pure for t in self.game])
            for k, t in enumerate(self.game):
                arrays[f"mixed_states_{k}"] = t.mixed_states
                arrays[f"uav_mixed_{k}"] = t.uav_mixed
                arrays[f"target_mixed_{k}"] = t.target_mixed
        buf = io.BytesIO()
        np.savez_compressed(
            buf, meta=np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8), **arrays
        )
        return write_atomic(dest, buf.getvalue())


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
        config = Config.from_dict(meta["config"], source=f"{p} (stored config)")
    except (ConfigError, KeyError) as e:
        raise PolicyFileError(f"{p}: the stored config is invalid: {e}") from None
    if check_digest and config.digest() != meta.get("config_digest"):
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
    game = _load_game_tables(p, config, stages, mu, extra_arrays)
    valid = mu < len(config.uav.roll_commands)
    if game is not None:
        valid |= mu == MIXED
    if not valid.all():
        bad = int(mu[~valid][0])
        raise PolicyFileError(f"{p}: command index {bad} outside the roll set C")
    if not np.all(np.isfinite(values)):
        raise PolicyFileError(f"{p}: non-finite values in V")
    extra = {k: v for k, v in meta.items()
             if k in ("simd", "wall_seconds", "package_version", "lookups")}
    policy = Policy(config=config, seed=int(meta["seed"]), mu=mu, values=values, stages=stages,
                    meta=extra, game=game)
    return policy, meta


def _load_game_tables(
    p: Path, config: Config, stages: tuple[int, ...], mu: np.ndarray,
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
            ms, um, tm = (arrays[f"{name}_{k}"] for name in
                          ("mixed_states", "uav_mixed", "target_mixed"))
        except KeyError as e:
            raise PolicyFileError(f"{p}: game policy without its mixed tables ({e})") from None
        m = ms.shape[0] if ms.ndim == 1 else -1
        if (ms.dtype != np.uint32 or um.dtype != np.float32 or tm.dtype != np.float32
                or um.shape != (m, nc) or tm.shape != (m, MAX_TARGET_ACTIONS)):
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
