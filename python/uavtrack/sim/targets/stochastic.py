"""The paper's stochastic target (Section 3.3): every T seconds an acceleration a ~ N(0, σ_a²)
and a turn rate ω ~ N(0, h²(v/v̄)) saturated to the minimum turn radius, drawn by the same
sampler the solver uses (:func:`uavtrack.model.sample_target`), held over the period with
eq. (4) integrated exactly."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from uavtrack import model
from uavtrack._utils.fields import check_arg, interval
from uavtrack.config import DEFAULT_PRESET, Config, load_preset
from uavtrack.sim._checks import check_grid, rng_list, whole_steps
from uavtrack.sim.targets.base import TargetBatch, TargetModel, zoh_states

__all__ = ["StochasticTarget"]

_INITIAL_SPEED = interval(ge=0, le="target.max_speed", unit="m/s")


class StochasticTarget(TargetModel):
    """The paper's stochastic target (Section 3.3), drawn by the solver's own sampler.

    ``config`` supplies σ_a, v̄, h (σ̄, σ_f, ν1, ν2), ϱ and the hold T; the default is the
    default preset (:data:`uavtrack.config.DEFAULT_PRESET`; Table 4: v̄ = 18 m/s). Each run
    starts at the origin with a uniform heading and a speed uniform on ``initial_speed`` (m/s).
    """

    name = "stochastic"

    def __init__(
        self, config: Config | None = None, *, initial_speed: tuple[float, float] = (4.0, 12.0)
    ) -> None:
        self.config = load_preset(DEFAULT_PRESET) if config is None else config
        self.initial_speed: tuple[float, float] = check_arg(
            "initial_speed",
            initial_speed,
            _INITIAL_SPEED,
            {"target.max_speed": self.config.target.max_speed},
        )

    def describe(self) -> str:
        t = self.config.target
        return (
            f"stochastic (Section 3.3: σ_a {t.accel_std:g} m/s², v̄ {t.max_speed:g} m/s, "
            f"ϱ {t.min_turn_radius:g} m, T {self.config.solver.period:g} s)"
        )

    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        rngs = rng_list(rngs)
        check_grid(n, log_dt)
        period = self.config.solver.period
        h = whole_steps(period, log_dt, "target hold T")
        holds = -(-(n - 1) // h)
        vmax = self.config.target.max_speed
        track = np.empty((len(rngs), n, 4))
        for r, rng in enumerate(rngs):
            start = np.empty((holds, 4))
            omega = np.empty(holds)
            accel = np.empty(holds)
            x, y = 0.0, 0.0
            psi = float(rng.uniform(0.0, 2 * math.pi))
            v = float(rng.uniform(*self.initial_speed))
            for k in range(holds):
                start[k] = (x, y, psi, v)
                d = model.sample_target([v], self.config, seed=int(rng.integers(0, 2**63)))
                omega[k], accel[k] = d["turn_rate"][0], d["accel"][0]
                c, s = math.cos(psi), math.sin(psi)
                dx, dy = float(d["dx"][0]), float(d["dy"][0])
                x, y = x + c * dx - s * dy, y + s * dx + c * dy
                psi, v = psi + float(d["dpsi"][0]), float(d["v_next"][0])
            inner = zoh_states(start, omega, accel, period=period, max_speed=vmax, n_out=h).reshape(
                holds * h, 4
            )
            track[r, 0] = start[0]
            track[r, 1:] = inner[: n - 1]
        return TargetBatch(track)
