"""Closed-loop simulation: a controller flies the UAV after a ground target (Section 4.1).

The receding-horizon loop applies the controller every ``period`` seconds (μ*_0 or γ*_0 every T,
Section 4.1); between decisions the UAV is integrated in continuous time on a fine step ``dt``
with a truth model richer than the planning models (:class:`TruthModel`): a second-order roll
autopilot with dead time, a roll-rate limit and roll turbulence, a fluctuating airspeed, steady
wind and optional gusts; the ground velocity is the air velocity plus the wind. A pan-tilt gimbal
(:class:`Gimbal`) with the pan limits and field of regard of Section 4.1 points the camera. The
controller sees the target through :class:`uavtrack.targets.Observation` and the wind through
its estimate (the true steady wind plus a settable error), which a policy uses in eqs (28)–(29).

Everything random is seeded: run ``r`` of seed ``s`` draws from its own streams
(:func:`run_streams`), so a run is the same whether simulated alone or in a batch, and the
same (seed, run) gives every controller the same target track, start and disturbances.

Integration (per step ``dt``): the roll autopilot is linear, φ̈ = ω_n²(r − φ) − 2ζω_n φ̇, and is
advanced by its exact discretization, then the roll rate is clipped to the limit; the heading
follows ψ̇ = −(α_g/s)·tan φ by the trapezoid rule and the position moves along the resulting arc
(as in the Section 3.2 sampler), plus the wind times ``dt``. Disturbances are Ornstein–Uhlenbeck
processes held over each step. Recorded samples are every ``log_dt`` seconds.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import model
from uavtrack.config import Config, load_preset
from uavtrack.metrics import Metrics, compute_metrics
from uavtrack.policy import Policy
from uavtrack.targets import Observation, TargetModel, _steps, write_text_atomic

if TYPE_CHECKING:
    import os

__all__ = [
    "CAMERA_HALF_FOV_DEG",
    "DEFAULT_DT",
    "DEFAULT_LOG_DT",
    "RUN_CSV_COLUMNS",
    "STREAMS",
    "TILT_LIMITS_DEG",
    "Controller",
    "ControllerInput",
    "Gimbal",
    "PolicyController",
    "Scenario",
    "Trajectory",
    "TruthModel",
    "as_controller",
    "fly",
    "run_streams",
    "simulate",
    "simulate_batch",
]

Array = NDArray[np.float64]

DEFAULT_DT = 0.01
"""Integration step of the truth model, s (the Section 3.2 library's step)."""
DEFAULT_LOG_DT = 0.1
"""Sampling interval of the recorded trajectory (and of the metrics), s."""

CAMERA_HALF_FOV_DEG: tuple[float, float] = (17.0, 13.0)
"""Assumed half-angles of the camera's field of view (horizontal, vertical), deg. The paper
gives no optics; the horizontal 17° is what its numbers imply (the field of regard
[−152°, 32°] is the pan range [−135°, 15°] widened by 17° on each side), the vertical one is a
4:3 sensor's (atan(0.75·tan 17°) ≈ 12.9°)."""

TILT_LIMITS_DEG: tuple[float, float] = (0.0, 90.0)
"""Assumed tilt range of the gimbal, deg below the body's x–y plane: from level to straight
down (the paper: the tilt limits leave no blind spot looking down)."""

STREAMS: tuple[str, ...] = ("target", "start", "truth", "observation", "controller", "wind")
"""The named random streams of a run (see :func:`run_streams`)."""


def run_streams(seed: int, run: int) -> dict[str, np.random.Generator]:
    """The random generators of run ``run`` of seed ``seed``, one per name in :data:`STREAMS`
    (``SeedSequence(seed, spawn_key=(run, k))``)."""
    for name, v in (("seed", seed), ("run", run)):
        if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < 0:
            raise ValueError(f"{name} = {v!r}: expected an integer >= 0")
    return {name: np.random.default_rng(np.random.SeedSequence(int(seed),
                                                               spawn_key=(int(run), k)))
            for k, name in enumerate(STREAMS)}


def _positive(name: str, v: Any, *, zero: bool = False) -> float:
    ok = isinstance(v, int | float | np.floating) and not isinstance(v, bool) and \
        math.isfinite(v) and (v >= 0 if zero else v > 0)
    if not ok:
        raise ValueError(f"{name} = {v!r}: expected a finite number {'>=' if zero else '>'} 0")
    return float(v)


def _pair(name: str, v: Any) -> tuple[float, float]:
    try:
        a = np.asarray(v, dtype=np.float64)
    except (TypeError, ValueError):
        a = np.zeros(0)
    if a.shape != (2,) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} = {v!r}: expected two finite numbers")
    return (float(a[0]), float(a[1]))


# ------------------------------------------------------------------------------------------------
# Truth model and gimbal

