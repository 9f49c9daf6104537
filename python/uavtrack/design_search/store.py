"""The finished units of a design on disk: ``DIR/units/KEY/`` holds a unit's ``result.json``
and, for a candidate, its ``policy.bin`` and ``policy.npz``. Every file is written atomically
(a temporary file, then a rename), and ``result.json`` last: a unit counts as done exactly when
its ``result.json`` is there, so a design interrupted at any point resumes from what was
finished, and redoes at most the units that were running."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from uavtrack._utils.io import write_atomic

__all__ = ["RESULT", "UnitStore"]

RESULT = "result.json"
"""The file whose presence marks a unit done."""
FORMAT = "uavtrack-design-unit"


class UnitStore:
    """The units folder of a design (``DIR/units``)."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)

    def path(self, key: str) -> Path:
        """The folder of unit ``key``."""
        return self.folder / key

    def load(self, key: str) -> dict[str, Any] | None:
        """The result of unit ``key``, or None when it is not finished (no ``result.json``,
        or a candidate's binary or policy file is missing)."""
        d = self.path(key)
        try:
            data = json.loads((d / RESULT).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            return None
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            return None
        if data.get("kind") == "candidate" and not all(
            (d / f).is_file() for f in ("policy.bin", "policy.npz")
        ):
            return None
        return data

    def save(self, key: str, result: dict[str, Any], files: dict[str, bytes] | None = None) -> None:
        """Writes unit ``key``: its ``files`` first, then ``result.json``, each atomically."""
        d = self.path(key)
        d.mkdir(exist_ok=True)
        for name, data in (files or {}).items():
            write_atomic(d / name, data)
        text = json.dumps({"format": FORMAT, **result}, indent=1, allow_nan=True)
        write_atomic(d / RESULT, text + "\n")
