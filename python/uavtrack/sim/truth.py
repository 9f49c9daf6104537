"""The simulated aircraft (Section 4.1): a truth model richer than the planning models.

:class:`TruthModel` describes it: a second-order roll autopilot with dead time, a roll-rate limit
and roll turbulence, a fluctuating airspeed, steady wind and optional gusts; the ground velocity
is the air velocity plus the wind. :func:`fly` flies it alone through a sequence of held roll
commands; the closed loop (:mod:`uavtrack.sim.run`) integrates it between decisions, through
the truth-model interface of :mod:`uavtrack.sim.aircraft` (:meth:`TruthModel.make_aircraft`
makes the :class:`KinematicAircraft` of a batch of runs).

Integration (per step ``dt``): the roll autopilot is linear, φ̈ = ω_n²(r − φ) − 2ζω_n φ̇, and is
advanced by its exact discretization, then the roll rate is clipped to the limit; the heading
follows ψ̇ = −(α_g/s)·tan φ by the trapezoid rule and the position moves along the resulting arc
(as in the Section 3.2 sampler), plus the wind times ``dt``. Disturbances are Ornstein–Uhlenbeck
processes held over each step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import model
from uavtrack._utils.fields import check_arg, check_fields, choice, number
from uavtrack.config import Config
from uavtrack.sim._checks import SECONDS, WIND
from uavtrack.sim.streams import run_streams

__all__ = ["DEFAULT_DT", "ROLL_MODELS", "KinematicAircraft", "TruthModel", "fly"]

Array = NDArray[np.float64]

DEFAULT_DT = 0.01
"""Integration step of the truth model, s (the Section 3.2 library's step)."""

ROLL_MODELS: tuple[str, ...] = ("second-order", "first-order")
"""Accepted values of :attr:`TruthModel.roll_model`."""


@dataclass(frozen=True, kw_only=True)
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

    roll_model: str = field(default="second-order", metadata=choice(ROLL_MODELS).meta)
    natural_frequency: float = field(default=3.0, metadata=number(gt=0, unit="rad/s").meta)
    damping: float = field(default=0.75, metadata=number(gt=0).meta)
    dead_time: float = field(default=0.1, metadata=number(ge=0, unit="s").meta)
    roll_rate_limit_deg: float | None = field(
        default=25.0, metadata=number(gt=0, unit="deg/s", optional=True).meta
    )
    roll_noise_deg: float = field(default=0.5, metadata=number(ge=0, unit="deg").meta)
    roll_noise_tau: float = field(default=0.3, metadata=number(gt=0, unit="s").meta)
    airspeed_std: float = field(default=0.8, metadata=number(ge=0, unit="m/s").meta)
    airspeed_tau: float = field(default=2.0, metadata=number(gt=0, unit="s").meta)
    gust_std: float = field(default=0.0, metadata=number(ge=0, unit="m/s").meta)
    gust_tau: float = field(default=10.0, metadata=number(gt=0, unit="s").meta)

    def __post_init__(self) -> None:
        check_fields(self)

    @classmethod
    def planning(cls) -> TruthModel:
        """The game's planning model (eq. 1): first-order roll, constant airspeed, no dead time,
        rate limit, turbulence or gusts."""
        return cls(
            roll_model="first-order",
            dead_time=0.0,
            roll_rate_limit_deg=None,
            roll_noise_deg=0.0,
            airspeed_std=0.0,
            gust_std=0.0,
        )

    def describe(self) -> str:
        """A one-line summary."""
        if self.roll_model == "first-order":
            roll = "first-order roll"
        else:
            roll = f"2nd-order roll (ω_n {self.natural_frequency:g} rad/s, ζ {self.damping:g})"
        lim = (
            "no rate limit"
            if self.roll_rate_limit_deg is None
            else f"≤ {self.roll_rate_limit_deg:g} deg/s"
        )
        return (
            f"{roll}, dead time {self.dead_time:g} s, {lim}, roll noise "
            f"{self.roll_noise_deg:g} deg, airspeed σ {self.airspeed_std:g} m/s, gusts σ "
            f"{self.gust_std:g} m/s"
        )

    # The truth-model interface (uavtrack.sim.aircraft.Truth).

    def make_aircraft(
        self,
        config: Config,
        dt: float,
        uav: Array,
        rngs: Sequence[np.random.Generator],
        wind: Array,
    ) -> KinematicAircraft:
        """The N aircraft of a batch (:class:`KinematicAircraft`); the steady ``wind`` is
        given at each step instead."""
        return KinematicAircraft(self, config, dt, uav, list(rngs))

    def n_workers(self, runs: int) -> int:
        """1: a batch is vectorized across runs in this process."""
        return 1

    def view(
        self, target: Array, recorded: Mapping[str, Array], config: Config
    ) -> tuple[Array, Array, Array, Array]:
        """The line of sight and the cost of the rolled, level aircraft at the config's
        altitude: ζ from eqs (9)–(10), (ϑ, φ_el, ρ) of PAPER_NOTES.md's body frame and g of
        eqs (11)–(12)."""
        zeta = model.relative_state(recorded["uav"], target)
        az, el, rho = model.line_of_sight(zeta, config.uav.altitude)
        return az, el, rho, model.cost(zeta, config)

    def trajectory_fields(self, recorded: Mapping[str, Array]) -> dict[str, Array]:
        """No fields: the kinematic model records no attitude beyond the roll."""
        return {}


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


class KinematicAircraft:
    """The kinematic truth model's state for N runs and its integration over whole steps (an
    :class:`uavtrack.sim.aircraft.Aircraft`)."""

    def __init__(
        self,
        truth: TruthModel,
        config: Config,
        dt: float,
        uav: Array,
        rngs: list[np.random.Generator],
    ) -> None:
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
        self.pmax = None if lim is None or truth.roll_model == "first-order" else math.radians(lim)
        sig = np.array(
            [math.radians(truth.roll_noise_deg), truth.airspeed_std, truth.gust_std, truth.gust_std]
        )
        tau = np.array([truth.roll_noise_tau, truth.airspeed_tau, truth.gust_tau, truth.gust_tau])
        self.ou_a = np.exp(-dt / tau)
        self.ou_b = sig * np.sqrt(1.0 - self.ou_a**2)
        self.noisy = bool(np.any(sig > 0))
        self.ou = (
            np.stack([rng.standard_normal(4) for rng in rngs]) * sig
            if self.noisy
            else np.zeros((n, 4))
        )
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

    def sample(self, wind: Array) -> dict[str, Array]:
        """The current state (N, 1, 4), roll rate (N, 1), airspeed (N, 1) and wind with gusts
        (N, 1, 2), as :meth:`advance` gives its samples, in the steady ``wind`` (N, 2)."""
        return {
            "uav": self.state()[:, None, :],
            "roll_rate": self.p[:, None],
            "airspeed": (self.airspeed + self.ou[:, 1])[:, None],
            "wind": (wind + self.ou[:, 2:4])[:, None, :],
        }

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
                self.phi, self.p, self.r_old, k_old
            )
        if steps > k_old:
            phis[:, k_old + 1 :], rates[:, k_old + 1 :] = self._roll_phase(
                phis[:, k_old], rates[:, k_old], self.r_new, steps - k_old
            )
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
            "uav": np.stack([xs[:, pick], ys[:, pick], psis[:, pick], roll[:, pick + 1]], axis=-1),
            "roll_rate": rates[:, pick + 1],
            "airspeed": self.airspeed + ous[:, pick + 1, 1],
            "wind": np.stack(
                [wind[:, 0:1] + ous[:, pick + 1, 2], wind[:, 1:2] + ous[:, pick + 1, 3]], axis=-1
            ),
        }


def fly(
    uav: ArrayLike,
    commands: ArrayLike,
    *,
    period: float,
    config: Config,
    truth: TruthModel | None = None,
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
    dt = check_arg("dt", dt, SECONDS)
    period = check_arg("period", period, SECONDS)
    steps = round(period / dt)
    if steps < 1 or abs(steps * dt - period) > 1e-9 * period:
        raise ValueError(f"period = {period!r}: expected a positive whole multiple of dt = {dt}")
    rngs = [run_streams(seed, r)["truth"] for r in range(u.shape[0])]
    ac = KinematicAircraft(TruthModel() if truth is None else truth, config, dt, u, rngs)
    w = np.tile(np.asarray(check_arg("wind", wind, WIND)), (u.shape[0], 1))
    out = [ac.state()]
    for k in range(c.shape[1]):
        ac.command(c[:, k])
        ac.advance(steps, w, steps)
        out.append(ac.state())
    return np.stack(out, axis=1)
