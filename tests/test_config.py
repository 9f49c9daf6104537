"""Configuration layer: presets, SI helpers, serialisation, user files and every rejection."""

from __future__ import annotations

import copy
import math
import tomllib
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from uavtrack.config import (
    DEFAULT_PRESET,
    PRESETS,
    Axis,
    Config,
    ConfigError,
    load_config,
    load_preset,
    resolve,
    toml_dumps,
)

STATE_COUNTS = {
    "paper-stochastic": 34_838_640,
    "paper-game": 9_032_640,
    "quick-game": 138_720,
    "quick-stochastic": 225_000,
    "road-stochastic": 43_354_752,
    "quick-road": 315_000,
    "road-generator": 37_935_408,
    "quick-road-generator": 262_500,
    "wing-road-generator": 37_935_408,
    "j3cub-stochastic": 225_000,
    "j3cub-paper": 34_838_640,
    "wing-stochastic": 34_838_640,
    "wing-road": 43_354_752,
    "paper-multilinear": 11_510_640,
    "paper-fast": 11_510_640,
    "quick-wind": 104_040,  # a wind library (issue 27): its W = 0 member; 832,320 in wind
    "paper-wind": 2_211_840,  # its W = 0 member; 17,694,720 in wind
    "wing-wind": 2_211_840,
    "road-wind": 2_752_512,  # 22,020,096 in wind
    "j3cub-wind": 2_211_840,
    "wing-road-wind": 2_752_512,  # 22,020,096 in wind
    "sumo-road": 14_324_352,
}


def complete(preset: str = "paper-stochastic") -> dict[str, Any]:
    """A complete, valid TOML-shaped dict (a deep copy of a preset's)."""
    return copy.deepcopy(load_preset(preset).to_dict())


def put(d: dict[str, Any], dotted: str, value: Any) -> dict[str, Any]:
    """Set ``dotted`` key in ``d`` (in place) and return ``d``."""
    *parents, last = dotted.split(".")
    for p in parents:
        d = d[p]
    d[last] = value
    return d


def rejected(data: dict[str, Any], *fragments: str, source: str = "<dict>") -> str:
    """Assert that ``data`` is rejected with a message naming source and every fragment."""
    with pytest.raises(ConfigError) as info:
        Config.from_dict(data)
    msg = str(info.value)
    assert msg.startswith(f"{source}: "), msg
    for f in fragments:
        assert f in msg, f"{f!r} not in {msg!r}"
    return msg


def with_key(dotted: str, value: Any, preset: str = "paper-stochastic") -> dict[str, Any]:
    """A complete dict of ``preset`` with one key set."""
    d = complete(preset)
    put(d, dotted, value)
    return d


# ------------------------------------------------------------------------------------------------
# Presets and helpers


def test_preset_names() -> None:
    assert set(PRESETS) == set(STATE_COUNTS)
    assert DEFAULT_PRESET == "quick-stochastic"


@pytest.mark.parametrize("name", PRESETS)
def test_presets_load_with_state_counts(name: str) -> None:
    cfg = load_preset(name)
    assert cfg.name == name
    assert cfg.source == f"preset {name}"
    assert cfg.seed == 1
    assert cfg.n_states == STATE_COUNTS[name]
    assert cfg.model == ("game" if "game" in name else "stochastic")


