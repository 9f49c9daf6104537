"""Fixtures shared by the test modules: one μ* and one γ* solve of the quick presets per
session. Tests must not change them in place. The design units' SUMO drive cache is a folder
of this session (a run of the tests neither reads nor fills the user's cache)."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile

import pytest

import uavtrack
from quick import QUICK, QUICK_GAME

os.environ["UAVTRACK_CACHE"] = tempfile.mkdtemp(prefix="uavtrack-test-cache-")
atexit.register(shutil.rmtree, os.environ["UAVTRACK_CACHE"], ignore_errors=True)


@pytest.fixture(scope="session")
def mu() -> uavtrack.Policy:
    """μ* of ``QUICK`` with every stage kept (stages 0–3)."""
    return uavtrack.solve(QUICK, progress=False, all_stages=True)


@pytest.fixture(scope="session")
def gamma() -> uavtrack.Policy:
    """γ* of ``QUICK_GAME``."""
    return uavtrack.solve(QUICK_GAME, progress=False)
