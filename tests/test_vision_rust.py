"""The compiled frame step (``[sensor] engine = "rust"``, ``src/vision/``) against the numpy one:
open loop on the same pre-drawn errors and the same recorded trajectories, closed loop by the
seed and in distribution, and the config key."""

from __future__ import annotations

import copy
import dataclasses
from collections.abc import Mapping
from typing import ClassVar

import numpy as np
import pytest

from quick import QUICK
from uavtrack import config, sim
from uavtrack.config import ConfigError, SensorConfig, load_sensor
from uavtrack.sim import run as run_module
from uavtrack.sim import targets, vision

CAMERA = load_sensor("camera")
RUST = dataclasses.replace(CAMERA, engine="rust")

RTOL = 1e-9
"""Relative tolerance of the continuous outputs (estimate, sd, NEES, pan, tilt) of the two
engines, frame by frame; both are float64 with the same formulas in the same order, so they
differ only where numpy's reductions and its sin/cos/matmul round differently: at most
1.2e-12 on the cases below (the estimate; 1e-13 on the NEES, 1e-14 on sd, pan and tilt), and no
threshold decision (detection, gate, confirmation, deletion) flipped on them."""

CONTINUOUS = ("estimate", "estimate_sd", "nees", "pan", "tilt")
EXACT = ("track_status", "detections", "false_detections", "in_fov")


class _Recording(vision.CameraObserver):
    """A numpy-engine observer that keeps its constructor's arguments (the generators copied
    before they draw) and every chunk it is handed."""

    made: ClassVar[list[_Recording]] = []

    def __init__(self, sensor: SensorConfig, cfg: config.Config, rngs: list, *a: object) -> None:
        self.args = (sensor, cfg, [copy.deepcopy(r) for r in rngs], *a)
        self.chunks: list[tuple[int, dict[str, np.ndarray]]] = []
        _Recording.made.append(self)
        super().__init__(sensor, cfg, rngs, *a)  # type: ignore[arg-type]

    def frames(self, i0: int, fields: Mapping[str, np.ndarray], track: np.ndarray) -> None:
        self.chunks.append((i0, {k: np.array(v) for k, v in fields.items()}))
        self.track = track
        super().frames(i0, fields, track)


def _recorded(
    monkeypatch: pytest.MonkeyPatch,
    sensor: SensorConfig,
    ctrl: object,
    *,
    minutes: float = 1.5,
    runs: int = 3,
    seed: int = 3,
) -> _Recording:
    """One closed-loop batch flown on the numpy engine, recorded."""
    _Recording.made = []
    monkeypatch.setattr(run_module, "CameraObserver", _Recording)
    sc = sim.Scenario.flight(minutes, warmup=30.0, sensor=sensor)
    sim.simulate_batch(ctrl, targets.StochasticTarget(), scenario=sc, seed=seed, runs=runs)
    monkeypatch.undo()
    return _Recording.made[0]


def _replay(
    rec: _Recording,
    sensor: SensorConfig,
    chunks: list[tuple[int, dict[str, np.ndarray]]] | None = None,
) -> tuple[vision.CameraObserver, list[np.ndarray]]:
    """A fresh observer of ``sensor`` fed the recorded chunks (open loop), and what it showed
    the controller at the first sample of each chunk."""
    _, cfg, rngs, *rest = rec.args
    obs = vision.CameraObserver(sensor, cfg, [copy.deepcopy(r) for r in rngs], *rest)  # type: ignore[arg-type]
    seen = []
    for i0, fields in rec.chunks if chunks is None else chunks:
        obs.frames(i0, fields, rec.track)
        seen.append(obs.observe(i0, rec.track, fields["uav"][:, 0]))
    return obs, seen


