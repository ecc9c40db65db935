"""Gymnasium environments. ``import deburr_env`` registers ``SoleDeburr-v0``."""

from deburr_env.envs.observation import OBSERVATION_STRUCTURE
from deburr_env.envs.sole_deburr import SoleDeburrEnv, yaw_window

__all__ = ["OBSERVATION_STRUCTURE", "SoleDeburrEnv", "yaw_window"]
