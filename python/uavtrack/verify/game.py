"""γ*: the stage games G (eq. 20) rebuilt and re-solved by scipy's linprog (check ``saddle``)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linprog

from uavtrack import _core, model
from uavtrack.config import Config
from uavtrack.policy import Policy
from uavtrack.verify.grid import _actions, _flat, _point, _q, _stratified_states
from uavtrack.verify.report import Check
from uavtrack.verify.values import _v1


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
    one = 2.0**_core.WARP_FRAC_BITS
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
            bb1 = np.clip(_round_half_away((b1 + 0.5) * one), -(2**29), 2**29)
            bb2 = np.clip(_round_half_away((b2 + 0.5) * one), -(2**29), 2**29)
            j1, j2 = int(idx[0]), int(idx[1])
            t1 = int(
                np.clip(
                    (int(a11) * j1 + int(a12) * j2 + int(bb1)) >> _core.WARP_FRAC_BITS, 0, n1 - 1
                )
            )
            t2 = int(
                np.clip(
                    (int(a21) * j1 + int(a22) * j2 + int(bb2)) >> _core.WARP_FRAC_BITS, 0, n2 - 1
                )
            )
            nxt = np.array([[t1, t2, 0, 0, 0]])
            rest = _q(cfg, np.array([[0.0, 0.0, z3 + u[2] - t[2], u[3], t[3]]]))
            nxt[0, 2:] = rest[0, 2:]
            out[i, j] = g + float(v1[_flat(cfg, nxt)[0]])
    return out


def _check_game(policy: Policy, states: int, seed: int) -> list[Check]:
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
        r = linprog(
            np.r_[np.zeros(m), 1.0],
            A_ub=np.c_[G.T, -np.ones(n)],
            b_ub=np.zeros(n),
            A_eq=np.r_[np.ones(m), 0.0][None],
            b_eq=[1.0],
            bounds=[(0, None)] * m + [(None, None)],
            method="highs",
        )
        val = float(r.x[-1])
        alpha = alpha_all[s][_actions(cfg, int(idx[s, 3]))]
        beta = beta_all[s][:n]
        played = float(alpha @ G @ beta)
        dev = max(played - float(np.min(G @ beta)), float(np.max(alpha @ G)) - played)
        v0 = float(policy.values[0, _flat(cfg, idx[s : s + 1])[0]])
        worst_dev = max(worst_dev, dev / abs(val))
        worst_val = max(worst_val, abs(v0 - val) / abs(val))
    ok = worst_dev <= 1e-4 and worst_val <= 1e-4
    return [
        Check(
            "saddle",
            ok,
            f"largest gain of a pure deviation {100 * worst_dev:.2e} % of the value, "
            f"largest |V_0 − linprog value| {100 * worst_val:.2e} % over {states} states "
            f"({source})",
            "both ≤ 1e-4 of the value",
            {
                "max_relative_deviation_gain": worst_dev,
                "max_relative_value_error": worst_val,
                "states": states,
                "v1_source": source,
            },
        )
    ]
