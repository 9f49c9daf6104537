"""The exceptions of uavtrack, in one place.

Each subclasses :class:`ValueError`, so code written against earlier versions (``except
ValueError``) keeps working, except :class:`MemoryLimitError`, a :class:`MemoryError`. The Rust
core raises :class:`PolicyFormatError` itself (the binding imports it from here), so this module
must import nothing of uavtrack's.
"""

from __future__ import annotations

__all__ = [
    "ConfigError",
    "MemoryLimitError",
    "PolicyFileError",
    "PolicyFormatError",
    "TrackFileError",
]


class ConfigError(ValueError):
    """An invalid, missing or unreadable configuration; the message names source and key."""

    def __init__(self, message: str, *, source: str | None = None, key: str | None = None):
        super().__init__(message)
        self.source = source
        self.key = key


class PolicyFileError(ValueError):
    """A policy file that is missing, corrupt, truncated or from an incompatible version."""


class PolicyFormatError(PolicyFileError):
    """A compact policy binary (``embedded_export/FORMAT.md``) that the reader refuses.

    ``kind`` is the reader's error kind, the name of the ``uavtrack_policy::Error`` variant
    (for example ``"Checksum"`` or ``"Truncated"``)."""

    def __init__(self, message: str, kind: str) -> None:
        super().__init__(message)
        self.kind = kind

    def __reduce__(self) -> tuple[type[PolicyFormatError], tuple[str, str]]:
        return (type(self), (str(self), self.kind))


class TrackFileError(ValueError):
    """A target-track CSV that cannot be used; the message names the file, line and column."""


class MemoryLimitError(MemoryError):
    """A solve whose estimated peak memory exceeds the memory available (or the limit given),
    refused before it allocates; the message names the estimate, the limit and how to shrink
    the grid."""

    def __init__(self, message: str, *, estimate: int = 0, limit: int = 0) -> None:
        super().__init__(message)
        self.estimate = estimate
        self.limit = limit

    def __reduce__(self) -> tuple[type[MemoryLimitError], tuple[str], dict[str, int]]:
        return (type(self), (str(self),), {"estimate": self.estimate, "limit": self.limit})
