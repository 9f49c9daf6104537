"""Run configuration: TOML presets and user files, validated into frozen dataclasses.

A configuration holds every parameter of the paper's two models (Tables 1–6, PAPER_NOTES.md):
the UAV, the roll-response library of the stochastic model (our Section 3.2 reconstruction), the
target, the cost, the camera, the state grid and the solver. Files are TOML; a user file may start
from a preset with ``preset = "NAME"`` and override any field. Angles are written in degrees in
the files (``*_deg`` names) and exposed in radians through properties; everything else is SI.

**Including a target model.** Instead of a ``[target]`` table, a file (a user file, a preset, or
a dict given to :meth:`Config.from_dict` / :meth:`Config.with_overrides`) may name a TOML file
that holds one, ``target = "target.toml"``, for example the output of ``uavtrack fit-target``
(:mod:`uavtrack.identify`). The path is relative to the including file's folder (the current
folder for dicts). The included file's ``[target]`` table, and nothing else of it, takes the
place of the including file's: with ``preset = "NAME"`` it is merged over the preset's
``[target]`` (keys it does not set keep the preset's values); in a complete file it must set
every key. Includes do not nest (the included ``[target]`` must be a table). An error in the
included table names the including file, the key and the included file, e.g. ``run.toml:
target.accel_std = -1.0: expected a finite number >= 0 (m/s²) (in the [target] table of
/abs/fit.toml, included by target = 'fit.toml')``. The resolved Config is the same as with the
table written inline: :meth:`Config.to_dict` and :meth:`Config.digest` see only the values.

Each field declares its type, range and unit once, as a :mod:`uavtrack._utils.fields` spec in its
dataclass metadata; one parser applies them table by table, and the checks that relate fields
(the roll set C and Δ, the grid's circle and speed set W, the hold period against the
roll-response timings, …) come after it.

The package, bottom up (each module imports only those listed before it; ``tests/test_layers.py``
checks it):

- :mod:`.toml`: reading TOML text, and the small writer :func:`toml_dumps`;
- :mod:`.tables`: the dataclasses of the tables (:class:`UavConfig`, :class:`RollResponseConfig`,
  :class:`TargetConfig`, :class:`CostConfig`, :class:`CameraConfig`, :class:`GridConfig` and its
  :class:`Axis`, :class:`SolverConfig`, :class:`SensorConfig`) with their field specs, and the
  accepted values (:data:`MODELS`, :data:`SAMPLINGS`, :data:`SUCCESSORS`, :data:`ROLL_SOURCES`,
  :data:`SENSOR_MODELS`, :data:`TRACKERS`, :data:`ENGINES`);
- :mod:`.presets`: the bundled presets (:data:`PRESETS`, :data:`DEFAULT_PRESET`,
  :data:`SENSOR_PRESETS`) and their files;
- :mod:`.validate`: the parser of the field specs and the checks across fields;
- :mod:`.load`: files, ``preset = "NAME"``, the ``target = "FILE"`` include, overrides;
- :mod:`.schema`: :class:`Config` itself (grid, serialisation, digest, ``from_dict``,
  ``with_overrides``) and :func:`load_preset`, :func:`load_config`, :func:`load_sensor`,
  :func:`resolve`.

The modules below :mod:`.schema` are handed the Config class by its constructors rather than
import it. Every public name is importable from here.
"""

from uavtrack.config.presets import DEFAULT_PRESET, PRESETS, SENSOR_PRESETS
from uavtrack.config.schema import Config, load_config, load_preset, load_sensor, resolve
from uavtrack.config.tables import MODELS as MODELS
from uavtrack.config.tables import ROLL_SOURCES as ROLL_SOURCES
from uavtrack.config.tables import (
    SAMPLINGS,
    SUCCESSORS,
    Axis,
    CameraConfig,
    CostConfig,
    GridConfig,
    RollResponseConfig,
    SensorConfig,
    SolverConfig,
    TargetConfig,
    UavConfig,
)
from uavtrack.config.toml import toml_dumps
from uavtrack.exceptions import ConfigError

__all__ = [
    "DEFAULT_PRESET",
    "PRESETS",
    "SAMPLINGS",
    "SENSOR_PRESETS",
    "SUCCESSORS",
    "Axis",
    "CameraConfig",
    "Config",
    "ConfigError",
    "CostConfig",
    "GridConfig",
    "RollResponseConfig",
    "SensorConfig",
    "SolverConfig",
    "TargetConfig",
    "UavConfig",
    "load_config",
    "load_preset",
    "load_sensor",
    "resolve",
    "toml_dumps",
]
