"""Where to cut, in the robot base frame: from simulator truth (oracle) or from the perception stages."""

from __future__ import annotations

from typing import TYPE_CHECKING

from deburr_env.geometry.burrs import arclength_mm
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.planning.clockwise import CutTargets
from deburr_env.sim.camera import CameraIntrinsics, backproject_to_plane

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # planning needs no perception module at run time
    from deburr_env.perception.burr_regions import BurrDetection

__all__ = ["CLAMP_CLEARANCE_M", "clamp_keep_out", "targets_as_seen", "targets_from_detection", "targets_from_workpiece"]

#: Room kept between the TCP and a clamp's outer edge [m]: the handle sits 12 mm off the TCP, 6 mm thick.
CLAMP_CLEARANCE_M = 0.020


def clamp_keep_out(centres_xy: NDArray[np.float64], outer_radius: float,
                   clearance: float = CLAMP_CLEARANCE_M) -> tuple[tuple[float, float, float], ...]:
    """Keep-out circles ``(x, y, r)`` [m] around clamp centres ``(C, 2)`` [m].

    A ring clamp sits on the sole's edge; the blade cuts at the parting line
    below it and the tool would hit the ring, so no cut is planned there.
    """
    r = float(outer_radius + clearance)
    return tuple((float(x), float(y), r) for x, y in np.asarray(centres_xy, dtype=np.float64).reshape(-1, 2))


def keep_out_from_mask(clamps: NDArray[np.bool_], intrinsics: CameraIntrinsics, T_world_cam: NDArray[np.float64],
                       z_ring: float, clearance: float = CLAMP_CLEARANCE_M, min_area_px: int = 30
                       ) -> tuple[tuple[float, float, float], ...]:
    """Keep-out circles from a segmented clamp mask: each component's enclosing circle, cast to ``z_ring``."""
    import cv2

    n, comp, stats, _ = cv2.connectedComponentsWithStats(np.ascontiguousarray(clamps).view(np.uint8))
    out = []
    for k in range(1, n):
        if stats[k, cv2.CC_STAT_AREA] < min_area_px:
            continue
        ys, xs = np.nonzero(comp == k)
        (cx, cy), r_px = cv2.minEnclosingCircle(np.c_[xs, ys].astype(np.float32))
        pts = backproject_to_plane(intrinsics, T_world_cam, np.array([[cx + 0.5, cy + 0.5],
                                                                       [cx + 0.5 + r_px + 0.5, cy + 0.5]]), z_ring)
        out.append((float(pts[0, 0]), float(pts[0, 1]), float(np.linalg.norm(pts[1] - pts[0]) + clearance)))
    return tuple(out)


def targets_from_workpiece(workpiece: Workpiece, T_world_sole: NDArray[np.float64],
                           keep_out: tuple[tuple[float, float, float], ...] = ()) -> CutTargets:
    """Oracle targets: the true nominal outline and the true burr roots, in the base frame."""
    nom = workpiece.nominal_mm  # counter-clockwise, sole frame [mm]
    n = len(nom)
    world = (np.c_[nom * 1e-3, np.zeros(n)] @ T_world_sole[:3, :3].T + T_world_sole[:3, 3])[:, :2]
    s = arclength_mm(nom)
    perimeter = float(s[-1])
    roots = []
    for b in workpiece.burrs:
        i0 = int(np.searchsorted(s[:-1], np.mod(b.s0_mm, perimeter))) % n
        i1 = (int(np.searchsorted(s[:-1], np.mod(b.s1_mm, perimeter), side="right")) - 1) % n
        # Reversing the outline makes it clockwise: index i becomes n - 1 - i and the ends swap.
        roots.append((n - 1 - i1, n - 1 - i0))
    z_cut = float(T_world_sole[2, 3] + workpiece.parting_z_mm * 1e-3)
    return CutTargets(np.ascontiguousarray(world[::-1]), tuple(roots), z_cut, keep_out)


def targets_as_seen(targets: CutTargets, seen, z_true: float, z_believed: float) -> CutTargets:
    """``targets`` (true, in the base frame) moved to where the cell believes they are.

    ``seen(points, z)`` maps true points ``(N, 3)`` [m] to believed ones on the plane ``z``
    (:func:`~deburr_env.sim.cell_errors.belief_map`); the outline is seen at the true cut height
    ``z_true`` and read at the believed one ``z_believed``, the clamps likewise.
    """
    c = targets.contour_xy
    xy = seen(np.c_[c, np.full(len(c), z_true)], z_believed)[:, :2]
    keep = []
    if targets.keep_out:
        k = np.array(targets.keep_out)
        centres = seen(np.c_[k[:, :2], np.full(len(k), z_true)], z_believed)[:, :2]
        keep = [(float(x), float(y), float(r)) for (x, y), r in zip(centres, k[:, 2])]
    return CutTargets(np.ascontiguousarray(xy), targets.roots, z_believed, tuple(keep))


def targets_from_detection(contour_px: NDArray[np.float64], detection: BurrDetection,
                           intrinsics: CameraIntrinsics, T_world_cam: NDArray[np.float64],
                           z_top: float, z_cut: float,
                           keep_out: tuple[tuple[float, float, float], ...] = ()) -> CutTargets:
    """Pipeline targets: the fitted top-face contour cast onto the top plane, roots from the detected burrs.

    The silhouette shows the sole's top face, so its pixels meet their rays at
    ``z_top`` (eq. 6.1-6.2 with that depth); the walls are vertical, so these
    x, y hold at the cutting height ``z_cut`` too.
    """
    world = backproject_to_plane(intrinsics, T_world_cam, contour_px, z_top)[:, :2]
    roots = tuple((int(b.root_idx[0]), int(b.root_idx[-1])) for b in detection.burrs if len(b.root_idx) >= 2)
    return CutTargets(np.ascontiguousarray(world), roots, float(z_cut), keep_out)
