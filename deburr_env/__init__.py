"""SoleDeburr: simulation environment and benchmark for robotic deburring of shoe soles.

Importing the package sets ``MUJOCO_GL=egl`` when it is unset, before MuJoCo
is imported anywhere: the variable is read once, at MuJoCo's import.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

from deburr_env.exceptions import (  # noqa: E402  (MUJOCO_GL must be set first)
    ActionError,
    ConfigError,
    DeburrError,
    OutlineError,
    PlacementError,
    ReachError,
    ViewError,
    WeightsError,
)

__version__ = "0.1.0"

#: Steps of the registered time limit: 160 s at the default 50 Hz, above the longest planned path.
MAX_EPISODE_STEPS = 8000


def _register() -> None:
    import gymnasium as gym

    if "SoleDeburr-v0" not in gym.registry:
        gym.register(id="SoleDeburr-v0", entry_point="deburr_env.envs.sole_deburr:SoleDeburrEnv",
                     max_episode_steps=MAX_EPISODE_STEPS)


_register()

__all__ = [
    "ActionError",
    "ConfigError",
    "DeburrError",
    "OutlineError",
    "PlacementError",
    "ReachError",
    "ViewError",
    "WeightsError",
    "__version__",
]
