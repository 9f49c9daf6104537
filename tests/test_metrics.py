"""Tracking statistics (Table 7 and additions) on hand-built trajectories with known answers,
the gimbal's pan saturation, field of regard and field of view, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest

from uavtrack import load_preset
from uavtrack.sim import CAMERA_HALF_FOV_DEG, Gimbal
from uavtrack.sim.metrics import (
    STATISTICS,
    aggregate,
    compute_metrics,
    default_commands_deg,
    roll_share_key,
)

# Ten samples one second apart.
T = np.arange(10.0)
AZ_DEG = np.array([-90.0, -60.0, -120.0, -150.0, -160.0, -30.0, 10.0, 40.0, -100.0, -80.0])
RHO = np.array([100.0, 110.0, 120.0, 130.0, 140.0, 150.0, 160.0, 170.0, 180.0, 190.0])
G = np.arange(10.0)
IN_FOR = np.array([1, 1, 1, 1, 0, 1, 1, 0, 0, 1], dtype=bool)
IN_FOV = np.array([1, 1, 1, 1, 0, 1, 1, 0, 1, 1], dtype=bool)
ROLL_DEG = np.array([0.0, -15.0, -15.0, -30.0, -30.0, -30.0, 15.0, 0.0, -14.0, 2.0])


def metrics(**kw):
    return compute_metrics(
        T, np.radians(AZ_DEG), RHO, G, IN_FOR, IN_FOV, np.radians(ROLL_DEG), **kw
    )


def test_whole_trajectory_known_answers() -> None:
    m = metrics()
    assert m.samples == 10 and m.t0 == 0.0 and m.t1 == 10.0 and m.duration == 10.0
    assert m.azimuth_min_deg == pytest.approx(-160.0)
    assert m.azimuth_max_deg == pytest.approx(40.0)
    assert m.azimuth_var_deg2 == pytest.approx(np.var(AZ_DEG))  # population variance
    assert m.rho_mean == pytest.approx(145.0)
    assert m.rho_var == pytest.approx(825.0)  # 10² · (10² − 1) / 12
    assert m.g_mean == pytest.approx(4.5)
    # Out of the FOR at samples 4, 7 and 8: two exits (4 and 7), 3 s out.
    assert m.lost_count == 2
    assert m.lost_time == pytest.approx(3.0)
    assert m.for_share == pytest.approx(0.7)
    assert m.fov_share == pytest.approx(0.8)
    # Commands binned to the nearest of C: −14° counts as −15°, 2° as 0°.
    assert m.roll_shares == pytest.approx(
        {"-30": 0.3, "-15": 0.3, "0": 0.3, "+15": 0.1, "+30": 0.0}
    )


def test_window_and_a_window_that_starts_out_of_sight() -> None:
    m = metrics(window=(4.0, 8.0))  # samples 4, 5, 6, 7
    assert m.samples == 4 and m.t0 == 4.0 and m.t1 == 8.0
    assert m.azimuth_min_deg == pytest.approx(-160.0)
    assert m.azimuth_max_deg == pytest.approx(40.0)
    assert m.rho_mean == pytest.approx(155.0)
    assert m.g_mean == pytest.approx(5.5)
    # Starts out of the FOR (one loss), back in, out again at 7: two losses, 2 s out.
    assert m.lost_count == 2
    assert m.lost_time == pytest.approx(2.0)
    assert metrics(window=(0.5, 3.5)).samples == 3  # samples 1, 2, 3


def test_aggregate_over_runs() -> None:
    a, b = metrics(), metrics(window=(4.0, 8.0))
    mean, sd = aggregate([a, b], "g_mean")
    assert mean == pytest.approx(5.0) and sd == pytest.approx(math.sqrt(0.5))
    assert aggregate([a], "roll_share_-30") == (pytest.approx(0.3), 0.0)
    assert {s.key for s in STATISTICS} <= set(a.as_dict())
    with pytest.raises(ValueError, match="no runs"):
        aggregate([], "g_mean")


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"t": np.array([0.0, 1.0, 2.0, 3.5, 4, 5, 6, 7, 8, 9])}, "intervals differ"),
        ({"t": np.array([0.0, 1, 2, 2, 4, 5, 6, 7, 8, 9])}, "strictly increasing"),
        ({"azimuth": np.r_[np.radians(AZ_DEG[:9]), np.nan]}, "azimuth: sample 9 is nan"),
        ({"rho": RHO[:5]}, r"rho: shape \(5,\); expected \(10,\)"),
        ({"window": (20.0, 30.0)}, "holds no samples"),
        ({"window": (5.0, 1.0)}, "t0 < t1"),
    ],
)
def test_bad_input(change: dict, message: str) -> None:
    args = {
        "t": T,
        "azimuth": np.radians(AZ_DEG),
        "rho": RHO,
        "g": G,
        "in_for": IN_FOR,
        "in_fov": IN_FOV,
        "roll_command": np.radians(ROLL_DEG),
    }
    window = change.pop("window", None)
    args.update(change)
    with pytest.raises(ValueError, match=message):
        compute_metrics(**args, window=window)


def test_argument_specs() -> None:
    args = {
        "t": T,
        "azimuth": np.radians(AZ_DEG),
        "rho": RHO,
        "g": G,
        "in_for": IN_FOR,
        "in_fov": IN_FOV,
        "roll_command": np.radians(ROLL_DEG),
    }
    with pytest.raises(ValueError) as err:
        compute_metrics(**args, window=(0.0, float("nan")))
    assert str(err.value) == "window = (0.0, nan): expected (t0, t1), finite times with t0 < t1 (s)"
    with pytest.raises(ValueError) as err:
        compute_metrics(**args, commands_deg=[])
    assert str(err.value) == "commands_deg = []: expected a non-empty list of finite numbers (deg)"
    gim = Gimbal.from_config(load_preset("paper-stochastic"))
    assert all(type(v) is float for v in (*gim.pan_limits, *gim.half_fov))
    with pytest.raises(
        ValueError,
        match=r"^pan_limits = \(0\.5, -0\.5\): expected \[lo, hi\] "
        r"with lo <= hi \(rad\)$",
    ):
        Gimbal((0.5, -0.5), gim.field_of_regard)
    with pytest.raises(ValueError, match=r"^half_fov = \(0\.3, 2\.0\): expected two half-angles"):
        Gimbal(gim.pan_limits, gim.field_of_regard, half_fov=(0.3, 2.0))


def test_gimbal_pan_saturates_at_the_nearer_limit() -> None:
    gim = Gimbal.from_config(load_preset("paper-stochastic"))
    az = np.radians([-90.0, -135.0, 15.0, 20.0, -140.0, 100.0, 170.0, -179.0])
    want = np.radians([-90.0, -135.0, 15.0, 15.0, -135.0, 15.0, -135.0, -135.0])
    assert np.allclose(gim.pan(az), want)
    assert list(gim.in_field_of_regard(np.radians([-152.0, -153.0, 32.0, 33.0, 0.0]))) == [
        True,
        False,
        True,
        False,
        True,
    ]
    assert np.allclose(gim.tilt(np.radians([-10.0, 45.0, 95.0])), np.radians([0.0, 45.0, 90.0]))


def test_field_of_view_after_pan_saturation() -> None:
    gim = Gimbal.from_config(load_preset("paper-stochastic"))
    half = CAMERA_HALF_FOV_DEG[0]
    # On the horizon (tilt 0) the view extends exactly the half-angle past the pan limits:
    # there the field of view matches the paper's field of regard [−152°, 32°].
    az = np.radians([15 + half - 0.5, 15 + half + 0.5, -135 - half + 0.5, -135 - half - 0.5])
    assert list(gim.in_field_of_view(az, np.zeros(4))) == [True, False, True, False]
    # Looking down 60°, an azimuth 30° past the upper pan limit is only 14.5° off the optical
    # axis horizontally (cos t·sin δ / (cos²t·cos δ + sin²t)): in view, though out of the FOR.
    az, el = np.radians([45.0]), np.radians([60.0])
    assert gim.in_field_of_view(az, el)[0] and not gim.in_field_of_regard(az)[0]
    # Within the pan limits the camera looks straight at the target.
    assert gim.in_field_of_view(np.radians([-100.0, 0.0]), np.radians([30.0, 80.0])).all()
    # Behind, in the blind spot.
    assert not gim.in_field_of_view(np.radians([120.0]), np.radians([20.0]))[0]


def test_default_roll_set_is_the_default_presets() -> None:
    """Without a roll set the histogram bins to C of the default preset (no literal copy)."""
    from uavtrack.config import DEFAULT_PRESET
    from uavtrack.sim import metrics as metrics_module

    c = load_preset(DEFAULT_PRESET).uav.roll_commands_deg
    assert default_commands_deg() == tuple(float(x) for x in c)
    assert list(metrics().roll_shares) == [roll_share_key(x) for x in c]
    assert metrics(commands_deg=list(c)) == metrics()
    wide = metrics(commands_deg=[-45.0, -30.0, -15.0, 0.0, 15.0, 30.0, 45.0])
    assert wide.roll_shares["+45"] == 0.0 and wide.roll_shares["-15"] == pytest.approx(0.3)
    assert not hasattr(metrics_module, "PAPER_COMMANDS_DEG")