ROLL_MODELS: tuple[str, ...] = ("second-order", "first-order")
"""Accepted values of :attr:`TruthModel.roll_model`."""


@dataclass(frozen=True)
class TruthModel:
    """The simulated aircraft (units: rad/s, s, deg, deg/s, m/s).

    ``roll_model`` ``"second-order"``: φ̈ = ω_n²(r − φ) − 2ζω_n φ̇ with ``natural_frequency`` ω_n
    and ``damping`` ζ (the middle of the Section 3.2 library's ranges: it settles in about
    T = 2 s), the command applied ``dead_time`` after it is issued, |φ̇| limited to
    ``roll_rate_limit_deg`` (None: no limit). ``"first-order"``: φ̇ = −α_φ(φ − r) with the
    config's α_φ (the game's planning model). Roll turbulence: an Ornstein–Uhlenbeck
    perturbation of the roll (``roll_noise_deg``, ``roll_noise_tau``). Airspeed: s̄ (config)
    plus an OU fluctuation (``airspeed_std`` = σ_s of Table 5, ``airspeed_tau``). Gusts: an OU
    wind perturbation per axis (``gust_std``, ``gust_tau``) on top of the scenario's steady wind.
    """

    roll_model: str = "second-order"
    natural_frequency: float = 3.0
    damping: float = 0.75
    dead_time: float = 0.1
    roll_rate_limit_deg: float | None = 25.0
    roll_noise_deg: float = 0.5
    roll_noise_tau: float = 0.3
    airspeed_std: float = 0.8
    airspeed_tau: float = 2.0
    gust_std: float = 0.0
    gust_tau: float = 10.0

    def __post_init__(self) -> None:
        if self.roll_model not in ROLL_MODELS:
            raise ValueError(f"roll_model = {self.roll_model!r}: expected one of "
                             f"{', '.join(ROLL_MODELS)}")
        for k in ("natural_frequency", "damping", "roll_noise_tau", "airspeed_tau", "gust_tau"):
            _positive(k, getattr(self, k))
        for k in ("dead_time", "roll_noise_deg", "airspeed_std", "gust_std"):
            _positive(k, getattr(self, k), zero=True)
        if self.roll_rate_limit_deg is not None:
            _positive("roll_rate_limit_deg", self.roll_rate_limit_deg)

    @classmethod
    def planning(cls) -> TruthModel:
        """The game's planning model (eq. 1): first-order roll, constant airspeed, no dead time,
        rate limit, turbulence or gusts."""
        return cls(roll_model="first-order", dead_time=0.0, roll_rate_limit_deg=None,
                   roll_noise_deg=0.0, airspeed_std=0.0, gust_std=0.0)

    def describe(self) -> str:
        """A one-line summary."""
        if self.roll_model == "first-order":
            roll = "first-order roll"
        else:
            roll = (f"2nd-order roll (ω_n {self.natural_frequency:g} rad/s, ζ {self.damping:g})")
        lim = "no rate limit" if self.roll_rate_limit_deg is None else \
            f"≤ {self.roll_rate_limit_deg:g} deg/s"
        return (f"{roll}, dead time {self.dead_time:g} s, {lim}, roll noise "
                f"{self.roll_noise_deg:g} deg, airspeed σ {self.airspeed_std:g} m/s, gusts σ "
                f"{self.gust_std:g} m/s")


def _expm2(a: Array) -> Array:
    """exp(A) of a 2 × 2 matrix (scaling and squaring of the Taylor series)."""
    k = max(0, math.ceil(math.log2(max(float(np.abs(a).sum()), 1e-300))) + 1)
    m = a / 2.0**k
    out, term = np.eye(2), np.eye(2)
    for i in range(1, 20):
        term = term @ m / i
        out = out + term
    for _ in range(k):
        out = out @ out
    return out


