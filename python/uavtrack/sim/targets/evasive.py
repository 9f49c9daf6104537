"""The evasive target: κ*_0 of a solved game policy γ* (eqs 17–18), played at the relative
state it sees (the true UAV and target states, eqs 9–10), its action drawn from the mixed
strategy where the equilibrium is mixed; eq. (4) with the game's (ω, a) held T seconds."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uavtrack import model
from uavtrack._utils.fields import check_arg, interval
from uavtrack._utils.sampling import pick_from_cdf
from uavtrack.sim._checks import check_grid, rng_list, whole_steps
from uavtrack.sim.targets.base import TargetBatch, TargetModel, zoh_states

if TYPE_CHECKING:
    from uavtrack.policy import Policy

__all__ = ["EvasiveTarget"]

_INITIAL_SPEED = interval(ge=0, unit="m/s")

Array = NDArray[np.float64]


class _EvasiveBatch(TargetBatch):
    def __init__(
        self,
        track: Array,
        hold_steps: int,
        policy: Policy,
        period: float,
        rngs: list[np.random.Generator],
    ) -> None:
        super().__init__(track, hold_steps=hold_steps)
        self.policy, self.period, self.rngs = policy, period, rngs
        self.actions_taken: list[Array] = []

    def advance(self, i: int, uav: Array) -> None:
        h = self.hold_steps
        assert h is not None
        n = self.track.shape[1]
        if i >= n - 1:
            return
        now = self.track[:, i]
        zeta = model.relative_state(uav, now)
        actions, probs = self.policy.target_strategy(zeta)
        pick = pick_from_cdf(probs, np.array([rng.random() for rng in self.rngs]))
        chosen = actions[np.arange(len(pick)), pick]
        self.actions_taken.append(chosen)
        cfg = self.policy.config
        inner = zoh_states(
            now,
            chosen[:, 0],
            chosen[:, 1],
            period=self.period,
            max_speed=cfg.target.max_speed,
            n_out=h,
        )
        m = min(h, n - 1 - i)
        self.track[:, i + 1 : i + 1 + m] = inner[:, :m]


class EvasiveTarget(TargetModel):
    """A target that plays κ*_0 of the game policy ``policy`` (γ*, Section 2).

    Every T seconds it looks up κ*_0 at q(ζ) for the true relative state (no wind transform:
    the target drives on the ground) and draws its action (ω, a) from D(v) with the
    equilibrium probabilities; eq. (4) holds it for ``period`` = T seconds, the speed stays in
    the game's W. Each run starts at the origin with a uniform heading and a speed drawn from
    the grid speeds in ``initial_speed`` (m/s).
    """

    name = "evasive"

    def __init__(self, policy: Policy, *, initial_speed: tuple[float, float] = (4.0, 10.0)) -> None:
        if not getattr(policy, "is_game", False):
            raise ValueError(
                "EvasiveTarget: policy must be a game policy γ* (model = 'game'); "
                "a stochastic policy has no target strategy"
            )
        self.policy = policy
        self.period = policy.config.solver.period
        speeds = policy.config.grid.speed.values()
        lo, hi = check_arg("initial_speed", initial_speed, _INITIAL_SPEED)
        self.speeds = speeds[(speeds >= lo - 1e-9) & (speeds <= hi + 1e-9)]
        if self.speeds.size == 0:
            raise ValueError(
                f"initial_speed = {initial_speed!r}: no grid speed of W {list(speeds)} lies in it"
            )

    def describe(self) -> str:
        c = self.policy.config
        return (
            f"evasive (κ* of {c.name}, v̄ {c.target.max_speed:g} m/s, "
            f"ω̄ {c.target.max_turn_rate_deg:g} deg/s)"
        )

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = rng_list(rngs)
        check_grid(n, log_dt)
        h = whole_steps(self.period, log_dt, "target hold T")
        track = np.full((len(rngs), n, 4), np.nan)
        for r, rng in enumerate(rngs):
            psi = float(rng.uniform(0.0, 2 * math.pi))
            track[r, 0] = (0.0, 0.0, psi, float(rng.choice(self.speeds)))
        return _EvasiveBatch(track, h, self.policy, self.period, rngs)
