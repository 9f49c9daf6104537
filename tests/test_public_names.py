"""The package split of issue #21 changes no caller: every public name the split modules had
(``uavtrack.config``, ``uavtrack.identify``, ``uavtrack.identify_roll``, the policy modules,
the package facade) is importable from the same place, and the public classes keep their
methods with the same signatures.

The lists below were computed from the code before the split (commit 362e9ee): the names each
module defined (not those it imported for its own use) and its ``__all__``; names added since
are marked with the issue that added them.
"""

from __future__ import annotations

import importlib
import inspect

import pytest

NAMES: dict[str, tuple[str, ...]] = {
    "uavtrack": (
        "PRESETS",
        "Config",
        "ConfigError",
        "Policy",
        "PolicyFileError",
        "PolicyFormatError",
        "TargetFit",
        "__version__",
        "design",  # added by issue #25 (the design search), after the split
        "fit_target",
        "load_config",
        "load_policy",
        "load_preset",
        "solve",
    ),
    "uavtrack.config": (
        "Axis",
        "CameraConfig",
        "Config",
        "ConfigError",
        "CostConfig",
        "DEFAULT_PRESET",
        "GridConfig",
        "MODELS",
        "PRESETS",
        "ROLL_SOURCES",
        "RollResponseConfig",
        "SAMPLINGS",
        "SolverConfig",
        "TargetConfig",
        "UavConfig",
        "load_config",
        "load_preset",
        "resolve",
        "toml_dumps",
    ),
    "uavtrack.identify": (
        "Array",
        "Estimate",
        "GAP_FACTOR",
        "Holds",
        "PARAMETERS",
        "PARTS",
        "TargetFit",
        "fit_target",
        "track_holds",
        "window",
    ),
    "uavtrack.identify_roll": (
        "Array",
        "RollTrial",
        "identify_roll",
        "roll_pairs",
        "write_roll_csv",
    ),
    "uavtrack.policy.file": (
        "FORMAT_NAME",
        "FORMAT_VERSION",
        "load_policy",
        "read_policy",
        "write_policy",
    ),
    "uavtrack.policy.tables": (
        "GameTables",
        "MAX_TARGET_ACTIONS",
        "MIXED",
        "Policy",
        "SolveReport",
    ),
    "uavtrack.policy.binary": (
        "ExportReport",
        "FORMATS",
        "PROB_UNIT",
        "encode",
        "export_policy",
        "open_binary",
    ),
}

ALL: dict[str, tuple[str, ...]] = {
    "uavtrack.config": (  # SUCCESSORS (the solver option) and the sensor names added since
        "DEFAULT_PRESET",
        "PRESETS",
        "SAMPLINGS",
        "SENSOR_PRESETS",  # added by issue #22 ([sensor]), after the split
        "SUCCESSORS",  # added by issue #26 ([solver] successor), after the split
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
    ),
    "uavtrack.identify": (
        "GAP_FACTOR",
        "KS_LEVEL",  # added by issue #24 (noisy logs), after the split
        "NEGLIGIBLE_NOISE",  # issue #24
        "PARAMETERS",
        "PARTS",
        "TURN_FLOOR",  # issue #24
        "Estimate",
        "Holds",
        "TargetFit",
        "fit_target",
        "track_holds",
        "window",
    ),
    "uavtrack.identify_roll": ("RollTrial", "identify_roll", "roll_pairs", "write_roll_csv"),
}