class _Aircraft:
    """The truth model's state for N runs and its integration over whole steps."""

    def __init__(self, truth: TruthModel, config: Config, dt: float, uav: Array,
                 rngs: list[np.random.Generator]) -> None:
        self.truth, self.dt = truth, dt
        u = config.uav
        self.airspeed, self.gravity = u.airspeed, u.gravity
        n = uav.shape[0]
        self.x, self.y = uav[:, 0].copy(), uav[:, 1].copy()
        self.psi, self.phi = uav[:, 2].copy(), uav[:, 3].copy()
        self.p = np.zeros(n)
        self.rngs = rngs
        if truth.roll_model == "second-order":
            w, z = truth.natural_frequency, truth.damping
            self.f = _expm2(np.array([[0.0, 1.0], [-w * w, -2 * z * w]]) * dt)
        else:
            self.alpha = u.roll_rate
            self.f1 = math.exp(-u.roll_rate * dt)
        self.delay = round(truth.dead_time / dt)
        lim = truth.roll_rate_limit_deg
        self.pmax = None if lim is None or truth.roll_model == "first-order" else \
            math.radians(lim)
        sig = np.array([math.radians(truth.roll_noise_deg), truth.airspeed_std,
                        truth.gust_std, truth.gust_std])
        tau = np.array([truth.roll_noise_tau, truth.airspeed_tau, truth.gust_tau,
                        truth.gust_tau])
        self.ou_a = np.exp(-dt / tau)
        self.ou_b = sig * np.sqrt(1.0 - self.ou_a**2)
        self.noisy = bool(np.any(sig > 0))
        self.ou = np.stack([rng.standard_normal(4) for rng in rngs]) * sig if self.noisy else \
            np.zeros((n, 4))
        self.r_old = np.zeros(n)
        self.r_new = np.zeros(n)
        self.since = 10**9

    def command(self, r: Array) -> None:
        """A new roll command, applied ``dead_time`` from now."""
        self.r_old = self.r_new if self.since >= self.delay else self.r_old
        self.r_new = np.asarray(r, dtype=np.float64).copy()
        self.since = 0

    @property
    def roll(self) -> Array:
        """The actual roll (autopilot response plus turbulence), rad."""
        return self.phi + self.ou[:, 0]

    def state(self) -> Array:
        """(N, 4): x, y, ψ (air heading), φ (actual roll)."""
        return np.column_stack([self.x, self.y, self.psi, self.roll])

    def _powers(self, steps: int) -> Array:
        """Φ^j for j = 0 … steps (steps + 1, 2, 2), cached."""
        have = getattr(self, "_pw", None)
        if have is None or have.shape[0] < steps + 1:
            pw = np.empty((max(steps, 1) + 1, 2, 2))
            pw[0] = np.eye(2)
            for j in range(1, pw.shape[0]):
                pw[j] = pw[j - 1] @ self.f
            self._pw = have = pw
        return have[: steps + 1]

    def _roll_phase(self, phi: Array, p: Array, r: Array, steps: int) -> tuple[Array, Array]:
        """The roll and roll rate after each of ``steps`` steps with the command ``r`` held:
        the exact response, then, in runs where it would pass the rate limit, step by step."""
        e0 = phi - r
        if self.truth.roll_model == "first-order":
            e = e0[:, None] * self.f1 ** np.arange(1, steps + 1)[None, :]
            return r[:, None] + e, -self.alpha * e
        pw = self._powers(steps)[1:]
        e = e0[:, None] * pw[None, :, 0, 0] + p[:, None] * pw[None, :, 0, 1]
        pr = e0[:, None] * pw[None, :, 1, 0] + p[:, None] * pw[None, :, 1, 1]
        phis, rates = r[:, None] + e, pr
        if self.pmax is not None:
            rows = np.flatnonzero(np.any(np.abs(pr) > self.pmax, axis=1))
            if rows.size:
                (f00, f01), (f10, f11) = self.f
                ph, pp, rr = phi[rows], p[rows], r[rows]
                dt, pm = self.dt, self.pmax
                for j in range(steps):
                    ee = ph - rr
                    phn = rr + f00 * ee + f01 * pp
                    pn = f10 * ee + f11 * pp
                    over = np.abs(pn) > pm
                    pc = np.clip(pn, -pm, pm)
                    ph = np.where(over, ph + 0.5 * dt * (pp + pc), phn)
                    pp = pc
                    phis[rows, j], rates[rows, j] = ph, pp
        return phis, rates

    def _noise(self, steps: int) -> Array:
        """The OU disturbances after each of ``steps`` steps (N, steps, 4)."""
        n = self.x.shape[0]
        if not self.noisy:
            return np.broadcast_to(self.ou[:, None, :], (n, steps, 4)).copy()
        z = np.stack([rng.standard_normal((steps, 4)) for rng in self.rngs]) * self.ou_b
        out = np.empty((n, steps, 4))
        x = self.ou
        # x_j = a^j·(x_0 + Σ_{i<j} a^(−i−1)·b·z_i), in blocks short enough for a^(−j) to stay
        # well conditioned.
        worst = float(-np.log(self.ou_a).max())
        block = max(1, min(steps, int(13.8 / max(worst, 1e-12))))
        for b0 in range(0, steps, block):
            k = min(block, steps - b0)
            j = np.arange(1, k + 1)[:, None]
            grow = self.ou_a[None, :] ** j  # (k, 4)
            acc = np.cumsum(z[:, b0 : b0 + k] / grow[None], axis=1)
            out[:, b0 : b0 + k] = grow[None] * (x[:, None, :] + acc)
            x = out[:, b0 + k - 1]
        return out

    def advance(self, steps: int, wind: Array, every: int) -> dict[str, Array]:
        """Integrate ``steps`` steps of ``dt`` in the steady ``wind`` (N, 2); returns the
        states at every ``every``-th step (N, steps // every, ...)."""
        n, dt = self.x.shape[0], self.dt
        phis = np.empty((n, steps + 1))
        rates = np.empty((n, steps + 1))
        ous = np.empty((n, steps + 1, 4))
        phis[:, 0], rates[:, 0], ous[:, 0] = self.phi, self.p, self.ou
        k_old = min(max(self.delay - self.since, 0), steps)
        if k_old:
            phis[:, 1 : k_old + 1], rates[:, 1 : k_old + 1] = self._roll_phase(
                self.phi, self.p, self.r_old, k_old)
        if steps > k_old:
            phis[:, k_old + 1 :], rates[:, k_old + 1 :] = self._roll_phase(
                phis[:, k_old], rates[:, k_old], self.r_new, steps - k_old)
        ous[:, 1:] = self._noise(steps)
        phi, p, ou = phis[:, -1].copy(), rates[:, -1].copy(), ous[:, -1].copy()
        self.since += steps
        roll = phis + ous[:, :, 0]
        s = np.maximum(self.airspeed + ous[:, :-1, 1], 0.5 * self.airspeed)
        k = -self.gravity * np.tan(roll)
        dpsi = 0.5 * dt * (k[:, :-1] + k[:, 1:]) / s
        mid = self.psi[:, None] + np.cumsum(dpsi, axis=1) - 0.5 * dpsi
        chord = s * dt * np.sinc(dpsi / (2 * np.pi))
        wx = wind[:, 0:1] + ous[:, :-1, 2]
        wy = wind[:, 1:2] + ous[:, :-1, 3]
        xs = self.x[:, None] + np.cumsum(chord * np.cos(mid) + wx * dt, axis=1)
        ys = self.y[:, None] + np.cumsum(chord * np.sin(mid) + wy * dt, axis=1)
        psis = self.psi[:, None] + np.cumsum(dpsi, axis=1)
        self.x, self.y, self.psi = xs[:, -1], ys[:, -1], psis[:, -1]
        self.phi, self.p, self.ou = phi, p, ou
        pick = np.arange(every - 1, steps, every)
        return {
            "uav": np.stack([xs[:, pick], ys[:, pick], psis[:, pick], roll[:, pick + 1]],
                            axis=-1),
            "roll_rate": rates[:, pick + 1],
            "airspeed": self.airspeed + ous[:, pick + 1, 1],
            "wind": np.stack([wind[:, 0:1] + ous[:, pick + 1, 2],
                              wind[:, 1:2] + ous[:, pick + 1, 3]], axis=-1),
        }


