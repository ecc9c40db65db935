"""Burr local frames (thesis §6.2): the frame the tool orientation T' is expressed in.

The burr frame at an outline point has columns [tangent, normal, z]: normal
out of the sole, z up, so for a counter-clockwise outline the tangent runs
clockwise (seen from above) and the frame is right-handed.
"""

from __future__ import annotations

from deburr_env.geometry.burrs import points_on_outline

import numpy as np
from numpy.typing import NDArray

__all__ = ["burr_frames_sole"]


def burr_frames_sole(outline_mm: NDArray[np.float64], s_mm: NDArray[np.float64], z_mm: float) -> NDArray:
    """4x4 burr frames ``(N, 4, 4)`` in the sole frame at arclengths ``s_mm`` and height ``z_mm`` [m]."""
    p, n = points_on_outline(outline_mm, np.asarray(s_mm, dtype=np.float64))
    t = np.c_[n[:, 1], -n[:, 0]]  # clockwise tangent: the counter-clockwise one reversed
    T = np.zeros((len(p), 4, 4))
    T[:, :2, 0] = t
    T[:, :2, 1] = n
    T[:, 2, 2] = 1.0
    T[:, :2, 3] = p * 1e-3
    T[:, 2, 3] = z_mm * 1e-3
    T[:, 3, 3] = 1.0
    return T
