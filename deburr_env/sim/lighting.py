"""Lighting conditions of the thesis' dataset (standard / brighter / darker) and exposure."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

from deburr_env.exceptions import ConfigError

import mujoco
import numpy as np

__all__ = ["LEVEL_GAIN", "Lighting", "LightingBase"]

LightingLevel = Literal["standard", "brighter", "darker"]

#: Light gain of each level relative to standard; brighter and darker mimic the
#: thesis' exposure changes, strong enough to break a fixed global threshold.
LEVEL_GAIN: dict[str, float] = {"standard": 1.0, "brighter": 2.6, "darker": 0.35}


@dataclass(frozen=True)
class Lighting:
    """A lighting condition: a named level times a continuous exposure.

    Attributes:
        level: ``"standard"``, ``"brighter"`` or ``"darker"``.
        exposure: Extra multiplicative gain on every light, in [0.1, 5].
    """

    level: LightingLevel = "standard"
    exposure: float = 1.0

    def __post_init__(self) -> None:
        if self.level not in LEVEL_GAIN:
            raise ConfigError(f"lighting level {self.level!r} is not one of {sorted(LEVEL_GAIN)}")
        if not (math.isfinite(self.exposure) and 0.1 <= self.exposure <= 5.0):
            raise ConfigError(f"exposure={self.exposure} must be a finite number in [0.1, 5]")

    @property
    def gain(self) -> float:
        """Total gain applied to the lights."""
        return LEVEL_GAIN[self.level] * self.exposure


class LightingBase:
    """The model's light colours at gain 1, so a condition is applied in place and undone exactly."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self._diffuse = model.light_diffuse.copy()
        self._ambient = model.light_ambient.copy()
        self._specular = model.light_specular.copy()
        head = model.vis.headlight
        self._head = (np.array(head.ambient), np.array(head.diffuse), np.array(head.specular))

    def apply(self, model: mujoco.MjModel, lighting: Lighting) -> None:
        """Scale every light of ``model`` by ``lighting.gain`` (no recompile, no allocation of models)."""
        g = lighting.gain
        model.light_diffuse[:] = self._diffuse * g
        model.light_ambient[:] = self._ambient * g
        model.light_specular[:] = self._specular * g
        head = model.vis.headlight
        head.ambient = self._head[0] * g
        head.diffuse = self._head[1] * g
        head.specular = self._head[2] * g
