"""Fixtures shared by the test modules: one μ* and one γ* solve of the quick presets per
session. Tests must not change them in place."""

from __future__ import annotations

import pytest

import uavtrack
from quick import QUICK, QUICK_GAME


@pytest.fixture(scope="session")
def mu() -> uavtrack.Policy:
    """μ* of ``QUICK`` with every stage kept (stages 0–3)."""
    return uavtrack.solve(QUICK, progress=False, all_stages=True)


@pytest.fixture(scope="session")
def gamma() -> uavtrack.Policy:
    """γ* of ``QUICK_GAME``."""
    return uavtrack.solve(QUICK_GAME, progress=False)
