"""Controllers: roll-command laws the closed loop applies every ``period`` seconds.

- :class:`PolicyController`: a solved policy μ* or γ* flown in receding horizon (Section 4.1).
- The baselines the optimal policies are compared with, what a user would otherwise fly:

  - :class:`LGVF`: Lyapunov guidance vector field standoff tracking (Frew, Lawrence & Morris,
    JGCD 2008; PAPER_NOTES.md), counter-clockwise so the target stays on the UAV's left as
    this gimbal needs. With the UAV's position relative to the target (x_r, y_r), range r and
    standoff radius r_d, the field is
    f = −1/(r(r² + r_d²))·[(r² − r_d²)x_r + 2 r r_d y_r, (r² − r_d²)y_r − 2 r r_d x_r];
    the desired air velocity is α·f/|f| + v_t − ŵ with α chosen so that its norm is the
    airspeed s (the target velocity v_t added, the airspeed held, the wind estimate ŵ
    removed). Its direction θ_d gives the heading-rate command ω = k·wrap(θ_d − ψ) + θ̇_d (θ̇_d
    by a finite difference along the current relative motion) and the roll command
    φ = −atan(s·ω/α_g), limited to ±``max_roll_deg`` and, from one decision to the next, to
    ``max_roll_rate_deg``. It runs every ``period`` = 0.2 s with continuous roll commands, as
    an autopilot would.
  - :class:`ConstantBank`: a constant-bank orbit, r = ``bank_deg`` always (open loop).

The standoff sweep that chose :data:`DEFAULT_STANDOFF` is :func:`uavtrack.sim.baselines.
standoff_sweep`.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from uavtrack import model
from uavtrack._utils.angles import wrap_angle
from uavtrack._utils.fields import check_arg, choice, number
from uavtrack._utils.sampling import pick_from_cdf
from uavtrack.config import Config
from uavtrack.policy import Policy
from uavtrack.sim._checks import SECONDS

__all__ = [
    "DEFAULT_STANDOFF",
    "LGVF",
    "ROLL_STATES",
    "ConstantBank",
    "Controller",
    "ControllerInput",
    "PolicyController",
    "apparent_rows",
    "as_controller",
]

Array = NDArray[np.float64]



@dataclass(frozen=True)
class ControllerInput:
    """What a controller gets at a decision: time ``t`` (s); ``uav`` (N, 4) = (x, y, ψ_a, φ),
    its own state (air heading, actual roll); ``last_command`` (N,) rad; ``target`` (N, 4) =
    (x, y, ψ_g, v) as observed; ``wind`` (N, 2) its wind estimate (m/s, blowing to); the
    nominal ``airspeed`` and ``gravity``."""

    t: float
    uav: Array
    last_command: Array
    target: Array
    wind: Array
    airspeed: float
    gravity: float


class Controller(ABC):
    """A roll-command law applied every ``period`` seconds (a whole multiple of the sampling
    interval). :meth:`reset` hands it one generator per run before the first decision."""

    name: str = "controller"
    period: float = 2.0
    config: Config | None = None

    def reset(self, rngs: Sequence[np.random.Generator]) -> None:  # noqa: B027
        """Called once per batch with the runs' controller streams."""

    @abstractmethod
    def __call__(self, inp: ControllerInput) -> Array:
        """Roll commands (N,), rad."""

    def describe(self) -> str:
        """A one-line description."""
        return self.name


def apparent_rows(target: Array, wind: Array) -> Array:
    """Eqs (28)–(29) row by row: target states (N, 4) with heading and speed replaced by the
    apparent ones in the winds (N, 2)."""
    t = target.copy()
    vx = t[:, 3] * np.cos(t[:, 2]) - wind[:, 0]
    vy = t[:, 3] * np.sin(t[:, 2]) - wind[:, 1]
    t[:, 2] = np.arctan2(vy, vx)
    t[:, 3] = np.hypot(vx, vy)
    return t


ROLL_STATES: tuple[str, ...] = ("measured", "command")
"""Accepted values of :attr:`PolicyController.roll_state`."""

_ROLL_STATE = choice(ROLL_STATES)


