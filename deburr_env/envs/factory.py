"""The registered ids' entry point: :class:`~deburr_env.envs.sole_deburr.SoleDeburrEnv`, made as asked.

``gym.make(id, render_mode="human")`` wraps an env whose ``metadata`` lists ``"rgb_array"`` in
Gymnasium's ``HumanRendering`` (which needs pygame and a display) and fails only at the first
reset. A function has no ``metadata``, so ``gym.make`` passes ``render_mode`` through as given
and the env refuses ``"human"`` at once, with the way to show frames instead.
"""

from __future__ import annotations

__all__ = ["make_sole_deburr_env"]


def make_sole_deburr_env(**kwargs):
    """``SoleDeburrEnv(**kwargs)``: the entry point of every registered id."""
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    return SoleDeburrEnv(**kwargs)
