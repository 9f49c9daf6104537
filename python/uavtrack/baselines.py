"""Baselines the optimal policies are compared with: what a user would otherwise fly.

- :class:`LGVF`: Lyapunov guidance vector field standoff tracking (Frew, Lawrence & Morris,
  JGCD 2008; PAPER_NOTES.md), counter-clockwise so the target stays on the UAV's left as this
  gimbal needs. With the UAV's position relative to the target (x_r, y_r), range r and
  standoff radius r_d, the field is
  f = −1/(r(r² + r_d²))·[(r² − r_d²)x_r + 2 r r_d y_r, (r² − r_d²)y_r − 2 r r_d x_r];
  the desired air velocity is α·f/|f| + v_t − ŵ with α chosen so that its norm is the airspeed
  s (the target velocity v_t added, the airspeed held, the wind estimate ŵ removed). Its
  direction θ_d gives the heading-rate command ω = k·wrap(θ_d − ψ) + θ̇_d (θ̇_d by a finite
  difference along the current relative motion) and the roll command φ = −atan(s·ω/α_g),
  limited to ±``max_roll_deg`` and, from one decision to the next, to ``max_roll_rate_deg``.
  It runs every ``period`` = 0.2 s with continuous roll commands, as an autopilot would.
- :class:`ConstantBank`: a constant-bank orbit, r = ``bank_deg`` always (open loop).
- :func:`standoff_sweep`: the LGVF standoff radius that minimizes the mean cost g (the metric
  the policies minimize) over a sweep of radii; :data:`DEFAULT_STANDOFF` is the result of the
  sweep documented in docs/evaluation.md.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from uavtrack.config import Config
from uavtrack.metrics import aggregate
from uavtrack.sim import Controller, ControllerInput, Scenario, simulate_batch
from uavtrack.targets import StochasticTarget, TargetModel

__all__ = [
    "DEFAULT_RADII",
    "DEFAULT_STANDOFF",
    "LGVF",
    "SWEEP_SEED",
    "ConstantBank",
    "SweepResult",
    "standoff_sweep",
]

DEFAULT_STANDOFF = 100.0
"""LGVF standoff radius r_d (m) chosen by the sweep of docs/evaluation.md (stochastic target,
no wind): the radius of :data:`DEFAULT_RADII` with the lowest mean cost g."""
DEFAULT_RADII: tuple[float, ...] = (60.0, 80.0, 100.0, 120.0, 140.0, 160.0, 180.0, 200.0,
                                    240.0)
"""Standoff radii (m) of the default sweep."""
SWEEP_SEED = 7919
"""Seed of the sweep's runs: not the evaluation's default seed, so the radius is not chosen on
the runs it is then scored on."""


def _wrap(a: np.ndarray) -> np.ndarray:
    return (a + np.pi) % (2 * np.pi) - np.pi


class LGVF(Controller):
    """Lyapunov guidance vector field standoff tracking (see the module notes)."""

    def __init__(
        self,
        standoff: float = DEFAULT_STANDOFF,
        *,
        period: float = 0.2,
        gain: float = 0.5,
        max_roll_deg: float = 30.0,
        max_roll_rate_deg: float = 25.0,
        config: Config | None = None,
    ) -> None:
        for name, v in (("standoff", standoff), ("period", period), ("gain", gain),
                        ("max_roll_deg", max_roll_deg), ("max_roll_rate_deg", max_roll_rate_deg)):
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v) \
                    or v <= 0:
                raise ValueError(f"{name} = {v!r}: expected a finite number > 0")
        if max_roll_deg >= 90:
            raise ValueError(f"max_roll_deg = {max_roll_deg!r}: expected less than 90")
        self.standoff, self.period, self.gain = float(standoff), float(period), float(gain)
        self.max_roll = math.radians(max_roll_deg)
        self.max_step = math.radians(max_roll_rate_deg) * self.period
        self.config = config
        self.name = f"LGVF {self.standoff:g} m"

    def describe(self) -> str:
        return (f"LGVF standoff tracking (r_d {self.standoff:g} m, k {self.gain:g} 1/s, every "
                f"{self.period:g} s, ±{math.degrees(self.max_roll):g} deg)")

    def heading(self, rel: np.ndarray, c: np.ndarray, s: float) -> np.ndarray:
        """Desired air heading θ_d (rad) at relative positions ``rel`` (N, 2) with the target
        velocity minus the wind estimate ``c`` (N, 2) and airspeed ``s``."""
        xr, yr = rel[:, 0], rel[:, 1]
        r = np.maximum(np.hypot(xr, yr), 1e-6)
        rd = self.standoff
        k = -1.0 / (r * (r * r + rd * rd))
        fx = k * ((r * r - rd * rd) * xr + 2 * r * rd * yr)
        fy = k * ((r * r - rd * rd) * yr - 2 * r * rd * xr)
        norm = np.maximum(np.hypot(fx, fy), 1e-12)
        ux, uy = fx / norm, fy / norm
        b = ux * c[:, 0] + uy * c[:, 1]
        disc = b * b - (c[:, 0] ** 2 + c[:, 1] ** 2) + s * s
        alpha = -b + np.sqrt(np.maximum(disc, 0.0))
        return np.arctan2(alpha * uy + c[:, 1], alpha * ux + c[:, 0])

    def __call__(self, inp: ControllerInput) -> np.ndarray:
        s, g = inp.airspeed, inp.gravity
        uav, tgt, w = inp.uav, inp.target, inp.wind
        vt = np.column_stack([tgt[:, 3] * np.cos(tgt[:, 2]), tgt[:, 3] * np.sin(tgt[:, 2])])
        c = vt - w
        rel = uav[:, :2] - tgt[:, :2]
        theta_d = self.heading(rel, c, s)
        ground = np.column_stack([s * np.cos(uav[:, 2]), s * np.sin(uav[:, 2])]) + w
        h = 0.1
        ahead = self.heading(rel + h * (ground - vt), c, s)
        rate_d = _wrap(ahead - theta_d) / h
        omega = self.gain * _wrap(theta_d - uav[:, 2]) + rate_d
        phi = -np.arctan(s * omega / g)
        phi = np.clip(phi, -self.max_roll, self.max_roll)
        last = inp.last_command
        return np.clip(phi, last - self.max_step, last + self.max_step)


class ConstantBank(Controller):
    """A constant-bank orbit: the roll command ``bank_deg`` (negative: a left, counter-clockwise
    turn) at every decision, whatever the target does."""

    def __init__(self, bank_deg: float = -15.0, *, period: float = 2.0) -> None:
        if isinstance(bank_deg, bool) or not isinstance(bank_deg, int | float) or \
                not math.isfinite(bank_deg) or abs(bank_deg) >= 90:
            raise ValueError(f"bank_deg = {bank_deg!r}: expected a finite angle in (-90, 90)")
        if not (isinstance(period, int | float) and math.isfinite(period) and period > 0):
            raise ValueError(f"period = {period!r}: expected a positive number of seconds")
        self.bank = math.radians(bank_deg)
        self.period = float(period)
        self.name = f"orbit {bank_deg:+g}°"

    def describe(self) -> str:
        return f"constant-bank orbit (roll command {math.degrees(self.bank):+g} deg)"

    def __call__(self, inp: ControllerInput) -> np.ndarray:
        return np.full(inp.uav.shape[0], self.bank)


@dataclass(frozen=True)
class SweepResult:
    """The standoff sweep: per radius (m) the mean and standard deviation over runs of the mean
    cost g, and the chosen radius."""

    radii: tuple[float, ...]
    g_mean: tuple[float, ...]
    g_sd: tuple[float, ...]
    best: float
    runs: int
    minutes: float
    seed: int

    def table(self) -> str:
        """A text table of the sweep."""
        lines = [f"LGVF standoff sweep ({self.runs} runs × {self.minutes:g} min, seed "
                 f"{self.seed}): mean g per standoff radius",
                 f"{'r_d (m)':>8}  {'avg g':>8}  {'sd':>7}"]
        for r, m, s in zip(self.radii, self.g_mean, self.g_sd, strict=True):
            mark = "  ← chosen" if r == self.best else ""
            lines.append(f"{r:8g}  {m:8.3f}  {s:7.3f}{mark}")
        return "\n".join(lines)


def standoff_sweep(
    target: TargetModel | None = None,
    radii: Sequence[float] = DEFAULT_RADII,
    *,
    runs: int = 8,
    minutes: float = 15.0,
    seed: int = SWEEP_SEED,
    scenario: Scenario | None = None,
    progress: Callable[[float], None] | None = None,
) -> SweepResult:
    """Flies :class:`LGVF` with each radius on the same ``runs`` runs of ``seed`` (default: the
    stochastic target, no wind) for ``scenario``'s warm-up (default 60 s) plus ``minutes``, and
    picks the radius with the lowest mean over runs of the mean cost g."""
    rs = [float(r) for r in radii]
    if not rs or any(not math.isfinite(r) or r <= 0 for r in rs):
        raise ValueError(f"radii = {radii!r}: expected positive radii (m)")
    if isinstance(runs, bool) or not isinstance(runs, int) or runs < 1:
        raise ValueError(f"runs = {runs!r}: expected an integer >= 1")
    if not (isinstance(minutes, int | float) and math.isfinite(minutes) and minutes > 0):
        raise ValueError(f"minutes = {minutes!r}: expected a positive number")
    tgt = StochasticTarget() if target is None else target
    base = scenario if scenario is not None else Scenario(duration=60.0 + 60.0 * minutes)
    sc = base.with_(duration=base.warmup + 60.0 * float(minutes))
    means, sds = [], []
    for k, r in enumerate(rs):
        def part(f: float, k: int = k) -> None:
            if progress is not None:
                progress((k + f) / len(rs))
        trajs = simulate_batch(LGVF(r), tgt, sc, seed=seed, runs=runs, progress=part)
        m, s = aggregate([t.metrics() for t in trajs], "g_mean")
        means.append(m)
        sds.append(s)
    best = rs[int(np.argmin(means))]
    return SweepResult(tuple(rs), tuple(means), tuple(sds), best, runs,
                       (sc.duration - sc.warmup) / 60.0, seed)
