"""Packaging: the modules import only the declared runtime dependencies, and a plain
``pip install .`` (no extras) into a fresh virtualenv runs the CLI end to end."""

from __future__ import annotations

import ast
import os
import subprocess
import sys
import tomllib
from pathlib import Path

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
    shipped in the package, in a virtualenv that has nothing else."""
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
