"""End-of-episode scores against the simulator's truth, usable without the env.

Given what the cutting model measured, the true sole and its pose, the true
clamp keep-out zones and the planned cut points, :func:`episode_scores` gives
the benchmark's numbers:

| key | meaning | unit |
|---|---|---|
| ``removed_burr_fraction`` | scored burr cut off / scored burr | - |
| ``removed_burr_mm2`` | scored burr cut off | mm² |
| ``burr_mm2`` | scored burr (beyond the tolerance band) | mm² |
| ``gouge_mm2`` | sole cut deeper than the band | mm² |
| ``clamp_free_burr_mm2`` | scored burr of the burrs no clamp's keep-out zone touches | mm² |
| ``removed_clamp_free_fraction`` | the removed fraction of those burrs | - |
| ``path_error_mm`` / ``path_error_max_mm`` | planned cut points along true roots to the true outline | mm |
| ``tracking_error_mm`` / ``tracking_error_max_mm`` | TCP position error over cut steps, mean / max | mm |
| ``tracking_error_deg`` | TCP orientation error over cut steps, mean | deg |

Path errors are in-plane distances (mean / max); tracking errors compare the
TCP with its target after each control step.
"""

from __future__ import annotations

from deburr_env.geometry.burrs import arclength_mm, points_on_outline
from deburr_env.geometry.polygon import resample_closed
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.sim.cutting import CuttingScores

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["SCORE_KEYS", "clamp_free_burrs", "episode_scores", "path_errors_mm"]

#: The keys :func:`episode_scores` returns, in the order of the module table.
SCORE_KEYS = ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2", "clamp_free_burr_mm2",
              "removed_clamp_free_fraction", "path_error_mm", "path_error_max_mm", "tracking_error_mm",
              "tracking_error_max_mm", "tracking_error_deg")


def _sole_xy_mm(points_world_m: NDArray[np.float64], T_world_sole: NDArray[np.float64]) -> NDArray[np.float64]:
    return ((points_world_m - T_world_sole[:3, 3]) @ T_world_sole[:3, :3])[:, :2] * 1e3


def path_errors_mm(cut_points_m: NDArray[np.float64], workpiece: Workpiece,
                   T_world_sole: NDArray[np.float64]) -> NDArray[np.float64]:
    """In-plane distance [mm] to the true outline of each planned cut point that lies along a true burr root.

    Args:
        cut_points_m: ``(C, 3)`` planned TCP positions of the cut samples, world frame [m].
        workpiece: The true sole.
        T_world_sole: True 4x4 pose of the sole frame [m].
    """
    if len(cut_points_m) == 0 or not workpiece.burrs:
        return np.zeros(0)
    sole_mm = _sole_xy_mm(cut_points_m, T_world_sole)
    dense = resample_closed(workpiece.nominal_mm, 20_000)
    d, i = cKDTree(dense).query(sole_mm)
    perimeter = float(arclength_mm(workpiece.nominal_mm)[-1])
    s = i * perimeter / len(dense)
    on_root = np.zeros(len(s), bool)
    for b in workpiece.burrs:
        on_root |= np.mod(s - b.s0_mm, perimeter) <= b.s1_mm - b.s0_mm
    return d[on_root]


def clamp_free_burrs(workpiece: Workpiece, T_world_sole: NDArray[np.float64],
                     keep_out: tuple[tuple[float, float, float], ...]) -> NDArray[np.bool_]:
    """``(n_burrs,)``: burrs whose whole root lies outside every keep-out circle ``(x, y, r)`` [m, world]."""
    free = np.ones(len(workpiece.burrs), bool)
    for k, b in enumerate(workpiece.burrs):
        p, _ = points_on_outline(workpiece.nominal_mm, np.linspace(b.s0_mm, b.s1_mm, 50))
        xy = (np.c_[p * 1e-3, np.zeros(len(p))] @ T_world_sole[:3, :3].T + T_world_sole[:3, 3])[:, :2]
        for x, y, r in keep_out:
            free[k] &= bool(np.all(np.hypot(xy[:, 0] - x, xy[:, 1] - y) > r))
    return free


def _mean_max(x: list[float] | NDArray[np.float64]) -> tuple[float, float]:
    return (float(np.mean(x)), float(np.max(x))) if len(x) else (0.0, 0.0)


def episode_scores(cut: CuttingScores, workpiece: Workpiece, T_world_sole: NDArray[np.float64],
                   keep_out: tuple[tuple[float, float, float], ...], cut_points_m: NDArray[np.float64],
                   tracking_mm: list[float], tracking_deg: list[float],
                   path_errors: NDArray[np.float64] | None = None) -> dict[str, float]:
    """The scores of the module table, as a dict keyed by :data:`SCORE_KEYS`.

    Args:
        cut: The cutting model's scores at the end of the episode.
        workpiece: The true sole.
        T_world_sole: True 4x4 pose of the sole frame [m].
        keep_out: True clamp keep-out circles ``(x, y, r)`` [m, world].
        cut_points_m: ``(C, 3)`` planned cut points [m, world].
        tracking_mm: TCP position error of each cut step [mm].
        tracking_deg: TCP orientation error of each cut step [deg].
        path_errors: The path errors [mm] when they come from several poses of the sole (a second
            clamping: :func:`path_errors_mm` of each pass, concatenated); None computes them from
            ``cut_points_m`` and ``T_world_sole``.
    """
    free = clamp_free_burrs(workpiece, T_world_sole, keep_out)
    free_mm2 = float(cut.per_burr_mm2[free].sum())
    if path_errors is None:
        path_errors = path_errors_mm(cut_points_m, workpiece, T_world_sole)
    pe_mean, pe_max = _mean_max(path_errors)
    tr_mean, tr_max = _mean_max(tracking_mm)
    return {
        "removed_burr_fraction": cut.removed_fraction, "removed_burr_mm2": cut.removed_mm2,
        "burr_mm2": cut.scored_burr_mm2, "gouge_mm2": cut.gouge_mm2, "clamp_free_burr_mm2": free_mm2,
        "removed_clamp_free_fraction": float(cut.per_burr_removed_mm2[free].sum() / free_mm2) if free_mm2 else 1.0,
        "path_error_mm": pe_mean, "path_error_max_mm": pe_max,
        "tracking_error_mm": tr_mean, "tracking_error_max_mm": tr_max,
        "tracking_error_deg": float(np.mean(tracking_deg)) if len(tracking_deg) else 0.0,
    }
