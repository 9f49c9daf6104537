"""Solved policies and their lookups from Python.

A :class:`Policy` holds the grid, the stage-0 tables the receding-horizon controller uses (μ_0 as
command indices into the roll set C, and V_0), optionally every stage, and the config and seed
that produced it. States off the grid are mapped by the quantization q of eq. (19): heading
wrapped, positions, roll and speed clamped to the grid's edge.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import _core
from uavtrack._utils.sampling import pick_from_cdf
from uavtrack.config import Config
from uavtrack.model import (
    apparent_target,
    as_rows,
    as_vector,
    relative_state,
    relative_wind_direction,
)
from uavtrack.policy._npz import write_policy
from uavtrack.policy.binary import ExportReport, export_policy

__all__ = ["MAX_TARGET_ACTIONS", "MIXED", "GameTables", "Policy", "SolveReport"]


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


MIXED: int = _core.MIXED
"""Entry of the pure-action tables of a game policy where the equilibrium is mixed."""
MAX_TARGET_ACTIONS: int = _core.MAX_TARGET_ACTIONS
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

    @classmethod
    def from_stage(cls, tables: _core.StageTables | None) -> GameTables | None:
        """The tables of one solver stage (its ``StageResult.tables``; None for μ*)."""
        if tables is None:
            return None
        return cls(
            target_pure=tables.target_pure,
            mixed_states=tables.mixed_states,
            uav_mixed=tables.uav_mixed,
            target_mixed=tables.target_mixed,
        )

    @property
    def pure_share(self) -> float:
        """Share of states where eq. (21) holds (a pure saddle point)."""
        n = self.target_pure.size
        return 1.0 - self.mixed_states.size / n if n else 1.0

    def mixed_rows(self, flat: NDArray[np.int64]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """Which flat states are mixed, and their rows in the mixed tables (0 where pure)."""
        pos = np.searchsorted(self.mixed_states, flat)
        pos = np.minimum(pos, max(self.mixed_states.size - 1, 0))
        hit = (
            (self.mixed_states.size > 0) & (self.mixed_states[pos] == flat)
            if self.mixed_states.size
            else np.zeros(flat.shape, dtype=bool)
        )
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

    @property
    def n_zeta(self) -> int:
        """Coordinates of a state ζ: 5, or 6 for a policy planned in wind (ζ6, the wind's
        direction relative to the target's heading)."""
        return len(self.config.axes())

    def flat_index(self, zeta: ArrayLike) -> tuple[NDArray[np.int64], NDArray[np.bool_]]:
        """Eq. (19): flat grid indices of ζ (N, 5), or (N, 6) for a policy planned in wind, and
        which rows lay outside the grid (ζ6 is periodic: never outside)."""
        z = as_rows(zeta, self.n_zeta, "zeta")
        axes = self.config.axes_si()
        idx, outside = _core.quantize(np.ascontiguousarray(z[:, :5]), axes[:5])
        counts = [a[2] for a in axes]
        flat = idx[:, 4]
        for d in (3, 2, 1, 0):
            flat = flat * counts[d] + idx[:, d]
        if len(axes) == 6:
            # ζ6 periodic, eq. (19) half up as on every axis: floor(ζ6/step + ½) mod n.
            _, step6, n6, _ = axes[5]
            i6 = np.mod(np.floor(z[:, 5] / step6 + 0.5).astype(np.int64), n6)
            flat = flat + i6 * (self.config.n_states // n6)
        return flat, outside

    def _stage_row(self, stage: int) -> int:
        if stage not in self.stages:
            raise ValueError(f"stage = {stage}: this policy stores stages {list(self.stages)}")
        return self.stages.index(stage)

    @overload
    def query(
        self, zeta: ArrayLike, *, stage: int = 0, return_outside: Literal[False] = False
    ) -> NDArray[np.float64]: ...

    @overload
    def query(
        self, zeta: ArrayLike, *, stage: int = 0, return_outside: Literal[True]
    ) -> tuple[NDArray[np.float64], NDArray[np.bool_]]: ...

    def query(
        self, zeta: ArrayLike, *, stage: int = 0, return_outside: bool = False
    ) -> NDArray[np.float64] | tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """The policy at q(ζ) for ζ (N, 5) = (m, m, rad, rad, m/s); a policy planned in wind
        takes ζ (N, 6), ζ6 the wind's direction relative to the target's heading (rad).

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
        return self.commands[pick_from_cdf(dist, rng.random(dist.shape[0]))]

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
        *,
        wind: tuple[float, float] = (0.0, 0.0),
        rng: np.random.Generator | None = None,
    ) -> NDArray[np.float64]:
        """Roll commands (rad) from world states: UAV (x, y, ψ_a, φ), target (x, y, ψ_g, v).

        With a wind estimate (w1, w2) m/s (the direction it blows to): a policy planned in wind
        (``[wind] speed`` > 0) takes the true ground-frame ζ of eqs (9)–(10) and the wind's
        direction relative to the target's heading as ζ6 (its speed is the policy's W; a
        library picks the policy by speed, :class:`PolicyLibrary`); a windless policy replaces
        the target's heading and speed by their apparent values (eqs 28–29) before eqs
        (9)–(10), as the paper does. A game policy draws its command from γ with ``rng``.
        """
        u = as_rows(uav_state, 4, "uav_state")
        t = as_rows(target_state, 4, "target_state").copy()
        if u.shape[0] != t.shape[0]:
            raise ValueError(f"uav_state has {u.shape[0]} rows, target_state {t.shape[0]}")
        w = as_vector(wind, "wind", 2)
        if self.config.has_wind:
            zeta6 = relative_wind_direction(t[:, 2], (float(w[0]), float(w[1])))
            zeta = np.column_stack([relative_state(u, t), zeta6])
        else:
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
        out = {
            f"{np.degrees(c):+.0f}": float(counts[k] / total) for k, c in enumerate(self.commands)
        }
        if self.game is not None:
            out["mixed"] = float(counts[MIXED] / total)
        return out

    # -- files ---------------------------------------------------------------------------------

    def export(
        self,
        path: str | os.PathLike[str],
        *,
        format: str = "bin",
        all_stages: bool = False,
        values: bool = False,
    ) -> ExportReport:
        """Writes the policy for the aircraft (see :func:`uavtrack.policy.export_policy`)."""
        return export_policy(self, path, format=format, all_stages=all_stages, values=values)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the policy to ``path`` (.npz) atomically: a temporary file, then a rename."""
        return write_policy(self, path)

    def __repr__(self) -> str:
        kind = "γ*" if self.game is not None else "μ*"
        return (
            f"Policy({kind}, config={self.config.name!r}, seed={self.seed}, "
            f"states={self.config.n_states:,}, stages={list(self.stages)})"
        )
