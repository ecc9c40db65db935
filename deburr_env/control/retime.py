"""Slow a path down where the arm's joints could not follow it: time scaling at the joint speed limits.

A path is sampled once per control period. Where the joints need more than a
fraction ``f`` of their speed limits between two samples (the wrist turning fast
near its singularity, q5 near zero), the servos lag and the TCP leaves the path.
:func:`retime_path` splits each such interval into ``m = ceil(ρ)`` sub-steps, where
``ρ = max_j |Δq_j| / (f · v_max,j · dt)``: positions are interpolated linearly and
orientations by slerp, so the tool moves along the same curve, only slower there.
Cut samples keep their segment, so a slower cut is still scored as a cut.
"""

from __future__ import annotations

from deburr_env.control.ik import A0509_JOINT_SPEED_RAD_S
from deburr_env.planning.toolpath import ToolPath

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation, Slerp

__all__ = ["retime_path"]


def _resample(T: NDArray[np.float64], u: NDArray[np.float64]) -> NDArray[np.float64]:
    """Poses ``(K, 4, 4)`` at fractional sample indices ``u`` (linear positions, slerped rotations)."""
    k = np.arange(len(T), dtype=np.float64)
    out = np.zeros((len(u), 4, 4))
    out[:, :3, :3] = Slerp(k, Rotation.from_matrix(T[:, :3, :3]))(u).as_matrix()
    for axis in range(3):
        out[:, axis, 3] = np.interp(u, k, T[:, axis, 3])
    out[:, 3, 3] = 1.0
    return out


def retime_path(path: ToolPath, q: NDArray[np.float64], q_start: NDArray[np.float64],
                max_speed_fraction: float) -> ToolPath:
    """``path`` with more samples wherever its joints ``q`` ``(K, 6)`` [rad] move faster than allowed.

    Args:
        path: The path.
        q: Its joint angles (``PathCheck.q``).
        q_start: The arm's configuration before the first sample [rad].
        max_speed_fraction: Allowed fraction of the A0509's joint speed limits.

    Returns:
        The same path where it was slow enough; elsewhere the same poses, with interpolated
        poses between them. The first sample is kept as it is.
    """
    vmax = np.asarray(A0509_JOINT_SPEED_RAD_S)
    steps = np.abs(np.diff(np.vstack([np.asarray(q_start)[:6], q]), axis=0))
    ratio = (steps / (max_speed_fraction * vmax * path.dt)).max(axis=1)
    m = np.maximum(np.ceil(ratio - 1e-9), 1).astype(np.int64)
    m[0] = 1  # nothing before the first sample to interpolate from
    if np.all(m == 1):
        return path
    ends = np.repeat(np.arange(len(path)), m)
    within = np.arange(len(ends)) - np.repeat(np.cumsum(m) - m, m) + 1
    u = ends - 1 + within / np.repeat(m, m)
    u[0] = 0.0
    return ToolPath(_resample(path.T_base_tcp, u), _resample(path.T_base_burr, u), path.segment[ends].copy(),
                    path.stroke[ends].copy(), path.dt, path.speed_mm_s)
