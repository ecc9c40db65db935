"""The simulated expert's strokes: the demonstrated orientation R_final along each true burr root.

A stroke runs clockwise over one burr, from 3 mm before it to 3 mm after it,
one sample every ``step_mm`` (0.2 mm: 20 mm/s at 100 Hz). The blade's edge
runs from the tip (the TCP) ``edge_mm`` along −x_tcp to its heel, as in
``assets/deburr_blade``.
"""

from __future__ import annotations

from deburr_env.geometry.frames import burr_frames_sole
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.planning.orientation import R_FINAL

import numpy as np
from numpy.typing import NDArray

__all__ = ["EDGE_MM", "STEP_MM", "expert_burr_frames", "expert_edges"]

#: Spacing of the expert's samples along the root [mm].
STEP_MM = 0.2
#: Blade edge length, tip to heel [mm] (site ``blade_heel`` of the tool).
EDGE_MM = 10.0


def _stroke_s_mm(wp: Workpiece, burr_index: int, step_mm: float) -> NDArray[np.float64]:
    """Arclengths of a clockwise stroke over one burr (s decreases: the outline runs counter-clockwise)."""
    b = wp.burrs[burr_index]
    return np.arange(b.s1_mm + 3.0, b.s0_mm - 3.0, -step_mm)


def expert_burr_frames(wp: Workpiece, burr_index: int, step_mm: float = STEP_MM) -> NDArray[np.float64]:
    """Burr frames ``(S, 4, 4)`` in the sole frame [m] along the stroke over burr ``burr_index``."""
    return burr_frames_sole(wp.nominal_mm, _stroke_s_mm(wp, burr_index, step_mm), wp.parting_z_mm)


def expert_edges(wp: Workpiece, burr_index: int, step_mm: float = STEP_MM) -> NDArray[np.float64]:
    """Blade (tip, heel) in the sole frame [m], ``(S, 2, 3)``, along one burr's root with R_final."""
    T = expert_burr_frames(wp, burr_index, step_mm)
    R_tcp = T[:, :3, :3] @ R_FINAL
    tip = T[:, :3, 3]
    heel = tip - EDGE_MM * 1e-3 * R_tcp[:, :, 0]
    return np.stack([tip, heel], axis=1)
