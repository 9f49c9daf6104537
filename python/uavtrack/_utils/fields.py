"""Declarative value constraints: each value declares its type, range, unit and message once.

A :class:`Spec` says what a value must be (a finite number, an integer, a string, one of a few
strings, a list of numbers or an interval ``[lo, hi]``), its bounds (``gt``/``ge``/``lt``/``le``,
open or closed), its unit and, where the generated wording will not do, a custom ``expected``
text. :func:`check` is the one function that applies a spec: it returns the converted value
(``float``, ``int``, ``str``, a tuple of floats) or raises with a message generated from the spec,
for example ``airspeed = -3.0: expected a finite number > 0 (m/s)``. The same spec gives a plain
:class:`ValueError` for a function argument (:func:`check_arg`) and a
:class:`~uavtrack.exceptions.ConfigError` naming file and key for a config file
(``check(..., source=, key=)``, what :mod:`uavtrack.config` does for every field).

Declaring the arguments of a function or class (simulator, evaluator, baselines): build each
spec once, at module level, and check each argument where it enters::

    from dataclasses import dataclass, field

    from uavtrack._utils.fields import check_arg, check_fields, choice, integer, interval, number

    _RUNS = integer(ge=1)                       # "an integer >= 1"
    _STANDOFF = number(gt=0, unit="m")          # "a finite number > 0 (m)"

    def fly(standoff: float = 80.0, runs: int = 1) -> None:
        standoff = check_arg("standoff", standoff, _STANDOFF)  # a float, or
        runs = check_arg("runs", runs, _RUNS)  # ValueError("runs = 0: expected an integer >= 1")

    @dataclass(frozen=True)
    class Truth:
        roll_model: str = field(default="second-order",
                                metadata=choice(("second-order", "first-order")).meta)
        dead_time: float = field(default=0.1, metadata=number(ge=0, unit="s").meta)
        rate_limit_deg: float | None = field(
            default=25.0, metadata=number(gt=0, unit="deg/s", optional=True).meta)
        span: tuple[float, float] = field(default=(50.0, 150.0),
                                          metadata=interval(ge=0, unit="m").meta)

        def __post_init__(self) -> None:
            check_fields(self)  # checks each declared field in order, stores the converted value

The spec goes in the metadata of a plain :func:`dataclasses.field` (``spec.meta``), so type
checkers still see which fields have defaults; :func:`specs` lists a dataclass's specs.

A bound may name another value instead of giving a number (``number(ge=0, le="peak")``): it is
resolved from ``refs`` (for :func:`check_fields` and the config tables: the fields checked before
it) and shown with its value, ``in [0, peak] = [0, 0.5]``. ``chain=True`` writes a two-sided
range as ``with 0 < dt <= 0.02`` instead of ``in (0, 0.02]``; ``note`` is free text added before
the unit; a custom ``expected`` text may show values of ``refs`` as ``{name}``. Accepted: Python
and NumPy numbers (never a bool), lists, tuples and 1-D arrays of them; ``optional=True`` also
lets ``None`` through.
"""

from __future__ import annotations

import dataclasses
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from uavtrack._utils.format import fmt_g
from uavtrack.exceptions import ConfigError

__all__ = [
    "SPEC_KEY",
    "Spec",
    "check",
    "check_arg",
    "check_fields",
    "choice",
    "describe",
    "integer",
    "interval",
    "number",
    "numbers",
    "specs",
    "string",
]

SPEC_KEY = "uavtrack.spec"
"""The dataclass field-metadata key under which :attr:`Spec.meta` holds the spec."""

KINDS: tuple[str, ...] = ("number", "integer", "string", "choice", "numbers", "interval")
"""The kinds of value a :class:`Spec` describes."""

Bound = float | str | None
"""A bound: a number, the name of another value (resolved from ``refs``), or None (no bound)."""


@dataclass(frozen=True)
class Spec:
    """What a value must be; build one with :func:`number`, :func:`integer`, :func:`string`,
    :func:`choice`, :func:`numbers` or :func:`interval`.

    Bounds apply to the value (``number``, ``integer``), to each item (``numbers``), or to the
    ends (``interval``: ``gt``/``ge`` to lo, ``lt``/``le`` to hi, and ``lo <= hi``, or
    ``lo < hi`` when ``strict``).
    """

    kind: str
    gt: Bound = None
    ge: Bound = None
    lt: Bound = None
    le: Bound = None
    unit: str = ""
    note: str = ""
    expected: str | None = None
    choices: tuple[str, ...] = ()
    nonempty: bool = False
    length: int | None = None
    min_length: int = 0
    strict: bool = False
    chain: bool = False
    optional: bool = False

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"Spec kind = {self.kind!r}: expected one of {', '.join(KINDS)}")
        if self.gt is not None and self.ge is not None:
            raise ValueError("Spec: give at most one of gt, ge")
        if self.lt is not None and self.le is not None:
            raise ValueError("Spec: give at most one of lt, le")
        if self.kind == "choice" and not self.choices:
            raise ValueError("Spec: a choice needs choices")

    @property
    def meta(self) -> dict[str, Spec]:
        """Dataclass field metadata carrying this spec: ``field(metadata=spec.meta)``."""
        return {SPEC_KEY: self}


