"""Solved policies: the tables and their lookups (:mod:`.tables`), the ``.npz`` policy file
(:mod:`.file`) and the compact binary for the aircraft (:mod:`.binary`).

Bottom up: :mod:`._npz` (the ``.npz`` layout and its writer) and :mod:`.binary` need a policy
only as what they are given; :mod:`.tables` (:class:`Policy`, whose ``save`` and ``export``
call them); :mod:`.file` (reading a policy file back into a :class:`Policy`)."""

from uavtrack.exceptions import PolicyFileError, PolicyFormatError
from uavtrack.policy.binary import (
    FORMATS,
    PROB_UNIT,
    ExportReport,
    encode,
    encode_library,
    export_library,
    export_policy,
    is_library_binary,
    library_digest,
    open_binary,
    open_library_binary,
)
from uavtrack.policy.file import FORMAT_NAME, FORMAT_VERSION, load_policy, read_policy, write_policy
from uavtrack.policy.library import LIBRARY_FORMAT, PolicyLibrary, is_library, load_library
from uavtrack.policy.tables import MAX_TARGET_ACTIONS, MIXED, GameTables, Policy, SolveReport

__all__ = [
    "FORMATS",
    "FORMAT_NAME",
    "FORMAT_VERSION",
    "LIBRARY_FORMAT",
    "MAX_TARGET_ACTIONS",
    "MIXED",
    "PROB_UNIT",
    "ExportReport",
    "GameTables",
    "Policy",
    "PolicyFileError",
    "PolicyFormatError",
    "PolicyLibrary",
    "SolveReport",
    "encode",
    "encode_library",
    "export_library",
    "export_policy",
    "is_library",
    "is_library_binary",
    "library_digest",
    "load_library",
    "load_policy",
    "open_binary",
    "open_library_binary",
    "read_policy",
    "write_policy",
]
