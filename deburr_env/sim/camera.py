"""Pinhole model of the wrist camera (RealSense D435i colour stream).

Image coordinates ``pts_px`` are continuous: pixel (row r, column c) covers
[c, c + 1) x [r, r + 1), so its centre is (c + 0.5, r + 0.5) and the
principal point (320, 240) is the image centre. Camera frames follow OpenCV:
x right, y down, z forward (thesis Fig. 6.6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from deburr_env.exceptions import ConfigError

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["CameraIntrinsics", "T_world_cam_from_data", "backproject_to_plane", "depth_ratio", "project_points"]


@dataclass(frozen=True)
class CameraIntrinsics:
    """Intrinsics of an ideal pinhole camera (no distortion).

    Attributes:
        width: Image width [px].
        height: Image height [px].
        fx: Focal length along x [px].
        fy: Focal length along y [px]; MuJoCo renders square pixels, fx == fy.
    """

    width: int = 640
    height: int = 480
    fx: float = 615.0
    fy: float = 615.0

    def __post_init__(self) -> None:
        if self.width <= 0 or self.height <= 0:
            raise ConfigError(f"image size must be positive, got {self.width}x{self.height}")
        if not (self.fx > 0 and self.fx == self.fy):
            raise ConfigError(f"need fx == fy > 0 (MuJoCo has square pixels), got fx={self.fx}, fy={self.fy}")

    @property
    def cx(self) -> float:
        """Principal point x [px]: the image centre."""
        return self.width / 2.0

    @property
    def cy(self) -> float:
        """Principal point y [px]: the image centre."""
        return self.height / 2.0

    @property
    def fovy_deg(self) -> float:
        """Vertical field of view [deg], MuJoCo's ``fovy``."""
        return math.degrees(2.0 * math.atan(self.height / (2.0 * self.fy)))

    @property
    def K(self) -> NDArray[np.float64]:
        """3x3 camera matrix."""
        return np.array([[self.fx, 0.0, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])


def project_points(
    intrinsics: CameraIntrinsics, T_world_cam: NDArray[np.float64], pts_world: NDArray[np.float64]
) -> NDArray[np.float64]:
    """Project world points ``(N, 3)`` [m] to ``(N, 2)`` image points [px].

    ``T_world_cam`` is the 4x4 pose of the OpenCV camera frame in the world.
    Points behind the camera come back as nan.
    """
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    p_cam = (np.asarray(pts_world, dtype=np.float64) - t) @ R
    z = p_cam[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = intrinsics.fx * p_cam[:, 0] / z + intrinsics.cx
        v = intrinsics.fy * p_cam[:, 1] / z + intrinsics.cy
    out = np.c_[u, v]
    out[z <= 0] = np.nan
    return out


def T_world_cam_from_data(model: mujoco.MjModel, data: mujoco.MjData, camera: str) -> NDArray[np.float64]:
    """Pose of a MuJoCo camera as an OpenCV camera frame in the world, 4x4 [m].

    MuJoCo cameras look along their -z with y up; OpenCV's look along +z with
    y down, so the axes differ by a half turn about x.
    """
    cam = data.cam(camera)
    T = np.eye(4)
    T[:3, :3] = cam.xmat.reshape(3, 3) @ np.diag([1.0, -1.0, -1.0])
    T[:3, 3] = cam.xpos
    return T


def backproject_to_plane(
    intrinsics: CameraIntrinsics, T_world_cam: NDArray[np.float64], pts_px: NDArray[np.float64], z_world: float
) -> NDArray[np.float64]:
    """World points ``(N, 3)`` [m] where the rays of image points ``(N, 2)`` [px] meet the plane z = ``z_world``.

    With the camera looking straight down this is the thesis' eq. 6.1-6.2,
    x = (u - cx) z / fx, y = (v - cy) z / fy at the plane's depth z, followed
    by the camera-to-world transform; the ray form also holds for a tilted camera.
    """
    uv = np.asarray(pts_px, dtype=np.float64)
    R, t = T_world_cam[:3, :3], T_world_cam[:3, 3]
    rays = np.c_[(uv[:, 0] - intrinsics.cx) / intrinsics.fx, (uv[:, 1] - intrinsics.cy) / intrinsics.fy,
                 np.ones(len(uv))] @ R.T
    with np.errstate(divide="ignore", invalid="ignore"):
        lam = (z_world - t[2]) / rays[:, 2]
    out = t + lam[:, None] * rays
    out[~(lam > 0)] = np.nan
    return out


def depth_ratio(T_world_cam: NDArray[np.float64], z_near: float, z_far: float) -> float:
    """Ratio of the camera depths of two horizontal planes, ``depth(z_near) / depth(z_far)``.

    For a sole seen from above, ``z_near`` is its top face and ``z_far`` its
    bottom: the bottom's image is the top's shrunk by this ratio about the
    principal point (camera looking straight down).
    """
    z_cam = T_world_cam[2, 3]
    return float((z_near - z_cam) / (z_far - z_cam))
