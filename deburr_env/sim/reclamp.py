"""The second clamping: release the sole, clamp it where no burr is left, and let it shift a little.

After the first lap the burr under the four ring clamps is still on the sole: the tool cannot
cut within a ring's keep-out zone. A cell then releases the fixture and clamps again. Here:

1. :func:`remaining_burrs` turns what the cutting model left into burrs: each run of outline
   columns with burr still on them, with the burr's own width profile there.
2. :func:`reclamp_centres_mm` places the four clamps again by the first clamping's rule (as an
   operator places them: :func:`~deburr_env.sim.scene.place_clamps`), now scored by the burr left
   inside each candidate's keep-out circle: each clamp slides along the outline from its extreme
   point to where it covers the least. When they still cover burr left, the clamps may slide
   farther from their extremes (:data:`RECLAMP_SEARCH_MM`), as an operator would to free the last
   burr; :func:`burr_under_clamps_mm2` measures what they cover.
3. Releasing and clamping again moves the sole: :func:`shifted_placement` draws the shift, a
   Gaussian in x, y (``shift_mm`` rms each) and yaw (``yaw_deg`` rms). The defaults, 1 mm and
   0.5°, are a guess at a plain plate without locating pins (no source); a fixture with pins
   repeats better, a user may set 0.

The first plan cannot be reused: the sole is not where it was, so the planner looks again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from deburr_env.geometry.burrs import Burr, burr_from_profile
from deburr_env.geometry.polygon import outward_normals
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.planning.targets import clamp_keep_out
from deburr_env.sim.cell import CellLayout
from deburr_env.sim.cutting import CuttingModel
from deburr_env.sim.placement import Placement
from deburr_env.sim.scene import place_clamps
from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

__all__ = ["RECLAMP_SEARCH_MM", "ReclampConfig", "burr_under_clamps_mm2", "reclamp_centres_mm", "remaining_burrs",
           "shifted_placement"]

#: How far each clamp may slide from its extreme point, tried in turn until no burr left is covered [mm]
#: (the first is the first clamping's range).
RECLAMP_SEARCH_MM = (170.0, 250.0, 340.0)


@dataclass(frozen=True)
class ReclampConfig:
    """How the second clamping goes.

    Attributes:
        shift_mm: Rms of the sole's shift along each of world x and y when clamped again [mm].
        yaw_deg: Rms of its turn about world z [deg].
        min_left_mm2: Burr left under the first clamps below which no second clamping happens [mm²].
    """

    shift_mm: float = 1.0
    yaw_deg: float = 0.5
    min_left_mm2: float = 1.0

    def __post_init__(self) -> None:
        check_ranges(self, {"shift_mm": (0.0, 20.0), "yaw_deg": (0.0, 10.0), "min_left_mm2": (0.0, 1e4)})


def remaining_burrs(workpiece: Workpiece, cutting: CuttingModel, min_mm2: float = 0.05) -> tuple[Burr, ...]:
    """The burr still on the sole, as burrs: one per run of columns with more than ``min_mm2`` left [mm²].

    Each keeps its parent burr's width profile and thickness over its own stretch, so the truth of the
    second look (masks, roots) is the first one's, less what was cut.
    """
    left = cutting.burr_left_mm2() > min_mm2
    out = []
    ds = float(cutting.s_mm[1] - cutting.s_mm[0])
    for k, b in enumerate(workpiece.burrs):
        cols = np.nonzero(left & (cutting.burr_of == k))[0]
        if len(cols) == 0:
            continue
        # Unwrap the columns' arclengths onto the burr's own [s0, s1] (it may wrap past the perimeter).
        s = b.s0_mm + np.mod(cutting.s_mm[cols] - b.s0_mm, workpiece.perimeter_mm)
        s = np.sort(s)
        breaks = np.nonzero(np.diff(s) > 1.5 * ds)[0]
        for run in np.split(s, breaks + 1):
            s0, s1 = max(run[0] - ds / 2, b.s0_mm), min(run[-1] + ds / 2, b.s1_mm)
            if s1 - s0 < ds:
                continue
            inner = b.profile_s_mm[(b.profile_s_mm > s0) & (b.profile_s_mm < s1)]
            prof_s = np.r_[s0, inner, s1]
            prof_w = np.interp(prof_s, b.profile_s_mm, b.profile_w_mm)
            burr = burr_from_profile(workpiece.nominal_mm, prof_s, prof_w, b.thickness_mm)
            if burr is not None:
                out.append(burr)
    return tuple(sorted(out, key=lambda r: r.s0_mm))


def burr_under_clamps_mm2(workpiece: Workpiece, cutting: CuttingModel, T_world_sole: NDArray[np.float64],
                          keep_out: tuple[tuple[float, float, float], ...]) -> float:
    """Scored burr left [mm²] in the columns whose outline point lies in a keep-out circle ``(x, y, r)`` [m, world]."""
    xy = (np.c_[cutting.P * 1e-3, np.zeros(len(cutting.P))] @ T_world_sole[:3, :3].T + T_world_sole[:3, 3])[:, :2]
    under = np.zeros(len(xy), bool)
    for x, y, r in keep_out:
        under |= np.hypot(xy[:, 0] - x, xy[:, 1] - y) <= r
    return float(cutting.burr_left_mm2()[under].sum())


def reclamp_centres_mm(workpiece: Workpiece, cutting: CuttingModel, layout: CellLayout) -> NDArray[np.float64]:
    """Clamp centres ``(4, 2)`` [mm, sole frame] for the second clamping: over the burr the cutting model left.

    Each outline vertex is scored by the burr left inside the keep-out circle a clamp there would have
    (the planner's: the ring's outer radius and the tool's clearance), and the clamps are placed by the
    first clamping's rule (:func:`~deburr_env.sim.scene.place_clamps`) on that score, sliding up to each
    of :data:`RECLAMP_SEARCH_MM` in turn until they cover none.
    """
    pts = workpiece.nominal_mm
    centres = pts + layout.clamp_outset * 1e3 * outward_normals(pts)
    r_mm = 1e3 * clamp_keep_out(np.zeros((1, 2)), layout.clamp_major_radius + layout.clamp_minor_radius)[0][2]
    left = cutting.burr_left_mm2()
    has = left > 0
    if not has.any():
        return centres[place_clamps(pts, np.zeros(len(pts)), RECLAMP_SEARCH_MM[0])]
    near = cKDTree(cutting.P[has]).query_ball_point(centres, r_mm)
    cost = np.array([left[has][i].sum() for i in near])
    best, best_cost = None, np.inf
    for search in RECLAMP_SEARCH_MM:
        idx = place_clamps(pts, cost, search)
        covered = float(cost[idx].sum())
        if covered < best_cost:
            best, best_cost = idx, covered
        if covered == 0.0:
            break
    return centres[best]


def shifted_placement(placement: Placement, rng: np.random.Generator, config: ReclampConfig) -> Placement:
    """Where the sole lies after it is released and clamped again (see the module docstring)."""
    dx, dy = rng.normal(0.0, config.shift_mm * 1e-3, 2)
    dyaw = rng.normal(0.0, math.radians(config.yaw_deg))
    return Placement(placement.x + float(dx), placement.y + float(dy), placement.yaw + float(dyaw))
