"""The ``binary`` check: every grid state of an exported binary decodes to the policy's action."""

from __future__ import annotations

import os

import numpy as np

from uavtrack.exceptions import PolicyFormatError
from uavtrack.policy import MIXED, PROB_UNIT, Policy, open_binary
from uavtrack.verify.report import Check

__all__ = ["check_binary", "check_binary_digest"]


def check_binary_digest(policy: Policy, path: str | os.PathLike[str],
                        npz_digest: str | None) -> Check:
    """The ``binary_digest`` check: the binary's config digest (FORMAT.md, "Config digest")
    equals the policy file's ``config_digest`` (and the policy's config)."""
    want = npz_digest if npz_digest is not None else policy.config.digest()
    expect = "the binary's config digest equals the policy's"
    try:
        b = open_binary(path)
    except (OSError, ValueError) as e:
        return Check("binary_digest", False, f"cannot open: {e}", expect)
    got = b.config_digest
    if got is None:
        return Check("binary_digest", False, "the binary records no config digest (all zeros)",
                     expect, {"binary": None, "policy": want})
    ok = got == want
    summary = (f"config digest {got[:12]}… matches" if ok else
               f"config digest {got[:12]}… differs from the policy's {want[:12]}…: the binary "
               f"was exported from another configuration")
    return Check("binary_digest", ok, summary, expect, {"binary": got, "policy": want})


def check_binary(policy: Policy, path: str | os.PathLike[str]) -> Check:
    """Every grid state of the binary decodes to the policy's stage-0 action (γ*: its mixed
    distribution within one quantization unit 2⁻¹⁵), after the binary validates (every body
    decoded once, so that no lookup can fail)."""
    try:
        b = open_binary(path)
    except (OSError, ValueError) as e:
        return Check("binary", False, f"cannot open: {e}", "file opens and validates")
    try:
        b.validate()
    except PolicyFormatError as e:
        return Check("binary", False, f"opens, but does not validate: {e} ({e.kind})",
                     "every body decodes (validate)", {"validate_error": e.kind})
    n = policy.config.n_states
    if b.n_states != n or 0 not in b.stages:
        return Check("binary", False, f"{b.n_states:,} states, stages {b.stages}; the policy has "
                     f"{n:,} states and stage 0", "same grid, stage 0 present")
    slot = b.stages.index(0)
    wrong = 0
    worst = 0.0
    chunk = 1 << 20
    for lo in range(0, n, chunk):
        flat = np.arange(lo, min(lo + chunk, n), dtype=np.uint32)
        try:
            cmd, probs = b.lookup_flat(flat, slot)
        except PolicyFormatError as e:
            # The file opened (header, offsets, CRC) but a body does not decode.
            return Check("binary", False, f"opens, but a lookup in states {lo:,}–"
                         f"{lo + flat.size - 1:,} fails: {e} ({e.kind})",
                         "every state decodes", {"lookup_error": e.kind})
        want = policy.mu[0, lo:lo + flat.size]
        wrong += int(np.count_nonzero(cmd != want))
        if policy.game is not None:
            t = policy.game[0]
            mixed = want == MIXED
            if mixed.any():
                hit, pos = t.mixed_rows(flat[mixed].astype(np.int64))
                err = np.abs(probs[mixed] - t.uav_mixed[pos]).max() if hit.all() else np.inf
                worst = max(worst, float(err))
    ok = wrong == 0 and worst <= PROB_UNIT
    summary = f"{wrong:,} of {n:,} grid states decode to another action"
    if policy.game is not None:
        summary += f"; mixed probabilities within {worst:.2e} (bound {PROB_UNIT:.2e})"
    return Check("binary", ok, summary, "every state exact; mixed within 2⁻¹⁵",
                 {"mismatches": wrong, "max_probability_error": worst})
