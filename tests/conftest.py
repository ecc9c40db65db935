"""Shared fixtures: one compiled cell per test session (compiling is cheap, the renderer is not)."""

from __future__ import annotations

import deburr_env  # noqa: F401  (sets MUJOCO_GL=egl before mujoco is imported)
from deburr_env.sim.scene import Scene

import pytest


@pytest.fixture(scope="session")
def scene():
    s = Scene()
    yield s
    s.close()
