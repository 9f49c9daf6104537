"""Independent verification of a solved policy (``uavtrack verify``).

Nothing here calls the solvers' stage code: the Bellman backups are recomputed in numpy from
the stored tables and from fresh model samples (μ*), or the stage matrices are rebuilt from the
stored values and re-solved with scipy's HiGHS (γ*).

Checks and their tolerances:

- ``config``: the stored config re-validates and matches its digest; the grid matches the tables;
  the package and file-format versions are compatible.
- ``table``: every stored action is a command of U(φ) (eq. 3); for γ*, the mixed strategies are
  distributions.
- ``bellman`` (μ*): at N grid states, stratified over (ζ3, ζ4, ζ5), eq. (27) is recomputed with
  N_p fresh samples per action (a different seed), using the stored V_1, or V_1 re-solved with
  ``resolve_samples`` samples per action when only V_0 is stored. A state passes when the stored
  command is the best one or within z·√2 Monte Carlo standard errors of it (the solver's choice
  is itself an N_p-sample estimate). Passes when at least 95 % of the states pass (90 % with a
  re-solved V_1, whose own Monte Carlo error the standard errors do not include).
- ``value`` (μ*): the relative residual of V_0 against the recomputed min over actions; a state
  passes within (z + 1)·√2 standard errors (both are minima of Monte Carlo averages, with
  heavier tails than one mean). Same shares.
- ``saddle`` (γ*): at N states, G (eq. 20) is rebuilt from the stored V_1 (or V_1 re-solved,
  exactly: the game is deterministic) and re-solved by linprog; the largest gain of a pure
  deviation of either player against the stored strategies, and the value difference, must be
  below 1e-4 of the value.
- ``binary`` (with ``bin``): every grid state of the exported file decodes to the policy's
  action (γ*: its distribution within the format's quantization bound).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from uavtrack import _core, model
from uavtrack.config import Config, ConfigError
from uavtrack.policy import FORMAT_VERSION, MIXED, Policy, read_policy

__all__ = ["Check", "VerifyReport", "verify"]


@dataclass
class Check:
    """One verification check: its outcome, figures and the tolerance it was held to."""

    name: str
    passed: bool
    summary: str
    tolerance: str
    figures: dict[str, Any] = field(default_factory=dict)


@dataclass
class VerifyReport:
    """All checks of one policy."""

    source: str
    model: str
    checks: list[Check]

    @property
    def passed(self) -> bool:
        """Whether every check passed."""
        return all(c.passed for c in self.checks)

    @property
    def failed(self) -> list[str]:
        """Names of the failed checks."""
        return [c.name for c in self.checks if not c.passed]

    def to_json(self) -> str:
        """The report as JSON."""
        return json.dumps({"source": self.source, "model": self.model, "passed": self.passed,
                           "checks": [asdict(c) for c in self.checks]}, indent=2, default=float)

    def table(self) -> str:
        """A readable summary table."""
        w = max(len(c.name) for c in self.checks)
        lines = [f"verify {self.source} ({self.model} policy)"]
        for c in self.checks:
            lines.append(f"  {'PASS' if c.passed else 'FAIL'}  {c.name:<{w}}  {c.summary}")
            lines.append(f"  {'':4}  {'':<{w}}  tolerance: {c.tolerance}")
        lines.append("all checks passed" if self.passed else
                     f"FAILED: {', '.join(self.failed)}")
        return "\n".join(lines)


# ------------------------------------------------------------------------------------------------
# Grid arithmetic in numpy (independent of src/grid.rs)


def _counts(cfg: Config) -> list[int]:
    return [a.count for a in cfg.axes()]


def _flat(cfg: Config, idx: np.ndarray) -> np.ndarray:
    n = _counts(cfg)
    f = idx[:, 4].astype(np.int64)
    for d in (3, 2, 1, 0):
        f = f * n[d] + idx[:, d]
    return f


def _unflat(cfg: Config, flat: np.ndarray) -> np.ndarray:
    out = np.empty((flat.size, 5), dtype=np.int64)
    f = flat.astype(np.int64).copy()
    for d, n in enumerate(_counts(cfg)):
        out[:, d] = f % n
        f //= n
    return out


def _point(cfg: Config, idx: np.ndarray) -> np.ndarray:
    si = cfg.axes_si()
    return np.column_stack([si[d][0] + idx[:, d] * si[d][1] for d in range(5)])


def _q(cfg: Config, zeta: np.ndarray) -> np.ndarray:
    """Eq. (19) per axis: nearest point, half up; heading wrapped, the rest clamped."""
    idx = np.empty(zeta.shape, dtype=np.int64)
    for d, (start, step, count, periodic) in enumerate(cfg.axes_si()):
        k = np.floor((zeta[..., d] - start) / step + 0.5).astype(np.int64)
        idx[..., d] = np.mod(k, count) if periodic else np.clip(k, 0, count - 1)
    return idx


def _actions(cfg: Config, i4: int) -> list[int]:
    c = cfg.uav.roll_commands
    return [j for j in range(len(c)) if abs(c[j] - c[i4]) <= cfg.uav.roll_step + 1e-9]


def _stratified_states(cfg: Config, n: int, rng: np.random.Generator) -> np.ndarray:
    """n grid multi-indices: the (ζ3, ζ4, ζ5) slices in a random order (each once before any
    repeats), each with a uniformly random position."""
    n3, n4, n5 = _counts(cfg)[2:]
    slices = np.concatenate([rng.permutation(n3 * n4 * n5) for _ in range(
        math.ceil(n / (n3 * n4 * n5)))])[:n]
    idx = np.empty((n, 5), dtype=np.int64)
    idx[:, 0] = rng.integers(0, cfg.axes()[0].count, n)
    idx[:, 1] = rng.integers(0, cfg.axes()[1].count, n)
    idx[:, 2] = slices % n3
    idx[:, 3] = (slices // n3) % n4
    idx[:, 4] = slices // (n3 * n4)
    return idx


def _successors(zeta: np.ndarray, u: dict[str, np.ndarray], t: dict[str, np.ndarray]
                ) -> np.ndarray:
    """ζ' from ζ (5,) and transitions in the agents' own initial frames (eqs 9–10)."""
    z3 = zeta[2]
    c1 = np.cos(z3) * u["dx"] - np.sin(z3) * u["dy"] - t["dx"]
    c2 = np.sin(z3) * u["dx"] + np.cos(z3) * u["dy"] - t["dy"]
    th = t["dpsi"]
    x, y = zeta[0] + c1, zeta[1] + c2
    return np.column_stack([np.cos(th) * x + np.sin(th) * y, -np.sin(th) * x + np.cos(th) * y,
                            z3 + u["dpsi"] - th, u["roll_end"], t["v_next"]])


# ------------------------------------------------------------------------------------------------
# Checks


def _check_config(policy: Policy, meta: dict[str, Any]) -> Check:
    problems = []
    try:
        again = Config.from_dict(policy.config.to_dict(), source="stored config")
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
    return Check("config", not problems, "; ".join(problems) or
                 f"config valid, digest matches, {n:,} states, written by uavtrack {ver}",
                 "exact", {"states": n, "package_version": ver})


def _check_table(policy: Policy) -> Check:
    cfg = policy.config
    mu = policy.mu[0]
    i4 = (np.arange(mu.size) // (cfg.axes()[0].count * cfg.axes()[1].count * cfg.axes()[2].count)
          ) % cfg.axes()[3].count
    c = cfg.uav.roll_commands
    pure = mu != MIXED
    bad = np.zeros(mu.size, dtype=bool)
    safe = np.where(pure, mu, 0).astype(np.int64)
    bad[pure] = (safe[pure] >= len(c)) | (np.abs(c[np.minimum(safe[pure], len(c) - 1)]
                                                 - c[i4[pure]]) > cfg.uav.roll_step + 1e-9)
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
    return Check("table", n_bad == 0, msg, "every action in U(φ); distributions within 1e-4",
                 figures)


def _v1(policy: Policy, resolve_samples: int, seed: int) -> tuple[np.ndarray, str]:
    if 1 in policy.stages:
        return policy.values[policy.stages.index(1)], "stored V_1"
    if policy.config.solver.horizon < 2:
        return policy.values[0] * 0 + _costs(policy.config), "V_1 = V_K = g (K = 1)"
    from uavtrack.solver import solve

    cfg = policy.config.with_overrides({"solver": {"horizon": policy.config.solver.horizon - 1}})
    how = "an exact re-solve"
    if policy.game is None:
        cfg = cfg.with_overrides({"solver": {"samples": resolve_samples}})
        how = f"a re-solve with N_p = {resolve_samples}, seed {seed}"
    # Stages K−1 … 1 of the original are stages K−2 … 0 of the shortened horizon.
    return solve(cfg, seed=seed, progress=False).values[0], f"V_1 from {how}"


def _costs(cfg: Config) -> np.ndarray:
    idx = _unflat(cfg, np.arange(cfg.n_states))
    return model.cost(_point(cfg, idx), cfg).astype(np.float32)


def _check_stochastic(policy: Policy, states: int, seed: int, z: float,
                      resolve_samples: int) -> list[Check]:
    cfg = policy.config
    rng = np.random.default_rng(seed)
    v1, source = _v1(policy, resolve_samples, seed + 1)
    stored = source == "stored V_1"
    # A re-solved V_1 carries Monte Carlo error of its own that the standard errors below do not
    # include, so its shares are held to a looser bound.
    share_tol = 0.95 if stored else 0.90
    z_value = z + 1.0  # V_0 is a minimum of noisy estimates: heavier tails than one mean
    idx = _stratified_states(cfg, states, rng)
    zeta = _point(cfg, idx)
    g = model.cost(zeta, cfg)
    lib = model.roll_library(cfg)
    n_p = cfg.solver.samples
    c_deg = np.degrees(cfg.uav.roll_commands)
    ok_action = np.zeros(states, dtype=bool)
    ok_value = np.zeros(states, dtype=bool)
    resid = np.zeros(states)
    ses = np.zeros(states)
    flat = _flat(cfg, idx)
    for s in range(states):
        i4, v = int(idx[s, 3]), float(zeta[s, 4])
        q_by, se_by = {}, {}
        for k, a in enumerate(_actions(cfg, i4)):
            key = int(rng.integers(0, 2**63))
            u = model.sample_uav(cfg, float(c_deg[i4]), float(c_deg[a]), n_p, seed=key,
                                 library=lib)
            t = model.sample_target(np.full(n_p, v), cfg, seed=key ^ (k + 1))
            vals = v1[_flat(cfg, _q(cfg, _successors(zeta[s], u, t)))].astype(np.float64)
            q_by[a] = g[s] + vals.mean()
            se_by[a] = vals.std(ddof=1) / math.sqrt(n_p) if n_p > 1 else 0.0
        best = min(q_by, key=q_by.get)
        a_star = int(policy.mu[0, flat[s]])
        gap = q_by[a_star] - q_by[best]
        # Both the solver's choice and this recomputation are N_p-sample averages: the gap is
        # judged against the standard error of a difference of two such estimates per action.
        ok_action[s] = gap <= z * math.sqrt(2.0) * math.hypot(se_by[a_star], se_by[best])
        v0 = float(policy.values[0, flat[s]])
        resid[s] = (v0 - q_by[best]) / q_by[best]
        ses[s] = se_by[best]
        ok_value[s] = abs(v0 - q_by[best]) <= z_value * math.sqrt(2) * se_by[best] + 1e-5 * abs(v0)
    share_a, share_v = float(ok_action.mean()), float(ok_value.mean())
    rel_se = float(np.median(ses / np.abs(policy.values[0, flat])))
    return [
        Check("bellman", share_a >= share_tol,
              f"stored command optimal or within {z:g}·√2 MC standard errors at "
              f"{100 * share_a:.2f} % of {states} states ({source}; median MC standard error "
              f"{100 * rel_se:.3f} % of V)",
              f"≥ {100 * share_tol:.0f} % of states",
              {"share": share_a, "states": states, "median_relative_se": rel_se,
               "v1_source": source, "z": z}),
        Check("value", share_v >= share_tol,
              f"V_0 residual: median {100 * float(np.median(np.abs(resid))):.3f} %, "
              f"99th percentile {100 * float(np.quantile(np.abs(resid), 0.99)):.3f} %; within "
              f"{z_value:g}·√2 standard errors at {100 * share_v:.2f} % of states",
              f"≥ {100 * share_tol:.0f} % of states",
              {"share": share_v, "median_relative_residual": float(np.median(np.abs(resid))),
               "p99_relative_residual": float(np.quantile(np.abs(resid), 0.99))}),
    ]


def _round_half_away(x: np.ndarray) -> np.ndarray:
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def _game_matrix(cfg: Config, v1: np.ndarray, idx: np.ndarray) -> np.ndarray:
    """G (eq. 20) at grid state idx from the deterministic successors of Section 2.1, with the
    solver's documented fixed-point position map (2⁻¹⁴ of a grid step)."""
    (x0, h1, n1, _), (y0, h2, n2, _), _, _, _ = cfg.axes_si()
    zeta = _point(cfg, idx[None])[0]
    c = cfg.uav.roll_commands
    ua = _actions(cfg, int(idx[3]))
    ta = model.target_actions(zeta[4], cfg)
    g = float(model.cost(zeta[None], cfg)[0])
    one = 2.0 ** _core.WARP_FRAC_BITS
    out = np.empty((len(ua), len(ta)))
    for i, a in enumerate(ua):
        u = model.uav_step([0, 0, 0, c[int(idx[3])]], [c[a]], cfg)[0]
        for j, (w, acc) in enumerate(ta):
            t = model.target_step([0, 0, 0, zeta[4]], [w], [acc], cfg)[0]
            z3 = zeta[2]
            c1 = np.cos(z3) * u[0] - np.sin(z3) * u[1] - t[0]
            c2 = np.sin(z3) * u[0] + np.cos(z3) * u[1] - t[1]
            st, ct = np.sin(t[2]), np.cos(t[2])
            b1 = (ct * (x0 + c1) + st * (y0 + c2) - x0) / h1
            b2 = (-st * (x0 + c1) + ct * (y0 + c2) - y0) / h2
            a11, a12 = _round_half_away(ct * one), _round_half_away(st * h2 / h1 * one)
            a21, a22 = _round_half_away(-st * h1 / h2 * one), _round_half_away(ct * one)
            bb1 = np.clip(_round_half_away((b1 + 0.5) * one), -2**29, 2**29)
            bb2 = np.clip(_round_half_away((b2 + 0.5) * one), -2**29, 2**29)
            j1, j2 = int(idx[0]), int(idx[1])
            t1 = int(np.clip((int(a11) * j1 + int(a12) * j2 + int(bb1)) >> _core.WARP_FRAC_BITS,
                             0, n1 - 1))
            t2 = int(np.clip((int(a21) * j1 + int(a22) * j2 + int(bb2)) >> _core.WARP_FRAC_BITS,
                             0, n2 - 1))
            nxt = np.array([[t1, t2, 0, 0, 0]])
            rest = _q(cfg, np.array([[0.0, 0.0, z3 + u[2] - t[2], u[3], t[3]]]))
            nxt[0, 2:] = rest[0, 2:]
            out[i, j] = g + float(v1[_flat(cfg, nxt)[0]])
    return out


