"""The Zagi flying wing shipped with uavtrack (issue 23), the default JSBSim aircraft: its
trim, turns and altitude hold, its agreement with an independent 6-DOF model of the same
figures (tests/wing6dof.py), and the flown trim that flies aircraft JSBSim's own trim cannot
trim (a light propeller, as an autopilot's SITL models have), with its refusals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import wing6dof
from uavtrack import model, sim
from uavtrack.cli import main
from uavtrack.config import load_preset
from uavtrack.identify.roll import identify_roll, roll_pairs, write_roll_csv
from uavtrack.sim import jsbsim
from uavtrack.sim.jsbsim import FDM_RATE_HZ

WING = load_preset("wing-stochastic")
CALM = sim.JSBSimTruth(turbulence_w20=0.0)
LIGHTPROP = str(Path(__file__).parent / "data" / "lightprop")


def test_the_wing_is_the_default_aircraft() -> None:
    t = sim.JSBSimTruth()
    assert t.aircraft == "zagi" and t.autopilot == sim.WING_AUTOPILOT
    assert sim.aircraft_file("zagi").endswith("uavtrack/aircraft/zagi/zagi.xml")
    assert WING.uav.airspeed == 18.0 and WING.uav.altitude == 170.0
    assert load_preset("wing-road").uav.airspeed == 18.0


def test_the_xml_carries_the_6dof_figures() -> None:
    """Every coefficient the XML declares (zagi/* properties) is the 6-DOF model's."""
    f = jsbsim._load("zagi")
    f.run_ic()
    z = wing6dof.Zagi()
    pairs = {
        "C-L-0": z.CL0, "C-L-alpha": z.CLa, "C-L-q": z.CLq, "C-L-delta-e": z.CLde,
        "C-D-p": z.CDp, "C-D-q": z.CDq, "C-D-delta-e": z.CDde, "e": z.e,
        "C-m-0": z.Cm0, "C-m-alpha": z.Cma, "C-m-q": z.Cmq, "C-m-delta-e": z.Cmde,
        "M": z.M, "alpha0-rad": z.alpha0,
        "C-Y-beta": z.CYb, "C-Y-p": z.CYp, "C-Y-r": z.CYr, "C-Y-delta-a": z.CYda,
        "C-ell-beta": z.Clb, "C-ell-p": z.Clp, "C-ell-r": z.Clr, "C-ell-delta-a": z.Clda,
        "C-n-beta": z.Cnb, "C-n-p": z.Cnp, "C-n-r": z.Cnr, "C-n-delta-a": z.Cnda,
        "C-Y-beta-winglets": z.CYb_w, "C-n-beta-winglets": z.Cnb_w,
        "C-Y-r-winglets": z.CYr_w, "C-n-r-winglets": z.Cnr_w,
        "k-motor-mps": z.k_motor, "S-prop-m2": z.S_prop, "C-prop": z.C_prop,
    }  # fmt: skip
    for name, value in pairs.items():
        assert f[f"zagi/{name}"] == pytest.approx(value, rel=1e-12, abs=1e-12), name
    assert f["zagi/AR"] == pytest.approx(z.AR, rel=1e-6)
    kg_m2 = 1.35581795  # per slug·ft²
    # (JSBSim converts kg·m² to slug·ft² with a factor 9e-5 off the exact one)
    assert f["inertia/ixx-slugs_ft2"] * kg_m2 == pytest.approx(z.Jx, rel=2e-4)
    assert f["inertia/iyy-slugs_ft2"] * kg_m2 == pytest.approx(z.Jy, rel=2e-4)
    assert f["inertia/izz-slugs_ft2"] * kg_m2 == pytest.approx(z.Jz, rel=2e-4)
    # JSBSim shows the inertia matrix's element, −Jxz (the book's sign convention).
    assert f["inertia/ixz-slugs_ft2"] * kg_m2 == pytest.approx(-z.Jxz, rel=2e-4)
    assert f["inertia/mass-slugs"] * 14.5939029 == pytest.approx(z.m, rel=2e-4)


def test_the_wing_trims_at_the_papers_airspeed() -> None:
    """JSBSim's trim fails on the wing's light propeller; the flown trim gives level flight at
    18 m/s, 170 m, and a run starts in it: height and airspeed steady hands-on for 60 s."""
    tr = sim.flown_trim("zagi", sim.WING_AUTOPILOT, 18.0, 170.0, 9.81)
    assert 0.7 < tr.throttle < 0.85 and math.degrees(tr.alpha) == pytest.approx(4.22, abs=0.05)
    r = sim.fly_commands([0.0], 60.0, config=WING, truth=CALM)
    assert np.abs(r["height"] - 170.0).max() < 0.1
    assert np.abs(r["airspeed"] - 18.0).max() < 0.05
    assert np.degrees(np.abs(r["phi"])).max() < 0.2


@pytest.mark.parametrize("bank", [30.0, -30.0])
def test_the_wing_holds_a_sustained_30_degree_bank(bank: float) -> None:
    """Two minutes at ±30° at 18 m/s in calm air: the roll within 1° of the command once
    settled, the height within 1 m, the airspeed within 0.3 m/s; the turn goes the way of eq.
    (1) (a right bank turns clockwise: ψ falls) at its rate, g·tan φ/V (the sideslip of a
    rudderless wing in a turn takes a little of it)."""
    r = sim.fly_commands([bank], 120.0, config=WING, truth=CALM)
    settled = slice(10 * FDM_RATE_HZ, None)
    assert np.abs(np.degrees(r["phi"][settled]) - bank).max() < 1.0
    assert np.abs(r["height"] - 170.0).max() < 1.0
    assert np.abs(r["airspeed"][settled] - 18.0).max() < 0.3
    rate = np.diff(r["psi"][settled]).mean() * FDM_RATE_HZ
    expected = -9.81 * math.tan(math.radians(bank)) / 18.0
    assert np.sign(rate) == np.sign(expected)
    assert rate == pytest.approx(expected, rel=0.03)


def test_the_wing_in_turbulence_and_wind() -> None:
    """In the default turbulence (W20 = 5 m/s) and a 6-m/s wind, steps through ±30° and a
    sustained bank: the roll holds its command (mean within 1°), the height within 5 m."""
    r = sim.fly_commands(
        [0.0, 15.0, 30.0, 30.0, 15.0, 0.0, -15.0, -30.0, -30.0],
        [10.0, 10.0, 30.0, 30.0, 10.0, 10.0, 10.0, 30.0, 30.0],
        config=WING,
        wind=(6.0, 0.0),
        seed=3,
    )
    assert np.abs(r["height"] - 170.0).max() < 5.0
    err = np.degrees(r["phi"]) - np.degrees(r["command"])
    for c in (30.0, -30.0):
        held = np.flatnonzero(np.isclose(np.degrees(r["command"]), c))[5 * FDM_RATE_HZ :]
        assert abs(err[held].mean()) < 1.0
        assert np.percentile(np.abs(err[held]), 95) < 3.0
    assert 0.1 < r["airspeed"].std() < 2.0  # the turbulence is there, and held


def test_the_wing_turns_as_the_kinematic_model() -> None:
    """A −15° bank turns left (counter-clockwise) in both models at about the same rate."""
    j = sim.fly_commands([-15.0, 15.0], 10.0, config=WING, truth=CALM)
    k = sim.fly(
        [[0.0, 0.0, 0.0, 0.0]],
        [[math.radians(-15.0)] * 5 + [math.radians(15.0)] * 5],
        period=2.0,
        config=WING,
    )
    half = 10 * FDM_RATE_HZ
    dj, dk = j["psi"][half] - j["psi"][0], k[0, 5, 2] - k[0, 0, 2]
    assert dj > 0 and dk > 0 and dj == pytest.approx(dk, rel=0.15)
    assert j["psi"][-1] - j["psi"][half] < 0


@pytest.mark.parametrize(
    ("airspeed", "bank"), [(14.0, 0.0), (18.0, 0.0), (22.0, 0.0), (18.0, 30.0), (18.0, -15.0)]
)
def test_trims_agree_with_the_independent_6dof(airspeed: float, bank: float) -> None:
    """Level flight and steady turns of the JSBSim wing (held by our autopilot) against the
    6-DOF's trim of the same state: α, β, θ, δe, δa within 0.02°, the throttle within 0.002,
    the turn rate within 0.02°/s (measured: 0.003°, 10⁻⁴, 0.004°/s)."""
    d = wing6dof.compare_trims(airspeed, bank)
    for k in ("alpha", "beta", "theta", "de", "da"):
        assert abs(d[k]) < 0.02, (k, d[k])
    assert abs(d["throttle"]) < 0.002
    assert abs(d["turn_rate"]) < 0.02


def test_step_responses_agree_with_the_independent_6dof() -> None:
    """Open-loop elevator step, aileron doublet and throttle step from the 18-m/s trim, 6 s:
    the 6-DOF fed JSBSim's surface positions and propeller speed stays within φ, ψ 0.3°,
    θ 0.15°, p 2°/s, q 1°/s, r 0.8°/s, V 0.03 m/s, α 0.1°, β 0.3°, height 0.1 m of JSBSim
    (measured at JSBSim's 120 Hz: 0.15°, 0.15°, 0.06°, 1.1°/s, 0.5°/s, 0.4°/s, 0.009 m/s, 0.04°,
    0.16°, 0.02 m, of a roll swing of 6.5° and a pitch-rate swing of 11°/s; at 1200 Hz the
    differences shrink tenfold, so they are JSBSim's integration error, not the model's)."""
    d = wing6dof.compare_steps()
    limits = dict(
        phi=0.3, psi=0.3, theta=0.15, p=2.0, q=1.0, r=0.8, airspeed=0.03, alpha=0.1, beta=0.3,
        height=0.1,
    )  # fmt: skip
    for k, lim in limits.items():
        assert d[k] < lim, (k, d[k])
    assert d["range_phi"] > 5.0 and d["range_q"] > 8.0  # the inputs did move it


def test_identify_roll_on_the_wing_gives_a_library_that_loads(tmp_path: Path) -> None:
    trials = identify_roll(WING, trials=2, seed=5)
    assert len(trials) == 2 * len(roll_pairs(WING)) == 26
    path = write_roll_csv(tmp_path / "roll.csv", trials, header="test")
    cfg = WING.with_overrides({"uav": {"roll_response": {"csv_path": str(path)}}})
    lib = model.roll_library(cfg)
    c = list(WING.uav.roll_commands_deg)
    for phi0, r in roll_pairs(WING):
        tr = np.degrees(lib.trajectories(c.index(phi0), c.index(r)))
        assert tr.shape[0] == 2
        assert np.all(np.abs(tr[:, 0] - phi0) < 2.0)
        assert np.all(np.abs(tr[:, -1] - r) < 3.0)
    # The presets' committed libraries are such files, 20 trials per pair.
    assert model.roll_library(WING).trajectories(2, 3).shape[0] == 20
    road = load_preset("wing-road")
    assert model.roll_library(road).trajectories(3, 4).shape[0] == 20


def test_a_run_does_not_depend_on_the_trim_cache() -> None:
    """The flown trim is computed once per process: a run flown with it cached or freshly
    computed is the same run."""
    a = sim.fly_commands([0.0, 15.0], 2.0, config=WING, seed=2)
    jsbsim._FLOWN.clear()
    b = sim.fly_commands([0.0, 15.0], 2.0, config=WING, seed=2)
    for k in ("x", "y", "phi", "height", "airspeed"):
        assert np.array_equal(a[k], b[k]), k


def test_an_aircraft_with_a_light_propeller_flies() -> None:
    """The test aircraft tests/data/lightprop (a 10-inch propeller of 2e-6 slug·ft², a plain
    electric motor): JSBSim's own engine start reports a thrust of 10⁹ lbf and its trim fails,
    as on an autopilot's SITL model; uavtrack trims it by flight and flies it with the default
    autopilot: the roll holds its commands and the height stays within 5 m in the default
    turbulence and a 6-m/s wind."""
    f = jsbsim._load(LIGHTPROP)
    jsbsim._set_ic(f, altitude=170.0, airspeed=18.0, psi=0.0, wind=(0.0, 0.0))
    with jsbsim._quiet():
        f.run_ic()
        f["propulsion/set-running"] = -1
        kick = f["propulsion/engine/thrust-lbs"]
        assert not jsbsim._trim(f)
    assert kick > 1e6
    truth = sim.JSBSimTruth(aircraft=LIGHTPROP)
    assert truth.autopilot == sim.Autopilot()
    r = sim.fly_commands(
        [0.0, 30.0, 0.0, -30.0], 15.0, config=WING, truth=truth, wind=(6.0, 0.0), seed=1
    )
    assert np.abs(r["height"] - 170.0).max() < 5.0
    err = np.degrees(r["phi"]) - np.degrees(r["command"])
    for c in (30.0, -30.0):
        held = np.flatnonzero(np.isclose(np.degrees(r["command"]), c))[5 * FDM_RATE_HZ :]
        assert abs(err[held].mean()) < 1.5


def test_an_airspeed_beyond_the_thrust_is_refused_saying_so(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """At 30 m/s the wing's thrust runs out (it tops out near 24 m/s): identify-roll with a
    config file refuses within seconds, naming the config file, the aircraft's file, what
    fails and which of the seven other airspeeds it holds, after printing its progress."""
    cfg = tmp_path / "fast.toml"
    cfg.write_text('preset = "wing-stochastic"\n[uav]\nairspeed = 30.0\n')
    rc = main(
        ["identify-roll", "--config", str(cfg), "--trials", "1", "-o", str(tmp_path / "r.csv")]
    )
    err = capsys.readouterr().err
    assert rc == 2
    assert f"uav.airspeed = 30 m/s ({cfg})" in err
    assert "aircraft 'zagi' (" in err and "zagi.xml) cannot hold it" in err
    assert ": thrust: at full throttle the airspeed settles at 24" in err
    assert "uavtrack jsbsim: " in err and "trying other airspeeds" in err
    # Every one of the seven is tried (the search's bounds are simulated time, not wall time).
    assert "of 19.5, 24, 37.5, 45, 60, 75, 90 m/s it holds 19.5, 24 m/s" in err, err
    assert not (tmp_path / "r.csv").exists()


def test_a_user_folder_is_named_in_the_refusal() -> None:
    fast = WING.with_overrides({"uav": {"airspeed": 40.0}})
    with pytest.raises(ValueError, match=r"aircraft '.*lightprop' \(.*lightprop\.xml\)"):
        sim.fly_commands([0.0], 1.0, config=fast, truth=sim.JSBSimTruth(aircraft=LIGHTPROP))


def test_the_wing_autopilot_settles_roll_steps_within_the_hold() -> None:
    """Calm air, 18 m/s: roll steps of 15° come within 2° of the command in 0.7 s and within
    1° at the policies' hold T = 2 s; steps of 30° within 2° in 1.2 s; the height stays within
    0.5 m (measured: 0.55 s, 0.8°, 1.0 s, 0.3 m)."""
    seq = [0.0, 15.0, 30.0, 15.0, 0.0, -15.0, -30.0, -15.0, 0.0, 30.0, 0.0]
    r = sim.fly_commands(seq, 6.0, config=WING, truth=CALM)
    assert np.abs(r["height"] - 170.0).max() < 0.5
    phi = np.degrees(r["phi"])
    n = 6 * FDM_RATE_HZ
    for k in range(1, len(seq)):
        seg = phi[1 + k * n : 1 + (k + 1) * n] - seq[k]
        within = np.flatnonzero(np.abs(seg) < 2.0)
        reach = within[0] / FDM_RATE_HZ
        if abs(seq[k] - seq[k - 1]) <= 15.0:
            assert reach < 0.7, (seq[k - 1], seq[k], reach)
            assert abs(seg[2 * FDM_RATE_HZ - 1]) < 1.0, (seq[k - 1], seq[k])
        else:
            assert reach < 1.2, (seq[k - 1], seq[k], reach)


def test_an_aircraft_xml_file_is_flown(tmp_path: Path) -> None:
    """An autopilot's SITL folder is often named otherwise than its XML file (ArduPilot's
    Rascal/ holds Rascal110-JSBSim.xml): the folder is refused with the files to pass, and the
    XML file itself flies, its engines found in the Engines/ beside it."""
    import shutil

    sitl = tmp_path / "Trainer"
    shutil.copytree(LIGHTPROP, sitl)
    (sitl / "lightprop.xml").rename(sitl / "trainer-jsbsim.xml")
    with pytest.raises(
        ValueError,
        match=r"the folder has no Trainer\.xml; its JSBSim aircraft files: trainer-jsbsim\.xml "
        r"\(pass the file itself",
    ):
        sim.JSBSimTruth(aircraft=str(sitl))
    truth = sim.JSBSimTruth(aircraft=str(sitl / "trainer-jsbsim.xml"))
    assert sim.aircraft_file(truth.aircraft) == str(sitl / "trainer-jsbsim.xml")
    r = sim.fly_commands([0.0, 30.0], 8.0, config=WING, truth=truth)
    assert np.abs(r["height"] - 170.0).max() < 5.0
    assert abs(np.degrees(r["phi"][-1]) - 30.0) < 3.0