def fly(
    uav: ArrayLike,
    commands: ArrayLike,
    period: float,
    config: Config,
    truth: TruthModel | None = None,
    *,
    wind: tuple[float, float] = (0.0, 0.0),
    dt: float = DEFAULT_DT,
    seed: int = 0,
) -> Array:
    """The truth model alone: UAV states (N, 4) flown through K roll commands (N, K) held
    ``period`` seconds each; returns the states (N, K + 1, 4) at the ends of the holds."""
    u = model.as_rows(uav, 4, "uav")
    c = np.asarray(commands, dtype=np.float64)
    if c.ndim != 2 or c.shape[0] != u.shape[0] or not np.all(np.isfinite(c)):
        raise ValueError(f"commands: shape {c.shape}; expected finite ({u.shape[0]}, K)")
    _positive("dt", dt)
    steps = round(period / dt)
    if steps < 1 or abs(steps * dt - period) > 1e-9 * period:
        raise ValueError(f"period = {period!r}: expected a positive whole multiple of dt = {dt}")
    rngs = [run_streams(seed, r)["truth"] for r in range(u.shape[0])]
    ac = _Aircraft(TruthModel() if truth is None else truth, config, dt, u, rngs)
    w = np.tile(np.asarray(_pair("wind", wind)), (u.shape[0], 1))
    out = [ac.state()]
    for k in range(c.shape[1]):
        ac.command(c[:, k])
        ac.advance(steps, w, steps)
        out.append(ac.state())
    return np.stack(out, axis=1)


