"""A policy library by wind speed (issue 27, item 2): one policy planned in wind per speed W of
``[wind] speeds``, and the onboard choice among them by the autopilot's wind estimate.

Selection is by the nearest speed (a tie goes to the lower one): the wind's direction is a
state of every member (ζ6), so only its speed picks the member. Interpolating between the
members' commands is not done: μ* is a table of discrete roll commands, and no measurement
here shows an interpolation of neighbouring members' values paying (see docs/solving.md,
"Wind").

The library file is one ``.npz`` holding each member's own policy file (as
:meth:`Policy.save` writes it, every check of :func:`load_policy` applies to each on reading)
and a small index; the compact binary for the aircraft does not carry a library yet.
"""

from __future__ import annotations

import json
import os
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

import numpy as np
from numpy.typing import ArrayLike, NDArray

from uavtrack._utils.io import write_atomic_with
from uavtrack.config import Config
from uavtrack.exceptions import PolicyFileError
from uavtrack.model import as_rows
from uavtrack.policy.file import load_policy
from uavtrack.policy.tables import Policy

__all__ = ["LIBRARY_FORMAT", "PolicyLibrary", "is_library", "load_library"]

LIBRARY_FORMAT = "uavtrack-policy-library"
"""The ``format`` field of a library file's index."""
_LIBRARY_VERSION = 1


