"""SoleDeburr: simulation environment and benchmark for robotic deburring of shoe soles.

Importing the package sets ``MUJOCO_GL=egl`` when it is unset, before MuJoCo
is imported anywhere: the variable is read once, at MuJoCo's import.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from deburr_env.exceptions import (  # noqa: E402  (MUJOCO_GL must be set first)
    ConfigError,
    DeburrError,
    OutlineError,
    PlacementError,
    ReachError,
    ViewError,
    WeightsError,
)

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "DeburrError",
    "OutlineError",
    "PlacementError",
    "ReachError",
    "ViewError",
    "WeightsError",
    "__version__",
]
