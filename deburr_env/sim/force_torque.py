"""The flange's 6-axis force/torque sensor, and the cutting force that the blade feels.

The cell model has MuJoCo ``force`` and ``torque`` sensors on the site ``ft_sensor``, at the
flange face, between ``link_6`` and the tool. MuJoCo reports the interaction force the tool
subtree passes to the arm, ``s = -Rᵀ (F_ext + m g - m a)`` in the site frame. Like a real
sensor with its payload set, :meth:`ForceTorqueSensor.read` removes the tool's weight (its
mass ``m`` and centre of mass from the model) and reports the external wrench on the tool,
in the sensor frame, averaged over the physics steps of one control step, plus Gaussian
noise: ``F = -s_F - Rᵀ m g``, ``τ = -s_τ - Rᵀ ((c - o) × m g)``. What is left besides the
cutting force is the tool's inertia, as on a real arm.

:meth:`ForceTorqueSensor.apply` puts a force on the ``blade`` body at a point (MuJoCo's
``xfrc_applied``, a wrench at the body's centre of mass), so the arm feels it.
"""

from __future__ import annotations

from deburr_env.sim.cutting_force import CuttingForceConfig

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["ForceTorqueSensor"]


class ForceTorqueSensor:
    """Reads the flange F/T sensor and applies forces to the blade of one cell model.

    Args:
        model: The cell model (with the ``ft_sensor`` site, ``ft_force`` / ``ft_torque`` sensors and
            the ``blade`` body).
        data: Its data.
        config: Sensor noise.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, config: CuttingForceConfig | None = None) -> None:
        self.model, self.data = model, data
        self.config = config or CuttingForceConfig()
        self._site = model.site("ft_sensor").id
        self._tool = model.site_bodyid[self._site]
        self._blade = model.body("blade").id
        self._force_adr = model.sensor_adr[model.sensor("ft_force").id]
        self._torque_adr = model.sensor_adr[model.sensor("ft_torque").id]
        self._weight = model.body_subtreemass[self._tool] * model.opt.gravity  # world [N]
        self._noise = np.zeros(6)
        self._out = np.zeros(6)
        self._moment = np.zeros(3)
        self._rng = np.random.default_rng(0)

    def reset(self, rng: np.random.Generator) -> None:
        """Start an episode: no applied force, the sensor noise drawn from ``rng``."""
        self._rng = rng
        self.data.xfrc_applied[self._blade] = 0.0

    def apply(self, force_world: NDArray[np.float64], point_world: NDArray[np.float64]) -> None:
        """Hold the force ``force_world`` [N] on the blade at ``point_world`` [m] (world frame) until changed."""
        f = self.data.xfrc_applied[self._blade]
        f[:3] = force_world
        _cross(point_world - self.data.xipos[self._blade], force_world, f[3:])

    def read(self, raw: NDArray[np.float64]) -> NDArray[np.float64]:
        """The external wrench on the tool, ``(6,)`` = (force [N], torque [N·m]), sensor frame.

        Args:
            raw: The model's sensor data for this reading (``data.sensordata``, or its mean over a
                control step); the F/T entries are picked from it.

        Returns:
            A buffer reused at every call (copy it to keep it).
        """
        d, out = self.data, self._out
        R = d.site_xmat[self._site].reshape(3, 3)
        _cross(d.subtree_com[self._tool] - d.site_xpos[self._site], self._weight, self._moment)
        out[:3] = -raw[self._force_adr:self._force_adr + 3] - R.T @ self._weight
        out[3:] = -raw[self._torque_adr:self._torque_adr + 3] - R.T @ self._moment
        cfg = self.config
        if cfg.sensor_noise_n > 0 or cfg.sensor_noise_nm > 0:
            self._rng.standard_normal(out=self._noise)
            out[:3] += cfg.sensor_noise_n * self._noise[:3]
            out[3:] += cfg.sensor_noise_nm * self._noise[3:]
        return out


def _cross(a: NDArray[np.float64], b: NDArray[np.float64], out: NDArray[np.float64]) -> None:
    """``out = a x b`` for 3-vectors (``np.cross`` costs about 100 µs a call in this loop, this 1 µs)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]