@dataclass(frozen=True, eq=False)
class PolicyLibrary:
    """Stochastic policies ``members`` planned at the wind speeds ``speeds`` (m/s, strictly
    increasing), on one grid apart from the wind-direction axis (one point at W = 0)."""

    speeds: tuple[float, ...]
    members: tuple[Policy, ...]

    def __post_init__(self) -> None:
        if len(self.speeds) == 0 or len(self.speeds) != len(self.members):
            raise ValueError(
                f"a library of {len(self.members)} policies for {len(self.speeds)} speeds; "
                "expected one policy per speed, at least one"
            )
        if any(b <= a for a, b in zip(self.speeds, self.speeds[1:], strict=False)):
            raise ValueError(f"speeds = {list(self.speeds)}: expected strictly increasing")
        first = self.members[0].config
        for w, p in zip(self.speeds, self.members, strict=True):
            c = p.config
            if c.model != "stochastic" or p.is_game:
                raise ValueError(f"member at {w:g} m/s: a {c.model} policy; expected μ*")
            if c.wind.speed != w:
                raise ValueError(
                    f"member at {w:g} m/s: planned for [wind] speed = {c.wind.speed:g} m/s"
                )
            if c.axes()[:5] != first.axes()[:5] or c.solver.period != first.solver.period:
                raise ValueError(
                    f"member at {w:g} m/s: its grid or hold differs from the first member's"
                )

    @property
    def config(self) -> Config:
        """The first member's config (the grid, the world and the hold all members share)."""
        return self.members[0].config

    def select(self, wind_speed: ArrayLike) -> NDArray[np.int64]:
        """The member index for each wind-speed estimate (m/s): the nearest of ``speeds``, the
        lower one on a tie."""
        w = np.atleast_1d(np.asarray(wind_speed, dtype=np.float64))
        if not np.all(np.isfinite(w)) or np.any(w < 0):
            raise ValueError("wind_speed: expected finite estimates >= 0 (m/s)")
        s = np.asarray(self.speeds)
        hi = np.clip(np.searchsorted(s, w, side="left"), 0, len(s) - 1)
        lo = np.clip(hi - 1, 0, len(s) - 1)
        return np.where(np.abs(w - s[lo]) <= np.abs(s[hi] - w), lo, hi).astype(np.int64)

    def command(
        self, uav_state: ArrayLike, target_state: ArrayLike, wind: ArrayLike
    ) -> NDArray[np.float64]:
        """Roll commands (rad) from world states, UAV (N, 4) and target (N, 4) as for
        :meth:`Policy.command`, and wind estimates (N, 2) or one (2,) m/s (blowing to): each
        row flies the member nearest its estimate's speed, with the estimate's direction as
        ζ6 (the W = 0 member, windless, applies eqs 28–29 to the estimate)."""
        u = as_rows(uav_state, 4, "uav_state")
        t = as_rows(target_state, 4, "target_state")
        w = as_rows(wind, 2, "wind")
        if w.shape[0] == 1 and u.shape[0] > 1:
            w = np.repeat(w, u.shape[0], axis=0)
        if not (u.shape[0] == t.shape[0] == w.shape[0]):
            raise ValueError(
                f"uav_state has {u.shape[0]} rows, target_state {t.shape[0]}, wind {w.shape[0]}"
            )
        pick = self.select(np.hypot(w[:, 0], w[:, 1]))
        out = np.empty(u.shape[0])
        for r in range(u.shape[0]):
            m = self.members[int(pick[r])]
            out[r] = m.command(u[r], t[r], wind=(float(w[r, 0]), float(w[r, 1])))[0]
        return out

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Writes the library to ``path`` (one .npz: the members' policy files and an index),
        atomically, one member at a time (the file is never held whole in memory)."""
        index = {
            "format": LIBRARY_FORMAT,
            "format_version": _LIBRARY_VERSION,
            "speeds": list(self.speeds),
        }

        def write(f: BinaryIO) -> None:
            with zipfile.ZipFile(f, "w", zipfile.ZIP_STORED, allowZip64=True) as z:
                _put(z, "index", np.frombuffer(json.dumps(index).encode(), dtype=np.uint8))
                with tempfile.TemporaryDirectory() as tmp:
                    for k, p in enumerate(self.members):
                        member = p.save(Path(tmp) / f"member{k}.npz")
                        _put(z, f"member{k}", np.fromfile(member, dtype=np.uint8))
                        member.unlink()

        return write_atomic_with(Path(path), write)

    def __repr__(self) -> str:
        return f"PolicyLibrary(speeds={list(self.speeds)}, config={self.members[0].config.name!r})"


def _put(z: zipfile.ZipFile, name: str, a: np.ndarray) -> None:
    """One array as ``name.npy`` in the archive, as ``np.savez`` stores it."""
    with z.open(f"{name}.npy", "w", force_zip64=True) as out:
        np.lib.format.write_array(out, a, allow_pickle=False)


def is_library(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a library file (an ``.npz`` whose index says so), not a policy."""
    try:
        with zipfile.ZipFile(path) as z:
            return "index.npy" in z.namelist()
    except (zipfile.BadZipFile, OSError):
        return False


def load_library(path: str | os.PathLike[str]) -> PolicyLibrary:
    """Reads a library written by :meth:`PolicyLibrary.save`; each member is read and checked
    as :func:`load_policy` checks a policy file."""
    p = Path(path)
    if not p.is_file():
        raise PolicyFileError(f"{p}: no such policy library")
    members = []
    try:
        with np.load(p, allow_pickle=False) as z:
            index = json.loads(bytes(z["index"]).decode())
            if not isinstance(index, dict) or index.get("format") != LIBRARY_FORMAT:
                raise PolicyFileError(f"{p}: not a uavtrack policy library")
            if index.get("format_version") != _LIBRARY_VERSION:
                raise PolicyFileError(
                    f"{p}: library format version {index.get('format_version')!r}; expected "
                    f"{_LIBRARY_VERSION}"
                )
            speeds = tuple(float(s) for s in index["speeds"])
            # One member at a time: its file is read, checked and dropped before the next.
            with tempfile.TemporaryDirectory() as tmp:
                for k in range(len(speeds)):
                    if f"member{k}" not in z.files:
                        raise PolicyFileError(f"{p}: member {k} ({speeds[k]:g} m/s) is missing")
                    f = Path(tmp) / f"member{k}.npz"
                    z[f"member{k}"].tofile(f)
                    members.append(load_policy(f))
                    f.unlink()
    except PolicyFileError:
        raise
    except (zipfile.BadZipFile, OSError, ValueError, EOFError, KeyError) as e:
        raise PolicyFileError(f"{p}: not a readable policy library ({e})") from None
    try:
        return PolicyLibrary(speeds, tuple(members))
    except ValueError as e:
        raise PolicyFileError(f"{p}: {e}") from None
