"""The quick presets the closed-loop, export and verify tests share (short horizons, so the
session's two solves take about a second)."""

from __future__ import annotations

import uavtrack

QUICK = uavtrack.load_preset("quick-stochastic").with_overrides({"solver": {"horizon": 4}})
QUICK_GAME = uavtrack.load_preset("quick-game").with_overrides({"solver": {"horizon": 4}})
