"""The checks of an exported binary against its policy (``uavtrack verify POLICY --bin FILE``).

A binary flies what its header says as much as what its bodies say: the axes decide which cell
a continuous state lands in, the command table which roll a command index commands, the stage
table which stage answers. So every field that changes what flies is compared with what the
policy's config and tables say it must be, each as a named check that lists every difference
(the field, the binary's value, the expected one):

- ``binary_header``: the format version, and the ``MIXED`` flag (set exactly when a stored
  stage has a mixed state);
- ``binary_axes``: each axis's count, start, step and periodic flag, bit for bit as
  ``Config.axes_si()`` gives them (the encoder stores them as f64);
- ``binary_commands``: |C| and each command, bit for bit as the f32 of the config's roll set;
- ``binary_stages``: the stored stage numbers are stage 0 alone, or every stage of the policy
  file, in order;
- ``binary_values`` (where the binary stores values): each stage's offset and scale equal the
  ones FORMAT.md's quantization gives for the policy's V_k, recomputed here in numpy, and every
  state's decoded value lies within half a step (plus the f32 rounding of o + h·q) of V_k;
- ``binary_digest``: the config digest of the trailer equals the policy file's;
- ``binary``: the file validates (every body decodes), then every grid state of every stored
  stage decodes to the policy's action at that stage (γ*: its mixed distribution within one
  quantization unit 2⁻¹⁵).

A wind library (FORMAT.md, "Wind libraries") flies what its member table says too: which
member an estimate picks and which slice a wind direction lands in. So
:func:`check_library_binary_file` adds ``library_members`` (the format version, the member
count, each speed bit for bit as f32, each ζ6 axis exactly as the member's config gives it),
``library_select`` (the reader's member and ζ6 slice for estimates at, between and beyond the
speeds and for directions around every grid point equal :meth:`PolicyLibrary.select` and the
member's own quantization of ζ6) and ``library_digest`` (the trailer holds the SHA-256 of the
members' config digests), and runs every check above on every slice against the member's
states at that ζ6 index, each reported once over all slices (a failure names the member and
the direction).

Fields that do not change an answer are not compared: the checkpoint spacing R and the
Exp-Golomb order κ (the encoder's choices; the state-by-state check proves the bodies decode to
the policy whatever they are), and the CRC (the reader checks it at open).
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np

from uavtrack import _core
from uavtrack.exceptions import PolicyFormatError
from uavtrack.policy import (
    MIXED,
    PROB_UNIT,
    Policy,
    PolicyLibrary,
    library_digest,
    open_binary,
    open_library_binary,
)
from uavtrack.policy.binary import slice_axis
from uavtrack.verify.report import Check

__all__ = [
    "BINARY_CHECKS",
    "check_binary",
    "check_binary_digest",
    "check_binary_file",
    "check_library_binary_file",
    "expected_value_quantization",
]

BINARY_CHECKS = (
    "binary_header",
    "binary_axes",
    "binary_commands",
    "binary_stages",
    "binary_values",
    "binary_digest",
    "binary",
)
"""The names of the binary checks, in the order they are reported."""

AXIS_NAMES = ("ζ1", "ζ2", "ζ3", "ζ4", "ζ5")
_VALUE_Q_MAX = 65535


def _diff(
    field: str, binary: Any, expected: Any, shown: tuple[str, str] | None = None
) -> dict[str, Any]:
    """One difference; ``shown`` is how the summary writes (binary, expected)."""
    d = {"field": field, "binary": binary, "expected": expected}
    if shown is not None:
        d["shown"] = shown
    return d


def _describe(diffs: Sequence[dict[str, Any]], limit: int = 4) -> str:
    def one(d: dict[str, Any]) -> str:
        got, want = d.get("shown", (repr(d["binary"]), repr(d["expected"])))
        return f"{d['field']} = {got}, expected {want}"

    parts = [one(d) for d in diffs[:limit]]
    more = f"; and {len(diffs) - limit} more" if len(diffs) > limit else ""
    return "; ".join(parts) + more


def _field_check(
    name: str, diffs: list[dict[str, Any]], ok_summary: str, tolerance: str, **figures: Any
) -> Check:
    if diffs:
        return Check(name, False, _describe(diffs), tolerance, {"differences": diffs, **figures})
    return Check(name, True, ok_summary, tolerance, {"differences": [], **figures})


def _f32_bits(x: float) -> int:
    return int(np.float32(x).view(np.uint32))


def expected_value_quantization(v: np.ndarray) -> tuple[float, float]:
    """FORMAT.md, "Values section": the (offset o, scale h) an encoder stores for the values
    ``v`` (f32): o is the smallest value rounded down to f32, h the smallest f32 with
    o + 65535·h ≥ max (0 when all values are equal). Recomputed here from the spec, not through
    the encoder."""
    v = np.asarray(v, dtype=np.float32)
    lo, hi = float(v.min()), float(v.max())
    o = np.float32(lo)
    if float(o) > lo:
        o = np.nextafter(o, np.float32(-np.inf))
    h = np.float32(0.0)
    if hi > float(o):
        h = np.float32((hi - float(o)) / _VALUE_Q_MAX)
        while float(o) + float(h) * _VALUE_Q_MAX < hi:
            h = np.nextafter(h, np.float32(np.inf))
    return float(o), float(h)


def _header_check(b: _core.PolicyBinary, policy: Policy, slots: list[int | None]) -> Check:
    diffs = []
    if b.format_version != _core.BINARY_FORMAT_VERSION:
        diffs.append(_diff("version", b.format_version, _core.BINARY_FORMAT_VERSION))
    rows = [j for j in slots if j is not None]
    want_mixed = bool(any(np.any(policy.mu[j] == MIXED) for j in rows))
    got_mixed = bool(b.flags & 1)
    if got_mixed != want_mixed:
        diffs.append(_diff("flags.MIXED", got_mixed, want_mixed))
    return _field_check(
        "binary_header",
        diffs,
        f"version {b.format_version}, MIXED {'set' if got_mixed else 'clear'}",
        "version and MIXED flag as the policy requires",
        checkpoint_rows=b.checkpoint_rows,
        length_k=b.length_k,
        flags=b.flags,
    )


def _axes_check(b: _core.PolicyBinary, policy: Policy) -> Check:
    diffs = []
    want_axes = policy.config.axes_si()
    for d, (got, want) in enumerate(zip(b.axes, want_axes, strict=True)):
        g_start, g_step, g_count, g_periodic = got
        w_start, w_step, w_count, w_periodic = want
        name = f"axes[{d}] ({AXIS_NAMES[d]})"
        if g_count != w_count:
            diffs.append(_diff(f"{name}.count", g_count, w_count))
        # Bit for bit: the encoder stores the config's f64 (-0.0 and 0.0 differ in the file
        # but quantize alike; compare values, and NaN never equals).
        if not (g_start == float(w_start)):
            diffs.append(_diff(f"{name}.start", g_start, float(w_start)))
        if not (g_step == float(w_step)):
            diffs.append(_diff(f"{name}.step", g_step, float(w_step)))
        if bool(g_periodic) != bool(w_periodic):
            diffs.append(_diff(f"{name}.periodic", bool(g_periodic), bool(w_periodic)))
    return _field_check(
        "binary_axes",
        diffs,
        "5 axes: counts, starts, steps, periodic flags equal the config's",
        "every axis field exactly as the config's grid",
    )


def _commands_check(b: _core.PolicyBinary, policy: Policy) -> Check:
    diffs = []
    got = list(b.commands)
    want = [float(np.float32(c)) for c in policy.commands]
    if len(got) != len(want):
        diffs.append(_diff("|C|", len(got), len(want)))
    for i, (g, w) in enumerate(zip(got, want, strict=False)):
        if _f32_bits(g) != _f32_bits(w):
            shown = (
                f"{np.float32(g)!s} rad ({math.degrees(g):.6g}°)",
                f"{np.float32(w)!s} rad ({math.degrees(w):.6g}°)",
            )
            diffs.append(_diff(f"commands[{i}]", g, w, shown))
    degrees = ", ".join(f"{math.degrees(c):g}°" for c in got)
    return _field_check(
        "binary_commands",
        diffs,
        f"|C| = {len(got)}: {degrees}",
        "every command the f32 of the config's roll set C",
    )


def _stage_slots(b: _core.PolicyBinary, policy: Policy) -> tuple[Check, list[int | None]]:
    """The ``binary_stages`` check, and per slot the row of the policy's tables it must equal
    (None where the stage number is not the policy's)."""
    got = list(b.stages)
    full = [int(k) for k in policy.stages]
    want = full if len(got) == len(full) else full[:1]
    diffs = [
        _diff(f"stages[{i}]", g, w)
        for i, (g, w) in enumerate(zip(got, want, strict=False))
        if g != w
    ]
    if len(got) != len(want):
        diffs.append(_diff("stage count", len(got), f"1 or {len(full)}"))
    row_of = {k: j for j, k in enumerate(full)}
    slots = [row_of.get(k) for k in got]
    check = _field_check(
        "binary_stages",
        diffs,
        f"stages {got}",
        "stage 0 alone, or every stage of the policy file in order",
    )
    return check, slots


def _values_check(b: _core.PolicyBinary, policy: Policy, slots: list[int | None]) -> Check:
    diffs: list[dict[str, Any]] = []
    infos = b.stage_info
    stored = [s for s, info in enumerate(infos) if info["has_values"]]
    if not stored:
        return Check(
            "binary_values",
            True,
            "the binary stores no values",
            "values as the policy's V_k where stored",
            {"differences": [], "stages_with_values": 0},
        )
    n = policy.config.n_states
    worst = 0.0
    for s in stored:
        info = infos[s]
        j = slots[s]
        if j is None or b.n_states != n:
            continue  # reported by binary_stages / binary_axes
        v = np.asarray(policy.values[j], dtype=np.float32)
        o, h = expected_value_quantization(v)
        number = info["number"]
        if _f32_bits(info["value_offset"]) != _f32_bits(o):
            diffs.append(_diff(f"stage {number}.value_offset", info["value_offset"], o))
        if _f32_bits(info["value_scale"]) != _f32_bits(h):
            diffs.append(_diff(f"stage {number}.value_scale", info["value_scale"], h))
        # Half a step, plus the f32 rounding of o + h·q (two roundings of magnitude ≤ max|V|).
        top = max(abs(float(v.min())), abs(float(v.max())))
        bound = 0.5 * float(h) + 4.0 * float(np.spacing(np.float32(top)))
        bad = 0
        err_max = 0.0
        chunk = 1 << 20
        for lo in range(0, n, chunk):
            flat = np.arange(lo, min(lo + chunk, n), dtype=np.uint32)
            got = b.values(flat, s).astype(np.float64)
            err = np.abs(got - v[lo : lo + flat.size].astype(np.float64))
            err = np.where(np.isfinite(err), err, np.inf)
            bad += int(np.count_nonzero(err > bound))
            err_max = max(err_max, float(err.max()))
        worst = max(worst, err_max / bound if bound > 0 else (0.0 if err_max == 0 else np.inf))
        if bad:
            diffs.append(
                _diff(
                    f"stage {number}.values",
                    f"{bad:,} of {n:,} states off by up to {err_max:.3g}",
                    f"within {bound:.3g}",
                )
            )
    return _field_check(
        "binary_values",
        diffs,
        f"{len(stored)} stage(s) with values: offset and scale as FORMAT.md's "
        f"quantization of V_k; every value within its bound",
        "offset and scale exact; every value within h/2 + f32 rounding",
        stages_with_values=len(stored),
        worst_error_over_bound=worst,
    )


def _digest_check(b: _core.PolicyBinary, policy: Policy, npz_digest: str | None) -> Check:
    want = npz_digest if npz_digest is not None else policy.config.digest()
    expect = "the binary's config digest equals the policy's"
    got = b.config_digest
    if got is None:
        return Check(
            "binary_digest",
            False,
            "the binary records no config digest (all zeros)",
            expect,
            {"binary": None, "policy": want},
        )
    ok = got == want
    summary = (
        f"config digest {got[:12]}… matches"
        if ok
        else f"config digest {got[:12]}… differs from the policy's {want[:12]}…: the binary "
        f"was exported from another configuration"
    )
    return Check("binary_digest", ok, summary, expect, {"binary": got, "policy": want})


def _states_check(b: _core.PolicyBinary, policy: Policy, slots: list[int | None]) -> Check:
    try:
        b.validate()
    except PolicyFormatError as e:
        return Check(
            "binary",
            False,
            f"opens, but does not validate: {e} ({e.kind})",
            "every body decodes (validate)",
            {"validate_error": e.kind},
        )
    n = policy.config.n_states
    if b.n_states != n:
        return Check("binary", False, f"{b.n_states:,} states; the policy has {n:,}", "same grid")
    wrong = 0
    worst = 0.0
    checked = 0
    chunk = 1 << 20
    for slot, j in enumerate(slots):
        if j is None:
            continue  # a stage the policy does not have: binary_stages fails
        checked += 1
        for lo in range(0, n, chunk):
            flat = np.arange(lo, min(lo + chunk, n), dtype=np.uint32)
            try:
                cmd, probs = b.lookup_flat(flat, slot)
            except PolicyFormatError as e:
                return Check(
                    "binary",
                    False,
                    f"validates, but a lookup in states {lo:,}–"
                    f"{lo + flat.size - 1:,} fails: {e} ({e.kind})",
                    "every state decodes",
                    {"lookup_error": e.kind},
                )
            want = policy.mu[j, lo : lo + flat.size]
            wrong += int(np.count_nonzero(cmd != want))
            if policy.game is not None:
                t = policy.game[j]
                mixed = want == MIXED
                if mixed.any():
                    hit, pos = t.mixed_rows(flat[mixed].astype(np.int64))
                    err = np.abs(probs[mixed] - t.uav_mixed[pos]).max() if hit.all() else np.inf
                    worst = max(worst, float(err))
    ok = wrong == 0 and worst <= PROB_UNIT and checked > 0
    summary = f"{wrong:,} of {n:,} grid states × {checked} stage(s) decode to another action"
    if policy.game is not None:
        summary += f"; mixed probabilities within {worst:.2e} (bound {PROB_UNIT:.2e})"
    return Check(
        "binary",
        ok,
        summary,
        "every state of every stored stage exact; mixed within 2⁻¹⁵",
        {"mismatches": wrong, "max_probability_error": worst, "stages_checked": checked},
    )


def _refused(e: PolicyFormatError, tolerance: str) -> Check:
    """The ``binary`` check of a file the reader refuses at open."""
    return Check("binary", False, f"the reader refuses it: {e}", tolerance, {"open_error": e.kind})


def check_binary_file(
    policy: Policy, path: str | os.PathLike[str], npz_digest: str | None = None
) -> list[Check]:
    """Every check of the binary at ``path`` against ``policy`` (see the module docstring), in
    :data:`BINARY_CHECKS` order. A file the reader refuses at open fails ``binary`` alone."""
    try:
        b = open_binary(path)
    except PolicyFormatError as e:
        return [_refused(e, "file opens (magic, version, sizes, offsets, CRC)")]
    stages, slots = _stage_slots(b, policy)
    return [
        _header_check(b, policy, slots),
        _axes_check(b, policy),
        _commands_check(b, policy),
        stages,
        _values_check(b, policy, slots),
        _digest_check(b, policy, npz_digest),
        _states_check(b, policy, slots),
    ]


def _checks_by_name(
    policy: Policy, path: str | os.PathLike[str], npz_digest: str | None
) -> dict[str, Check]:
    return {c.name: c for c in check_binary_file(policy, path, npz_digest)}


def check_binary(policy: Policy, path: str | os.PathLike[str]) -> Check:
    """The ``binary`` check alone: the file validates and every grid state of every stored
    stage decodes to the policy's action (the other checks: :func:`check_binary_file`)."""
    return _checks_by_name(policy, path, None)["binary"]


def check_binary_digest(
    policy: Policy, path: str | os.PathLike[str], npz_digest: str | None
) -> Check:
    """The ``binary_digest`` check alone: the trailer's config digest equals ``npz_digest``
    (or, when None, the policy's config digest)."""
    checks = _checks_by_name(policy, path, npz_digest)
    return checks.get("binary_digest", checks["binary"])


# -- wind libraries ---------------------------------------------------------------------------

LIBRARY_CHECKS = ("library_members", "library_select", "library_digest")
"""The library-level checks, reported before the per-slice ones."""


@dataclass(frozen=True)
class _SliceConfig:
    """What the per-file checks ask of a config, for one ζ6 slice of a member: its five axes,
    their states, and the member's digest."""

    member: Any

    def axes_si(self) -> list[tuple[float, float, int, bool]]:
        return list(self.member.axes_si()[:5])

    @property
    def n_states(self) -> int:
        return math.prod(a[2] for a in self.axes_si())

    def digest(self) -> str:
        return str(self.member.digest())


@dataclass(frozen=True)
class _SliceView:
    """A member's states at one ζ6 index, as the five-axis policy its slice must hold."""

    config: _SliceConfig
    mu: np.ndarray
    values: np.ndarray
    stages: tuple[int, ...]
    commands: np.ndarray
    game: None = None


def _slice_view(p: Policy, direction: int) -> Policy:
    cfg = _SliceConfig(p.config)
    n5 = cfg.n_states
    part = slice(None) if not p.config.has_wind else slice(direction * n5, (direction + 1) * n5)
    view = _SliceView(cfg, p.mu[:, part], p.values[:, part], tuple(p.stages), p.commands)
    return cast(Policy, view)


def _members_check(b: _core.LibraryBinary, library: PolicyLibrary) -> Check:
    diffs: list[dict[str, Any]] = []
    if b.format_version != _core.LIBRARY_FORMAT_VERSION:
        diffs.append(_diff("format version", b.format_version, _core.LIBRARY_FORMAT_VERSION))
    want_speeds = [float(np.float32(w)) for w in library.speeds]
    if len(b.speeds) != len(want_speeds):
        diffs.append(_diff("members", len(b.speeds), len(want_speeds)))
    for k, (got, want) in enumerate(zip(b.speeds, want_speeds, strict=False)):
        if _f32_bits(got) != _f32_bits(want):
            diffs.append(_diff(f"member {k} speed (m/s)", got, want))
    for k, (got, p) in enumerate(zip(b.directions, library.members, strict=False)):
        want = slice_axis(p.config)
        if tuple(got) != tuple(want):
            diffs.append(_diff(f"member {k} ζ6 axis (start, step, count, periodic)", got, want))
    return _field_check(
        "library_members",
        diffs,
        f"{len(want_speeds)} members at {', '.join(f'{w:g}' for w in library.speeds)} m/s",
        "version, member count, speeds (f32 bits) and ζ6 axes exact",
    )


def _select_check(b: _core.LibraryBinary, library: PolicyLibrary) -> Check:
    s = np.asarray(library.speeds, dtype=np.float64)
    mids = (s[:-1] + s[1:]) / 2 if len(s) > 1 else np.zeros(0)
    speeds = np.unique(
        np.concatenate([s, mids, mids - 0.01, mids + 0.01, [s[-1] + 5.0, 0.0]])
    ).astype(np.float32)
    speeds = speeds[speeds >= 0].astype(np.float64)
    wrong: list[str] = []
    checked = 0
    for w in speeds:
        k = int(library.select(w)[0])
        start, step, count, _ = slice_axis(library.members[k].config)
        grid = start + step * np.arange(count)
        z6 = np.concatenate([grid, grid - 0.3 * step, grid + 0.3 * step, grid + 2 * math.pi])
        z6 = z6.astype(np.float32).astype(np.float64)
        want_j = np.mod(np.floor((z6 - start) / step + 0.5), count).astype(np.int64)
        got_m, got_j = b.select(np.full(z6.size, w), z6)
        checked += z6.size
        bad = np.flatnonzero((got_m != k) | (got_j != want_j))
        wrong += [
            f"wind {w:g} m/s, ζ6 {z6[i]:.4f} rad: member {got_m[i]} slice {got_j[i]}, "
            f"expected {k} and {want_j[i]}"
            for i in bad[:2]
        ]
    return Check(
        "library_select",
        not wrong,
        f"{checked} estimates pick the expected member and slice"
        if not wrong
        else f"{len(wrong)}+ estimates pick another slice: {'; '.join(wrong[:4])}",
        "the nearest speed (lower on a tie), then eq. (19) on the member's ζ6 axis",
        {"estimates": checked, "wrong": wrong[:8]},
    )


def _library_digest_check(b: _core.LibraryBinary, library: PolicyLibrary) -> Check:
    want = library_digest(library.members)
    got = b.digest
    return _field_check(
        "library_digest",
        [] if got == want else [_diff("digest", got, want)],
        f"the SHA-256 of the {len(library.members)} members' config digests",
        "equal to the library's",
    )


def check_library_binary_file(library: PolicyLibrary, path: str | os.PathLike[str]) -> list[Check]:
    """Every check of the wind-library binary at ``path`` against ``library`` (see the module
    docstring): :data:`LIBRARY_CHECKS`, then :data:`BINARY_CHECKS` over every slice."""
    try:
        b = open_library_binary(path)
    except PolicyFormatError as e:
        return [_refused(e, "library opens (magic, version, sizes, tables, CRC, every slice)")]
    checks = [
        _members_check(b, library),
        _select_check(b, library),
        _library_digest_check(b, library),
    ]
    per_name: dict[str, list[tuple[str, Check]]] = {n: [] for n in BINARY_CHECKS}
    for k, (w, p) in enumerate(zip(library.speeds, library.members, strict=True)):
        for j in range(slice_axis(p.config)[2]):
            where = f"member {k} ({w:g} m/s), direction {j}"
            try:
                sb = b.slice(k, j)
            except (PolicyFormatError, ValueError) as e:
                per_name["binary"].append(
                    (where, Check("binary", False, f"no such slice: {e}", "", {}))
                )
                continue
            view = _slice_view(p, j)
            stages, slots = _stage_slots(sb, view)
            for c in (
                _header_check(sb, view, slots),
                _axes_check(sb, view),
                _commands_check(sb, view),
                stages,
                _values_check(sb, view, slots),
                _digest_check(sb, view, p.config.digest()),
                _states_check(sb, view, slots),
            ):
                per_name[c.name].append((where, c))
    for name in BINARY_CHECKS:
        results = per_name[name]
        bad = [(where, c) for where, c in results if not c.passed]
        tolerance = results[0][1].tolerance if results else ""
        if bad:
            where, c = bad[0]
            summary = f"{len(bad)} of {len(results)} slices fail; first, {where}: {c.summary}"
        else:
            summary = f"all {len(results)} slices: {results[0][1].summary}" if results else ""
        checks.append(
            Check(
                name,
                not bad and bool(results),
                summary,
                tolerance,
                {"slices": len(results), "failed": [w for w, _ in bad][:16]},
            )
        )
    return checks
