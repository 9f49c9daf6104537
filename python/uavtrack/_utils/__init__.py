"""Helpers shared by every layer: number formatting and tables, progress lines, angle wrapping,
atomic file writes, argument checks and inverse-CDF sampling. Imports nothing of uavtrack's but
:mod:`uavtrack.exceptions`, so any module may use it."""
