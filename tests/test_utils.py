"""The shared helpers of ``uavtrack._utils``: tables, number formats, the progress line, angle
wrapping, inverse-CDF draws, atomic writes and seed checks."""

from __future__ import annotations

import io
import math
import os
from pathlib import Path

import numpy as np
import pytest

from uavtrack._utils.angles import wrap_angle
from uavtrack._utils.checks import SEED_BOUND, check_seed
from uavtrack._utils.format import fmt_g, fmt_stat, text_table
from uavtrack._utils.io import write_atomic, write_atomic_with
from uavtrack._utils.progress import Progress
from uavtrack._utils.sampling import pick_from_cdf


def test_text_table_aligns_and_titles() -> None:
    t = text_table(["name", "n"], [["a", "1"], ["bbb", "22"]], title="T")
    assert t.splitlines() == ["T", "name   n", "a      1", "bbb   22"]
    assert text_table(["x", "y"], [["1", "2"]], left=()).splitlines() == ["x  y", "1  2"]


def test_number_formats() -> None:
    assert fmt_g(0.1 + 0.2) == "0.3" and fmt_g(1 / 3, 6) == "0.333333"
    assert [fmt_stat(x) for x in (1234.7, 123.46, 12.346, 1.2345, 0.001, math.nan, 0.0)] == [
        "1,235",
        "123.5",
        "12.35",
        "1.23",
        "1.00e-03",
        "nan",
        "0",
    ]


def test_progress_lines_in_a_log() -> None:
    out = io.StringIO()
    bar = Progress("stage", True, total=4, unit="states", out=out)
    for k in range(1, 5):
        bar.update(k, work=10 * k)
    bar.finish()
    lines = out.getvalue().splitlines()
    assert len(lines) == 4 and lines[-1].startswith("stage [")
    assert "100.0 % 4/4" in lines[-1] and "states/s" in lines[-1] and "ETA" in lines[-1]
    quiet = io.StringIO()
    Progress("x", False, out=quiet).update(0.5)
    assert quiet.getvalue() == ""
    with pytest.raises(ValueError, match="total = 0"):
        Progress("x", total=0)


def test_wrap_angle() -> None:
    a = np.array([-math.pi, math.pi, 3 * math.pi, -0.5, 7.0])
    w = wrap_angle(a)
    assert np.all((w >= -math.pi) & (w < math.pi))
    assert np.allclose(np.cos(w), np.cos(a)) and np.allclose(np.sin(w), np.sin(a))


def test_pick_from_cdf_is_the_inverse_cdf() -> None:
    probs = np.array([[0.2, 0.3, 0.5], [0.0, 1.0, 0.0], [1.0, 1.0, 2.0]])
    u = np.array([0.49, 0.99, 0.5])
    assert pick_from_cdf(probs, u).tolist() == [1, 1, 2]
    rng = np.random.default_rng(3)
    picks = pick_from_cdf(np.tile([0.1, 0.6, 0.3], (20000, 1)), rng.random(20000))
    assert np.allclose(np.bincount(picks, minlength=3) / 20000, [0.1, 0.6, 0.3], atol=0.015)


def test_write_atomic_mode_and_no_leftovers(tmp_path: Path) -> None:
    old = os.umask(0o022)
    try:
        p = write_atomic(tmp_path / "a.txt", "héllo")
    finally:
        os.umask(old)
    assert p.read_text(encoding="utf-8") == "héllo"
    assert p.stat().st_mode & 0o777 == 0o644
    assert [f.name for f in tmp_path.iterdir()] == ["a.txt"]
    with pytest.raises(OSError, match="does not exist"):
        write_atomic(tmp_path / "missing" / "b.bin", b"x")


def test_write_atomic_with_streams_and_leaves_nothing_on_failure(tmp_path: Path) -> None:
    p = write_atomic_with(tmp_path / "s.bin", lambda f: [f.write(b"ab"), f.write(b"cd")])
    assert p.read_bytes() == b"abcd"

    def fail(f) -> None:
        f.write(b"half")
        raise RuntimeError("interrupted")

    with pytest.raises(RuntimeError, match="interrupted"):
        write_atomic_with(tmp_path / "s.bin", fail)
    # The old file is untouched and no temporary file is left.
    assert p.read_bytes() == b"abcd"
    assert [f.name for f in tmp_path.iterdir()] == ["s.bin"]


def test_check_seed() -> None:
    assert check_seed(np.uint64(SEED_BOUND - 1)) == SEED_BOUND - 1
    for bad in (-1, SEED_BOUND, True, 1.0, "1"):
        with pytest.raises(ValueError, match=r"seed = .*: expected an integer in \[0, 2\*\*64\)"):
            check_seed(bad)
