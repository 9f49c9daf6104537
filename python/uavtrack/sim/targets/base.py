"""What every target model shares: the :class:`TargetModel` interface and its
:class:`TargetBatch` of states, eq. (4) with held (ω, a) (:func:`zoh_states`), and the
controller's view of the target: :class:`Observation` describes it, and the
:class:`TargetObserver` it makes for a batch of runs (:meth:`Observation.observer`) turns the
true target states into what the controller sees, at the one place the closed loop asks
(:mod:`uavtrack.sim.run`)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack import _core, model
from uavtrack._utils.fields import check_fields, choice, number
from uavtrack.sim._checks import SECONDS

__all__ = [
    "VELOCITY_ESTIMATES",
    "Observation",
    "TargetBatch",
    "TargetModel",
    "TargetObserver",
    "zoh_states",
]

Array = NDArray[np.float64]


def zoh_states(
    start: ArrayLike,
    omega: ArrayLike,
    accel: ArrayLike,
    *,
    period: float,
    max_speed: float,
    n_out: int,
) -> Array:
    """Eq. (4) with (ω, a) held from each start state: the states (H, n_out, 4) at
    τ = period·j/n_out, j = 1 … n_out (exact; speed saturated at 0 and ``max_speed``)."""
    s = model.as_rows(start, 4, "start")
    h = s.shape[0]
    w = model.as_vector(omega, "omega", h)
    a = model.as_vector(accel, "accel", h)
    out = np.empty((h, n_out, 4))
    for j in range(1, n_out + 1):
        out[:, j - 1] = _core.target_step(s, w, a, period=period * j / n_out, max_speed=max_speed)
    return out


class TargetBatch:
    """States of N targets on the sampling grid: ``track`` (N, n, 4) = (x, y, ψ_g, v).

    An open-loop target fills ``track`` at once; a reactive one (the evasive target) fills it
    hold by hold from :meth:`advance`, called by the simulator at every multiple of
    ``hold_steps`` with the UAV states at that sample.
    """

    def __init__(self, track: Array, *, hold_steps: int | None = None) -> None:
        self.track = track
        self.hold_steps = hold_steps

    @property
    def reactive(self) -> bool:
        """Whether the target's motion depends on the UAV (then :meth:`advance` must be called)."""
        return self.hold_steps is not None

    def advance(self, i: int, uav: Array) -> None:
        """Fill the samples after ``i`` up to the next decision, given the UAV states (N, 4) at
        sample ``i`` (no-op for an open-loop target)."""


class TargetModel(ABC):
    """A target model: :meth:`prepare` returns the states of one run per generator (a reactive
    target says how often it decides through its batch's ``hold_steps``)."""

    name: str = "target"

    @abstractmethod
    def prepare(self, rngs: Sequence[np.random.Generator], n: int, log_dt: float) -> TargetBatch:
        """Targets for ``len(rngs)`` runs sampled at t = 0, log_dt, …, (n − 1)·log_dt."""

    def describe(self) -> str:
        """A one-line description for tables and files."""
        return self.name


# ------------------------------------------------------------------------------------------------
# What the controller sees


class TargetObserver(Protocol):
    """What the controller sees of the targets of a batch of N runs: made once per batch,
    before the first decision, and asked at every decision."""

    def observe(self, i: int, track: Array, uav: Array) -> Array:
        """The target states (N, 4) = (x, y, ψ_g, v) the controller sees at sample ``i``,
        given the true target states ``track`` (N, n, 4), filled at least up to ``i``, and the
        UAV states (N, 4) = (x, y, ψ_a, φ) at sample ``i``."""


VELOCITY_ESTIMATES: tuple[str, ...] = ("truth", "track")
"""Accepted values of :attr:`Observation.velocity`."""


@dataclass(frozen=True, kw_only=True)
class Observation:
    """The controller's view of the target.

    ``noise_std`` (m): standard deviation of independent Gaussian errors on each coordinate of
    the target position at every sample (GPS-like). ``velocity``: ``"truth"`` gives the
    controller the true heading and speed; ``"track"`` estimates them from the observed
    positions ``window`` seconds apart (a finite difference; the heading is held while the
    estimated speed is below ``0.5`` m/s).
    """

    noise_std: float = field(default=0.0, metadata=number(ge=0, unit="m").meta)
    velocity: str = field(default="truth", metadata=choice(VELOCITY_ESTIMATES).meta)
    window: float = field(default=2.0, metadata=SECONDS.meta)

    def __post_init__(self) -> None:
        check_fields(self)

    def noise(self, rngs: Sequence[np.random.Generator], n: int) -> Array:
        """Position errors (N, n, 2) for every run and sample."""
        if self.noise_std == 0.0:
            return np.zeros((len(rngs), n, 2))
        return np.stack([rng.normal(0.0, self.noise_std, (n, 2)) for rng in rngs])

    def observe(
        self, track: Array, noise: Array, i: int, log_dt: float, last: Array | None
    ) -> Array:
        """The target states (N, 4) the controller sees at sample ``i``; ``last`` is the
        previous estimate (for holding the heading when stopped)."""
        true = track[:, i]
        seen = true.copy()
        seen[:, :2] += noise[:, i]
        if self.velocity == "truth":
            return seen
        m = max(1, round(self.window / log_dt))
        j = max(0, i - m)
        if j == i:
            return seen
        back = track[:, j, :2] + noise[:, j]
        d = (seen[:, :2] - back) / ((i - j) * log_dt)
        speed = np.hypot(d[:, 0], d[:, 1])
        heading = np.arctan2(d[:, 1], d[:, 0])
        prev = true[:, 2] if last is None else last[:, 2]
        seen[:, 2] = np.where(speed >= 0.5, heading, prev)
        seen[:, 3] = speed
        return seen

    def observer(
        self, rngs: Sequence[np.random.Generator], n: int, log_dt: float
    ) -> TargetObserver:
        """The observer of a batch of ``len(rngs)`` runs of ``n`` samples ``log_dt`` seconds
        apart: the position errors are drawn now from ``rngs`` (each run's ``observation``
        stream, :meth:`noise`), and each decision sees :meth:`observe` of the true track."""
        return _NoisyObserver(self, self.noise(rngs, n), log_dt)


class _NoisyObserver:
    """:class:`Observation`'s :class:`TargetObserver`: the true states with the batch's
    position errors, the velocity true or estimated from the observed track."""

    def __init__(self, observation: Observation, noise: Array, log_dt: float) -> None:
        self.observation, self.noise, self.log_dt = observation, noise, log_dt
        self.last: Array | None = None

    def observe(self, i: int, track: Array, uav: Array) -> Array:
        self.last = self.observation.observe(track, self.noise, i, self.log_dt, self.last)
        return self.last