@dataclass(frozen=True)
class Gimbal:
    """The pan-tilt gimbal (Section 4.1, Figure 1): the pan follows the azimuth ϑ within the
    pan limits [θ_ℓ, θ_u] and saturates at the nearer limit outside them; the tilt follows the
    elevation within :data:`TILT_LIMITS_DEG`. The target is in the field of regard when ϑ lies
    in [ϑ_ℓ, ϑ_u], and in the field of view when its line of sight falls inside the camera's
    rectangular field (:data:`CAMERA_HALF_FOV_DEG`) around where the gimbal points. Radians."""

    pan_limits: tuple[float, float]
    field_of_regard: tuple[float, float]
    tilt_limits: tuple[float, float] = tuple(math.radians(a) for a in TILT_LIMITS_DEG)
    half_fov: tuple[float, float] = tuple(math.radians(a) for a in CAMERA_HALF_FOV_DEG)

    @classmethod
    def from_config(cls, config: Config) -> Gimbal:
        """The gimbal of ``config.camera`` with the module's tilt and field-of-view constants."""
        return cls(config.camera.pan_limits, config.camera.field_of_regard)

    def pan(self, azimuth: ArrayLike) -> Array:
        """Pan angles (rad) for azimuths ϑ (rad)."""
        a = np.asarray(azimuth, dtype=np.float64)
        lo, hi = self.pan_limits
        inside = (a >= lo) & (a <= hi)
        d_lo = np.abs((a - lo + np.pi) % (2 * np.pi) - np.pi)
        d_hi = np.abs((a - hi + np.pi) % (2 * np.pi) - np.pi)
        return np.where(inside, a, np.where(d_lo <= d_hi, lo, hi))

    def tilt(self, elevation: ArrayLike) -> Array:
        """Tilt angles (rad) for elevations φ_el (rad)."""
        return np.clip(np.asarray(elevation, dtype=np.float64), *self.tilt_limits)

    def in_field_of_regard(self, azimuth: ArrayLike) -> NDArray[np.bool_]:
        """ϑ ∈ [ϑ_ℓ, ϑ_u]."""
        a = np.asarray(azimuth, dtype=np.float64)
        return (a >= self.field_of_regard[0]) & (a <= self.field_of_regard[1])

    def in_field_of_view(self, azimuth: ArrayLike, elevation: ArrayLike) -> NDArray[np.bool_]:
        """Whether the line of sight (ϑ, φ_el) falls in the camera's field of view with the
        gimbal at (pan(ϑ), tilt(φ_el)) (pinhole camera, rectangular sensor)."""
        az = np.asarray(azimuth, dtype=np.float64)
        el = np.asarray(elevation, dtype=np.float64)
        p, t = self.pan(az), self.tilt(el)
        los = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        bore = np.stack([np.cos(t) * np.cos(p), np.cos(t) * np.sin(p), np.sin(t)])
        right = np.stack([-np.sin(p), np.cos(p), np.zeros_like(p)])
        down = np.stack([-np.sin(t) * np.cos(p), -np.sin(t) * np.sin(p), np.cos(t)])
        depth = (los * bore).sum(axis=0)
        u = (los * right).sum(axis=0)
        v = (los * down).sum(axis=0)
        th, tv = math.tan(self.half_fov[0]), math.tan(self.half_fov[1])
        return (depth > 0) & (np.abs(u) <= th * depth) & (np.abs(v) <= tv * depth)


# ------------------------------------------------------------------------------------------------
# Controllers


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


class PolicyController(Controller):
    """A solved policy flown in receding horizon (Section 4.1): r_k = μ*_0(q(ζ)), or
    r_k ~ γ*_0(q(ζ)) drawn with the run's controller stream, every T seconds, with ζ from
    eqs (9)–(10) after eqs (28)–(29) with the wind estimate. ``roll_state``: ζ4 is the measured
    roll (``"measured"``, the paper's φ) or the last command (``"command"``)."""

    def __init__(self, policy: Policy, roll_state: str = "measured",
                 name: str | None = None) -> None:
        if not isinstance(policy, Policy):
            raise ValueError(f"policy: {type(policy).__name__}; expected a uavtrack Policy")
        if roll_state not in ROLL_STATES:
            raise ValueError(f"roll_state = {roll_state!r}: expected one of "
                             f"{', '.join(ROLL_STATES)}")
        self.policy, self.roll_state = policy, roll_state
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
        cdf = np.cumsum(dist, axis=1)
        pick = np.empty(dist.shape[0], dtype=np.int64)
        for r in range(dist.shape[0]):
            u = self.rngs[r].random() * cdf[r, -1]
            pick[r] = min(int(np.count_nonzero(cdf[r] <= u)), dist.shape[1] - 1)
        return self.policy.commands[pick]


def as_controller(obj: Controller | Policy) -> Controller:
    """A :class:`Controller` for a controller or a policy (wrapped in :class:`PolicyController`)."""
    if isinstance(obj, Controller):
        return obj
    if isinstance(obj, Policy):
        return PolicyController(obj)
    raise ValueError(f"controller: {type(obj).__name__}; expected a Controller or a Policy")


# ------------------------------------------------------------------------------------------------
# Scenario and results


