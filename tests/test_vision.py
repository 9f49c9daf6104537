"""Issue 22: the camera (uavtrack.sim.sensor), the tracker (uavtrack.sim.tracker, checked against
Stone Soup's components in uavtrack.sim._stonesoup), the camera in the closed loop
(uavtrack.sim.vision) and the ``[sensor]`` config section."""

from __future__ import annotations

import dataclasses
import itertools
import math
import sys

import numpy as np
import pytest

from quick import QUICK
from uavtrack import config, sim
from uavtrack.config import ConfigError, SensorConfig, load_sensor
from uavtrack.sim import sensor as S
from uavtrack.sim import targets
from uavtrack.sim import tracker as T

CAMERA = load_sensor("camera")


def _pose(n: int, heading: float = 0.3, pitch: float = 0.05, roll: float = -0.4) -> S.Pose:
    return S.Pose.of(
        np.zeros((n, 2)),
        np.full(n, 170.0),
        np.full(n, heading),
        np.full(n, pitch),
        np.full(n, roll),
    )


def _errors(sensor: SensorConfig, n: int, seed: int = 0) -> S.FrameErrors:
    """n independent frame-0 draws (one per 'run') of ``sensor``'s errors."""
    e = S.draw_errors(sensor, [np.random.default_rng(seed)], n)
    return S.FrameErrors(
        detect=np.zeros((n, 1)),
        pixel=e.pixel[0][:, None],
        attitude=e.attitude[0][:, None],
        turn=e.turn[0][:, None],
        gimbal=e.gimbal[0][:, None],
        position=e.position[0][:, None],
        false_count=np.zeros((n, 1), dtype=np.int64),
        false_pixel=np.zeros((n, 1, S.MAX_FALSE, 2)),
        cue=e.cue,
    )


# ------------------------------------------------------------------------------------------------
# The camera


@pytest.mark.parametrize("target", [(60.0, 120.0), (-100.0, 330.0), (-20.0, 60.0)])
def test_geolocation_error_matches_the_propagated_covariance(target: tuple[float, float]) -> None:
    """A still target seen from a known pose, 20,000 times with independent errors: the sample
    covariance of the geolocated points matches the first-order R within 4 % per entry (of the
    largest), their mean is the target within 4 standard errors, and the mean NEES is 2."""
    n = 20_000
    cam = S.Camera(CAMERA, QUICK)
    pose = _pose(n)
    tx = np.tile(target, (n, 1))
    pan, tilt = cam.aim(pose, tx + np.array([8.0, -5.0]))  # the target off the image centre
    det = cam.frame(0.0, pose, pan, tilt, tx, _errors(CAMERA, n), 0)
    assert det.valid[:, 0].all()
    e = det.xy[:, 0] - tx
    r = det.cov[:, 0].mean(axis=0)
    c = np.cov(e.T)
    assert np.abs(c - r).max() <= 0.04 * np.abs(r).max()
    assert np.all(np.abs(e.mean(axis=0)) <= 4 * np.sqrt(np.diag(r) / n))
    nees = np.einsum("ni,nij,nj->n", e, np.linalg.inv(det.cov[:, 0]), e)
    assert abs(nees.mean() - 2.0) < 0.06


def test_the_error_grows_with_range_and_at_grazing_angles() -> None:
    cam = S.Camera(CAMERA, QUICK)
    sds = []
    for rng in (80.0, 200.0, 400.0, 700.0):
        pose = _pose(1, heading=0.0, pitch=0.0, roll=0.0)
        tx = np.array([[0.0, rng]])  # on the left
        pan, tilt = cam.aim(pose, tx)
        det = cam.frame(0.0, pose, pan, tilt, tx, _errors(CAMERA, 1), 0)
        sds.append(math.sqrt(np.trace(det.cov[0, 0]) / 2))
    assert all(b > 1.5 * a for a, b in itertools.pairwise(sds))