def _compare(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> float:
    """Asserts the records agree (continuous within :data:`RTOL`, NaN where NaN; counts and
    status exactly); returns the largest relative difference seen."""
    worst = 0.0
    for k in EXACT:
        assert a[k].dtype == b[k].dtype, k
        assert np.array_equal(a[k], b[k]), k
    for k in CONTINUOUS:
        x, y = a[k], b[k]
        assert x.shape == y.shape and x.dtype == y.dtype, k
        assert np.array_equal(np.isnan(x), np.isnan(y)), k
        ok = ~np.isnan(x)
        scale = np.maximum(np.abs(x[ok]), 1.0)
        rel = np.abs(x[ok] - y[ok]) / scale
        worst = max(worst, float(rel.max(initial=0.0)))
        assert np.all(rel <= RTOL), (k, float(rel.max()))
    return worst


@pytest.mark.parametrize(
    "sensor",
    [
        # Lost, searched for, re-initiated on false detections and confirmed again (the
        # Stone Soup comparison's case: 25 times the false detections, a short coast).
        dataclasses.replace(CAMERA, false_alarm_rate=0.5, pd_half_px=9.0, coast_s=2.0),
        # Gauss-Markov errors, no latency, M of N = 1 of 1.
        dataclasses.replace(
            CAMERA, error_tau_s=2.0, latency_s=0.0, confirm_hits=1, confirm_window=1
        ),
    ],
    ids=["losses", "gauss-markov"],
)
def test_the_engines_agree_frame_by_frame_open_loop(
    monkeypatch: pytest.MonkeyPatch, sensor: SensorConfig
) -> None:
    """The same pre-drawn errors, the same recorded UAV and target trajectories: every
    recorded output of the compiled engine equals the numpy engine's (:data:`RTOL`; status,
    detections, false detections and in-image exactly), and so does what the controller is
    shown."""
    rec = _recorded(monkeypatch, sensor, sim.ConstantBank(-15.0))
    py, seen_py = _replay(rec, sensor)
    rs, seen_rs = _replay(rec, dataclasses.replace(sensor, engine="rust"))
    a, b = py.record(), rs.record()
    assert np.array_equal(a["estimate"], rec.record()["estimate"])  # the replay is the run
    _compare(a, b)
    for x, y in zip(seen_py, seen_rs, strict=True):
        assert np.allclose(x, y, rtol=RTOL, atol=RTOL)
    status = set(np.unique(a["track_status"]).tolist())
    if sensor.confirm_hits > 1:
        assert status == {0, 1, 2}  # every path of the tracker ran
    assert a["false_detections"].sum() > 0 and (a["detections"] == 0).any()


def test_the_engines_agree_with_a_recorded_attitude(monkeypatch: pytest.MonkeyPatch) -> None:
    """Chunks carrying a truth model's ``attitude`` and ``altitude`` (as JSBSim records them):
    the poses come from them in both engines, and the engines agree."""
    rec = _recorded(monkeypatch, CAMERA, sim.ConstantBank(-15.0), minutes=1.0, runs=2)
    chunks = []
    for i0, fields in rec.chunks:
        uav = fields["uav"]
        att = np.stack([uav[..., 2] + 0.05, np.full(uav.shape[:2], 0.04), uav[..., 2]], axis=-1)
        alt = 160.0 + 5.0 * np.sin(0.01 * np.arange(i0, i0 + uav.shape[1]))[None, :]
        alt = np.broadcast_to(alt, uav.shape[:2]).copy()
        chunks.append((i0, {**fields, "attitude": att, "altitude": alt}))
    py, _ = _replay(rec, CAMERA, chunks)
    rs, _ = _replay(rec, RUST, chunks)
    a, b = py.record(), rs.record()
    assert not np.array_equal(a["tilt"], rec.record()["tilt"])  # the attitude was used
    _compare(a, b)


def test_the_compiled_engine_refuses_bad_chunks(monkeypatch: pytest.MonkeyPatch) -> None:
    """Shapes that do not fit are refused with the array's name (no panic across the
    boundary), and leave the observer usable."""
    rec = _recorded(monkeypatch, CAMERA, sim.ConstantBank(-15.0), minutes=0.5, runs=2)
    _, cfg, rngs, *rest = rec.args
    obs = vision.CameraObserver(RUST, cfg, rngs, *rest)  # type: ignore[arg-type]
    assert obs._rust is not None
    i0, fields = rec.chunks[0]
    with pytest.raises(ValueError, match="uav"):
        obs._rust.frames(i0, fields["uav"][:, :, :3], None, None, rec.track)
    with pytest.raises(ValueError, match="track"):
        obs._rust.frames(i0, fields["uav"], None, None, rec.track[:1])
    with pytest.raises(ValueError, match="past the"):
        obs._rust.frames(10**6, fields["uav"], None, None, rec.track)
    with pytest.raises(ValueError, match="attitude and altitude"):
        obs._rust.frames(i0, fields["uav"], fields["uav"][..., :3], None, rec.track)
    with pytest.raises(ValueError, match="a sample index below"):
        obs._rust.estimate(10**6)
    obs.frames(i0, fields, rec.track)
    assert np.isfinite(obs.observe(i0, rec.track, fields["uav"][:, 0])).all()


# ------------------------------------------------------------------------------------------------
# The closed loop


def test_a_rust_engine_run_is_determined_by_the_seed() -> None:
    """Same seed: the same runs, alone or in a batch; another seed: other runs."""
    sc = sim.Scenario.flight(1.0, warmup=20.0, sensor=RUST)
    tgt = targets.StochasticTarget()
    ctrl = sim.LGVF(sim.DEFAULT_STANDOFF)
    batch = sim.simulate_batch(ctrl, tgt, scenario=sc, seed=4, runs=3)
    again = sim.simulate_batch(ctrl, tgt, scenario=sc, seed=4, runs=3)
    alone = sim.simulate(ctrl, tgt, scenario=sc, seed=4, run=2)
    other = sim.simulate(ctrl, tgt, scenario=sc, seed=5, run=2)
    for a, b in zip(batch, again, strict=True):
        for k in ("uav", "estimate", "nees", "pan", "detections", "false_detections"):
            assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k
    for k in ("uav", "estimate", "track_status", "tilt", "roll_command"):
        assert np.array_equal(getattr(batch[2], k), getattr(alone, k)), k
    assert not np.array_equal(alone.estimate, other.estimate)
    assert batch[0].tracked


GEO_RMS_RTOL = 0.03
"""The closed loop's mean geolocation RMS of the two engines agree within this share: their
runs are the same to roundoff until a decision of the controller flips on it, after which
they are two draws of the same distribution."""


def test_the_engines_agree_in_the_closed_loop() -> None:
    """A batch of closed-loop runs per engine, the same seed: the mean geolocation RMS within
    :data:`GEO_RMS_RTOL`, the share of tracked samples within 1 %."""
    tgt = targets.StochasticTarget()
    ctrl = sim.LGVF(sim.DEFAULT_STANDOFF)
    got = {}
    for engine, sensor in (("python", CAMERA), ("rust", RUST)):
        sc = sim.Scenario.flight(2.0, warmup=20.0, sensor=sensor)
        runs = sim.simulate_batch(ctrl, tgt, scenario=sc, seed=11, runs=8)
        m = [r.metrics(window=(sc.warmup, sc.duration)) for r in runs]
        got[engine] = (
            float(np.mean([x.value("geo_rms_m") for x in m])),
            float(np.mean([x.value("track_share") for x in m])),
        )
    (g_py, s_py), (g_rs, s_rs) = got["python"], got["rust"]
    assert abs(g_rs - g_py) <= GEO_RMS_RTOL * g_py, got
    assert abs(s_rs - s_py) <= 0.01, got


# ------------------------------------------------------------------------------------------------
# The config key


@pytest.mark.parametrize(
    ("table", "fragment"),
    [
        ({"engine": "numba"}, "'python', 'rust'"),
        ({"engine": "rust", "tracker": "stonesoup"}, "'stonesoup' has no compiled engine"),
    ],
)
def test_a_bad_engine_is_refused_naming_the_key(table: dict, fragment: str) -> None:
    with pytest.raises(ConfigError) as err:
        QUICK.with_overrides({"sensor": {"model": "camera", **table}})
    assert err.value.key == "sensor.engine"
    assert "sensor.engine" in str(err.value) and fragment in str(err.value)


def test_a_bad_engine_in_a_sensor_file_is_refused(tmp_path: object) -> None:
    from pathlib import Path

    f = Path(str(tmp_path)) / "s.toml"
    f.write_text('[sensor]\nmodel = "camera"\nengine = "c"\n', encoding="utf-8")
    with pytest.raises(ConfigError, match=r"s\.toml: sensor\.engine = 'c'"):
        load_sensor(f)
    f.write_text('[sensor]\nmodel = "camera"\nengine = "rust"\n', encoding="utf-8")
    assert load_sensor(f) == RUST


def test_the_stone_soup_tracker_with_the_rust_engine_is_refused_by_the_observer() -> None:
    """A SensorConfig built around the config's checks is refused where the observer is made."""
    sensor = dataclasses.replace(RUST, tracker="stonesoup")
    sc = sim.Scenario.flight(0.5, warmup=10.0, sensor=sensor)
    with pytest.raises(ValueError, match="stonesoup' has no compiled engine"):
        sim.simulate(sim.ConstantBank(), targets.StochasticTarget(), scenario=sc)


def test_the_default_engine_leaves_every_digest_unchanged() -> None:
    """``engine = "python"`` (the default) is left out of the config's dict, TOML and digest;
    ``"rust"`` is written and loads back."""
    cam = QUICK.with_overrides({"sensor": {"model": "camera"}})
    same = QUICK.with_overrides({"sensor": {"model": "camera", "engine": "python"}})
    assert "engine" not in cam.to_dict()["sensor"]
    assert same.digest() == cam.digest() and same.to_toml() == cam.to_toml()
    rust = QUICK.with_overrides({"sensor": {"model": "camera", "engine": "rust"}})
    assert rust.to_dict()["sensor"]["engine"] == "rust" and rust.digest() != cam.digest()
    assert config.Config.from_dict(rust.to_dict()) == rust
