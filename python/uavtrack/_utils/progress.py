"""The one progress line of every long call (solve stages, closed-loop batches, sweeps).

Written on stderr by default. On a terminal the line is redrawn in place at most every 0.2 s;
in a log (not a terminal) one line is written per tenth of the work, so logs stay short and
greppable. A hand-written line rather than rich or tqdm: it is forty lines, adds no dependency,
and keeps the log form (one line per 10 %) that CI logs and tests read.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

__all__ = ["Progress"]


class Progress:
    """``label [bar] pct % [done/total] [rate unit/s,] elapsed s, ETA s``.

    ``total`` is the amount of work (1.0: :meth:`update` takes fractions); an integer total
    (stages, say) is shown as ``done/total``. With ``unit``, the rate of the ``work`` passed to
    :meth:`update` is shown. Disabled, every call does nothing."""

    def __init__(
        self,
        label: str,
        enabled: bool = True,
        *,
        total: float = 1.0,
        unit: str | None = None,
        out: TextIO | None = None,
    ) -> None:
        if not total > 0:
            raise ValueError(f"total = {total!r}: expected a number > 0")
        self.label, self.enabled, self.total, self.unit = label, enabled, total, unit
        self.out = sys.stderr if out is None else out
        self.t0 = time.perf_counter()
        self.tty = bool(getattr(self.out, "isatty", lambda: False)())
        self.last_draw, self.last_decile = -1.0, -1

    def update(self, done: float, note: str = "", *, work: float | None = None) -> None:
        """Shows ``done`` of ``total`` (and the rate of ``work`` done so far, if given)."""
        if not self.enabled:
            return
        f = min(max(done / self.total, 0.0), 1.0)
        now = time.perf_counter()
        el = now - self.t0
        decile = int(10 * f)
        if self.tty:
            if now - self.last_draw < 0.2 and f < 1.0:
                return
        elif decile == self.last_decile and f < 1.0:
            return
        self.last_draw, self.last_decile = now, decile
        eta = el / f * (1 - f) if f > 0 else float("nan")
        parts = [f"{self.label} [{'#' * int(30 * f):<30}] {100 * f:5.1f} %"]
        if isinstance(self.total, int):
            parts.append(f" {done:g}/{self.total}")
        if self.unit is not None and work is not None:
            parts.append(f" {work / el if el > 0 else 0.0:.3g} {self.unit}/s,")
        parts.append(f" elapsed {el:.1f} s, ETA {eta:.1f} s" + (f"  {note}" if note else ""))
        line = "".join(parts)
        self.out.write(("\r" + line + "\x1b[K") if self.tty else (line + "\n"))
        if self.tty and f >= 1.0:
            self.out.write("\n")
        self.out.flush()

    def finish(self) -> None:
        """Draws the final 100 % line (once)."""
        if self.enabled and self.last_decile < 10:
            self.update(self.total)