# ------------------------------------------------------------------------------------------------
# Constructors


def number(
    *,
    gt: Bound = None,
    ge: Bound = None,
    lt: Bound = None,
    le: Bound = None,
    unit: str = "",
    note: str = "",
    expected: str | None = None,
    chain: bool = False,
    optional: bool = False,
) -> Spec:
    """A finite number (an int is accepted), converted to float: ``a finite number > 0 (m/s)``."""
    return Spec("number", gt, ge, lt, le, unit, note, expected, chain=chain, optional=optional)


def integer(
    *,
    gt: Bound = None,
    ge: Bound = None,
    lt: Bound = None,
    le: Bound = None,
    unit: str = "",
    note: str = "",
    expected: str | None = None,
    chain: bool = False,
    optional: bool = False,
) -> Spec:
    """An integer (never a bool or a float), converted to int: ``an integer >= 1``."""
    return Spec("integer", gt, ge, lt, le, unit, note, expected, chain=chain, optional=optional)


def string(
    *,
    nonempty: bool = False,
    note: str = "",
    expected: str | None = None,
    optional: bool = False,
) -> Spec:
    """A string (``nonempty``: not blank): ``a string``, ``a non-empty string``."""
    return Spec("string", note=note, expected=expected, nonempty=nonempty, optional=optional)


def choice(
    choices: tuple[str, ...], *, expected: str | None = None, optional: bool = False
) -> Spec:
    """One of ``choices`` (strings): ``one of 'stochastic', 'game'``."""
    return Spec("choice", expected=expected, choices=tuple(choices), optional=optional)


def numbers(
    *,
    gt: Bound = None,
    ge: Bound = None,
    lt: Bound = None,
    le: Bound = None,
    length: int | None = None,
    min_length: int = 0,
    unit: str = "",
    note: str = "",
    expected: str | None = None,
    optional: bool = False,
) -> Spec:
    """A list of finite numbers (bounds on each item), converted to a tuple of floats:
    ``a non-empty list of finite numbers >= 0 (m/s)``."""
    return Spec(
        "numbers",
        gt,
        ge,
        lt,
        le,
        unit,
        note,
        expected,
        length=length,
        min_length=min_length,
        optional=optional,
    )


def interval(
    *,
    gt: Bound = None,
    ge: Bound = None,
    lt: Bound = None,
    le: Bound = None,
    strict: bool = False,
    unit: str = "",
    note: str = "",
    expected: str | None = None,
    optional: bool = False,
) -> Spec:
    """A pair ``[lo, hi]`` of finite numbers with ``lo <= hi`` (``lo < hi`` when ``strict``),
    converted to a tuple of two floats: ``[lo, hi] with 0 < lo <= hi (rad/s)``."""
    return Spec("interval", gt, ge, lt, le, unit, note, expected, strict=strict, optional=optional)


def specs(cls: Any) -> dict[str, Spec]:
    """The specs declared on the fields of dataclass ``cls`` (or an instance), in field order."""
    return {f.name: f.metadata[SPEC_KEY] for f in dataclasses.fields(cls) if SPEC_KEY in f.metadata}


# ------------------------------------------------------------------------------------------------
# Checking


def check(
    value: Any,
    spec: Spec,
    *,
    name: str,
    refs: Mapping[str, Any] | None = None,
    source: str | None = None,
    key: str | None = None,
) -> Any:
    """``value`` checked against ``spec`` and converted; else an error whose message names
    ``name`` (or ``key``), the value and :func:`describe`'s text.

    Without ``source``: a ValueError ``"{name} = {value!r}: expected …"``. With ``source`` (a
    config file or other origin): a ConfigError ``"{source}: {key} = {value!r}: expected …"``
    carrying ``source`` and ``key`` (default ``name``). A bound that names a value is looked up in
    ``refs`` (a KeyError if absent; no bound if it is None).
    """
    out = _convert(value, spec, refs)
    if out is not _BAD:
        return out
    expected = describe(spec, name, refs)
    if source is None:
        raise ValueError(f"{name} = {value!r}: expected {expected}")
    key = name if key is None else key
    raise ConfigError(f"{source}: {key} = {value!r}: expected {expected}", source=source, key=key)


