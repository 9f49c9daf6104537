"""Atomic file writing: every file uavtrack writes goes to a temporary file in the destination's
folder first and is renamed into place, so a failure never leaves a half-written file."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import BinaryIO

__all__ = ["FILE_MODE", "write_atomic", "write_atomic_with"]

FILE_MODE = 0o644
"""Mode of the files uavtrack writes (before the umask): readable by everyone, like ``open``'s
files, so a colleague or a web server can read a report."""


def write_atomic(path: str | os.PathLike[str], data: bytes | str) -> Path:
    """Writes ``data`` (bytes, or text as UTF-8) to ``path`` atomically; returns the path.

    The file gets :data:`FILE_MODE` masked by the process umask (``mkstemp`` alone would give
    0600). The folder must exist (OSError naming it otherwise)."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    return write_atomic_with(path, lambda f: f.write(raw))


def write_atomic_with(path: str | os.PathLike[str], writer: Callable[[BinaryIO], object]) -> Path:
    """:func:`write_atomic` for a file written piece by piece: ``writer`` gets the open
    temporary file (binary) and writes it; the file is renamed into place only if it returns."""
    dest = Path(path)
    folder = dest.parent if str(dest.parent) else Path()
    if not folder.exists():
        raise OSError(f"{dest}: folder {folder} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as f:
            writer(f)
            f.flush()
            os.fchmod(f.fileno(), FILE_MODE & ~_umask())
            os.fsync(f.fileno())
        os.replace(tmp, dest)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return dest


def _umask() -> int:
    """The process umask (read by setting and restoring it: the only portable way)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
