"""Gymnasium environments. ``import deburr_env`` registers ``SoleDeburr-v0``."""

from deburr_env.envs.sole_deburr import EpisodeMasks, SoleDeburrEnv

__all__ = ["EpisodeMasks", "SoleDeburrEnv"]
