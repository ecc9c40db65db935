"""Pose metrics of the 6-D pose literature (Hinterstoisser et al., ACCV 2012; as EfficientPose evaluates).

For a model's points ``x`` (tool frame) and poses ``(R, t)`` (true) and ``(R', t')`` (estimated):

- ADD = mean over x of ``|(R x + t) - (R' x + t')|``;
- ADD-S = mean over x of ``min over y |(R x + t) - (R' y + t')|`` (the closest estimated point:
  symmetric objects, here the handle's body of revolution, are not charged for turns that
  look the same);
- a pose is correct when the value is at most 10 % of the model's diameter.

Also the rotation error (geodesic angle of ``R'^T R``) and the translation error ``|t' - t|``.
"""

from __future__ import annotations

from deburr_env.lfd.hand_tool import DIAMETER_M, MODEL_POINTS_TOOL

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["ADD_S_THRESHOLD_M", "add", "add_s", "rotation_error_deg", "translation_error_m"]

#: A pose counts as correct when its ADD(-S) is at most this [m]: 10 % of the tool's diameter.
ADD_S_THRESHOLD_M = 0.1 * DIAMETER_M


def _apply(T: NDArray[np.float64], points: NDArray[np.float64]) -> NDArray[np.float64]:
    return points @ T[:3, :3].T + T[:3, 3]


def add(T_true: NDArray[np.float64], T_est: NDArray[np.float64], points: NDArray[np.float64] = MODEL_POINTS_TOOL
        ) -> float:
    """ADD [m] of one pose (4x4 each, same frame)."""
    return float(np.linalg.norm(_apply(T_true, points) - _apply(T_est, points), axis=1).mean())


def add_s(T_true: NDArray[np.float64], T_est: NDArray[np.float64], points: NDArray[np.float64] = MODEL_POINTS_TOOL
          ) -> float:
    """ADD-S [m] of one pose: each true model point to the closest estimated one."""
    d, _ = cKDTree(_apply(T_est, points)).query(_apply(T_true, points))
    return float(np.mean(d))


def rotation_error_deg(R_true: NDArray[np.float64], R_est: NDArray[np.float64]) -> float:
    """Geodesic angle between two rotations [deg]."""
    c = (np.trace(R_est.T @ R_true) - 1.0) / 2.0
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def translation_error_m(T_true: NDArray[np.float64], T_est: NDArray[np.float64]) -> float:
    """Distance between the two poses' origins [m]."""
    return float(np.linalg.norm(T_true[:3, 3] - T_est[:3, 3]))