def test_no_detection_outside_the_image() -> None:
    """Targets beside the field of view, behind the camera or past the pan limits are never
    detected (and never in the image), however likely the detection."""
    sensor = dataclasses.replace(CAMERA, pd_max=1.0, false_alarm_rate=0.0)
    cam = S.Camera(sensor, QUICK)
    n = 400
    rng = np.random.default_rng(3)
    pose = _pose(n, heading=0.0, pitch=0.0, roll=0.0)
    aim = np.column_stack([rng.uniform(-50, 50, n), rng.uniform(50, 250, n)])
    pan, tilt = cam.aim(pose, aim)
    ang = rng.uniform(0, 2 * np.pi, n)
    far = aim + np.column_stack([np.cos(ang), np.sin(ang)]) * rng.uniform(0, 300, n)[:, None]
    u, v, inside, _ = cam.project(pose, pan, tilt, far)
    det = cam.frame(0.0, pose, pan, tilt, far, _errors(sensor, n, seed=4), 0)
    assert not det.valid[~inside, 0].any()
    assert np.array_equal(det.in_image, inside)
    assert det.valid[inside, 0].all()  # P_D = 1 inside
    assert (~inside).sum() > 100 and inside.sum() > 10
    w, h = cam.half
    assert np.all((np.abs(u[inside]) <= w) & (np.abs(v[inside]) <= h))


def test_no_detection_outside_the_image_in_closed_loop(mu: object) -> None:
    sc = sim.Scenario.flight(1.0, warmup=20.0, sensor=CAMERA)
    for tr in sim.simulate_batch(sim.LGVF(), targets.StochasticTarget(), scenario=sc, runs=3):
        assert tr.detections is not None
        assert not np.any(tr.detections[~tr.in_fov] > 0)
        assert tr.detections.sum() > 0


def test_the_detection_probability_falls_with_the_target_size() -> None:
    cam = S.Camera(CAMERA, QUICK)
    p = cam.p_detect(np.array([150.0, 250.0, 350.0, 500.0, 900.0]), np.full(5, 170.0))
    assert np.all(np.diff(p) < 0) and p[0] > 0.9 and p[-1] < 0.05


# ------------------------------------------------------------------------------------------------
# The tracker, part by part and on streams of detections


def _feed(
    trk: T.Tracker,
    times: np.ndarray,
    truth: np.ndarray,
    rng: np.random.Generator,
    *,
    sd: float = 3.0,
    present: np.ndarray | None = None,
    extra: list[np.ndarray] | None = None,
) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """Feeds one run's detections of ``truth`` (F, 2) at ``times`` (and the false ones of
    ``extra``); returns (status, x, used) after each frame."""
    out = []
    for f, t in enumerate(times):
        pts = [truth[f] + rng.normal(0.0, sd, 2)]
        ok = [True if present is None else bool(present[f])]
        for q in [] if extra is None else extra[f]:
            pts.append(q)
            ok.append(True)
        xy = np.array(pts)[None]
        cov = np.tile(sd * sd * np.eye(2), (1, len(pts), 1, 1))
        centre = np.zeros((1, len(pts)))
        trk.step(float(t), xy, cov, np.array(ok)[None], centre)
        out.append((trk.status.copy(), trk.x.copy(), trk.used.copy()))
    return out


def test_an_outlier_burst_does_not_capture_the_track() -> None:
    """A confirmed track on a target at 10 m/s, then two seconds of 8 false detections per frame
    clustered 25–40 m from it (a clutter object beside the road), the target still detected:
    the track uses only the target's detections and stays within 8 m of it."""
    trk = T.Tracker(CAMERA, 1)
    rng = np.random.default_rng(5)
    times = np.arange(1, 301) * 0.1
    truth = np.column_stack([10.0 * times, np.zeros_like(times)])
    trk.cue(0.0, np.zeros((1, 2)), np.array([[10.0, 0.0]]), 5.0, 2.0)
    burst = [
        [
            truth[f] + rng.uniform(25, 40) * np.array([math.cos(a), math.sin(a)])
            for a in rng.uniform(0, 2 * np.pi, 8)
        ]
        if 150 <= f < 170
        else []
        for f in range(times.size)
    ]
    got = _feed(trk, times, truth, rng, extra=burst)
    for f in range(150, 170):
        status, x, used = got[f]
        assert status[0] == T.CONFIRMED and used[0] == 0
        assert math.hypot(x[0, 0] - truth[f, 0], x[0, 2] - truth[f, 1]) < 8.0


