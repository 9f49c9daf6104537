"""Design search (issue 25): from a base config and a space of settings to the best
flight-ready policy, searched on Ray (``uavtrack design``, :func:`design`).

Each candidate of the space (:mod:`.space`) is solved, exported to its compact binary and flown
from that binary, paired on common random numbers against the auto-tuned LGVF on every target
and wind (:mod:`.unit`); a successive-halving screen solves cheap grids first and the
finalists at full scale (:mod:`.search`); finished units stay on disk (:mod:`.store`), so an
interrupted design resumes; the table, the report and the winner are written by
:mod:`.output`. Ray is the ``design`` extra (``pip install 'uavtrack[design]'``).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

from uavtrack._utils.io import write_atomic
from uavtrack.config import Config, load_config
from uavtrack.design_search.output import write_outputs
from uavtrack.design_search.search import (
    CandidateResult,
    DesignResult,
    require_ray,
    run_search,
    start_ray,
)
from uavtrack.design_search.space import SEARCH_KEYS, Candidate, Space, load_space

__all__ = [
    "SEARCH_KEYS",
    "Candidate",
    "CandidateResult",
    "DesignResult",
    "Space",
    "design",
    "load_space",
    "require_ray",
]


def design(
    config: Config | str | os.PathLike[str],
    space: Space | str | os.PathLike[str],
    out: str | os.PathLike[str],
    *,
    address: str | None = None,
    workers: int | None = None,
    use_ray: bool = True,
    progress: bool = False,
    argv: Sequence[str] | None = None,
    on_unit: Callable[[str, str], None] | None = None,
) -> DesignResult:
    """Searches ``space`` (a :class:`Space` or the path of a space.toml) over the base
    ``config`` (a Config or a TOML file) into the folder ``out``: design.csv, report.html,
    best/ and units/ (the finished units, reused when the same design runs again).

    Runs on Ray: the cluster at ``address`` (``ray://…`` or ``HOST:PORT``), else a local Ray
    of ``workers`` CPUs on the loopback address (a Ray already initialized in this process is
    used as it is); ``use_ray=False`` runs every unit in this process (same results).
    ``on_unit(event, key)`` is called as each unit is found on disk (``"reused"``) or
    finished (``"computed"``)."""
    base = config if isinstance(config, Config) else load_config(config)
    sp = space if isinstance(space, Space) else load_space(space, base)
    if sp.base != base:
        raise ValueError(f"space {sp.source}: was validated against another base config")
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise ValueError(f"output {folder}: exists and is not a folder")
    folder.mkdir(parents=True, exist_ok=True)
    write_atomic(folder / "base.toml", base.to_toml())
    if sp.text:
        write_atomic(folder / "space.toml", sp.text)
    ray = require_ray() if use_ray else None
    stop = start_ray(address, workers) if use_ray else None
    try:
        result = run_search(sp, folder, ray=ray, progress=progress, on_unit=on_unit)
    finally:
        if stop is not None:
            stop()
    write_outputs(result, argv)
    return result
