"""Target-model fits of noisy, sparse tracks (issue 24): the noise estimate, the RTS smoother,
the fit of 1-Hz logs at T = dt with the correction by simulation (and how the same fit fails
without it), and what the fit says when the model does not fit."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import uavtrack
from uavtrack import identify, sim
from uavtrack.cli import main
from uavtrack.identify.smooth import noise_std, smooth_coordinates
from uavtrack.sim import targets

# Known parameters of a slow, turning vehicle (not a preset's), solved with T = 1 s.
TRUE = {
    "max_speed": 12.0,
    "accel_std": 0.8,
    "turn_rate_peak_std": 0.4,
    "turn_rate_final_std": 0.08,
    "window_nu1": 0.2,
    "window_nu2": 0.6,
    "min_turn_radius": 6.0,
}
CONFIG = uavtrack.load_preset("quick-stochastic").with_overrides(
    {
        "target": TRUE,
        "solver": {"period": 1.0},
        "grid": {"speed": {"start": 0.0, "stop": 12.0, "step": 3.0}},
    }
)
NOISE = 3.0  # m, per coordinate
# Relative tolerances of the noise-corrected fit of four 20-minute 1-Hz tracks with 3 m of
# noise (3600 fitted holds of 1 s). Measured on this data set: v̄ +2.6 %, σ_a +12 %,
# σ̄ -0.5 %, σ_f -2.6 %, ν2 -3.3 %; with 2 m and 5 m of noise see docs/own-vehicle.md. σ_a
# is the loosest: under 3 m of noise a 1-s hold's speed change (0.8 m/s) is far below the
# smoother's speed error (about 1 m/s), so σ_a is matched on 5-s increments, whose
# sensitivity to σ_a is about one half. ν1 and ϱ are not tested: the fit says they are
# poorly identified (the headings of holds below about 3 m/s are noise).
TOLERANCE = {
    "max_speed": 0.05,
    "accel_std": 0.25,
    "turn_rate_peak_std": 0.15,
    "turn_rate_final_std": 0.2,
    "window_nu2": 0.15,
}


def gps_tracks(
    n_tracks: int, minutes: float, noise: float, seed: int = 7
) -> tuple[list[sim.Track], list[sim.Track]]:
    """Tracks of the stochastic target with CONFIG, logged at 1 Hz: with white noise of
    ``noise`` m on each coordinate, and exact."""
    n = round(60 * minutes / 0.1) + 1
    rngs = [sim.run_streams(seed, r)["target"] for r in range(n_tracks)]
    states = targets.StochasticTarget(CONFIG).prepare(rngs, n, 0.1).track[:, ::10]
    rng = np.random.default_rng(seed + 1000)
    noisy, exact = [], []
    t = np.arange(states.shape[1]) * 1.0
    for k, s in enumerate(states):
        e = rng.normal(0.0, noise, (2, t.size))
        noisy.append(
            sim.Track.from_positions(t, s[:, 0] + e[0], s[:, 1] + e[1], source=f"<gps {k}>")
        )
        exact.append(sim.Track.from_positions(t, s[:, 0], s[:, 1], source=f"<exact {k}>"))
    return noisy, exact


@pytest.fixture(scope="module")
def logs() -> tuple[list[sim.Track], list[sim.Track]]:
    return gps_tracks(4, 20.0, NOISE)


@pytest.fixture(scope="module")
def noisy_fit(logs: tuple[list[sim.Track], list[sim.Track]]) -> identify.TargetFit:
    return identify.fit_target(logs[0], period=1.0, bootstrap=0)


# ------------------------------------------------------------------------------------------------
# The pieces


def test_smoother_is_the_gaussian_posterior_mean() -> None:
    # The RTS smoother's states are the posterior mean of the linear-Gaussian model; solve the
    # same model densely (the joint Gaussian of positions and velocities) and compare.
    rng = np.random.default_rng(3)
    n, dt, q, r = 25, 1.0, 0.7, 4.0
    z = np.cumsum(np.cumsum(rng.normal(0, 1, n))) + rng.normal(0, 2, n)
    f = np.array([[1.0, dt], [0.0, 1.0]])
    qm = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    p0 = np.diag([r, 1e4])  # what the smoother assumes of the first state: p = z0 ± √r
    # Prior covariance of the states s_0..s_{n-1} with s_0 ~ N((z0, 0), p0).
    cov = np.zeros((2 * n, 2 * n))
    blocks = [p0]
    for _ in range(1, n):
        blocks.append(f @ blocks[-1] @ f.T + qm)
    for i in range(n):
        for j in range(i, n):
            c = np.linalg.matrix_power(f, j - i) @ blocks[i]
            cov[2 * j : 2 * j + 2, 2 * i : 2 * i + 2] = c
            cov[2 * i : 2 * i + 2, 2 * j : 2 * j + 2] = c.T
    mean = np.zeros(2 * n)
    mean[0::2] = z[0]  # the prior mean propagates (z0, 0) unchanged
    # The first measurement is the prior's centre; the others update it.
    h = np.zeros((n - 1, 2 * n))
    h[np.arange(n - 1), 2 * np.arange(1, n)] = 1.0
    s = h @ cov @ h.T + r * np.eye(n - 1)
    post = mean + cov @ h.T @ np.linalg.solve(s, z[1:] - h @ mean)
    pos, vel, _ = smooth_coordinates(z[None], dt, sigma_n=np.sqrt(r), q=q)
    assert np.allclose(pos[0], post[0::2], atol=1e-6)
    assert np.allclose(vel[0], post[1::2], atol=1e-6)


def test_noise_estimate(logs: tuple[list[sim.Track], list[sim.Track]]) -> None:
    noisy, exact = logs
    coords = [c for tr in noisy for c in (tr.x, tr.y)]
    assert noise_std(coords) == pytest.approx(NOISE, rel=0.03)
    # Exact positions: next to nothing (motion held over whole samples cancels).
    # Exact positions: a little (0.05 m), from the turns within a sample interval.
    assert noise_std([c for tr in exact for c in (tr.x, tr.y)]) < 0.06


# ------------------------------------------------------------------------------------------------
# Recovery from 1-Hz logs with noise


def test_noisy_1hz_logs_recover_the_parameters(noisy_fit: identify.TargetFit) -> None:
    fit = noisy_fit
    assert fit.period == 1.0 and fit.n_fit == 4 * 900
    assert fit.noise["estimated"] and fit.noise["corrected"]
    assert fit.noise["position_noise"] == pytest.approx(NOISE, rel=0.03)
    for key, tol in TOLERANCE.items():
        assert fit[key] == pytest.approx(TRUE[key], rel=tol), (key, fit[key])
    assert fit.warnings == (), fit.warnings
    assert max(fit.gof.values()) < fit.gof_level
    table = fit.table()
    assert "σ_n = " in table and "corrected by simulation" in table
    assert "poorly identified" in table


def test_without_the_noise_handling_the_fit_fails(
    logs: tuple[list[sim.Track], list[sim.Track]], noisy_fit: identify.TargetFit
) -> None:
    # The same tracks taken as exact (position_noise = 0) at T = 2 s, the estimator of the
    # chords as it was before the noise handling: the noise is fitted as motion. Measured:
    # v̄ 3.0×, σ_a 7.8×, σ̄ 3.8× the truth, ϱ 1/40 of it.
    naive = identify.fit_target(logs[0], period=2.0, bootstrap=0, position_noise=0.0)
    assert not naive.noise["smoothed"] and not naive.noise["corrected"]
    assert naive["max_speed"] > 2 * TRUE["max_speed"]
    assert naive["accel_std"] > 4 * TRUE["accel_std"]
    assert naive["turn_rate_peak_std"] > 3 * TRUE["turn_rate_peak_std"]
    assert naive["min_turn_radius"] < 0.1 * TRUE["min_turn_radius"]
    # And the smoothed holds without the correction by simulation are biased too.
    raw = noisy_fit.raw
    assert abs(raw["accel_std"] / TRUE["accel_std"] - 1) > 0.3
    assert abs(raw["turn_rate_peak_std"] / TRUE["turn_rate_peak_std"] - 1) > 0.3


def test_exact_1hz_logs_fit_at_t_equal_dt(
    logs: tuple[list[sim.Track], list[sim.Track]],
) -> None:
    # Exact 1-Hz tracks: the noise estimate is negligible (0.05 m); holds of one sample come
    # from the smoother through the samples (a cubic spline), which smooths a hold's speed
    # change and turn: measured v̄ +0.8 %, σ_a -33 %, σ̄ -37 %, and the fit says so. (The
    # correction by simulation is for noisy tracks; on exact ones its search is unstable.)
    fit = identify.fit_target(logs[1], period=1.0, bootstrap=0)
    assert fit.noise["smoothed"] and not fit.noise["corrected"]
    assert fit.noise["position_noise"] < 0.06
    assert fit["max_speed"] == pytest.approx(TRUE["max_speed"], rel=0.05)
    assert 0.5 < fit["accel_std"] / TRUE["accel_std"] < 0.8
    assert any("fit with T = 2·dt where you can" in w for w in fit.warnings), fit.warnings


# ------------------------------------------------------------------------------------------------
# Saying so


def test_a_model_that_does_not_fit_is_said_so(tmp_path: Path) -> None:
    drives = []
    for seed in (101, 102):
        path = tmp_path / f"drive{seed}.csv"
        args = ["target-track", "--target", "road", "--seed", str(seed), "--minutes", "4"]
        assert main([*args, "-o", str(path)]) == 0
        drives.append(path)
    fit = identify.fit_target(drives, period=2.0, bootstrap=0)
    assert any("the model does not fit these tracks" in w for w in fit.warnings), fit.warnings
    assert "WARNING: the model does not fit" in fit.table()
    assert "# WARNING: the model does not fit" in fit.to_toml()


def test_unusable_logs_are_refused_naming_the_file(tmp_path: Path) -> None:
    t = np.arange(300) * 1.0
    rng = np.random.default_rng(0)
    x, y = 5.0 * t + rng.normal(0, 3, t.size), rng.normal(0, 3, t.size)
    a = tmp_path / "a.csv"
    targets.write_track_csv(a, t, x, y)
    b = tmp_path / "b.csv"
    targets.write_track_csv(b, t * 0.5, x / 2, y)  # every 0.5 s
    with pytest.raises(
        ValueError,
        match=r"b.csv is sampled every 0.5 s, .*a.csv every 1 s: the smoothed fit of noisy or "
        r"sparse tracks \(position noise .* m\) needs one sample interval; fit them apart$",
    ):
        identify.fit_target([a, b], period=1.0)
    with pytest.raises(ValueError, match=r"position_noise = -1.0: expected a finite number >= 0"):
        identify.fit_target([a], period=1.0, position_noise=-1.0)


def test_fit_target_command_takes_the_position_noise(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["fit-target", "x.csv", "--position-noise", "loud"]) == 2
    assert "--position-noise: 'loud': expected a number >= 0 (m) or 'auto'" in (
        capsys.readouterr().err
    )
