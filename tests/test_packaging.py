"""Packaging: the modules import only the declared runtime dependencies, a plain
``pip install .`` (no extras) into a fresh virtualenv runs the CLI end to end, and the sumo
extra added to it runs docs/sumo.md's workflow in a new user's environment."""

from __future__ import annotations

import ast
import itertools
import json
import math
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import uavtrack

ROOT = Path(uavtrack.__file__).parent
REPO = Path(__file__).resolve().parent.parent


def _declared() -> set[str]:
    """Import names of the declared runtime dependencies (each is imported by its
    distribution name)."""
    deps = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["dependencies"]
    names = set()
    for d in deps:
        dist = d.split(";")[0].split("[")[0]
        for sep in "<>=!~ ":
            dist = dist.split(sep)[0]
        names.add(dist.lower())
    return names


OPTIONAL: dict[str, tuple[str, str, str]] = {
    "stonesoup": ("vision", "sim/_stonesoup.py", "stonesoup"),
    "ray": ("design", "design_search/search.py", "ray"),
    "sumo": ("sumo", "sim/targets/sumo.py", "eclipse-sumo"),
}
"""Modules of an optional extra: (the extra, the one file that may import them, lazily, and
that refuses with ``pip install 'uavtrack[EXTRA]'`` when they are missing, the distribution
that brings them)."""


def test_modules_import_only_declared_dependencies() -> None:
    allowed = _declared() | set(sys.stdlib_module_names) | {"uavtrack"}
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    for module, (extra, file, dist) in OPTIONAL.items():
        assert any(d.lower().startswith(dist) for d in extras[extra]), (module, extra)
        text = (ROOT / file).read_text(encoding="utf-8")
        assert f"pip install 'uavtrack[{extra}]'" in text, file
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        ok = allowed | {m for m, (_, f, _) in OPTIONAL.items() if f == rel}
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and not node.level and node.module:
                names = [node.module]
            else:
                continue
            bad += [
                f"{path.relative_to(ROOT)}:{node.lineno}: {n}"
                for n in names
                if n.split(".")[0] not in ok
            ]
    assert not bad, "undeclared runtime dependencies: " + "; ".join(bad)
    assert {"numpy", "matplotlib", "scipy", "jsbsim"} <= _declared()