def check_arg(name: str, value: Any, spec: Spec, refs: Mapping[str, Any] | None = None) -> Any:
    """Function argument ``name``: ``value`` checked against ``spec`` and converted, or a
    ValueError ``"{name} = {value!r}: expected …"``."""
    return check(value, spec, name=name, refs=refs)


def check_fields(obj: Any) -> None:
    """Check every spec'd field of dataclass instance ``obj`` in field order (a bound may name
    an earlier field) and store the converted values (frozen dataclasses too); a ValueError
    names the first field that fails. Meant for ``__post_init__``."""
    done: dict[str, Any] = {}
    for name, spec in specs(obj).items():
        done[name] = check(getattr(obj, name), spec, name=name, refs=done)
        object.__setattr__(obj, name, done[name])


_BAD = object()


def _is_number(x: Any) -> bool:
    return isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)


def _finite(x: Any) -> float | None:
    """``x`` as a finite float, else None."""
    if not _is_number(x):
        return None
    try:
        f = float(x)
    except OverflowError:
        return None
    return f if math.isfinite(f) else None


def _resolve(b: Bound, refs: Mapping[str, Any] | None) -> Any:
    if not isinstance(b, str):
        return b
    if refs is None or b not in refs:
        raise KeyError(f"spec bound {b!r} names no value in refs")
    return refs[b]


def _within(
    x: float, spec: Spec, refs: Mapping[str, Any] | None, *, lo: bool = True, hi: bool = True
) -> bool:
    """Whether ``x`` satisfies the spec's lower (``lo``) and upper (``hi``) bounds."""
    gt, ge, lt, le = (_resolve(b, refs) for b in (spec.gt, spec.ge, spec.lt, spec.le))
    return not (
        (lo and gt is not None and not x > gt)
        or (lo and ge is not None and not x >= ge)
        or (hi and lt is not None and not x < lt)
        or (hi and le is not None and not x <= le)
    )


def _convert(v: Any, spec: Spec, refs: Mapping[str, Any] | None) -> Any:
    """The converted value, or ``_BAD``."""
    if v is None and spec.optional:
        return None
    kind = spec.kind
    if kind == "number":
        f = _finite(v)
        return f if f is not None and _within(f, spec, refs) else _BAD
    if kind == "integer":
        ok = isinstance(v, int | np.integer) and not isinstance(v, bool)
        return int(v) if ok and _within(int(v), spec, refs) else _BAD
    if kind in ("string", "choice"):
        if not isinstance(v, str):
            return _BAD
        if kind == "choice":
            return v if v in spec.choices else _BAD
        return v if v.strip() or not spec.nonempty else _BAD
    # numbers, interval
    if isinstance(v, np.ndarray) and v.ndim == 1:
        v = list(v)
    if not isinstance(v, list | tuple):
        return _BAD
    items = [_finite(x) for x in v]
    if any(x is None for x in items):
        return _BAD
    vals = tuple(float(x) for x in items if x is not None)
    if kind == "interval":
        if len(vals) != 2:
            return _BAD
        lo, hi = vals
        ordered = lo < hi if spec.strict else lo <= hi
        ok = ordered and _within(lo, spec, refs, hi=False) and _within(hi, spec, refs, lo=False)
        return vals if ok else _BAD
    if (spec.length is not None and len(vals) != spec.length) or len(vals) < spec.min_length:
        return _BAD
    return vals if all(_within(x, spec, refs) for x in vals) else _BAD


# ------------------------------------------------------------------------------------------------
# Messages


def describe(spec: Spec, name: str, refs: Mapping[str, Any] | None = None) -> str:
    """The ``expected …`` text of ``spec`` for value ``name`` (refs, where given, show the values
    of named bounds): ``a finite number in [0, peak] = [0, 0.5] (rad/s)``."""
    if spec.expected is not None:
        text = _PLACEHOLDER.sub(lambda m: _placeholder(m, refs), spec.expected)
    else:
        text = _generated(spec, name, refs)
    return text + " or None" if spec.optional else text


_PLACEHOLDER = re.compile(r"\{(\w+)\}")


def _placeholder(m: re.Match[str], refs: Mapping[str, Any] | None) -> str:
    v = None if refs is None else refs.get(m[1])
    return m[0] if v is None else _fmt_value(v)


def _fmt_bound(b: Any) -> str:
    """A bound in messages: ints exactly (large powers of two as ``2**N``), floats by fmt_g."""
    if isinstance(b, int | np.integer) and not isinstance(b, bool):
        b = int(b)
        if b >= 2**32 and b & (b - 1) == 0:
            return f"2**{b.bit_length() - 1}"
        return str(b)
    return fmt_g(float(b))


