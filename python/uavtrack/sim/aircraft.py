"""The interface of the simulated aircraft: what the closed loop (:mod:`uavtrack.sim.run`) asks
of a truth model, whichever it is.

A truth model (:class:`Truth`) describes an aircraft: the kinematic
:class:`uavtrack.sim.truth.TruthModel` or JSBSim's :class:`uavtrack.sim.jsbsim.JSBSimTruth`.
It makes the N aircraft of a batch of runs (:meth:`Truth.make_aircraft`), which the loop
commands and integrates (:class:`Aircraft`), and it turns the samples they recorded into the
line of sight and the cost of eqs (11)–(12) (:meth:`Truth.view`) and into the extra fields of the
:class:`~uavtrack.sim.trajectory.Trajectory` (:meth:`Truth.trajectory_fields`). The loop never
asks which model it flies.

The recorded samples are a mapping from field names to arrays (N, n, ...) over the N runs and
the n samples: every aircraft records ``"uav"`` (N, n, 4) = (x, y, ψ_a, φ) (m, rad: the air
heading and the actual roll), ``"roll_rate"`` φ̇ (rad/s), ``"airspeed"`` (m/s) and ``"wind"``
(N, n, 2) (m/s, the steady wind plus any gusts); a model may record more (JSBSim: the
``"attitude"`` (ψ body, θ, β) in rad and the ``"altitude"`` in m above the target).

This module imports nothing of the simulator: each truth model implements the protocols
structurally.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import Field
from typing import TYPE_CHECKING, Any, ClassVar, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from uavtrack.config import Config

__all__ = ["KINEMATIC_FIELDS", "Aircraft", "Truth"]

Array = NDArray[np.float64]

KINEMATIC_FIELDS: tuple[str, ...] = ("uav", "roll_rate", "airspeed", "wind")
"""The fields every aircraft records (see the module docstring)."""


class Aircraft(Protocol):
    """N aircraft of one truth model flown together, one per run of a batch."""

    def command(self, r: Array) -> None:
        """New roll commands r (N,), rad (applied after the model's dead time)."""

    def state(self) -> Array:
        """(N, 4): x, y (m), ψ_a (the air heading, unwrapped), φ (the actual roll), rad; what
        the controller sees of its own aircraft."""

    def sample(self, wind: Array) -> dict[str, Array]:
        """The current sample of every recorded field in the steady ``wind`` (N, 2), m/s,
        each (N, 1, ...) as :meth:`advance` gives them (a run's first sample, at t = 0)."""

    def advance(self, steps: int, wind: Array, every: int) -> dict[str, Array]:
        """Integrates ``steps`` steps of the scenario's ``dt`` in the steady ``wind`` (N, 2),
        m/s; returns the samples of every recorded field at every ``every``-th step, each
        (N, steps // every, ...)."""


@runtime_checkable
class Truth(Protocol):
    """A truth model: the description of the simulated aircraft, a frozen dataclass (picklable,
    so that a batch can be spread over processes; its fields are recorded in an evaluation's
    settings)."""

    __dataclass_fields__: ClassVar[dict[str, Field[Any]]]

    @property
    def dead_time(self) -> float:
        """Seconds from a roll command to its effect; the controller's decision period must be
        at least this (:func:`uavtrack.sim.run.check_decision_period`)."""

    def describe(self) -> str:
        """A one-line summary."""

    def make_aircraft(
        self,
        config: Config,
        dt: float,
        uav: Array,
        rngs: Sequence[np.random.Generator],
        wind: Array,
    ) -> Aircraft:
        """The N aircraft of a batch in the world of ``config`` (airspeed, gravity, altitude),
        integrated on steps of ``dt`` (s), starting level at ``uav`` (N, 4) = (x, y, ψ, φ) in
        the steady ``wind`` (N, 2), m/s, drawing their disturbances from ``rngs`` (each run's
        ``truth`` stream)."""

    def n_workers(self, runs: int) -> int:
        """How many processes a batch of ``runs`` runs is spread over (1: flown in this
        process, vectorized across runs)."""

    def view(
        self, target: Array, recorded: Mapping[str, Array], config: Config
    ) -> tuple[Array, Array, Array, Array]:
        """The azimuth ϑ and elevation φ_el (rad) of the line of sight, the horizontal range
        ρ (m) and the cost g (eqs 11–12) at every recorded sample: ``target`` (M, 4) the true
        target states and ``recorded`` the aircraft's fields flattened to (M, ...)."""

    def trajectory_fields(self, recorded: Mapping[str, Array]) -> dict[str, Array]:
        """The optional :class:`~uavtrack.sim.trajectory.Trajectory` fields this model records
        (``pitch``, ``sideslip``, ``altitude``), each (N, n), from the recorded fields (N, n,
        ...); empty when it records none."""