@pytest.mark.skipif(
    os.environ.get("UAVTRACK_SKIP_INSTALL_TEST") == "1", reason="UAVTRACK_SKIP_INSTALL_TEST=1"
)
def test_plain_install_runs_the_cli(tmp_path: Path) -> None:
    """``pip install .`` without extras, then the main job on both quick presets and verify,
    export, evaluate and plot, and identify-roll → solve → evaluate in JSBSim with the wing
    shipped in the package, in a virtualenv that has nothing else; then the sumo extra into
    it and the SUMO workflow (:func:`_sumo_extra_workflow`)."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True)
    py, exe = venv / "bin" / "python", venv / "bin" / "uavtrack"
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH")}
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", str(REPO)],
        check=True,
        env=env,
        timeout=1800,
    )
    listed = subprocess.run(
        [str(py), "-m", "pip", "list", "--format=freeze"],
        check=True,
        capture_output=True,
        text=True,
        env=env,
    ).stdout.lower()
    for extra in ("pytest", "hypothesis", "stonesoup", "eclipse-sumo"):
        assert f"\n{extra}==" not in "\n" + listed, f"{extra} installed by a plain install"

    def cli(*args: str) -> str:
        r = subprocess.run(
            [str(exe), *args], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=900
        )
        assert r.returncode == 0, f"uavtrack {' '.join(args)}: {r.returncode}\n{r.stderr}"
        return r.stdout

    for preset in ("quick-stochastic", "quick-game"):
        out = cli("run", "--preset", preset, "--model-draws", "200", "--out", preset)
        assert "all checks passed" in out, out
    cli("verify", "quick-game/policy.npz", "--states", "20")
    cli("export", "quick-stochastic/policy.npz", "--format", "bin", "-o", "mu.bin")
    cli(
        "evaluate",
        "--policy",
        "quick-stochastic/policy.npz",
        "--baseline",
        "lgvf",
        "--runs",
        "2",
        "--minutes",
        "1",
        "-o",
        "ev",
        "--no-progress",
    )
    # The camera loop (issue 22) runs on numpy alone; Stone Soup's tracker is refused, naming
    # the extra.
    cli(
        "simulate",
        "--policy",
        "quick-stochastic/policy.npz",
        "--sensor",
        "camera",
        "--minutes",
        "0.5",
        "-o",
        "cam.csv",
        "--no-progress",
    )
    cli("plot", "track", "cam.csv", "-o", "track.png")
    (tmp_path / "stone.toml").write_text('[sensor]\nmodel = "camera"\ntracker = "stonesoup"\n')
    r = subprocess.run(
        [str(exe), "simulate", "--baseline", "orbit", "--sensor", "stone.toml", "-o", "x.csv"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert r.returncode == 2 and "pip install 'uavtrack[vision]'" in r.stderr, r.stderr
    r = subprocess.run(
        [str(exe), "design", "--space", "space.toml", "-o", "design"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert r.returncode == 2 and "pip install 'uavtrack[design]'" in r.stderr, r.stderr
    # SUMO's traffic (issue 24) is the sumo extra: refused, naming it, before any work.
    r = subprocess.run(
        [str(exe), "target-track", "--target", "sumo", "-o", "sumo.csv"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        env=env,
        timeout=300,
    )
    assert r.returncode == 2 and "pip install 'uavtrack[sumo]'" in r.stderr, r.stderr
    assert not (tmp_path / "sumo.csv").exists()
    cli("plot", "surface", "quick-game/policy.npz", "-o", "surface.png")
    assert (tmp_path / "mu.bin").stat().st_size > 0
    # JSBSim in the loop (issues 13, 23): identify the roll response of the Zagi wing shipped
    # in the package (its XML files come with the wheel), solve with it on a quick grid at the
    # wing's 18 m/s, evaluate in JSBSim with the wing; the wing's and the J3Cub's presets and
    # their committed libraries come with the package too.
    cli("identify-roll", "--preset", "quick-stochastic", "--trials", "2", "-o", "roll.csv")
    (tmp_path / "wing.toml").write_text(
        'preset = "quick-stochastic"\n[uav.roll_response]\nsource = "csv"\n'
        'csv_path = "roll.csv"\nlibrary_size = 2\n'
    )
    cli("solve", "--config", "wing.toml", "-o", "wing.npz", "--no-progress")
    out = cli(
        "evaluate",
        "--policy",
        "wing.npz",
        "--baseline",
        "lgvf",
        "--truth-model",
        "jsbsim",
        "--runs",
        "2",
        "--minutes",
        "1",
        "-o",
        "evj",
        "--no-progress",
    )
    assert (tmp_path / "evj-paired.csv").is_file(), out
    info = cli("info", "--preset", "wing-stochastic")
    assert "34,838,640" in info, info
    cli("solve", "--preset", "j3cub-stochastic", "-o", "j3p.npz", "--no-progress")
    assert (tmp_path / "surface.png").stat().st_size > 0
    # Last, so that everything above ran without extras: the sumo extra into the same venv,
    # then docs/sumo.md's workflow as a new user runs it.
    _sumo_extra_workflow(venv, tmp_path / "sumo", env)


def _user_env(venv: Path) -> dict[str, str]:
    """A new user's environment for ``venv``'s ``uavtrack``: no SUMO_HOME, PYTHONPATH,
    VIRTUAL_ENV or LD_LIBRARY_PATH (only HOME, the temporary folder and the locale come from
    this one), and a PATH without this interpreter's venv, without ``venv``'s bin (not
    activated: the SUMO binaries must be found without PATH) and without any folder with a
    ``sumo`` of its own (a system SUMO cannot stand in)."""
    env = {
        k: v
        for k, v in os.environ.items()
        if k in ("HOME", "TMPDIR", "LANG", "LC_ALL", "USER", "LOGNAME")
    }
    skip = {Path(sys.executable).parent.resolve(), (venv / "bin").resolve()}
    env["PATH"] = os.pathsep.join(
        d
        for d in os.environ.get("PATH", "").split(os.pathsep)
        if d and Path(d).resolve() not in skip and not (Path(d) / "sumo").exists()
    )
    return env


def _sumo_extra_workflow(venv: Path, work: Path, pip_env: dict[str, str]) -> None:
    """Issue 24: the sumo extra installed into the plain install's venv, then docs/sumo.md's
    workflow with the smallest sizes its commands take, in a new user's environment: a SUMO
    drive (target-track --target sumo) → fit-target → a quick solve with the fitted target
    → evaluate --target sumo."""
    py, exe = venv / "bin" / "python", venv / "bin" / "uavtrack"
    work.mkdir()
    # `pip install 'REPO[sumo]'`, the command a user runs, not the extra's requirements read
    # from pyproject.toml and installed directly: pip repackages and reinstalls the uavtrack
    # wheel from the path (about 15 s here), but the Rust extension is not compiled again:
    # pip builds in REPO, and cargo finds the build of the install above fresh in its
    # target/ ("Finished `release` profile ... in 0.15s"). What costs is SUMO's 150-MB
    # wheel. The requirements are read from pyproject.toml below, to check them installed.
    subprocess.run(
        [str(py), "-m", "pip", "install", "-q", "--disable-pip-version-check", f"{REPO}[sumo]"],
        check=True,
        env=pip_env,
        timeout=1800,
    )
    listed = subprocess.run(
        [str(py), "-m", "pip", "list", "--format=freeze"],
        check=True,
        capture_output=True,
        text=True,
        env=pip_env,
    ).stdout.lower()
    extras = tomllib.loads((REPO / "pyproject.toml").read_text())["project"][
        "optional-dependencies"
    ]
    for req in extras["sumo"]:
        dist = req.split(";")[0].split("[")[0]
        for sep in "<>=!~ ":
            dist = dist.split(sep)[0]
        assert f"\n{dist.lower()}==" in "\n" + listed, f"{req}: not installed by [sumo]"
    env = _user_env(venv)

    def cli(*args: str) -> str:
        r = subprocess.run(
            [str(exe), *args], cwd=work, capture_output=True, text=True, env=env, timeout=900
        )
        assert r.returncode == 0, f"uavtrack {' '.join(args)}: {r.returncode}\n{r.stderr}"
        return r.stdout

    # A drive: 60 s of warm-up + 2 min, every 0.1 s, on the default 6 × 6 grid.
    out = cli("target-track", "--target", "sumo", "--seed", "3", "--minutes", "2", "-o", "d.csv")
    assert "SUMO traffic on grid" in out, out
    rows = (work / "d.csv").read_text().splitlines()
    assert rows[0] == "t,x,y" and len(rows) == 1 + 1801, rows[:2]
    txy = [tuple(map(float, r.split(","))) for r in rows[1:]]
    assert txy[-1][0] == pytest.approx(180.0)
    steps = [math.dist(a[1:], b[1:]) / (b[0] - a[0]) for a, b in itertools.pairwise(txy)]
    assert sum(steps) * 0.1 > 300.0 and max(steps) < 30.0  # it drove; at road speeds
    # The target model fitted to it, the speed part as docs/sumo.md fits it.
    cli(
        "fit-target", "d.csv", "--period", "1", "--parts", "speed", "--bootstrap", "0",
        "-o", "t.toml",
    )  # fmt: skip
    fitted = tomllib.loads((work / "t.toml").read_text())["target"]
    assert set(fitted) == {"max_speed", "accel_std", "min_turn_radius"}, fitted
    assert 9.0 < fitted["max_speed"] < 30.0, fitted
    # A quick solve with it (quick-road's grid, the speed axis below the fitted v̄).
    (work / "my.toml").write_text(
        'preset = "quick-road"\nname = "sumo-road"\ntarget = "t.toml"\n'
        "[grid]\nspeed = { start = 0.0, stop = 9.0, step = 3.0 }\n",
        encoding="utf-8",
    )
    cli("solve", "--config", "my.toml", "-o", "p.npz", "--no-progress")
    meta = json.loads(np.load(work / "p.npz")["meta"].tobytes())
    assert meta["config"]["name"] == "sumo-road"
    assert meta["config"]["target"]["accel_std"] == pytest.approx(fitted["accel_std"])
    # Evaluated on SUMO traffic: a drive per run, SUMO run from within the simulator.
    out = cli(
        "evaluate", "--policy", "p.npz", "--baseline", "lgvf", "--standoff", "80",
        "--target", "sumo", "--runs", "2", "--minutes", "1", "--warmup", "10",
        "-o", "ev", "--no-progress",
    )  # fmt: skip
    assert "SUMO traffic on grid" in out, out
    paired = (work / "ev-paired.csv").read_text().splitlines()
    assert len(paired) == 2 and paired[1].startswith('"μ*","LGVF 80 m",0,g_mean'), paired
