"""The tiny base configs the design tests share: a preset on a 13 × 13-position, 60°-heading
grid with K = 6 and N_p = 20 (a unit costs about a second of CPU)."""

from __future__ import annotations


def tiny_base(preset: str, *, grid: str = "", extra: str = "") -> str:
    """The TOML of ``preset`` on the tiny grid; ``grid`` adds lines to its ``[grid]`` table,
    ``extra`` whole tables after ``[solver]``."""
    return (
        f'preset = "{preset}"\n'
        "[grid]\n"
        "position = { start = -240.0, stop = 240.0, step = 40.0 }\n"
        "heading = { start = 0.0, stop = 300.0, step = 60.0 }\n"
        f"{grid}"
        "[solver]\n"
        "horizon = 6\n"
        "samples = 20\n"
        f"{extra}"
    )
