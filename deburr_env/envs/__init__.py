"""Gymnasium environments. ``import deburr_env`` registers ``SoleDeburr-v0``."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "OBSERVATION_STRUCTURE",
    "SoleDeburrEnv",
    "yaw_window",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "OBSERVATION_STRUCTURE": "observation",
    "SoleDeburrEnv": "sole_deburr",
    "yaw_window": "sole_deburr",
})
