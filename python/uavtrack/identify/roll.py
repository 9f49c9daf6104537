"""Roll-response identification in JSBSim (issue 13; the paper's Section 3.2 path from measured
roll data to μ*). Also importable as :mod:`uavtrack.identify_roll`, its home before issue #21.

:func:`identify_roll` flies the JSBSim aircraft (:class:`uavtrack.sim.JSBSimTruth`) trimmed at
the config's airspeed and altitude, in its turbulence, through roll-command steps: for every
pair (φ0, r) of the roll set C with r ∈ U(φ0) = {r ∈ C : |r − φ0| ≤ Δ}, ``trials`` times, it
holds φ0 long enough to settle (2T plus a random part of up to T, so the turbulence differs from
trial to trial), then commands r and records the roll for the hold T (every other 1/120-s FDM
step: 60 Hz). :func:`write_roll_csv`
writes the trials in the CSV layout that ``[uav.roll_response] source = "csv"`` loads
(``trial,phi0_deg,r_deg,t_s,roll_deg``; ``#`` lines are comments), atomically.

Trials of one pair fly one after another on one aircraft (seeded per pair from the seed), so
the whole identification is reproducible from (aircraft, config, trials, seed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from uavtrack._utils.fields import check_arg, integer
from uavtrack._utils.io import write_atomic
from uavtrack.config import Config
from uavtrack.sim.jsbsim import FDM_RATE_HZ, JSBSimTruth, fly_commands
from uavtrack.sim.streams import run_streams

if TYPE_CHECKING:
    import os

__all__ = ["RollTrial", "identify_roll", "roll_pairs", "write_roll_csv"]

Array = NDArray[np.float64]

_TRIALS = integer(ge=1)
_THIN = 2
"""Every _THIN-th FDM step is recorded (60 Hz: the library resamples by linear interpolation)."""


@dataclass(frozen=True)
class RollTrial:
    """One recorded step: the nominal roll ``phi0_deg`` held before it, the command ``r_deg``
    (deg), the times ``t`` (s, 0 at the step, to T) and the roll ``roll`` (rad); and
    ``settled_error_deg``, the roll error at the end of the settling hold (φ − φ0, deg)."""

    trial: str
    phi0_deg: float
    r_deg: float
    t: Array
    roll: Array
    settled_error_deg: float


def roll_pairs(config: Config) -> list[tuple[float, float]]:
    """The pairs (φ0, r) (deg) with r ∈ U(φ0), in the order of C."""
    c = list(config.uav.roll_commands_deg)
    d = config.uav.roll_step_deg
    return [(a, b) for a in c for b in c if abs(b - a) <= d + 1e-9]


def identify_roll(
    config: Config, *, truth: JSBSimTruth | None = None, trials: int = 10, seed: int = 1
) -> list[RollTrial]:
    """The roll-command steps of every (φ0, r) pair, ``trials`` each (module docstring)."""
    truth = JSBSimTruth() if truth is None else truth
    trials = check_arg("trials", trials, _TRIALS)
    period = config.solver.period
    steps = round(period * FDM_RATE_HZ)
    if abs(steps - period * FDM_RATE_HZ) > 1e-6 or steps % _THIN:
        raise ValueError(
            f"solver.period = {period:g} s: expected a whole multiple of the "
            f"JSBSim step 1/{FDM_RATE_HZ // _THIN} s"
        )
    out: list[RollTrial] = []
    for k, (phi0, r) in enumerate(roll_pairs(config)):
        rng = run_streams(seed, k)["truth"]
        settle = [
            2 * period + round(float(rng.uniform(0, period)) * FDM_RATE_HZ) / FDM_RATE_HZ
            for _ in range(trials)
        ]
        cmds: list[float] = []
        holds: list[float] = []
        for s in settle:
            cmds += [phi0, r]
            holds += [s, period]
        fl = fly_commands(
            cmds, holds, config=config, truth=truth, seed=int(rng.integers(1, 2**31 - 1))
        )
        start = 0
        for j, s in enumerate(settle):
            switch = start + round(s * FDM_RATE_HZ)
            seg = fl["phi"][switch : switch + steps + 1 : _THIN]
            out.append(
                RollTrial(
                    trial=f"{phi0:+g}>{r:+g}#{j}",
                    phi0_deg=phi0,
                    r_deg=r,
                    t=np.arange(0, steps + 1, _THIN) / FDM_RATE_HZ,
                    roll=seg.copy(),
                    settled_error_deg=math.degrees(float(fl["phi"][switch]) - math.radians(phi0)),
                )
            )
            start = switch + steps
    return out


def write_roll_csv(
    path: str | os.PathLike[str], trials: list[RollTrial], *, header: str = ""
) -> Path:
    """Writes ``trials`` as a roll-response CSV (``trial,phi0_deg,r_deg,t_s,roll_deg``, the
    layout of ``[uav.roll_response] source = "csv"``), atomically; ``header`` becomes ``#``
    comment lines at the top."""
    lines = [f"# {h}" if h else "#" for h in header.splitlines()]
    lines.append("trial,phi0_deg,r_deg,t_s,roll_deg")
    for tr in trials:
        for t, phi in zip(tr.t.tolist(), np.degrees(tr.roll).tolist(), strict=True):
            lines.append(f"{tr.trial},{tr.phi0_deg:g},{tr.r_deg:g},{t:.6f},{phi:.5f}")
    return write_atomic(path, "\n".join(lines) + "\n")
