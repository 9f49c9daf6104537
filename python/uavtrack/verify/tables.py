"""The checks of what a file stores: the config (digest, grid, versions) and the tables (every
action in U(φ), distributions)."""

from __future__ import annotations

from typing import Any

import numpy as np

from uavtrack import _core
from uavtrack.config.schema import _stored_config
from uavtrack.exceptions import ConfigError
from uavtrack.policy import FORMAT_VERSION, MIXED, Policy
from uavtrack.verify.report import Check


def _check_config(policy: Policy, meta: dict[str, Any]) -> Check:
    problems = []
    try:
        again = _stored_config(policy.config.to_dict(), source="stored config")
        if again.digest() != meta.get("config_digest"):
            problems.append("the stored config does not match its digest (edited after solving)")
    except ConfigError as e:
        problems.append(f"the stored config does not validate: {e}")
    n = policy.config.n_states
    if policy.mu.shape[1] != n or policy.values.shape[1] != n:
        problems.append(f"tables of {policy.mu.shape[1]} states for a grid of {n}")
    if meta.get("format_version") != FORMAT_VERSION:
        problems.append(f"file format {meta.get('format_version')} (reader: {FORMAT_VERSION})")
    ver = str(meta.get("package_version", "?"))
    if ver.split(".")[:2] != _core.__version__.split(".")[:2]:
        problems.append(f"written by uavtrack {ver}, this is {_core.__version__}")
    return Check(
        "config",
        not problems,
        "; ".join(problems)
        or f"config valid, digest matches, {n:,} states, written by uavtrack {ver}",
        "exact",
        {"states": n, "package_version": ver},
    )


def _check_table(policy: Policy) -> Check:
    cfg = policy.config
    mu = policy.mu[0]
    i4 = (
        np.arange(mu.size) // (cfg.axes()[0].count * cfg.axes()[1].count * cfg.axes()[2].count)
    ) % cfg.axes()[3].count
    c = cfg.uav.roll_commands
    pure = mu != MIXED
    bad = np.zeros(mu.size, dtype=bool)
    safe = np.where(pure, mu, 0).astype(np.int64)
    bad[pure] = (safe[pure] >= len(c)) | (
        np.abs(c[np.minimum(safe[pure], len(c) - 1)] - c[i4[pure]]) > cfg.uav.roll_step + 1e-9
    )
    if policy.game is None:
        bad |= ~pure
    n_bad = int(bad.sum())
    figures: dict[str, Any] = {"invalid_actions": n_bad}
    msg = f"{n_bad} stored actions outside U(φ)"
    if policy.game is not None:
        t = policy.game[0]
        sums = t.uav_mixed.sum(axis=1)
        dist_err = float(np.max(np.abs(sums - 1))) if sums.size else 0.0
        figures["max_distribution_error"] = dist_err
        msg += f"; mixed strategies sum to 1 within {dist_err:.1e}"
        n_bad += int(dist_err > 1e-4)
    return Check(
        "table", n_bad == 0, msg, "every action in U(φ); distributions within 1e-4", figures
    )