def test_an_outlier_burst_alone_does_not_capture_the_track() -> None:
    """A burst 45 m beside the target while it is not detected (occluded for 2 s): the false
    points stay outside the gate of the coasting track (which grows to about ±30 m in 2 s at
    q = 10 m²/s³), so the track coasts (no update) and is not dragged towards them."""
    trk = T.Tracker(CAMERA, 1)
    rng = np.random.default_rng(6)
    times = np.arange(1, 201) * 0.1
    truth = np.column_stack([10.0 * times, np.zeros_like(times)])
    trk.cue(0.0, np.zeros((1, 2)), np.array([[10.0, 0.0]]), 5.0, 2.0)
    present = np.array([not (150 <= f < 170) for f in range(times.size)])
    burst = [
        [truth[f] + [0.0, 45.0 + rng.uniform(-3, 3)] for _ in range(5)] if 150 <= f < 170 else []
        for f in range(times.size)
    ]
    got = _feed(trk, times, truth, rng, present=present, extra=burst)
    for f in range(150, 170):
        status, x, used = got[f]
        assert status[0] == T.CONFIRMED and used[0] == -1
        assert abs(x[0, 2] - truth[f, 1]) < 6.0


def test_a_track_is_lost_and_reacquired_by_the_stated_rules() -> None:
    """Detections stop at 5 s: the track coasts and is deleted at the first frame more than
    ``coast_s`` after its last update; detections resume at 20 s: a tentative track at once,
    confirmed at the ``confirm_hits``-th hit; one with too few hits in ``confirm_window``
    frames is dropped. (The covariance rule is set out of the way here: it has its own test.)"""
    s = dataclasses.replace(CAMERA, max_position_sd_m=1000.0)
    trk = T.Tracker(s, 1)
    rng = np.random.default_rng(7)
    times = np.round(np.arange(1, 401) * 0.1, 10)
    truth = np.column_stack([5.0 * times, 2.0 * times])
    present = (times <= 5.0 + 1e-9) | (times >= 20.0 - 1e-9)
    trk.cue(0.0, truth[0][None], np.array([[5.0, 2.0]]), 5.0, 2.0)
    got = _feed(trk, times, truth, rng, present=present)
    status = np.array([g[0][0] for g in got])
    gone = times[np.flatnonzero(status == T.NONE)[0]]
    assert math.isclose(gone, 5.0 + s.coast_s + 0.1, abs_tol=1e-9)
    back = np.flatnonzero(times >= 20.0 - 1e-9)[0]
    assert status[back] == T.TENTATIVE
    assert status[back + s.confirm_hits - 2] == T.TENTATIVE
    assert status[back + s.confirm_hits - 1] == T.CONFIRMED
    # Two hits and then misses: dropped once M hits within N frames are out of reach.
    trk2 = T.Tracker(s, 1)
    pres = np.zeros(20, dtype=bool)
    pres[:2] = True
    got2 = _feed(trk2, times[:20], truth[:20], rng, present=pres)
    st2 = [g[0][0] for g in got2]
    drop = s.confirm_window - (s.confirm_hits - 2) + 1  # the frame after the last chance
    assert st2[: drop - 1] == [T.TENTATIVE] * (drop - 1) and st2[drop - 1] == T.NONE


def test_the_covariance_deleter() -> None:
    trk = T.Tracker(dataclasses.replace(CAMERA, max_position_sd_m=10.0, coast_s=100.0), 1)
    trk.cue(0.0, np.zeros((1, 2)), np.zeros((1, 2)), 8.0, 8.0)
    empty = np.zeros((1, 0, 2))
    for f in range(1, 40):
        trk.step(0.1 * f, empty, np.zeros((1, 0, 2, 2)), np.zeros((1, 0), bool), np.zeros((1, 0)))
        p = trk.p[0]
        if trk.status[0] == T.NONE:
            assert p[0, 0] + p[2, 2] > 2 * 10.0**2
            break
    else:
        pytest.fail("the coasting track was never deleted")


