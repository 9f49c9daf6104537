"""``uavtrack verify``: passes on quick policies, fails naming the check on damaged ones."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import uavtrack
from uavtrack.cli import main
from uavtrack.verify import verify


def _replace(p: uavtrack.Policy, **kw) -> uavtrack.Policy:
    fields = {
        "config": p.config,
        "seed": p.seed,
        "mu": p.mu,
        "values": p.values,
        "stages": p.stages,
        "meta": p.meta,
        "game": p.game,
    }
    fields.update(kw)
    return uavtrack.Policy(**fields)


def test_good_policies_pass(mu: uavtrack.Policy, gamma: uavtrack.Policy) -> None:
    r = verify(mu, states=400)
    assert r.passed, r.table()
    assert [c.name for c in r.checks] == ["config", "table", "bellman", "value"]
    assert r.checks[2].figures["median_relative_se"] > 0  # the MC error is reported
    g = verify(gamma, states=60)
    assert g.passed, g.table()
    assert g.checks[-1].name == "saddle"


def _slices_mask(cfg: uavtrack.Config, share: float, seed: int) -> np.ndarray:
    p = cfg.axes()[0].count * cfg.axes()[1].count
    n_slices = cfg.n_states // p
    rng = np.random.default_rng(seed)
    chosen = rng.choice(n_slices, int(share * n_slices), replace=False)
    mask = np.zeros(cfg.n_states, dtype=bool)
    for s in chosen:
        mask[s * p : (s + 1) * p] = True
    return mask


def test_flipped_actions_fail_bellman(mu: uavtrack.Policy) -> None:
    cfg = mu.config
    mask = _slices_mask(cfg, 0.3, 1)
    bad = mu.mu.copy()
    i4 = (np.arange(cfg.n_states) // (cfg.axes()[0].count ** 2 * cfg.axes()[2].count)) % 5
    # Replace the command by another of U(φ): the farthest from the stored one.
    for k in range(5):
        sel = mask & (i4 == k)
        choices = [j for j in range(5) if abs(j - k) <= 1]
        stored = bad[0, sel].astype(int)
        far = np.array([max(choices, key=lambda j, s=s: abs(j - s)) for s in stored], np.uint8)
        bad[0, sel] = far
    r = verify(_replace(mu, mu=bad), states=400)
    assert not r.passed and "bellman" in r.failed and "table" not in r.failed


def test_invalid_action_fails_table(mu: uavtrack.Policy) -> None:
    bad = mu.mu.copy()
    bad[0, 0] = 4  # +30° from roll index 0 (−30°) is not in U(φ)
    r = verify(_replace(mu, mu=bad), states=50)
    assert "table" in r.failed


def test_perturbed_values_fail_value(mu: uavtrack.Policy) -> None:
    vals = mu.values.copy()
    vals[0, _slices_mask(mu.config, 0.3, 2)] *= 1.25
    r = verify(_replace(mu, values=vals), states=400)
    assert "value" in r.failed


def test_game_damage_fails_saddle(gamma: uavtrack.Policy) -> None:
    vals = gamma.values.copy()
    vals[0] *= 1.01
    r = verify(_replace(gamma, values=vals), states=20)
    assert r.failed == ["saddle"]


def test_edited_config_fails_config(mu: uavtrack.Policy, tmp_path: Path) -> None:
    path = mu.save(tmp_path / "mu.npz")
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    meta = json.loads(arrays["meta"].tobytes())
    meta["config"]["solver"]["samples"] = 41
    arrays["meta"] = np.frombuffer(json.dumps(meta).encode(), dtype=np.uint8)
    edited = tmp_path / "edited.npz"
    np.savez(edited, **arrays)
    assert main(["verify", str(edited), "--states", "20"]) == 1
    r = verify(edited, states=20)
    assert r.failed == ["config"]


def test_cli_exit_codes_and_json(
    mu: uavtrack.Policy, tmp_path: Path, capsys: pytest.CaptureFixture
) -> None:
    path = mu.save(tmp_path / "mu.npz")
    assert main(["verify", str(path), "--states", "100", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["passed"] and {c["name"] for c in out["checks"]} >= {"bellman", "value"}
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"garbage")
    assert main(["verify", str(junk)]) == 2
    assert "unusable input" in capsys.readouterr().err
