"""The cell's rigid miss, fitted from where the blade found the root: what a corrector learns in one episode.

The errors of a cell are mostly a rigid miss of the whole sole (hand–eye, plate, TCP): the
true root sits off the believed path by a planar rigid motion, a shift ``t`` [m] and a
small turn ``ω`` [rad] about the path's centre ``c``. A sample of the normal offset ``u``
[m] at which the blade held the root at path sample ``k`` (position ``p_k``, outward normal
``n_k``, tangent ``τ_k``) gives one linear equation

    u_k = n_k · (t + ω ẑ × (p_k - c)),

and the ridge least-squares solution of all samples so far (a 3 x 3 system, prior
``diag(σ²/s², σ²/s², σ²/θ²)`` for on-root scatter ``σ``, expected shift ``s`` and turn
``θ``) predicts the miss at any sample, along the normal and along the tangent:

    miss_n(k) = n_k · (t + ω ẑ × (p_k - c)),   miss_τ(k) = τ_k · (t + ω ẑ × (p_k - c)).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

__all__ = ["RigidMissFit"]


class RigidMissFit:
    """Ridge fit of a planar rigid miss to on-root normal offsets along one path.

    Args:
        T_base_burr: ``(K, 4, 4)`` burr frames of the path (x tangent, y outward normal), world [m].
        scatter_m: ``σ``, scatter of on-root offsets along a cut [m].
        shift_m: ``s``, expected size of the cell's shift [m].
        turn_rad: ``θ``, expected size of its turn [rad].
    """

    def __init__(self, T_base_burr: NDArray[np.float64], scatter_m: float = 0.2e-3, shift_m: float = 2e-3,
                 turn_rad: float = math.radians(1.0)) -> None:
        p = T_base_burr[:, :2, 3]
        self.centre = p.mean(axis=0) if len(p) else np.zeros(2)
        r = p - self.centre
        normal, tangent = T_base_burr[:, :2, 1], T_base_burr[:, :2, 0]

        def regressors(d: NDArray[np.float64]) -> NDArray[np.float64]:
            return np.c_[d, d[:, 1] * r[:, 0] - d[:, 0] * r[:, 1]]  # d · t, ω d · (ẑ × r)

        self._normal_basis = regressors(normal)
        self._tangent_basis = regressors(tangent)
        self._prior = np.diag([(scatter_m / shift_m) ** 2, (scatter_m / shift_m) ** 2, (scatter_m / turn_rad) ** 2])
        self.reset()

    def reset(self) -> None:
        """Forget every sample."""
        self._gram = np.zeros((3, 3))
        self._rhs = np.zeros(3)
        #: ``(t_x, t_y, ω)``: the fitted shift [m] and turn [rad].
        self.motion = np.zeros(3)
        #: Samples added so far.
        self.samples = 0

    def add(self, k: int, offset_m: float) -> None:
        """One on-root sample: at path sample ``k`` the root was ``offset_m`` outward of the path [m]."""
        b = self._normal_basis[k]
        self._gram += np.outer(b, b)
        self._rhs += b * offset_m
        self.motion = np.linalg.solve(self._gram + self._prior, self._rhs)
        self.samples += 1

    def normal_miss(self, k: int) -> float:
        """Predicted outward offset of the root from the path at sample ``k`` [m]."""
        return float(self._normal_basis[k] @ self.motion)

    def tangent_miss(self, k: int) -> float:
        """Predicted shift of the root along the path's tangent at sample ``k`` [m]."""
        return float(self._tangent_basis[k] @ self.motion)
