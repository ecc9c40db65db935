"""Where the sole lies on the fixture: random position and yaw, always in view and in reach."""

from __future__ import annotations

import math
from dataclasses import dataclass

from deburr_env.exceptions import ReachError, ViewError
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.sim.camera import CameraIntrinsics, project_points

import numpy as np
from numpy.typing import NDArray

__all__ = ["Placement", "ReachModel", "check_placement", "sample_placement", "workpiece_points_world"]


@dataclass(frozen=True)
class Placement:
    """Pose of the sole frame on the fixture plate (world frame).

    Attributes:
        x: Sole-frame origin x [m].
        y: Sole-frame origin y [m].
        yaw: Rotation of the sole frame about world z [rad].
    """

    x: float
    y: float
    yaw: float

    def T_world_sole(self, z: float) -> NDArray[np.float64]:
        """4x4 pose of the sole frame, its bottom face at height ``z`` [m]."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        T = np.eye(4)
        T[:2, :2] = [[c, -s], [s, c]]
        T[:3, 3] = [self.x, self.y, z]
        return T

    @property
    def quat(self) -> NDArray[np.float64]:
        """Orientation as a MuJoCo quaternion (w, x, y, z)."""
        return np.array([math.cos(self.yaw / 2.0), 0.0, 0.0, math.sin(self.yaw / 2.0)])


@dataclass(frozen=True)
class ReachModel:
    """A conservative reach test for cutting with the tool about vertical.

    The wrist centre sits ``tool_length + d6`` above the cut point; it must lie
    within ``a2 + d4 - margin`` of the shoulder and at least ``min_radius``
    from the J1 axis (away from the base singularity).

    Attributes:
        shoulder: Shoulder (J2 axis) position [m].
        arm_length: a2 + d4 of the A0509 [m].
        tool_length: Flange to TCP along z [m].
        d6: Wrist centre to flange [m].
        margin: Kept from full stretch, for tilted tool orientations [m].
        min_radius: Minimum horizontal distance of the wrist from J1 [m].
    """

    shoulder: tuple[float, float, float] = (0.0, 0.0, 0.1555)
    arm_length: float = 0.409 + 0.367
    tool_length: float = 0.166
    d6: float = 0.124
    margin: float = 0.04
    min_radius: float = 0.2

    def unreachable(self, pts_world: NDArray[np.float64]) -> NDArray[np.bool_]:
        """Mask of the points ``(N, 3)`` [m] that the tool tip cannot reach."""
        wrist = pts_world + np.array([0.0, 0.0, self.tool_length + self.d6])
        dist = np.linalg.norm(wrist - np.asarray(self.shoulder), axis=1)
        radius = np.linalg.norm(wrist[:, :2], axis=1)
        return (dist > self.arm_length - self.margin) | (radius < self.min_radius)


def workpiece_points_world(workpiece: Workpiece, T_world_sole: NDArray[np.float64]) -> NDArray[np.float64]:
    """Outline and burr vertices at the bottom and top of the sole, in the world ``(M, 3)`` [m]."""
    xy = np.vstack([workpiece.nominal_mm, *workpiece.burr_polygons_mm]) * 1e-3
    top = workpiece.thickness_mm * 1e-3
    pts = np.vstack([np.c_[xy, np.zeros(len(xy))], np.c_[xy, np.full(len(xy), top)]])
    return pts @ T_world_sole[:3, :3].T + T_world_sole[:3, 3]


def check_placement(
    workpiece: Workpiece,
    placement: Placement,
    *,
    plate_z: float,
    intrinsics: CameraIntrinsics,
    T_world_cam: NDArray[np.float64],
    reach: ReachModel | None = None,
    margin_px: float = 8.0,
) -> None:
    """Raise :class:`ViewError` or :class:`ReachError` if the placement is not usable."""
    T = placement.T_world_sole(plate_z)
    pts = workpiece_points_world(workpiece, T)
    uv = project_points(intrinsics, T_world_cam, pts)
    lo, hi = margin_px, np.array([intrinsics.width, intrinsics.height]) - margin_px
    outside = ~np.all((uv >= lo) & (uv <= hi), axis=1)
    if outside.any():
        raise ViewError(
            f"{int(outside.sum())} of {len(uv)} sole points leave the home view "
            f"(margin {margin_px} px) at x={placement.x:.3f} m, y={placement.y:.3f} m, "
            f"yaw={math.degrees(placement.yaw):.1f} deg; move the sole toward the image centre"
        )
    far = (reach or ReachModel()).unreachable(pts[: len(pts) // 2])
    if far.any():
        raise ReachError(
            f"{int(far.sum())} outline points are out of the A0509's reach at x={placement.x:.3f} m, "
            f"y={placement.y:.3f} m; place the sole closer to the robot"
        )


def sample_placement(
    workpiece: Workpiece,
    rng: np.random.Generator,
    *,
    centre: tuple[float, float],
    plate_z: float,
    intrinsics: CameraIntrinsics,
    T_world_cam: NDArray[np.float64],
    max_offset: float = 0.08,
    max_tries: int = 200,
    reach: ReachModel | None = None,
) -> Placement:
    """Draw a placement: yaw uniform on [0, 2 pi), offset uniform within ``max_offset`` [m].

    Offsets shrink as draws fail, so a long sole still finds a pose; raises
    :class:`ViewError` (or :class:`ReachError`) when none of ``max_tries`` fits.
    """
    last: Exception | None = None
    for k in range(max_tries):
        shrink = 1.0 - k / max_tries
        yaw = float(rng.uniform(0.0, 2.0 * math.pi))
        dx, dy = rng.uniform(-max_offset, max_offset, 2) * shrink
        cand = Placement(centre[0] + float(dx), centre[1] + float(dy), yaw)
        try:
            check_placement(workpiece, cand, plate_z=plate_z, intrinsics=intrinsics,
                            T_world_cam=T_world_cam, reach=reach)
            return cand
        except (ViewError, ReachError) as exc:
            last = exc
    assert last is not None
    raise type(last)(f"no placement found in {max_tries} draws; last: {last}")