def test_kinematics_of_a_slow_or_stopped_target() -> None:
    """Heading from the velocity when it is well above its noise; held otherwise; the speed
    is bias-corrected (a stopped target reads 0)."""
    p = np.tile(np.diag([1.0, 0.25, 1.0, 0.25]), (3, 1, 1))
    x = np.array([[0, 8.0, 0, 6.0], [0, 0.3, 0, -0.2], [0, 0.0, 0, 0.0]])
    held = np.array([1.0, 2.0, -2.5])
    heading, speed = T.kinematics(x, p, held)
    assert math.isclose(heading[0], math.atan2(6, 8)) and math.isclose(speed[0], math.sqrt(99.5))
    assert heading[1] == 2.0 and heading[2] == -2.5
    assert speed[1] == 0.0 and speed[2] == 0.0


def test_the_gate_threshold_is_the_chi2_quantile() -> None:
    from scipy import stats

    for p in (0.9, 0.99, 0.999):
        assert math.isclose(T.MahalanobisGate(p).threshold, stats.chi2.ppf(p, 2), rel_tol=1e-12)


# ------------------------------------------------------------------------------------------------
# The vectorized tracker against Stone Soup's, on the same detections


class _Recorder:
    """Wraps a tracker and keeps every frame it is given."""

    def __init__(self, inner: T.Tracker) -> None:
        self.inner, self.frames = inner, []

    def __getattr__(self, name: str) -> object:
        return getattr(self.inner, name)

    def cue(self, *a: object) -> None:
        self.cued = a
        self.inner.cue(*a)

    def step(self, *a: object) -> None:
        self.frames.append(a)
        self.inner.step(*a)


TOLERANCE_M = 1e-6
"""The vectorized tracker agrees with Stone Soup's within this (m, m/s, m², …: every state
and covariance entry), frame by frame; both are float64 Kalman filters with the same
formulas, so the agreement is at roundoff (about 1e-10 here)."""


def test_the_vectorized_tracker_agrees_with_stone_soups(monkeypatch: pytest.MonkeyPatch) -> None:
    """The detections of three closed-loop runs (an orbit the target drives out of, and 25 times
    the default false detections, so that gating, misses, deletions and re-initiations all
    occur) fed to the vectorized tracker and to
    Stone Soup's predictor, updater, hypothesiser, associator and deleters: the same status
    and the same association every frame, and states and covariances within
    :data:`TOLERANCE_M`."""
    pytest.importorskip("stonesoup")
    from uavtrack.sim import vision
    from uavtrack.sim._stonesoup import StoneSoupTracker

    sensor = dataclasses.replace(CAMERA, false_alarm_rate=0.5, pd_half_px=9.0, coast_s=2.0)
    made: list[_Recorder] = []
    real = vision.Tracker

    def recording(s: SensorConfig, n: int) -> _Recorder:
        made.append(_Recorder(real(s, n)))
        return made[-1]

    monkeypatch.setattr(vision, "Tracker", recording)
    sc = sim.Scenario.flight(1.5, warmup=30.0, sensor=sensor)
    ctrl = sim.ConstantBank(-15.0)  # an orbit the target drives out of: the track is lost
    sim.simulate_batch(ctrl, targets.StochasticTarget(), scenario=sc, seed=3, runs=3)
    rec = made[0]
    ref = StoneSoupTracker(sensor, 3)
    mine = T.Tracker(sensor, 3)
    ref.cue(*rec.cued)
    mine.cue(*rec.cued)
    statuses = set()
    worst = 0.0
    for frame in rec.frames:
        ref.step(*frame)
        mine.step(*frame)
        assert np.array_equal(ref.status, mine.status)
        assert np.array_equal(ref.used, mine.used)
        live = mine.status > T.NONE
        worst = max(
            worst,
            float(np.abs(ref.x - mine.x)[live].max(initial=0.0)),
            float(np.abs(ref.p - mine.p)[live].max(initial=0.0)),
        )
        statuses.update(mine.status.tolist())
    assert worst < TOLERANCE_M
    assert statuses == {T.NONE, T.TENTATIVE, T.CONFIRMED}
    t = rec.frames[-1][0] + 0.3
    live = mine.status > T.NONE
    assert np.allclose(
        ref.predicted(t)[0][live], mine.predicted(t)[0][live], rtol=0, atol=TOLERANCE_M
    )