@dataclass(frozen=True)
class Scenario:
    """One simulated situation.

    ``duration`` (s, warm-up included) and ``warmup`` (s, left out of the metrics); ``wind``
    (w1, w2) m/s, the steady wind (the direction it blows to); the controller's wind estimate is
    ``wind + wind_error`` plus, per run, independent N(0, ``wind_error_std``²) errors per axis;
    ``observation``: what the controller sees of the target; ``truth``: the aircraft;
    ``dt`` and ``log_dt``: integration and sampling steps (s); the UAV starts level at a distance
    uniform on ``initial_range`` (m) from the target, at a uniform bearing and heading.
    ``config`` supplies the airspeed, gravity, altitude, cost and camera (default: the
    controller's config, else the ``paper-stochastic`` preset).
    """

    duration: float
    warmup: float = 60.0
    wind: tuple[float, float] = (0.0, 0.0)
    wind_error: tuple[float, float] = (0.0, 0.0)
    wind_error_std: float = 0.0
    observation: Observation = field(default_factory=Observation)
    truth: TruthModel = field(default_factory=TruthModel)
    dt: float = DEFAULT_DT
    log_dt: float = DEFAULT_LOG_DT
    initial_range: tuple[float, float] = (80.0, 200.0)
    config: Config | None = None

    def __post_init__(self) -> None:
        _positive("duration", self.duration)
        _positive("warmup", self.warmup, zero=True)
        if self.warmup >= self.duration:
            raise ValueError(f"warmup = {self.warmup:g} s: expected less than the duration "
                             f"{self.duration:g} s")
        object.__setattr__(self, "wind", _pair("wind", self.wind))
        object.__setattr__(self, "wind_error", _pair("wind_error", self.wind_error))
        _positive("wind_error_std", self.wind_error_std, zero=True)
        _positive("dt", self.dt)
        _positive("log_dt", self.log_dt)
        _steps(self.log_dt, self.dt, "log_dt")
        _steps(self.duration, self.log_dt, "duration")
        lo, hi = _pair("initial_range", self.initial_range)
        if not 0 <= lo <= hi:
            raise ValueError(f"initial_range = {self.initial_range!r}: expected 0 <= lo <= hi")
        if not isinstance(self.observation, Observation):
            raise ValueError("observation: expected a uavtrack.targets.Observation")
        if not isinstance(self.truth, TruthModel):
            raise ValueError("truth: expected a uavtrack.sim.TruthModel")

    def with_(self, **changes: Any) -> Scenario:
        """A copy with some fields changed."""
        return replace(self, **changes)


RUN_CSV_COLUMNS: tuple[tuple[str, str], ...] = (
    ("t", "s"),
    ("uav_x", "m"), ("uav_y", "m"), ("uav_psi", "rad, air heading, wrapped to [-pi, pi)"),
    ("uav_phi", "rad, actual roll"), ("uav_roll_rate", "rad/s"),
    ("target_x", "m"), ("target_y", "m"), ("target_psi", "rad, wrapped"), ("target_v", "m/s"),
    ("azimuth_deg", "deg"), ("elevation_deg", "deg"), ("rho", "m"), ("g", "cost, eq. 11"),
    ("roll_command_deg", "deg, the command held"), ("pan_deg", "deg"), ("tilt_deg", "deg"),
    ("in_for", "0/1"), ("in_fov", "0/1"), ("airspeed", "m/s"), ("wind_x", "m/s"),
    ("wind_y", "m/s"),
)
"""Columns of a run CSV (:meth:`Trajectory.to_csv`) and their units."""


def _wrap(a: Array) -> Array:
    return (a + np.pi) % (2 * np.pi) - np.pi


