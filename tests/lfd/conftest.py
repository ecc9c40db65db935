"""One demonstration scene for the lfd tests (the renderer is the costly part)."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="session")
def demo():
    from deburr_env.lfd.demonstration import demo_scene

    s = demo_scene()
    yield s
    s.close()
