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
- with ``bin``, the exported binary against the policy, every field that changes what flies
  (:mod:`uavtrack.verify.binary`): ``binary_header`` (version, MIXED flag), ``binary_axes``
  (count, start, step, periodic of each axis, exactly), ``binary_commands`` (C, bit for bit in
  f32), ``binary_stages`` (stage 0, or every stage), ``binary_values`` (offset and scale as the
  format's quantization of V_k, every value within its bound), ``binary_digest`` (the config
  digest equals the policy file's), and ``binary`` (the file validates, and every grid state of
  every stored stage decodes to the policy's action; γ*: its distribution within the format's
  quantization bound). Each failure names the field, the binary's value and the expected one.
  A ``bin`` file that is missing or unreadable raises :class:`PolicyFileError` (the CLI's exit
  2); one the reader refuses fails ``binary``.
- a **wind library** (a library ``.npz``, or a :class:`PolicyLibrary`): every check above for
  each member, named ``W=<speed>: <check>``; with ``bin`` (a wind-library binary; a single
  policy planned in wind exports to one of one member) ``library_members``, ``library_select``
  and ``library_digest``, then every binary check over all slices
  (:func:`~uavtrack.verify.binary.check_library_binary_file`).
"""

from __future__ import annotations

from pathlib import Path

from uavtrack import _core
from uavtrack._utils.checks import check_seed
from uavtrack.exceptions import PolicyFileError
from uavtrack.policy import (
    FORMAT_VERSION,
    Policy,
    PolicyLibrary,
    is_library,
    load_library,
    read_policy,
)
from uavtrack.verify.binary import (
    check_binary,
    check_binary_digest,
    check_binary_file,
    check_library_binary_file,
)
from uavtrack.verify.game import _check_game
from uavtrack.verify.report import Check, VerifyReport
from uavtrack.verify.stochastic import _check_stochastic
from uavtrack.verify.tables import _check_config, _check_table

__all__ = [
    "Check",
    "VerifyReport",
    "check_binary",
    "check_binary_digest",
    "check_binary_file",
    "check_library_binary_file",
    "verify",
]


def _check_readable(path: str | Path) -> None:
    """A ``bin`` that is missing or unreadable is unusable input (before any check runs)."""
    p = Path(path)
    try:
        with p.open("rb"):
            pass
    except OSError as e:
        raise PolicyFileError(f"--bin {p}: cannot read policy binary: {e.strerror or e}") from None


def verify(
    policy: Policy | str | Path,
    *,
    bin: str | Path | None = None,
    states: int = 1000,
    seed: int = 20240607,
    z: float = 3.0,
    resolve_samples: int = 200,
) -> VerifyReport:
    """Verifies a policy (object or .npz path) or a wind library (object or .npz path); see the
    module docstring for the checks."""
    if isinstance(policy, PolicyLibrary) or (
        isinstance(policy, (str, Path)) and is_library(policy)
    ):
        return _verify_library(
            policy, bin=bin, states=states, seed=seed, z=z, resolve_samples=resolve_samples
        )
    if isinstance(policy, (str, Path)):
        source = str(policy)
        pol, meta = read_policy(policy, check_digest=False)
    else:
        source = "<policy>"
        pol, meta = (
            policy,
            {
                "config_digest": policy.config.digest(),
                "format_version": FORMAT_VERSION,
                "package_version": _core.__version__,
            },
        )
    seed = check_seed(seed)
    if isinstance(states, bool) or not isinstance(states, int) or states < 1:
        raise ValueError(f"states = {states!r}: expected an integer >= 1")
    if bin is not None:
        _check_readable(bin)
    checks = [_check_config(pol, meta), _check_table(pol)]
    if checks[0].passed:
        if pol.is_game:
            checks += _check_game(pol, states, seed)
        else:
            checks += _check_stochastic(pol, states, seed, z, resolve_samples)
    if bin is not None:
        if pol.config.has_wind:
            # Exported as a wind library of one member (FORMAT.md, "Wind libraries").
            one = PolicyLibrary((pol.config.wind.speed,), (pol,))
            checks += check_library_binary_file(one, bin)
        else:
            checks += check_binary_file(pol, bin, meta.get("config_digest"))
    return VerifyReport(source, pol.config.model, checks)


def _verify_library(
    library: PolicyLibrary | str | Path,
    *,
    bin: str | Path | None,
    states: int,
    seed: int,
    z: float,
    resolve_samples: int,
) -> VerifyReport:
    """Every member's checks (named ``W=<speed>: <check>``), then with ``bin`` the library
    binary's (:func:`check_library_binary_file`)."""
    source = "<library>" if isinstance(library, PolicyLibrary) else str(library)
    lib = library if isinstance(library, PolicyLibrary) else load_library(library)
    if bin is not None:
        _check_readable(bin)
    checks: list[Check] = []
    for w, member in zip(lib.speeds, lib.members, strict=True):
        report = verify(member, states=states, seed=seed, z=z, resolve_samples=resolve_samples)
        for c in report.checks:
            c.name = f"W={w:g}: {c.name}"
            checks.append(c)
    if bin is not None:
        checks += check_library_binary_file(lib, bin)
    return VerifyReport(source, f"{lib.config.model} wind library", checks)