def _fmt_value(v: Any) -> str:
    if isinstance(v, str):
        return v
    if isinstance(v, list | tuple | np.ndarray):
        return "[" + ", ".join(_fmt_value(x) for x in v) + "]"
    return _fmt_bound(v)


def _generated(spec: Spec, name: str, refs: Mapping[str, Any] | None) -> str:
    kind = spec.kind
    if kind == "choice":
        return "one of " + ", ".join(map(repr, spec.choices))
    if kind == "string":
        text = "a non-empty string" if spec.nonempty else "a string"
    elif kind == "interval":
        text = "[lo, hi] with " + _interval_range(spec, refs)
    else:
        if kind == "number":
            head = "a finite number"
        elif kind == "integer":
            head = "an integer"
        elif spec.length is not None:
            head = f"a list of {spec.length} finite number{'s' if spec.length != 1 else ''}"
        elif spec.min_length == 1:
            head = "a non-empty list of finite numbers"
        elif spec.min_length > 1:
            head = f"a list of at least {spec.min_length} finite numbers"
        else:
            head = "a list of finite numbers"
        text = head + _range(spec, name, refs, chain=spec.chain and kind != "numbers")
    if spec.note:
        text += " " + spec.note
    if spec.unit:
        text += f" ({spec.unit})"
    return text


def _ends(spec: Spec) -> tuple[tuple[bool, Any] | None, tuple[bool, Any] | None]:
    """The lower and upper bounds as ``(open, bound)``, or None."""
    lo = (
        (True, spec.gt)
        if spec.gt is not None
        else (False, spec.ge)
        if spec.ge is not None
        else None
    )
    hi = (
        (True, spec.lt)
        if spec.lt is not None
        else (False, spec.le)
        if spec.le is not None
        else None
    )
    return lo, hi


def _shown(b: Any, refs: Mapping[str, Any] | None, values: bool) -> str | None:
    """Bound ``b`` as text: its name (or number), or with ``values`` its value (None if unknown)."""
    if not isinstance(b, str):
        return _fmt_bound(b)
    if not values:
        return b
    v = None if refs is None else refs.get(b)
    return None if v is None else _fmt_value(v)


def _range(spec: Spec, name: str, refs: Mapping[str, Any] | None, *, chain: bool) -> str:
    """`` > 0``, `` in [0, 90]``, `` with 0 < dt <= 0.02``; named bounds followed by values."""
    lo, hi = _ends(spec)
    named = any(isinstance(e[1], str) for e in (lo, hi) if e is not None)
    if lo is not None and hi is not None:
        (lo_open, lo_b), (hi_open, hi_b) = lo, hi
        a, b = _shown(lo_b, refs, True), _shown(hi_b, refs, True)
        vals = (
            None
            if a is None or b is None
            else f"{'(' if lo_open else '['}{a}, {b}{')' if hi_open else ']'}"
        )
        if chain:
            text = (
                f" with {_shown(lo_b, refs, False)} {'<' if lo_open else '<='} {name} "
                f"{'<' if hi_open else '<='} {_shown(hi_b, refs, False)}"
            )
            sep = ", i.e. in "
        else:
            text = (
                f" in {'(' if lo_open else '['}{_shown(lo_b, refs, False)}, "
                f"{_shown(hi_b, refs, False)}{')' if hi_open else ']'}"
            )
            sep = " = "
    else:
        end, ops = (lo, (">", ">=")) if lo is not None else (hi, ("<", "<="))
        if end is None:
            return ""
        open_, b = end
        text = f" {ops[0] if open_ else ops[1]} {_shown(b, refs, False)}"
        vals, sep = _shown(b, refs, True), " = "
    return text + sep + vals if named and vals is not None else text


def _interval_range(spec: Spec, refs: Mapping[str, Any] | None) -> str:
    """``0 < lo <= hi``, ``-180 <= lo < hi <= 180``; named bounds followed by values."""
    lo, hi = _ends(spec)
    mid = f"lo {'<' if spec.strict else '<='} hi"

    def chain(values: bool) -> str | None:
        a = b = ""
        if lo is not None:
            s = _shown(lo[1], refs, values)
            if s is None:
                return None
            a = f"{s} {'<' if lo[0] else '<='} "
        if hi is not None:
            s = _shown(hi[1], refs, values)
            if s is None:
                return None
            b = f" {'<' if hi[0] else '<='} {s}"
        return a + mid + b

    text = chain(False) or mid
    named = any(isinstance(e[1], str) for e in (lo, hi) if e is not None)
    vals = chain(True) if named else None
    return text + ", i.e. " + vals if vals is not None else text
