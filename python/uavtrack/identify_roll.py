"""Roll-response identification in JSBSim: the module :mod:`uavtrack.identify.roll`, under
the name it had before the identification modules became the package :mod:`uavtrack.identify`
(issue #21). Every name of that module is importable from here."""

from uavtrack.identify.roll import Array as Array
from uavtrack.identify.roll import RollTrial, identify_roll, roll_pairs, write_roll_csv

__all__ = ["RollTrial", "identify_roll", "roll_pairs", "write_roll_csv"]
