"""The A0509's kinematics as published (URDF joint origins), independent of our MJCF.

Used to check the MJCF: the flange pose must equal the product of the URDF
joint origins and joint rotations,

.. math:: T_{base,flange}(q) = \\prod_{i=1}^{6} T_{origin,i} \\, R_z(q_i),

with exact pi/2 and d1 = 0.1555 m (``docs/a0509_kinematics.md``, joint table).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["JOINT_NAMES", "URDF_JOINT_ORIGINS", "urdf_flange_pose", "urdf_flange_poses"]

JOINT_NAMES = tuple(f"joint_{i}" for i in range(1, 7))

_HALF_PI = np.pi / 2
#: (xyz [m], rpy [rad]) of each joint origin in its parent link.
URDF_JOINT_ORIGINS = (
    ((0.0, 0.0, 0.1555), (0.0, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (0.0, -_HALF_PI, -_HALF_PI)),
    ((0.409, 0.0, 0.0), (0.0, 0.0, _HALF_PI)),
    ((0.0, -0.367, 0.0), (_HALF_PI, 0.0, 0.0)),
    ((0.0, 0.0, 0.0), (-_HALF_PI, 0.0, 0.0)),
    ((0.0, -0.124, 0.0), (_HALF_PI, 0.0, 0.0)),
)


def urdf_flange_pose(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """4x4 pose of the flange (link_6) in the base frame for joint angles ``q`` [rad]."""
    T = np.eye(4)
    for (xyz, rpy), qi in zip(URDF_JOINT_ORIGINS, q):
        A = np.eye(4)
        A[:3, :3] = Rotation.from_euler("xyz", rpy).as_matrix() @ Rotation.from_euler("z", qi).as_matrix()
        A[:3, 3] = xyz
        T = T @ A
    return T


def urdf_flange_poses(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """``(N, 4, 4)`` flange poses in the base frame for ``(N, 6)`` joint angles ``q`` [rad] (one product per joint)."""
    q = np.asarray(q, dtype=np.float64)
    T = np.broadcast_to(np.eye(4), (len(q), 4, 4)).copy()
    c, s = np.cos(q), np.sin(q)
    for i, (xyz, rpy) in enumerate(URDF_JOINT_ORIGINS):
        A = np.zeros((len(q), 4, 4))
        R0 = Rotation.from_euler("xyz", rpy).as_matrix()
        # R0 Rz(q): Rz's columns (c, s, 0), (-s, c, 0), (0, 0, 1) mixed by R0.
        A[:, :3, 0] = c[:, i, None] * R0[:, 0] + s[:, i, None] * R0[:, 1]
        A[:, :3, 1] = -s[:, i, None] * R0[:, 0] + c[:, i, None] * R0[:, 1]
        A[:, :3, 2] = R0[:, 2]
        A[:, :3, 3] = xyz
        A[:, 3, 3] = 1.0
        T = T @ A
    return T
