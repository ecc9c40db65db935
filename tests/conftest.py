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


@pytest.fixture(autouse=True)
def _scene_looks_reset(request):
    """Tests that use the shared scene start from standard lighting, aluminium plate, clamps on."""
    if "scene" in request.fixturenames:
        from deburr_env.sim.lighting import Lighting

        s = request.getfixturevalue("scene")
        s.set_lighting(Lighting())
        s.set_background("aluminium")
        s.set_clamps_visible(True)
    yield