@dataclass(frozen=True, eq=False)
class Trajectory:
    """One simulated run sampled every ``log_dt``: times ``t`` (n,); ``uav`` (n, 4) = (x, y,
    ψ_a unwrapped, φ actual); ``roll_rate``; ``target`` (n, 4) true; ``roll_command`` (rad, the
    command held); ``airspeed``; ``wind`` (n, 2) with gusts; line of sight ``azimuth`` ϑ,
    ``elevation`` φ_el (rad), ``rho`` (m), cost ``g``; gimbal ``pan``, ``tilt`` (rad),
    ``in_for``, ``in_fov``."""

    t: Array
    uav: Array
    roll_rate: Array
    target: Array
    roll_command: Array
    airspeed: Array
    wind: Array
    azimuth: Array
    elevation: Array
    rho: Array
    g: Array
    pan: Array
    tilt: Array
    in_for: NDArray[np.bool_]
    in_fov: NDArray[np.bool_]
    controller: str = ""
    target_name: str = ""
    seed: int = 0
    run: int = 0
    warmup: float = 0.0
    commands_deg: tuple[float, ...] = (-30.0, -15.0, 0.0, 15.0, 30.0)

    def metrics(self, window: tuple[float, float] | None = None) -> Metrics:
        """The statistics (:func:`uavtrack.metrics.compute_metrics`) over ``window`` (default:
        from the end of the warm-up to the end of the run)."""
        if window is None:
            window = (self.warmup, float(self.t[-1]))
        return compute_metrics(self.t, self.azimuth, self.rho, self.g, self.in_for,
                               self.in_fov, self.roll_command, window=window,
                               commands_deg=self.commands_deg)

    def columns(self) -> dict[str, Array]:
        """The run CSV's columns (:data:`RUN_CSV_COLUMNS`)."""
        return {
            "t": self.t, "uav_x": self.uav[:, 0], "uav_y": self.uav[:, 1],
            "uav_psi": _wrap(self.uav[:, 2]), "uav_phi": self.uav[:, 3],
            "uav_roll_rate": self.roll_rate,
            "target_x": self.target[:, 0], "target_y": self.target[:, 1],
            "target_psi": _wrap(self.target[:, 2]), "target_v": self.target[:, 3],
            "azimuth_deg": np.degrees(self.azimuth), "elevation_deg": np.degrees(self.elevation),
            "rho": self.rho, "g": self.g, "roll_command_deg": np.degrees(self.roll_command),
            "pan_deg": np.degrees(self.pan), "tilt_deg": np.degrees(self.tilt),
            "in_for": self.in_for.astype(np.float64), "in_fov": self.in_fov.astype(np.float64),
            "airspeed": self.airspeed, "wind_x": self.wind[:, 0], "wind_y": self.wind[:, 1],
        }

    def to_csv(self, path: str | os.PathLike[str]) -> Path:
        """Writes the run as CSV (header :data:`RUN_CSV_COLUMNS`), atomically."""
        cols = self.columns()
        names = [c for c, _ in RUN_CSV_COLUMNS]
        data = np.column_stack([cols[c] for c in names])
        ints = {"in_for", "in_fov"}
        fmts = ["%d" if c in ints else "%.10g" for c in names]
        lines = [",".join(names)]
        fmt = ",".join(fmts)
        lines += [fmt % tuple(row) for row in data]
        return write_text_atomic(path, "\n".join(lines) + "\n")


# ------------------------------------------------------------------------------------------------
# The loop


def _world_config(controller: Controller, scenario: Scenario) -> Config:
    if scenario.config is not None:
        return scenario.config
    if controller.config is not None:
        return controller.config
    return load_preset("paper-stochastic")