def test_the_stone_soup_tracker_flies_the_loop() -> None:
    """``tracker = "stonesoup"`` in the closed loop gives the vectorized tracker's run (the same
    decisions: the estimates differ by roundoff only)."""
    pytest.importorskip("stonesoup")
    sc = sim.Scenario.flight(0.5, warmup=10.0, sensor=CAMERA)
    a = sim.simulate(sim.ConstantBank(), targets.StochasticTarget(), scenario=sc, seed=2)
    stone = dataclasses.replace(CAMERA, tracker="stonesoup")
    b = sim.simulate(
        sim.ConstantBank(), targets.StochasticTarget(), scenario=sc.with_(sensor=stone), seed=2
    )
    assert a.estimate is not None and b.estimate is not None
    assert np.array_equal(a.track_status, b.track_status)
    assert np.allclose(a.estimate, b.estimate, rtol=0, atol=TOLERANCE_M)


def test_a_missing_extra_is_refused_with_its_name(monkeypatch: pytest.MonkeyPatch) -> None:
    from uavtrack.sim._stonesoup import require_stonesoup

    monkeypatch.setitem(sys.modules, "stonesoup", None)
    with pytest.raises(ImportError, match=r"pip install 'uavtrack\[vision\]'"):
        require_stonesoup()
    stone = dataclasses.replace(CAMERA, tracker="stonesoup")
    sc = sim.Scenario.flight(0.5, warmup=10.0, sensor=stone)
    with pytest.raises(ImportError, match=r"uavtrack\[vision\]"):
        sim.simulate(sim.ConstantBank(), targets.StochasticTarget(), scenario=sc)


def test_the_cli_refuses_a_stone_soup_sensor_without_the_extra(
    monkeypatch: pytest.MonkeyPatch, tmp_path: object, capsys: pytest.CaptureFixture[str]
) -> None:
    from pathlib import Path

    from uavtrack.cli import main

    monkeypatch.setitem(sys.modules, "stonesoup", None)
    f = Path(str(tmp_path)) / "s.toml"
    f.write_text('[sensor]\nmodel = "camera"\ntracker = "stonesoup"\n', encoding="utf-8")
    rc = main(
        [
            "simulate",
            "--baseline",
            "orbit",
            "--sensor",
            str(f),
            "--minutes",
            "0.5",
            "-o",
            str(Path(str(tmp_path)) / "r.csv"),
            "--no-progress",
        ]
    )
    assert rc == 2
    assert "pip install 'uavtrack[vision]'" in capsys.readouterr().err


# ------------------------------------------------------------------------------------------------
# The loop


def test_the_whole_loop_is_determined_by_the_seed(mu: object) -> None:
    """Same seed: the same runs, alone or in a batch; another seed: other runs."""
    sc = sim.Scenario.flight(1.0, warmup=20.0, sensor=CAMERA)
    tgt = targets.StochasticTarget()
    batch = sim.simulate_batch(mu, tgt, scenario=sc, seed=4, runs=3)
    again = sim.simulate_batch(mu, tgt, scenario=sc, seed=4, runs=3)
    alone = sim.simulate(mu, tgt, scenario=sc, seed=4, run=2)
    other = sim.simulate(mu, tgt, scenario=sc, seed=5, run=2)
    for a, b in zip(batch, again, strict=True):
        for k in ("uav", "estimate", "nees", "pan", "detections", "false_detections"):
            assert np.array_equal(getattr(a, k), getattr(b, k), equal_nan=True), k
    for k in ("uav", "estimate", "track_status", "tilt", "roll_command"):
        assert np.array_equal(getattr(batch[2], k), getattr(alone, k)), k
    assert not np.array_equal(alone.estimate, other.estimate)