@pytest.mark.parametrize("name", PRESETS)
def test_preset_files_are_complete_and_commented(
    name: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = Path(__file__).parents[1] / "python" / "uavtrack" / "presets" / f"{name}.toml"
    monkeypatch.chdir(path.parent)  # a preset's relative csv_path is beside it
    text = path.read_text(encoding="utf-8")
    assert text.startswith("#")
    if "road" in name:
        # The road presets say where their target came from: the drives' seeds and commands.
        # The reference road traffic is SUMO's (issue 24); the *-generator presets are fitted to
        # the home-made generator's drives.
        generator = name.endswith("generator")
        ref = "road-generator" if generator else "road-stochastic"
        src = text if name == ref else (path.parent / f"{ref}.toml").read_text(encoding="utf-8")
        assert ref in text.splitlines()[0] + text.splitlines()[1]
        assert "for s in 101 102 103 104 105 106" in src
        if generator:
            assert "uavtrack target-track --target road --seed $s" in src
            assert "uavtrack fit-target drive10?.csv --period 1 --parts speed" in src
        else:
            assert "uavtrack target-track --target sumo --seed $s" in src
            assert "uavtrack fit-target sumo10?.csv --period 1 --parts speed" in src
    else:
        assert "Table" in text.splitlines()[0]
    if name == "j3cub-stochastic":
        # The identified roll library says how it was made.
        assert (
            "uavtrack identify-roll --preset j3cub-stochastic --aircraft J3Cub --trials 20 --seed 1"
        ) in text
        assert (
            (path.parent / "j3cub-roll.csv")
            .read_text()
            .startswith("# roll responses of JSBSim J3Cub (uavtrack identify-roll)")
        )
    if name.startswith("wing-"):
        # The wing's identified roll libraries say how they were made (issue 23); the roll
        # library does not depend on the target, and wing-road-generator shares wing-road's;
        # wing-wind flies wing-stochastic's and wing-road-wind wing-road's (nor does it depend on
        # the wind).
        made_for = {"wing-wind": "wing-stochastic", "wing-road-wind": "wing-road"}.get(
            name, name.removesuffix("-generator")
        )
        assert (
            f"uavtrack identify-roll --preset {made_for} --aircraft zagi --trials 20 --seed 1"
            in text
        )
        csv = tomllib.loads(text)["uav"]["roll_response"]["csv_path"]
        head = (path.parent / csv).read_text().splitlines()[:2]
        assert head[0] == "# roll responses of JSBSim zagi (uavtrack identify-roll)"
        assert head[1].startswith(f"# config {made_for}: airspeed 18 m/s, altitude 170 m")
    data = tomllib.loads(text)
    assert "preset" not in data
    assert Config.from_dict(data) == load_preset(name)


def test_paper_values() -> None:
    game, sto = load_preset("paper-game"), load_preset("paper-stochastic")
    assert (game.target.max_speed, sto.target.max_speed) == (14.0, 18.0)
    assert game.grid.position.count == 97 and sto.grid.position.count == 127
    assert game.grid.speed.values().tolist() == list(range(0, 15, 2))
    assert sto.grid.speed.values().tolist() == list(range(18))
    assert sto.uav.airspeed_std**2 == pytest.approx(16 / 25)
    assert sto.cost.lambda1 == pytest.approx(16 / math.pi)
    assert sto.cost.lambda2 == pytest.approx(20 / math.pi)
    assert sto.cost.lambda3 == pytest.approx(3 / 200)
    assert sto.solver.samples == 1000 and sto.solver.horizon == 15
    quick = load_preset("quick-stochastic")
    assert (quick.solver.samples, quick.roll_response.library_size) == (40, 20)


def test_si_helpers() -> None:
    cfg = load_preset("paper-stochastic")
    np.testing.assert_allclose(cfg.uav.roll_commands, np.radians([-30, -15, 0, 15, 30]))
    assert cfg.uav.roll_step == pytest.approx(math.pi / 12)
    assert cfg.target.max_turn_rate == pytest.approx(2 * math.pi / 24)
    assert cfg.cost.azimuth_lo == pytest.approx(-math.pi / 2)
    assert cfg.cost.azimuth_hi == pytest.approx(-math.pi / 6)
    assert cfg.cost.elevation_ref == pytest.approx(math.pi / 4)
    assert cfg.roll_response.noise_std == pytest.approx(math.radians(0.5))
    assert cfg.roll_response.csv_file is None
    assert cfg.camera.pan_limits == pytest.approx((math.radians(-135), math.radians(15)))


def test_axes_display_and_si() -> None:
    cfg = load_preset("paper-stochastic")
    axes = cfg.axes()
    assert [a.count for a in axes] == [127, 127, 24, 5, 18]
    assert [a.unit for a in axes] == ["m", "m", "deg", "deg", "m/s"]
    assert [a.periodic for a in axes] == [False, False, True, False, False]
    assert axes[3].values().tolist() == [-30.0, -15.0, 0.0, 15.0, 30.0]
    assert axes[0].stop == 252.0 and axes[2].stop == 345.0
    si = cfg.axes_si()
    assert si[0] == (-252.0, 4.0, 127, False)
    start, step, count, periodic = si[2]
    assert (start, count, periodic) == (0.0, 24, True)
    assert count * step == pytest.approx(2 * math.pi)
    assert si[3][0] == pytest.approx(-math.pi / 6) and si[3][1] == pytest.approx(math.pi / 12)
    assert si[4] == (0.0, 1.0, 18, False)
    assert all(isinstance(c, int) for _, _, c, _ in si)


def test_axis_values() -> None:
    ax = Axis("position", -4.0, 2.0, 5, False, "m")
    assert ax.values().tolist() == [-4.0, -2.0, 0.0, 2.0, 4.0]
    assert ax.stop == 4.0


# ------------------------------------------------------------------------------------------------
# Serialisation


@pytest.mark.parametrize("name", PRESETS)
def test_to_toml_round_trip(name: str) -> None:
    cfg = load_preset(name)
    back = Config.from_dict(tomllib.loads(cfg.to_toml()))
    assert back == cfg
    assert back.digest() == cfg.digest()


def test_to_toml_round_trip_with_awkward_strings(tmp_path: Path) -> None:
    cfg = load_preset("quick-game").with_overrides(
        {"description": 'quotes " and \\ backslash\ttab\nnewline, γ*', "seed": 2**64 - 1}
    )
    path = tmp_path / "c.toml"
    path.write_text(cfg.to_toml(), encoding="utf-8")
    assert load_config(path) == cfg


def test_toml_dumps_nested() -> None:
    data = {"a": 1, "b": {"c": [1.5, 2.0], "d": {"e": "x"}, "f": {"g": True}}, "h.i": "y"}
    text = toml_dumps(data, inline=frozenset({"b.f"}))
    assert tomllib.loads(text) == data


def test_to_dict_is_plain() -> None:
    d = load_preset("paper-stochastic").to_dict()
    assert d["grid"]["position"] == {"start": -252.0, "stop": 252.0, "step": 4.0}
    assert d["uav"]["roll_response"]["source"] == "generated"
    assert isinstance(d["uav"]["roll_commands_deg"], list)


def test_digest_stable_and_sensitive() -> None:
    a, b = load_preset("quick-stochastic"), Config.from_dict(complete("quick-stochastic"))
    assert a.digest() == b.digest()
    assert len(a.digest()) == 64 and int(a.digest(), 16) >= 0
    assert a == b and a.source != b.source  # source is excluded from equality
    c = a.with_overrides({"solver": {"samples": 41}})
    assert c.digest() != a.digest()
    assert a.with_overrides({"seed": 2}).digest() != a.digest()
    assert a.with_overrides({}).digest() == a.digest()


def test_with_overrides() -> None:
    base = load_preset("quick-stochastic")
    cfg = base.with_overrides({"uav": {"altitude": 150}, "grid": {"speed": [0.0, 5.0, 10.0]}})
    assert cfg.uav.altitude == 150.0 and isinstance(cfg.uav.altitude, float)
    assert cfg.uav.airspeed == base.uav.airspeed
    assert cfg.grid.speed.values().tolist() == [0.0, 5.0, 10.0]
    assert cfg.source == "<quick-stochastic + overrides>"
    with pytest.raises(ConfigError, match=r"<quick-stochastic \+ overrides>: uav.altitude = 0"):
        base.with_overrides({"uav": {"altitude": 0}})


def test_with_overrides_roll_response_alias(tmp_path: Path) -> None:
    csv = tmp_path / "roll.csv"
    csv.write_text("trial,phi0_deg,r_deg,t_s,roll_deg\n", encoding="utf-8")
    base = load_preset("paper-stochastic")
    a = base.with_overrides({"roll_response": {"source": "csv", "csv_path": str(csv)}})
    b = base.with_overrides({"uav": {"roll_response": {"source": "csv", "csv_path": str(csv)}}})
    assert a == b and a.roll_response.csv_file == csv.resolve()
    assert a.roll_response.library_size == base.roll_response.library_size


# ------------------------------------------------------------------------------------------------
# User files and resolution


def test_user_file_with_preset(tmp_path: Path) -> None:
    path = tmp_path / "my.toml"
    path.write_text(
        'preset = "paper-game"\n'
        'name = "mine"\n'
        "seed = 7\n"
        "[uav]\naltitude = 150\n"
        "[grid]\nposition = [-8, -4, 0, 4, 8]\n"
        "[solver]\nhorizon = 3\n",
        encoding="utf-8",
    )
    cfg = load_config(path)
    base = load_preset("paper-game")
    assert (cfg.name, cfg.seed, cfg.uav.altitude, cfg.solver.horizon) == ("mine", 7, 150.0, 3)
    assert cfg.grid.position == Axis("position", -8.0, 4.0, 5, False, "m")
    assert cfg.grid.heading == base.grid.heading and cfg.target == base.target
    assert cfg.uav.airspeed == base.uav.airspeed and cfg.model == "game"
    assert cfg.source == str(path)
    assert cfg.n_states == 5 * 5 * 24 * 5 * 8


def test_axis_table_replaces_whole_axis(tmp_path: Path) -> None:
    path = tmp_path / "my.toml"
    path.write_text(
        'preset = "quick-stochastic"\n[grid]\nposition = { start = 0, stop = 2, step = 1 }\n',
        encoding="utf-8",
    )
    assert load_config(path).grid.position.values().tolist() == [0.0, 1.0, 2.0]
    path.write_text('preset = "quick-stochastic"\n[grid]\nposition = { step = 1 }\n')
    with pytest.raises(ConfigError, match=r"missing key 'grid.position.start'"):
        load_config(path)


def test_axis_list_equals_table() -> None:
    a = Config.from_dict(with_key("grid.speed", [float(v) for v in range(18)]))
    assert a == load_preset("paper-stochastic")
    one = Config.from_dict(with_key("grid.position", [0.0]))
    assert one.grid.position.count == 1 and one.n_states == 24 * 5 * 18
    assert Config.from_dict(one.to_dict()) == one


def test_complete_user_file(tmp_path: Path) -> None:
    path = tmp_path / "full.toml"
    path.write_text(load_preset("paper-game").to_toml(), encoding="utf-8")
    assert load_config(path) == load_preset("paper-game")


def test_resolve() -> None:
    assert resolve(None, None) == load_preset(DEFAULT_PRESET)
    assert resolve("paper-game", None).name == "paper-game"
    with pytest.raises(ConfigError, match="not both"):
        resolve("paper-game", "x.toml")


def test_paper_stochastic_top_speed_equal_to_airspeed_validates() -> None:
    # Table 4: v̄ = 18 = s̄, the grid W tops at 17 < s̄: valid.
    cfg = load_preset("paper-stochastic")
    assert cfg.target.max_speed == cfg.uav.airspeed == 18.0
    assert cfg.grid.speed.stop == 17.0


def test_csv_roll_response_relative_path(tmp_path: Path) -> None:
    (tmp_path / "data").mkdir()
    csv = tmp_path / "data" / "roll.csv"
    csv.write_text("phi0,r,t,roll\n", encoding="utf-8")
    path = tmp_path / "my.toml"
    path.write_text(
        'preset = "quick-stochastic"\n'
        '[uav.roll_response]\nsource = "csv"\ncsv_path = "data/roll.csv"\n',
        encoding="utf-8",
    )
    cfg = load_config(path)
    assert cfg.roll_response.csv_file == csv.resolve()
    assert cfg.roll_response.csv_file.is_absolute()
    assert Config.from_dict(tomllib.loads(cfg.to_toml())) == cfg


# ------------------------------------------------------------------------------------------------
# Including a [target] table from another file: target = "FILE"

_FITTED = "[target]\naccel_std = 0.7\nturn_rate_peak_std = 0.4\nmax_speed = 15.0\n"


def _include(
    tmp_path: Path,
    included: str,
    head: str = 'preset = "quick-stochastic"\n',
    name: str = "fit.toml",
) -> Path:
    (tmp_path / "models").mkdir(exist_ok=True)
    (tmp_path / "models" / name).write_text(included, encoding="utf-8")
    path = tmp_path / "run.toml"
    path.write_text(f'{head}target = "models/{name}"\n', encoding="utf-8")
    return path


def test_include_target_merges_over_the_preset(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    path = _include(
        tmp_path,
        "# comments and other tables are ignored\n" + _FITTED + "[grid]\nspeed = [0.0, 1.0]\n",
    )
    monkeypatch.chdir(Path(path.anchor))  # the path is relative to the config file's folder
    cfg = load_config(path)
    base = load_preset("quick-stochastic")
    t = cfg.target
    assert (t.accel_std, t.turn_rate_peak_std, t.max_speed) == (0.7, 0.4, 15.0)
    assert t.min_turn_radius == base.target.min_turn_radius and cfg.grid == base.grid
    inline = base.with_overrides(
        {"target": {"accel_std": 0.7, "turn_rate_peak_std": 0.4, "max_speed": 15.0}}
    )
    assert cfg == inline and cfg.digest() == inline.digest()
    assert cfg.to_dict() == inline.to_dict() and cfg.source == str(path)


def test_include_target_in_a_complete_file_and_dicts(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    full = load_preset("paper-stochastic")
    d = full.to_dict()
    table = toml_dumps({"target": d.pop("target")})
    (tmp_path / "t.toml").write_text(table, encoding="utf-8")
    path = tmp_path / "full.toml"
    path.write_text(toml_dumps({**d, "target": "t.toml"}), encoding="utf-8")
    assert load_config(path) == full
    monkeypatch.chdir(tmp_path)  # dicts: relative to the current folder
    assert Config.from_dict({**d, "target": "t.toml"}) == full
    over = load_preset("quick-stochastic").with_overrides({"target": "t.toml"})
    assert over.target == full.target
    (tmp_path / "part.toml").write_text("[target]\naccel_std = 1.0\n", encoding="utf-8")
    with pytest.raises(
        ConfigError,
        match=r"missing key 'target.max_speed'.*"
        r"in the \[target\] table of .*part.toml, included by "
        r"target = 'part.toml'",
    ):
        Config.from_dict({**d, "target": "part.toml"})


def test_include_target_errors_name_both_files_and_the_key(tmp_path: Path) -> None:
    inc = str((tmp_path / "models" / "fit.toml").resolve())
    cases = [
        (
            "[target]\naccel_std = -1.0\n",
            r"run.toml: target.accel_std = -1.0: expected a finite number >= 0 \(m/s²\) "
            r"\(in the \[target\] table of .*fit.toml, included by target = 'models/fit.toml'\)",
        ),
        (
            "[target]\nspeed_max = 3.0\n",
            r"run.toml: unknown key 'target.speed_max'.*\(in the \[target\] table of .*fit.toml",
        ),
        (
            "[target]\nwindow_nu1 = 0.6\n",
            r"run.toml: target.window_nu2 = 0.5: .*\(in the \[target\] table of .*fit.toml",
        ),
        (
            "[grid]\nspeed = [0.0]\n",
            r"run.toml: target = 'models/fit.toml': included file .*fit.toml: no \[target\] "
            r"table in it",
        ),
        (
            'target = "other.toml"\n',
            r"included file .*fit.toml: its target = 'other.toml' is "
            r"not a table \(includes do not nest\)",
        ),
        (
            "[target\n",
            r"run.toml: target = 'models/fit.toml': included file .*fit.toml: TOML "
            r"syntax error",
        ),
    ]
    for included, pattern in cases:
        path = _include(tmp_path, included)
        with pytest.raises(ConfigError, match=pattern) as info:
            load_config(path)
        assert info.value.source == str(path)
        assert inc in str(info.value)
    path = _include(tmp_path, _FITTED)
    path.write_text('preset = "quick-stochastic"\ntarget = "models/none.toml"\n')
    with pytest.raises(
        ConfigError,
        match=r"run.toml: target = 'models/none.toml': included "
        r"file .*none.toml: no such file; expected a table "
        r"\[target\], or the path",
    ) as info:
        load_config(path)
    assert info.value.key == "target"
    for value in ("3", '""', "[1, 2]"):
        path.write_text(f'preset = "quick-stochastic"\ntarget = {value}\n')
        with pytest.raises(
            ConfigError,
            match=r"run.toml: target = .*: expected a table "
            r"\[target\], or the path",
        ):
            load_config(path)


def test_include_errors_outside_target_are_unchanged(tmp_path: Path) -> None:
    path = _include(tmp_path, _FITTED, head='preset = "quick-stochastic"\nseed = -1\n')
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(f"{path}: seed = -1: expected")
    assert "included" not in str(info.value)
    # The fitted top speed against the preset's speed axis: a [grid] error, named as such.
    path = _include(tmp_path, "[target]\nmax_speed = 12.0\n")
    with pytest.raises(ConfigError, match=r"grid.speed = .*above the target's max speed") as e:
        load_config(path)
    assert "included" not in str(e.value)
    path.write_text(path.read_text() + "[grid]\nspeed = { start = 0.0, stop = 12.0, step = 3.0 }\n")
    assert load_config(path).grid.speed.stop == 12.0


# ------------------------------------------------------------------------------------------------
# Rejections: unknown keys, types, non-finite values


def test_unknown_key_top_level() -> None:
    d = complete()
    d["horizon"] = 15
    rejected(d, "unknown key 'horizon'", "accepted keys at top level: name, description")


def test_unknown_key_in_section(tmp_path: Path) -> None:
    path = tmp_path / "my.toml"
    path.write_text('preset = "paper-stochastic"\n[uav]\nairspeeed = 18.0\n', encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value) == (
        f"{path}: unknown key 'uav.airspeeed'; accepted keys in [uav]: airspeed, airspeed_std, "
        "gravity, roll_rate, altitude, roll_commands_deg, roll_step_deg, roll_response"
    )


def test_unknown_key_in_subsection_and_axis() -> None:
    rejected(
        with_key("uav.roll_response.size", 3),
        "unknown key 'uav.roll_response.size'",
        "accepted keys in [uav.roll_response]: source, csv_path, library_size",
    )
    rejected(
        with_key("grid.position.num", 3),
        "unknown key 'grid.position.num'",
        "accepted keys in [grid.position]: start, stop, step",
    )


def test_wrong_type_string_for_int() -> None:
    msg = rejected(with_key("solver.horizon", "15"))
    assert msg == "<dict>: solver.horizon = '15': expected an integer >= 1"


def test_wrong_type_bool_for_number() -> None:
    rejected(
        with_key("uav.airspeed", True), "uav.airspeed = True", "expected a finite number > 0 (m/s)"
    )
    rejected(with_key("seed", False), "seed = False", "0 <= seed < 2**64")


def test_wrong_type_float_for_int() -> None:
    rejected(
        with_key("solver.samples", 1000.0), "solver.samples = 1000.0", "expected an integer >= 1"
    )


def test_int_accepted_for_float() -> None:
    cfg = Config.from_dict(with_key("uav.airspeed", 19))
    assert cfg.uav.airspeed == 19.0 and isinstance(cfg.uav.airspeed, float)


def test_wrong_type_section_and_list() -> None:
    rejected(with_key("uav", 5), "uav = 5", "expected a table")
    rejected(with_key("camera.pan_limits_deg", [1.0]), "camera.pan_limits_deg = [1.0]", "[lo, hi]")
    rejected(with_key("model", "markov"), "model = 'markov'", "'stochastic', 'game'")


@pytest.mark.parametrize(("text", "shown"), [("nan", "nan"), ("inf", "inf"), ("-inf", "-inf")])
def test_non_finite_rejected(tmp_path: Path, text: str, shown: str) -> None:
    path = tmp_path / "my.toml"
    path.write_text(f'preset = "paper-stochastic"\n[uav]\ngravity = {text}\n', encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value) == (
        f"{path}: uav.gravity = {shown}: expected a finite number > 0 (m/s²)"
    )


def test_non_finite_in_list_rejected() -> None:
    rejected(
        with_key("uav.roll_response.damping", [0.5, math.inf]),
        "uav.roll_response.damping = [0.5, inf]",
        "0 < lo <= hi",
    )


# ------------------------------------------------------------------------------------------------
# Rejections: ranges


def test_negative_airspeed() -> None:
    msg = rejected(with_key("uav.airspeed", -3.0))
    assert msg == "<dict>: uav.airspeed = -3.0: expected a finite number > 0 (m/s)"


def test_horizon_zero() -> None:
    rejected(with_key("solver.horizon", 0), "solver.horizon = 0", "expected an integer >= 1")


def test_samples_zero() -> None:
    rejected(with_key("solver.samples", 0), "solver.samples = 0", "expected an integer >= 1")


def test_nu1_not_below_nu2() -> None:
    d = with_key("target.window_nu1", 0.5)
    rejected(d, "target.window_nu2 = 0.5", "0 < window_nu1 < window_nu2 < 1", "(0.5, 1)")
    rejected(
        with_key("target.window_nu1", 0.0),
        "target.window_nu1 = 0.0",
        "0 < window_nu1 < window_nu2 < 1",
    )


def test_other_ranges() -> None:
    rejected(with_key("seed", -1), "seed = -1", "0 <= seed < 2**64")
    rejected(
        with_key("target.turn_rate_final_std", 0.6), "target.turn_rate_final_std = 0.6", "[0, 0.5]"
    )
    rejected(with_key("cost.azimuth_hi_deg", -100.0), "cost.azimuth_hi_deg = -100.0", "[-90, 180]")
    rejected(with_key("cost.elevation_ref_deg", 91), "cost.elevation_ref_deg = 91", "[0, 90]")
    rejected(with_key("cost.lambda3", -0.1), "cost.lambda3 = -0.1", ">= 0")
    rejected(
        with_key("camera.field_of_regard_deg", [-100.0, 32.0]),
        "camera.field_of_regard_deg = [-100.0, 32.0]",
        "contains the pan limits [-135, 15]",
    )
    rejected(
        with_key("uav.roll_response.dead_time", [0.0, 2.0]),
        "uav.roll_response.dead_time = [0.0, 2.0]",
        "hi < solver.period = 2",
    )
    rejected(
        with_key("uav.roll_response.dt", 0.03), "uav.roll_response.dt = 0.03", "0 < dt <= 0.02"
    )
    rejected(
        with_key("uav.roll_response.dt", 0.015),
        "uav.roll_response.dt = 0.015",
        "divides solver.period = 2",
    )
    rejected(
        with_key("uav.roll_response.library_size", 0),
        "uav.roll_response.library_size = 0",
        "an integer >= 1",
    )


def test_game_target_max_speed_not_below_airspeed() -> None:
    d = with_key("target.max_speed", 18.0, "paper-game")
    rejected(
        d,
        "target.max_speed = 18.0",
        "target max speed not below the airspeed",
        "< uav.airspeed = 18",
    )


def test_stochastic_speed_grid_top_not_below_airspeed() -> None:
    d = with_key("grid.speed", {"start": 0.0, "stop": 18.0, "step": 1.0})
    rejected(
        d,
        "grid.speed = {'start': 0.0, 'stop': 18.0, 'step': 1.0}",
        "target max speed not below the airspeed",
        "< uav.airspeed = 18",
    )


def test_stochastic_speed_grid_above_target_max_speed() -> None:
    d = with_key("target.max_speed", 12.0)
    rejected(d, "grid.speed = ", "<= target.max_speed = 12")


def test_empty_axis_list() -> None:
    rejected(
        with_key("grid.position", []),
        "grid.position = []",
        "empty axis",
        "non-empty, strictly increasing, uniformly spaced list",
    )


def test_non_uniform_axis_list() -> None:
    rejected(
        with_key("grid.position", [0.0, 1.0, 3.0]),
        "grid.position = [0.0, 1.0, 3.0]",
        "not strictly increasing and uniformly spaced",
        "uniformly spaced list",
    )
    rejected(
        with_key("grid.position", [3.0, 2.0, 1.0]),
        "grid.position = [3.0, 2.0, 1.0]",
        "strictly increasing",
    )


def test_axis_table_non_integer_count() -> None:
    d = with_key("grid.position", {"start": -252.0, "stop": 252.0, "step": 5.0})
    rejected(
        d,
        "grid.position = {'start': -252.0, 'stop': 252.0, 'step': 5.0}",
        "(stop - start)/step = 100.8 is not an integer",
        "divides stop - start",
    )


def test_axis_table_bad_fields() -> None:
    rejected(
        with_key("grid.position", {"start": 0.0, "stop": 4.0, "step": 0.0}),
        "grid.position.step = 0.0",
        "> 0 (m)",
    )
    rejected(
        with_key("grid.position", {"start": 0.0, "stop": -4.0, "step": 1.0}),
        "grid.position.stop = -4.0",
        ">= start = 0",
    )
    rejected(with_key("grid.position", "wide"), "grid.position = 'wide'", "a table {start, ")


def test_heading_axis_not_covering_circle() -> None:
    d = with_key("grid.heading", {"start": 0.0, "stop": 330.0, "step": 15.0})
    rejected(
        d,
        "grid.heading = {'start': 0.0, 'stop': 330.0, 'step': 15.0}",
        "count·step = 23 × 15 = 345 deg does not cover the circle",
        "count·step = 360",
    )
    d = with_key("grid.heading", [10.0 * k for k in range(37)])
    rejected(d, "grid.heading = [0.0, 10.0", "values in [0, 360)")
    rejected(with_key("grid.heading", [0.0]), "grid.heading = [0.0]", "at least 2 grid points")


def test_speed_axis_negative_start() -> None:
    d = with_key("grid.speed", [-1.0, 0.0, 1.0])
    rejected(d, "grid.speed = [-1.0, 0.0, 1.0]", "start >= 0")


def test_game_speed_axis_not_w() -> None:
    d = with_key("grid.speed", {"start": 0.0, "stop": 14.0, "step": 1.0}, "paper-game")
    rejected(
        d,
        "grid.speed = {'start': 0.0, 'stop': 14.0, 'step': 1.0}",
        "exactly W = {0, āT, 2āT, …, v̄}",
        "step = 2",
        "eq. 5",
    )
    d = with_key("grid.speed", {"start": 0.0, "stop": 12.0, "step": 2.0}, "paper-game")
    rejected(d, "grid.speed = ", "stop = 14")


def test_game_max_speed_not_multiple_of_at() -> None:
    d = with_key("target.max_speed", 13.0, "paper-game")
    rejected(d, "target.max_speed = 13.0", "multiple of āT = 2", "eq. 5")


def test_roll_step_does_not_fit_c() -> None:
    d = with_key("uav.roll_step_deg", 10.0)
    rejected(
        d,
        "uav.roll_step_deg = 10.0",
        "the roll step Δ does not fit the roll set C",
        "spacing of uav.roll_commands_deg, 15 deg",
    )


def test_c_without_zero() -> None:
    d = with_key("uav.roll_commands_deg", [-22.5, -7.5, 7.5, 22.5])
    rejected(
        d,
        "uav.roll_commands_deg = [-22.5, -7.5, 7.5, 22.5]",
        "does not contain 0",
        "in (-90, 90) deg",
    )


def test_c_other_rejections() -> None:
    rejected(with_key("uav.roll_commands_deg", [-90.0, 0.0, 90.0]), "outside (-90, 90)")
    rejected(with_key("uav.roll_commands_deg", [-30.0, 0.0, 15.0]), "uniformly spaced")
    rejected(with_key("uav.roll_commands_deg", [0.0]), "fewer than 2 commands")


def test_missing_key_in_complete_file(tmp_path: Path) -> None:
    d = complete()
    del d["target"]["accel_std"]
    path = tmp_path / "full.toml"
    path.write_text(toml_dumps(d), encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert msg.startswith(f"{path}: missing key 'target.accel_std'")
    assert "expected a finite number >= 0 (m/s²)" in msg
    d = complete()
    del d["solver"]
    rejected(d, "missing key 'solver'")


def test_unknown_preset(tmp_path: Path) -> None:
    with pytest.raises(ConfigError) as info:
        load_preset("paper")
    assert "'paper'" in str(info.value) and ", ".join(PRESETS) in str(info.value)
    path = tmp_path / "my.toml"
    path.write_text('preset = "paper"\n', encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value) == f"{path}: preset = 'paper': expected one of {', '.join(PRESETS)}"


def test_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "nope.toml"
    with pytest.raises(ConfigError, match="no such config file") as info:
        load_config(path)
    assert str(path) in str(info.value)
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config(tmp_path)  # a directory


def test_toml_syntax_error(tmp_path: Path) -> None:
    path = tmp_path / "bad.toml"
    path.write_text('preset = "paper-game"\n[uav\naltitude = 1\n', encoding="utf-8")
    with pytest.raises(ConfigError) as info:
        load_config(path)
    assert str(info.value).startswith(f"{path}: TOML syntax error: ")
    assert "line 2" in str(info.value)


def test_csv_source_without_csv_path() -> None:
    d = with_key("uav.roll_response.source", "csv")
    rejected(d, "uav.roll_response.csv_path = ''", "non-empty path to an existing")


def test_csv_source_missing_file(tmp_path: Path) -> None:
    path = tmp_path / "my.toml"
    path.write_text(
        'preset = "paper-stochastic"\n[uav.roll_response]\nsource = "csv"\ncsv_path = "none.csv"\n',
        encoding="utf-8",
    )
    with pytest.raises(ConfigError) as info:
        load_config(path)
    msg = str(info.value)
    assert "uav.roll_response.csv_path = 'none.csv'" in msg
    assert str(tmp_path.resolve() / "none.csv") in msg


def test_first_error_is_reported() -> None:
    d = complete()
    put(d, "solver.horizon", 0)
    put(d, "uav.airspeed", -1.0)
    d["zzz"] = 1
    rejected(d, "unknown key 'zzz'")
    del d["zzz"]
    rejected(d, "uav.airspeed = -1.0")


# ------------------------------------------------------------------------------------------------
# The field-spec vocabulary (uavtrack._utils.fields) and the config's use of it


def test_config_error_is_the_exceptions_class() -> None:
    import uavtrack
    from uavtrack import config, exceptions

    assert config.ConfigError is exceptions.ConfigError is uavtrack.ConfigError is ConfigError
    assert issubclass(ConfigError, ValueError)
    assert config.MODELS == ("stochastic", "game") and config.ROLL_SOURCES == ("generated", "csv")


def test_config_repr_is_short() -> None:
    cfg = load_preset("quick-stochastic")
    assert repr(cfg) == (
        "Config(name='quick-stochastic', model='stochastic', states=225000, "
        "source='preset quick-stochastic')"
    )
    other = Config.from_dict(cfg.to_dict())
    assert repr(other).endswith("source='<dict>')") and other == cfg


def test_every_section_field_declares_a_spec() -> None:
    import dataclasses

    from uavtrack._utils.fields import Spec, specs
    from uavtrack.config import (
        CameraConfig,
        CostConfig,
        RollResponseConfig,
        SolverConfig,
        TargetConfig,
        UavConfig,
    )

    for cls in (
        UavConfig,
        RollResponseConfig,
        TargetConfig,
        CostConfig,
        CameraConfig,
        SolverConfig,
    ):
        declared = specs(cls)
        assert list(declared) == [f.name for f in dataclasses.fields(cls)], cls.__name__
        assert all(isinstance(s, Spec) for s in declared.values())
    assert list(specs(Config)) == ["name", "description", "model", "seed"]


@pytest.mark.parametrize(
    ("spec_args", "text"),
    [
        (("number", {}), "a finite number"),
        (("number", {"gt": 0, "unit": "m/s"}), "a finite number > 0 (m/s)"),
        (("number", {"ge": 0, "unit": "m/s²"}), "a finite number >= 0 (m/s²)"),
        (("number", {"lt": 1}), "a finite number < 1"),
        (("number", {"le": 2.5}), "a finite number <= 2.5"),
        (
            ("number", {"ge": -180, "le": 180, "unit": "deg"}),
            "a finite number in [-180, 180] (deg)",
        ),
        (("number", {"gt": 0, "lt": 1}), "a finite number in (0, 1)"),
        (("number", {"gt": 0, "le": 0.02}), "a finite number in (0, 0.02]"),
        (
            ("number", {"gt": 0, "le": 0.02, "chain": True, "note": "and x", "unit": "s"}),
            "a finite number with 0 < dt <= 0.02 and x (s)",
        ),
        (("integer", {"ge": 1}), "an integer >= 1"),
        (("integer", {"ge": 0, "lt": 2**64}), "an integer in [0, 2**64)"),
        (("integer", {"ge": 0, "lt": 2**64, "chain": True}), "an integer with 0 <= dt < 2**64"),
        (("integer", {"ge": 0, "lt": 4097}), "an integer in [0, 4097)"),
        (("string", {}), "a string"),
        (("string", {"nonempty": True}), "a non-empty string"),
        (("choice", {"choices": ("stochastic", "game")}), "one of 'stochastic', 'game'"),
        (("numbers", {}), "a list of finite numbers"),
        (
            ("numbers", {"ge": 0, "min_length": 1, "unit": "m/s"}),
            "a non-empty list of finite numbers >= 0 (m/s)",
        ),
        (("numbers", {"length": 3}), "a list of 3 finite numbers"),
        (
            ("numbers", {"min_length": 2, "gt": -90, "lt": 90}),
            "a list of at least 2 finite numbers in (-90, 90)",
        ),
        (("interval", {}), "[lo, hi] with lo <= hi"),
        (("interval", {"gt": 0, "unit": "rad/s"}), "[lo, hi] with 0 < lo <= hi (rad/s)"),
        (
            ("interval", {"ge": -180, "le": 180, "strict": True, "unit": "deg"}),
            "[lo, hi] with -180 <= lo < hi <= 180 (deg)",
        ),
        (
            ("interval", {"ge": 0, "note": "< solver.period", "unit": "s"}),
            "[lo, hi] with 0 <= lo <= hi < solver.period (s)",
        ),
        (
            ("number", {"gt": 0, "optional": True, "unit": "deg/s"}),
            "a finite number > 0 (deg/s) or None",
        ),
        (("number", {"expected": "a custom text"}), "a custom text"),
    ],
)
def test_spec_generated_text(spec_args: tuple[str, dict[str, Any]], text: str) -> None:
    from uavtrack._utils import fields

    kind, kwargs = spec_args
    spec = getattr(fields, kind)(**kwargs)
    assert fields.describe(spec, "dt") == text


def test_spec_named_bounds_show_their_values() -> None:
    from uavtrack._utils.fields import check_arg, describe, interval, number

    final = number(ge=0, le="peak", unit="rad/s")
    assert describe(final, "final") == "a finite number in [0, peak] (rad/s)"
    assert describe(final, "final", {"peak": 0.5}) == (
        "a finite number in [0, peak] = [0, 0.5] (rad/s)"
    )
    assert describe(number(ge="start"), "stop", {"start": 0.0}) == "a finite number >= start = 0"
    assert describe(number(gt="a", lt=1, chain=True), "b", {"a": 0.25}) == (
        "a finite number with a < b < 1, i.e. in (0.25, 1)"
    )
    assert describe(interval(ge=0, le="cap"), "w", {"cap": 2.0}) == (
        "[lo, hi] with 0 <= lo <= hi <= cap, i.e. 0 <= lo <= hi <= 2"
    )
    custom = number(expected="x inside {span}, past {lo}")
    assert describe(custom, "x", {"span": (-135.0, 15.0), "lo": 2}) == (
        "x inside [-135, 15], past 2"
    )
    assert describe(custom, "x") == "x inside {span}, past {lo}"
    assert check_arg("final", 0.5, final, {"peak": 0.5}) == 0.5
    with pytest.raises(ValueError, match=r"= \[0, 0\.4\]"):
        check_arg("final", 0.5, final, {"peak": 0.4})
    assert check_arg("final", 3.0, final, {"peak": None}) == 3.0  # an unset bound: no bound
    with pytest.raises(KeyError, match="peak"):
        check_arg("final", 0.5, final)


def test_spec_bounds_open_and_closed() -> None:
    from uavtrack._utils.fields import check_arg, integer, interval, number, numbers

    def ok(spec: Any, value: Any) -> bool:
        try:
            check_arg("v", value, spec)
        except ValueError:
            return False
        return True

    assert ok(number(ge=0), 0) and not ok(number(gt=0), 0)
    assert ok(number(le=1), 1.0) and not ok(number(lt=1), 1.0)
    assert ok(number(gt=0, lt=1), 0.5) and not ok(number(gt=0, lt=1), 1)
    assert ok(integer(ge=0, lt=2**64), 2**64 - 1) and not ok(integer(ge=0, lt=2**64), 2**64)
    assert not ok(integer(ge=0), -1)
    assert ok(interval(), [1.0, 1.0]) and not ok(interval(strict=True), [1.0, 1.0])
    assert not ok(interval(), [2.0, 1.0])
    assert ok(interval(gt=0), (0.5, 1)) and not ok(interval(gt=0), (0, 1))
    assert ok(interval(le=180), [-500.0, 180.0]) and not ok(interval(lt=180), [0.0, 180.0])
    assert not ok(interval(), [1.0]) and not ok(interval(), [1.0, 2.0, 3.0])
    assert ok(numbers(ge=0), [0, 1.5]) and not ok(numbers(ge=0), [0, -1.5])
    assert ok(numbers(length=2), [0, 1]) and not ok(numbers(length=2), [0])
    assert not ok(numbers(min_length=1), []) and ok(numbers(), [])


def test_spec_conversions_and_types() -> None:
    from uavtrack._utils.fields import (
        check_arg,
        choice,
        integer,
        interval,
        number,
        numbers,
        string,
    )

    got = check_arg("v", 3, number())
    assert got == 3.0 and isinstance(got, float)
    got = check_arg("v", np.float32(0.5), number())
    assert got == 0.5 and type(got) is float
    got = check_arg("n", np.int64(7), integer(ge=1))
    assert got == 7 and type(got) is int
    assert check_arg("p", [1, 2.5], interval()) == (1.0, 2.5)
    assert check_arg("p", np.array([1.0, 2.0]), numbers()) == (1.0, 2.0)
    assert check_arg("s", "", string()) == ""
    assert check_arg("m", "game", choice(("stochastic", "game"))) == "game"
    assert check_arg("r", None, number(gt=0, optional=True)) is None
    for spec, value in [
        (number(), True),
        (number(), np.True_),
        (integer(), False),
        (integer(), 1.0),
        (integer(), "1"),
        (number(), "1"),
        (number(), None),
        (string(), 1),
        (string(nonempty=True), "  "),
        (choice(("a",)), "b"),
        (numbers(), "12"),
        (numbers(), [True, 1.0]),
        (interval(), [0, False]),
        (numbers(), np.zeros((2, 2))),
    ]:
        with pytest.raises(ValueError):
            check_arg("v", value, spec)


@pytest.mark.parametrize("value", [math.nan, math.inf, -math.inf, np.float64("nan"), 10**400])
def test_spec_rejects_non_finite(value: Any) -> None:
    from uavtrack._utils.fields import check_arg, interval, number, numbers

    with pytest.raises(ValueError, match="expected a finite number"):
        check_arg("v", value, number())
    with pytest.raises(ValueError, match="finite numbers"):
        check_arg("v", [0.0, value], numbers())
    with pytest.raises(ValueError, match=r"\[lo, hi\]"):
        check_arg("v", [0.0, value], interval())


def test_check_arg_message_and_config_message_from_one_spec() -> None:
    from uavtrack._utils.fields import check, check_arg, number

    spec = number(gt=0, unit="m/s")
    with pytest.raises(ValueError) as info:
        check_arg("airspeed", -3.0, spec)
    assert type(info.value) is ValueError
    assert str(info.value) == "airspeed = -3.0: expected a finite number > 0 (m/s)"
    with pytest.raises(ConfigError) as cinfo:
        check(-3.0, spec, name="airspeed", source="my.toml", key="uav.airspeed")
    assert str(cinfo.value) == "my.toml: uav.airspeed = -3.0: expected a finite number > 0 (m/s)"
    assert (cinfo.value.source, cinfo.value.key) == ("my.toml", "uav.airspeed")
    with pytest.raises(ConfigError) as cinfo:
        check("x", spec, name="airspeed", source="<dict>")
    assert cinfo.value.key == "airspeed"


def test_check_fields_on_a_dataclass() -> None:
    from dataclasses import dataclass, field

    from uavtrack._utils.fields import check_fields, choice, integer, number, specs

    @dataclass(frozen=True)
    class Truth:
        mode: str = field(default="a", metadata=choice(("a", "b")).meta)
        peak: float = field(default=1, metadata=number(ge=0, unit="s").meta)
        final: float = field(default=0, metadata=number(ge=0, le="peak", unit="s").meta)
        runs: int = field(default=1, metadata=integer(ge=1).meta)
        plain: object = None

        def __post_init__(self) -> None:
            check_fields(self)

    t = Truth()
    assert (t.peak, t.final) == (1.0, 0.0) and isinstance(t.peak, float)
    assert list(specs(Truth)) == ["mode", "peak", "final", "runs"]
    with pytest.raises(ValueError) as info:
        Truth(final=2)
    assert str(info.value) == "final = 2: expected a finite number in [0, peak] = [0, 1] (s)"
    with pytest.raises(ValueError, match=r"^runs = 0: expected an integer >= 1$"):
        Truth(runs=0)
    with pytest.raises(ValueError, match=r"^mode = 'c': expected one of 'a', 'b'$"):
        Truth(mode="c")


def test_spec_declaration_errors() -> None:
    from uavtrack._utils.fields import Spec, number

    with pytest.raises(ValueError, match="gt, ge"):
        number(gt=0, ge=0)
    with pytest.raises(ValueError, match="lt, le"):
        number(lt=0, le=0)
    with pytest.raises(ValueError, match="kind"):
        Spec("float")
    with pytest.raises(ValueError, match="choices"):
        Spec("choice")