MEMBERS: dict[str, dict[str, str]] = {
    "uavtrack.config.Config": {
        "__init__": "(self, name: 'str', description: 'str', model: 'str', "
        "seed: 'int', uav: 'UavConfig', roll_response: "
        "'RollResponseConfig', target: 'TargetConfig', cost: "
        "'CostConfig', camera: 'CameraConfig', grid: "
        "'GridConfig', solver: 'SolverConfig', sensor: 'SensorConfig' = "
        "<factory>, wind: 'WindConfig' = <factory>, source: 'str' = '<dict>') -> None",
        # sensor: issue 22, wind: issue 27, both defaulted
        "axes": "(self) -> 'list[Axis]'",
        "axes_si": "(self) -> 'list[tuple[float, float, int, bool]]'",
        "digest": "(self) -> 'str'",
        "from_dict": "(cls, data: 'Mapping[str, Any]', source: 'str' = '<dict>') -> 'Config'",
        "has_wind": "property",  # issue 27
        "n_states": "property",
        "to_dict": "(self) -> 'dict[str, Any]'",
        "to_toml": "(self) -> 'str'",
        "wind_axis": "(self) -> 'Axis'",  # issue 27
        "with_overrides": "(self, overrides: 'Mapping[str, Any]') -> 'Config'",
        "with_wind_speed": "(self, speed: 'float') -> 'Config'",  # issue 27
    },
    "uavtrack.identify.Estimate": {
        "__init__": "(self, key: 'str', symbol: 'str', unit: 'str', "
        "value: 'float', low: 'float', high: 'float', "
        "holds: 'int', how: 'str') -> None",
        "interval": "property",
    },
    "uavtrack.identify.Holds": {
        "__init__": "(self, period: 'float', track: 'NDArray[np.int64]', "
        "index: 'NDArray[np.int64]', t0: 'Array', v0: "
        "'Array', v1: 'Array', dpsi: 'Array', dx: 'Array', "
        "dy: 'Array', heldout: 'NDArray[np.bool_]') -> None",
        "accel": "property",
        "n": "property",
        "select": "(self, mask: 'NDArray[np.bool_]') -> 'Holds'",
        "turn_rate": "property",
    },
    "uavtrack.identify.TargetFit": {
        "__getitem__": "(self, key: 'str') -> 'float'",
        "__init__": "(self, period: 'float', estimates: 'dict[str, "
        "Estimate]', holds: 'Holds', n_fit: 'int', "
        "n_heldout: 'int', sources: 'tuple[str, ...]', "
        "bootstrap: 'int', seed: 'int', block: 'int', "
        "failed: 'int', gof: 'dict[str, float]', "
        "settings: 'dict[str, float]', noise: 'dict[str, Any]' = <factory>, "
        "raw: 'dict[str, float]' = <factory>, gof_level: 'float' = nan, "
        "warnings: 'tuple[str, ...]' = ()) -> None",  # noise … warnings: issue 24, defaulted
        "apply": "(self, config: 'Config', parts: 'str' = 'all') -> 'Config'",
        "config_overrides": "(self, parts: 'str' = 'all') -> 'dict[str, Any]'",
        "model_config": "(self, base: 'Config | None' = None) -> 'Config'",
        "observed": "(self) -> 'dict[str, Array]'",
        "predicted": "(self, per_hold: 'int | None' = None, *, seed: "
        "'int | None' = None) -> 'dict[str, Array]'",
        "speed_axis": "(self, step: 'float' = 1.0, *, start: 'float' "
        "= 0.0, below: 'float | None' = None) -> "
        "'dict[str, float]'",
        "table": "(self) -> 'str'",
        "to_toml": "(self, parts: 'str' = 'all') -> 'str'",
        "values": "property",
        "write": "(self, path: 'str | os.PathLike[str]', parts: 'str' = 'all') -> 'Path'",
    },
    "uavtrack.policy.Policy": {
        "__init__": "(self, config: 'Config', seed: 'int', mu: "
        "'NDArray[np.uint8]', values: 'NDArray[np.float32]', "
        "stages: 'tuple[int, ...]' = (0,), meta: 'dict[str, "
        "Any]' = <factory>, report: 'SolveReport | None' = "
        "None, game: 'tuple[GameTables, ...] | None' = None) "
        "-> None",
        "command": "(self, uav_state: 'ArrayLike', target_state: "
        "'ArrayLike', *, wind: 'tuple[float, float]' = (0.0, "
        "0.0), rng: 'np.random.Generator | None' = None) -> "
        "'NDArray[np.float64]'",
        "command_shares": "(self, stage: 'int' = 0) -> 'dict[str, float]'",
        "commands": "property",
        "export": "(self, path: 'str | os.PathLike[str]', *, format: 'str' "
        "= 'bin', all_stages: 'bool' = False, values: 'bool' = "
        "False) -> 'ExportReport'",
        "flat_index": "(self, zeta: 'ArrayLike') -> 'tuple[NDArray[np.int64], NDArray[np.bool_]]'",
        "is_game": "property",
        "n_zeta": "property",  # issue 27
        "pure_share": "(self, stage: 'int' = 0) -> 'float'",
        "query": "(self, zeta: 'ArrayLike', *, stage: 'int' = 0, "
        "return_outside: 'bool' = False) -> 'NDArray[np.float64] "
        "| tuple[NDArray[np.float64], NDArray[np.bool_]]'",
        "query_deg": "(self, zeta: 'ArrayLike', *, stage: 'int' = 0) -> 'NDArray[np.float64]'",
        "sample": "(self, zeta: 'ArrayLike', rng: 'np.random.Generator', "
        "*, stage: 'int' = 0) -> 'NDArray[np.float64]'",
        "save": "(self, path: 'str | os.PathLike[str]') -> 'Path'",
        "target_strategy": "(self, zeta: 'ArrayLike', *, stage: 'int' = 0) "
        "-> 'tuple[NDArray[np.float64], "
        "NDArray[np.float64]]'",
        "value": "(self, zeta: 'ArrayLike', *, stage: 'int' = 0) -> 'NDArray[np.float64]'",
    },
}


@pytest.mark.parametrize("module", sorted(NAMES))
def test_every_name_is_importable_where_it_was(module: str) -> None:
    m = importlib.import_module(module)
    missing = [n for n in NAMES[module] if not hasattr(m, n)]
    assert not missing, f"{module} lost {missing}"


@pytest.mark.parametrize("module", sorted(ALL))
def test_star_exports_are_unchanged(module: str) -> None:
    assert list(importlib.import_module(module).__all__) == list(ALL[module])


@pytest.mark.parametrize("qualname", sorted(MEMBERS))
def test_public_classes_keep_their_methods(qualname: str) -> None:
    module, _, name = qualname.rpartition(".")
    cls = getattr(importlib.import_module(module), name)
    got: dict[str, str] = {}
    for attr, value in vars(cls).items():
        if attr.startswith("_") and attr not in ("__getitem__", "__init__"):
            continue
        if isinstance(value, classmethod | staticmethod):
            value = value.__func__
        if inspect.isfunction(value):
            got[attr] = str(inspect.signature(value))
        elif isinstance(value, property):
            got[attr] = "property"
    assert got == MEMBERS[qualname]


def test_facade_names_are_the_objects_of_their_new_homes() -> None:
    import uavtrack
    from uavtrack.config import schema, tables
    from uavtrack.identify import fit, roll

    assert uavtrack.Config is schema.Config
    assert uavtrack.config.UavConfig is tables.UavConfig
    assert uavtrack.TargetFit is fit.TargetFit and uavtrack.fit_target is fit.fit_target
    from uavtrack import design_search

    assert uavtrack.design is design_search.design
    identify_roll = importlib.import_module("uavtrack.identify_roll")
    assert identify_roll.identify_roll is roll.identify_roll