class PolicyController(Controller):
    """A solved policy flown in receding horizon (Section 4.1): r_k = μ*_0(q(ζ)), or
    r_k ~ γ*_0(q(ζ)) drawn with the run's controller stream, every T seconds, with ζ from
    eqs (9)–(10) after eqs (28)–(29) with the wind estimate. ``roll_state``: ζ4 is the measured
    roll (``"measured"``, the paper's φ) or the last command (``"command"``)."""

    def __init__(self, policy: Policy, *, roll_state: str = "measured",
                 name: str | None = None) -> None:
        if not isinstance(policy, Policy):
            raise ValueError(f"policy: {type(policy).__name__}; expected a uavtrack Policy")
        self.policy, self.roll_state = policy, check_arg("roll_state", roll_state, _ROLL_STATE)
        self.config = policy.config
        self.period = policy.config.solver.period
        self.name = name or ("γ*" if policy.is_game else "μ*")
        self.rngs: list[np.random.Generator] = []

    def describe(self) -> str:
        c = self.policy.config
        return f"{self.name} ({c.name}, {c.n_states:,} states, K = {c.solver.horizon})"

    def reset(self, rngs: Sequence[np.random.Generator]) -> None:
        self.rngs = list(rngs)

    def __call__(self, inp: ControllerInput) -> Array:
        uav = inp.uav.copy()
        if self.roll_state == "command":
            uav[:, 3] = inp.last_command
        zeta = model.relative_state(uav, apparent_rows(inp.target, inp.wind))
        if not self.policy.is_game:
            return np.asarray(self.policy.query(zeta), dtype=np.float64)
        dist = np.asarray(self.policy.query(zeta))
        u = np.array([self.rngs[r].random() for r in range(dist.shape[0])])
        return self.policy.commands[pick_from_cdf(dist, u)]


def as_controller(obj: Controller | Policy) -> Controller:
    """A :class:`Controller` for a controller or a policy (wrapped in :class:`PolicyController`)."""
    if isinstance(obj, Controller):
        return obj
    if isinstance(obj, Policy):
        return PolicyController(obj)
    raise ValueError(f"controller: {type(obj).__name__}; expected a Controller or a Policy")


# ------------------------------------------------------------------------------------------------
# Baselines

DEFAULT_STANDOFF = 100.0
"""LGVF standoff radius r_d (m) chosen by the sweep of docs/evaluation.md (stochastic target,
no wind): the radius of :data:`uavtrack.sim.baselines.DEFAULT_RADII` with the lowest mean cost
g."""

_STANDOFF = number(gt=0, unit="m")
_GAIN = number(gt=0, unit="1/s")
_MAX_ROLL = number(gt=0, lt=90, unit="deg")
_MAX_ROLL_RATE = number(gt=0, unit="deg/s")
_BANK = number(gt=-90, lt=90, unit="deg")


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
        self.standoff = check_arg("standoff", standoff, _STANDOFF)
        self.period = check_arg("period", period, SECONDS)
        self.gain = check_arg("gain", gain, _GAIN)
        max_roll_deg = check_arg("max_roll_deg", max_roll_deg, _MAX_ROLL)
        max_roll_rate_deg = check_arg("max_roll_rate_deg", max_roll_rate_deg, _MAX_ROLL_RATE)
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
        rate_d = wrap_angle(ahead - theta_d) / h
        omega = self.gain * wrap_angle(theta_d - uav[:, 2]) + rate_d
        phi = -np.arctan(s * omega / g)
        phi = np.clip(phi, -self.max_roll, self.max_roll)
        last = inp.last_command
        return np.clip(phi, last - self.max_step, last + self.max_step)


class ConstantBank(Controller):
    """A constant-bank orbit: the roll command ``bank_deg`` (negative: a left, counter-clockwise
    turn) at every decision, whatever the target does."""

    def __init__(self, bank_deg: float = -15.0, *, period: float = 2.0) -> None:
        bank_deg = check_arg("bank_deg", bank_deg, _BANK)
        self.period = check_arg("period", period, SECONDS)
        self.bank = math.radians(bank_deg)
        self.name = f"orbit {bank_deg:+g}°"

    def describe(self) -> str:
        return f"constant-bank orbit (roll command {math.degrees(self.bank):+g} deg)"

    def __call__(self, inp: ControllerInput) -> np.ndarray:
        return np.full(inp.uav.shape[0], self.bank)