def simulate_batch(
    controller: Controller | Policy,
    target: TargetModel,
    scenario: Scenario,
    *,
    seed: int = 0,
    runs: Sequence[int] | int = 1,
    winds: ArrayLike | None = None,
    progress: Callable[[float], None] | None = None,
) -> list[Trajectory]:
    """Simulates the runs ``runs`` (indices, or a count: 0 … n − 1) of ``seed`` together,
    vectorized across runs. ``winds`` (len(runs), 2), m/s, gives each run its own steady wind
    in place of the scenario's (the estimate errors apply to each). ``progress(fraction)`` is
    called as simulated time passes."""
    ctrl = as_controller(controller)
    if not isinstance(target, TargetModel):
        raise ValueError(f"target: {type(target).__name__}; expected a uavtrack.targets model")
    if not isinstance(scenario, Scenario):
        raise ValueError(f"scenario: {type(scenario).__name__}; expected a Scenario")
    run_ids = list(range(runs)) if isinstance(runs, int) else [int(r) for r in runs]
    if not run_ids:
        raise ValueError(f"runs = {runs!r}: expected at least one run")
    streams = [run_streams(seed, r) for r in run_ids]
    cfg = _world_config(ctrl, scenario)
    sc, tr = scenario, scenario.truth
    n_runs = len(run_ids)
    n = round(sc.duration / sc.log_dt) + 1
    sub = _steps(sc.log_dt, sc.dt, "log_dt")
    c_steps = _steps(ctrl.period, sc.log_dt, f"controller period of {ctrl.name}")
    if tr.dead_time > ctrl.period + 1e-12:
        raise ValueError(f"truth dead_time = {tr.dead_time:g} s: expected at most the "
                         f"controller period {ctrl.period:g} s")
    batch = target.prepare([s["target"] for s in streams], n, sc.log_dt)
    h_steps = batch.hold_steps
    chunk = math.gcd(c_steps, h_steps) if h_steps else c_steps

    # Start: the UAV level, at a random range and bearing from the target, random heading.
    tgt0 = batch.track[:, 0]
    start = np.empty((n_runs, 4))
    for k, s in enumerate(streams):
        rng = s["start"]
        rng_r = rng.uniform(*sc.initial_range)
        bearing = rng.uniform(0.0, 2 * math.pi)
        start[k] = (tgt0[k, 0] + rng_r * math.cos(bearing),
                    tgt0[k, 1] + rng_r * math.sin(bearing), rng.uniform(0.0, 2 * math.pi), 0.0)
    ac = _Aircraft(tr, cfg, sc.dt, start, [s["truth"] for s in streams])
    if winds is None:
        wind = np.tile(np.asarray(sc.wind), (n_runs, 1))
    else:
        wind = np.array(winds, dtype=np.float64)
        if wind.shape != (n_runs, 2) or not np.all(np.isfinite(wind)):
            raise ValueError(f"winds: shape {wind.shape}; expected finite ({n_runs}, 2) m/s")
    est = wind + np.asarray(sc.wind_error)
    if sc.wind_error_std > 0:
        est = est + np.stack([s["wind"].normal(0.0, sc.wind_error_std, 2) for s in streams])
    noise = sc.observation.noise([s["observation"] for s in streams], n)
    ctrl.reset([s["controller"] for s in streams])

    uav = np.empty((n_runs, n, 4))
    rate = np.empty((n_runs, n))
    speed = np.empty((n_runs, n))
    gust_wind = np.empty((n_runs, n, 2))
    held = np.empty((n_runs, n))
    uav[:, 0], rate[:, 0] = ac.state(), ac.p
    speed[:, 0] = cfg.uav.airspeed + ac.ou[:, 1]
    gust_wind[:, 0] = wind + ac.ou[:, 2:4]
    last_cmd = np.zeros(n_runs)
    seen: Array | None = None
    for i in range(0, n - 1, chunk):
        now = ac.state()
        if batch.reactive and i % (h_steps or 1) == 0:
            batch.advance(i, now)
        if i % c_steps == 0:
            seen = sc.observation.observe(batch.track, noise, i, sc.log_dt, seen)
            cmd = np.asarray(ctrl(ControllerInput(i * sc.log_dt, now, last_cmd.copy(), seen,
                                                  est.copy(), cfg.uav.airspeed,
                                                  cfg.uav.gravity)), dtype=np.float64)
            if cmd.shape != (n_runs,) or not np.all(np.isfinite(cmd)):
                raise ValueError(f"controller {ctrl.name}: returned {cmd.shape} commands "
                                 f"(finite: {bool(np.all(np.isfinite(cmd)))}); expected "
                                 f"({n_runs},) finite roll commands")
            ac.command(cmd)
            last_cmd = cmd
        m = min(chunk, n - 1 - i)
        held[:, i] = last_cmd
        got = ac.advance(m * sub, wind, sub)
        uav[:, i + 1 : i + 1 + m] = got["uav"]
        rate[:, i + 1 : i + 1 + m] = got["roll_rate"]
        speed[:, i + 1 : i + 1 + m] = got["airspeed"]
        gust_wind[:, i + 1 : i + 1 + m] = got["wind"]
        held[:, i + 1 : i + 1 + m] = last_cmd[:, None]
        if progress is not None:
            progress((i + m) / (n - 1))
    track = batch.track
    if not np.all(np.isfinite(track)):
        raise ValueError(f"target {target.name}: produced non-finite states")
    zeta = model.relative_state(uav.reshape(-1, 4), track.reshape(-1, 4))
    az, el, rho = model.line_of_sight(zeta, cfg.uav.altitude)
    g = model.cost(zeta, cfg)
    gim = Gimbal.from_config(cfg)
    pan, tilt = gim.pan(az), gim.tilt(el)
    in_for, in_fov = gim.in_field_of_regard(az), gim.in_field_of_view(az, el)
    t = np.arange(n) * sc.log_dt
    shape = (n_runs, n)
    out = []
    for k, r in enumerate(run_ids):
        out.append(Trajectory(
            t=t, uav=uav[k], roll_rate=rate[k], target=track[k], roll_command=held[k],
            airspeed=speed[k], wind=gust_wind[k],
            azimuth=az.reshape(shape)[k], elevation=el.reshape(shape)[k],
            rho=rho.reshape(shape)[k], g=g.reshape(shape)[k], pan=pan.reshape(shape)[k],
            tilt=tilt.reshape(shape)[k], in_for=in_for.reshape(shape)[k],
            in_fov=in_fov.reshape(shape)[k], controller=ctrl.name, target_name=target.name,
            seed=int(seed), run=r, warmup=sc.warmup,
            commands_deg=tuple(float(c) for c in cfg.uav.roll_commands_deg),
        ))
    return out


def simulate(
    controller: Controller | Policy,
    target: TargetModel,
    scenario: Scenario | None = None,
    *,
    minutes: float | None = None,
    seed: int = 0,
    run: int = 0,
    progress: Callable[[float], None] | None = None,
) -> Trajectory:
    """One run: ``scenario`` or, with ``minutes``, a default scenario of a 60-s warm-up plus
    that many minutes. See :func:`simulate_batch`."""
    if scenario is None:
        if minutes is None:
            raise ValueError("simulate: give a scenario or minutes")
        _positive("minutes", minutes)
        scenario = Scenario(duration=60.0 + 60.0 * float(minutes))
    elif minutes is not None:
        raise ValueError("simulate: give a scenario or minutes, not both")
    return simulate_batch(controller, target, scenario, seed=seed, runs=[run],
                          progress=progress)[0]
