"""Number formatting and plain-text tables for messages, the CLI and reports."""

from __future__ import annotations

import math
from collections.abc import Collection, Sequence

__all__ = ["fmt_g", "fmt_stat", "text_table"]


def fmt_g(x: float, digits: int = 10) -> str:
    """``x`` in ``%g`` form with ``digits`` significant digits (messages, axis labels)."""
    return f"{x:.{digits}g}"


def fmt_stat(x: float) -> str:
    """A statistic for a table: 3–4 significant figures, thousands grouped, ``nan`` kept."""
    if not math.isfinite(x):
        return "nan"
    a = abs(x)
    if a >= 1000:
        return f"{x:,.0f}"
    if a >= 100:
        return f"{x:.1f}"
    if a >= 10:
        return f"{x:.2f}"
    return f"{x:.3g}" if a >= 0.01 or a == 0 else f"{x:.2e}"


def text_table(
    header: Sequence[str],
    rows: Sequence[Sequence[str]],
    *,
    title: str | None = None,
    left: Collection[int] = (0,),
) -> str:
    """A plain-text table: columns two spaces apart, the columns in ``left`` left-aligned and
    the others right-aligned, trailing blanks stripped, ``title`` (if any) on the first line."""
    widths = [max(len(h), *(len(r[i]) for r in rows)) for i, h in enumerate(header)]
    lines = [] if title is None else [title]
    for r in (header, *rows):
        cells = [
            c.ljust(w) if i in left else c.rjust(w)
            for i, (c, w) in enumerate(zip(r, widths, strict=True))
        ]
        lines.append("  ".join(cells).rstrip())
    return "\n".join(lines)