def _check_game(policy: Policy, states: int, seed: int) -> list[Check]:
    from scipy.optimize import linprog

    cfg = policy.config
    rng = np.random.default_rng(seed)
    v1, source = _v1(policy, 0, seed)
    idx = _stratified_states(cfg, states, rng)
    zeta = _point(cfg, idx)
    alpha_all = policy.query(zeta)
    _, beta_all = policy.target_strategy(zeta)
    worst_dev, worst_val = 0.0, 0.0
    for s in range(states):
        G = _game_matrix(cfg, v1, idx[s])
        m, n = G.shape
        r = linprog(np.r_[np.zeros(m), 1.0], A_ub=np.c_[G.T, -np.ones(n)], b_ub=np.zeros(n),
                    A_eq=np.r_[np.ones(m), 0.0][None], b_eq=[1.0],
                    bounds=[(0, None)] * m + [(None, None)], method="highs")
        val = float(r.x[-1])
        alpha = alpha_all[s][_actions(cfg, int(idx[s, 3]))]
        beta = beta_all[s][:n]
        played = float(alpha @ G @ beta)
        dev = max(played - float(np.min(G @ beta)), float(np.max(alpha @ G)) - played)
        v0 = float(policy.values[0, _flat(cfg, idx[s:s + 1])[0]])
        worst_dev = max(worst_dev, dev / abs(val))
        worst_val = max(worst_val, abs(v0 - val) / abs(val))
    ok = worst_dev <= 1e-4 and worst_val <= 1e-4
    return [Check("saddle", ok,
                  f"largest gain of a pure deviation {100 * worst_dev:.2e} % of the value, "
                  f"largest |V_0 − linprog value| {100 * worst_val:.2e} % over {states} states "
                  f"({source})", "both ≤ 1e-4 of the value",
                  {"max_relative_deviation_gain": worst_dev, "max_relative_value_error":
                   worst_val, "states": states, "v1_source": source})]


def verify(
    policy: Policy | str | Path,
    bin: str | Path | None = None,
    *,
    states: int = 1000,
    seed: int = 20240607,
    z: float = 3.0,
    resolve_samples: int = 200,
) -> VerifyReport:
    """Verifies a policy (object or .npz path); see the module docstring for the checks."""
    if isinstance(policy, (str, Path)):
        source = str(policy)
        pol, meta = read_policy(policy, check_digest=False)
    else:
        source = "<policy>"
        pol, meta = policy, {"config_digest": policy.config.digest(),
                             "format_version": FORMAT_VERSION,
                             "package_version": _core.__version__}
    if isinstance(states, bool) or not isinstance(states, int) or states < 1:
        raise ValueError(f"states = {states!r}: expected an integer >= 1")
    checks = [_check_config(pol, meta), _check_table(pol)]
    if checks[0].passed:
        if pol.is_game:
            checks += _check_game(pol, states, seed)
        else:
            checks += _check_stochastic(pol, states, seed, z, resolve_samples)
    if bin is not None:
        from uavtrack.export import check_binary

        checks.append(check_binary(pol, bin))
    return VerifyReport(source, pol.config.model, checks)