def test_controllers_fly_on_the_estimate_not_the_truth(mu: object) -> None:
    """A camera that never detects (P_D ≈ 0): the cue coasts, is deleted, and the UAV orbits
    where it was lost while the target drives on; the run reports no track."""
    blind = dataclasses.replace(CAMERA, pd_max=1e-9, false_alarm_rate=0.0)
    sc = sim.Scenario.flight(1.0, warmup=10.0, sensor=blind)
    tr = sim.simulate(mu, targets.StochasticTarget(), scenario=sc, seed=1)
    m = tr.metrics()
    assert m.track_share == 0.0 and m.detections_per_min == 0.0
    assert tr.track_status is not None and tr.track_status[-1] == T.NONE
    assert tr.estimate is not None
    last = tr.estimate[-1, :2]
    assert np.array_equal(last, tr.estimate[200, :2]) and tr.estimate[-1, 3] == 0.0
    d_last = np.hypot(*(tr.uav[-1, :2] - last))
    d_true = np.hypot(*(tr.uav[-1, :2] - tr.target[-1, :2]))
    assert d_last < 300.0 < d_true


def test_a_camera_run_records_and_writes_the_track(tmp_path: object, mu: object) -> None:
    from pathlib import Path

    from uavtrack import plots

    sc = sim.Scenario.flight(1.0, warmup=20.0, sensor=CAMERA)
    tr = sim.simulate(mu, targets.StochasticTarget(), scenario=sc, seed=1)
    m = tr.metrics()
    assert m.tracked and m.track_share > 0.9 and 0.5 < m.geo_rms_m < 20
    assert m.geo_p95_m >= m.geo_rms_m * 0.9 and 0.3 < m.nees < 10
    d = m.as_dict()
    assert {st.key for st in sim.TRACK_STATISTICS} <= set(d)
    path = tr.to_csv(Path(str(tmp_path)) / "run.csv")
    header = path.read_text().splitlines()[0].split(",")
    assert header[-len(sim.TRACK_CSV_COLUMNS) :] == [c for c, _ in sim.TRACK_CSV_COLUMNS]
    plots.save(plots.track(path), Path(str(tmp_path)) / "track.png")
    truth = sim.simulate(mu, targets.StochasticTarget(), scenario=sc.with_(sensor=None), seed=1)
    assert not truth.tracked and not truth.metrics().tracked
    assert "geo_rms_m" not in truth.metrics().as_dict()


def test_a_camera_in_the_jsbsim_truth_model_uses_its_attitude() -> None:
    """JSBSim runs see through the recorded attitude (pitch included), and a batch spread over
    two processes gives the runs it gives in one."""
    pytest.importorskip("jsbsim")
    cfg = config.load_preset("j3cub-stochastic")
    fields = {
        "uav": np.array([[[0.0, 0.0, 0.2, -0.3]]]),
        "attitude": np.array([[[0.25, 0.08, 0.0]]]),
        "altitude": np.array([[165.0]]),
    }
    pose = S.poses(fields, cfg).at(0)
    assert pose.pitch[0] == 0.08 and pose.heading[0] == 0.25 and pose.height[0] == 165.0
    truth1 = sim.JSBSimTruth(workers=1)
    sc = sim.Scenario.flight(0.3, warmup=10.0, sensor=CAMERA, truth=truth1, config=cfg)
    one = sim.simulate_batch(sim.LGVF(140.0), targets.StochasticTarget(), scenario=sc, runs=2)
    sc2 = sc.with_(truth=sim.JSBSimTruth(workers=2))
    two = sim.simulate_batch(sim.LGVF(140.0), targets.StochasticTarget(), scenario=sc2, runs=2)
    for a, b in zip(one, two, strict=True):
        assert np.array_equal(a.estimate, b.estimate) and np.array_equal(a.pan, b.pan)
        assert a.metrics().track_share > 0.5


# ------------------------------------------------------------------------------------------------
# The [sensor] config section


@pytest.mark.parametrize(
    ("table", "key", "fragment"),
    [
        ({"pd_max": 1.5}, "sensor.pd_max", "in (0, 1]"),
        ({"latency_s": 0.15}, "sensor.latency_s", "whole number of frames"),
        ({"model": "lidar"}, "sensor.model", "'truth', 'camera'"),
        ({"tracker": "mine"}, "sensor.tracker", "'vectorized', 'stonesoup'"),
        ({"fov_deg": [34.0]}, "sensor.fov_deg", "2"),
        ({"resolution_px": [8, 480]}, "sensor.resolution_px", ">= 16"),
        ({"confirm_hits": 4, "confirm_window": 3}, "sensor.confirm_window", "confirm_hits"),
        ({"false_alarm_rate": -1}, "sensor.false_alarm_rate", "in [0, 2]"),
        ({"frame_rate_hz": 0}, "sensor.frame_rate_hz", "> 0"),
        ({"tilt_limits_deg": [30, 10]}, "sensor.tilt_limits_deg", "lo < hi"),
        ({"zoom": 3}, "sensor.zoom", "accepted keys in [sensor]"),
    ],
)
def test_the_sensor_config_refuses_bad_values_naming_the_key(
    table: dict, key: str, fragment: str
) -> None:
    with pytest.raises(ConfigError) as err:
        QUICK.with_overrides({"sensor": table})
    assert err.value.key == key
    assert key in str(err.value) and fragment in str(err.value)


def test_the_sensor_file_refuses_bad_values_naming_the_key(tmp_path: object) -> None:
    from pathlib import Path

    f = Path(str(tmp_path)) / "s.toml"
    f.write_text("[sensor]\npixel_noise_px = -2\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"s\.toml: sensor\.pixel_noise_px = -2"):
        load_sensor(f)
    f.write_text("[camera]\nx = 1\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"exactly one table \[sensor\]"):
        load_sensor(f)
    with pytest.raises(ConfigError, match="'truth', a sensor preset"):
        load_sensor("no-such-sensor")


def test_a_default_sensor_leaves_every_digest_and_file_unchanged() -> None:
    """A config with ``[sensor]`` absent or at its defaults has the same digest and TOML as
    before the section existed; a camera changes the digest and loads back equal."""
    base = config.load_preset("quick-stochastic")
    same = base.with_overrides({"sensor": {"model": "truth"}})
    assert same.digest() == base.digest() and same.to_toml() == base.to_toml()
    assert "sensor" not in base.to_dict()
    cam = base.with_overrides({"sensor": {"model": "camera", "pixel_noise_px": 2.0}})
    assert cam.digest() != base.digest()
    back = config.Config.from_dict(cam.to_dict())
    assert back == cam and back.sensor.pixel_noise_px == 2.0


def test_the_sensor_presets_load_and_differ() -> None:
    got = {name: load_sensor(name) for name in config.SENSOR_PRESETS}
    assert all(s.camera for s in got.values())
    assert got["camera"] == dataclasses.replace(SensorConfig(), model="camera")
    assert got["camera-noisy"].pixel_noise_px > got["camera"].pixel_noise_px
    assert got["camera-short"].pd_half_px > got["camera"].pd_half_px
    assert load_sensor("truth") == SensorConfig() and not SensorConfig().camera


def test_a_config_sensor_flies_the_camera(mu: object) -> None:
    """A world config with ``[sensor] model = "camera"`` flies the camera without a scenario
    sensor; the scenario's sensor wins over the config's."""
    world = QUICK.with_overrides({"sensor": {"model": "camera"}})
    sc = sim.Scenario.flight(0.5, warmup=10.0, config=world)
    assert sim.simulate(sim.ConstantBank(), targets.StochasticTarget(), scenario=sc).tracked
    sc2 = sc.with_(sensor=SensorConfig())
    assert not sim.simulate(sim.ConstantBank(), targets.StochasticTarget(), scenario=sc2).tracked


def test_a_camera_and_observation_noise_are_refused() -> None:
    with pytest.raises(ValueError, match="observation"):
        sim.Scenario.flight(1.0, sensor=CAMERA, observation=targets.Observation(noise_std=3.0))
