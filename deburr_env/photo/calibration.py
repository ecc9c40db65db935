"""A real cell's calibration, read from YAML: the wrist camera, its home view, the fixture, the tool, the home joints.

The file (units in the key names; poses in the robot base frame as ``position_m`` and
``quaternion_xyzw``; the camera frame is OpenCV's, x right, y down, z forward)::

    camera:
      width: 640                      # [px]; the pipeline reads 640 x 480 images
      height: 480
      fx: 615.0                       # focal lengths and principal point [px]
      fy: 615.0
      cx: 320.0
      cy: 240.0
      distortion: [0, 0, 0, 0, 0]     # OpenCV k1, k2, p1, p2, k3
      T_base_cam:                     # the camera at the home view
        position_m: [x, y, z]
        quaternion_xyzw: [x, y, z, w]
    plate_z_m: 0.015                  # height of the fixture top, where the sole's bottom rests
    clamp_ring_height_m: 0.006        # clamp tops above the sole's top face
    fixture:                          # the fixture (user) frame the robot program's poses refer to
      position_m: [x, y, z]
      quaternion_xyzw: [x, y, z, w]
    tool:
      name: soledeburr_blade          # the name the program registers the TCP under
      T_flange_tcp:
        position_m: [x, y, z]
        quaternion_xyzw: [x, y, z, w]
    q_home_deg: [q1, q2, q3, q4, q5, q6]   # joints at the home view [deg]

A photo from a camera with other intrinsics, or with lens distortion, is resampled to the ideal
pinhole camera the pipeline was trained on (:meth:`CellCalibration.ideal_image`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.export.robot_cell import RobotCell, check_rigid
from deburr_env.sim.camera import CameraIntrinsics
from deburr_env.text_file import read_yaml
from deburr_env.validation import check_number

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["CellCalibration", "load_calibration"]

_IMAGE_SIZE = (640, 480)


def _pose(name: str, value) -> NDArray[np.float64]:
    if not isinstance(value, dict) or set(value) != {"position_m", "quaternion_xyzw"}:
        raise ConfigError(f"{name} must be a mapping with exactly 'position_m' [x, y, z] and "
                          f"'quaternion_xyzw' [x, y, z, w], got {value!r}")
    p = _numbers(f"{name}.position_m", value["position_m"], 3)
    q = _numbers(f"{name}.quaternion_xyzw", value["quaternion_xyzw"], 4)
    if abs(np.linalg.norm(q) - 1.0) > 1e-3:
        raise ConfigError(f"{name}.quaternion_xyzw={q.tolist()} must be a unit quaternion (norm 1 within 1e-3)")
    T = np.eye(4)
    T[:3, :3] = Rotation.from_quat(q).as_matrix()
    T[:3, 3] = p
    return T


def _numbers(name: str, value, n: int) -> NDArray[np.float64]:
    if not isinstance(value, (list, tuple)) or len(value) != n:
        raise ConfigError(f"{name} must be a list of {n} numbers, got {value!r}")
    return np.array([check_number(f"{name}[{i}]", v) for i, v in enumerate(value)])


def _pose_yaml(T: NDArray[np.float64]) -> dict:
    return {"position_m": [round(float(v), 9) for v in T[:3, 3]],
            "quaternion_xyzw": [round(float(v), 12) for v in Rotation.from_matrix(T[:3, :3]).as_quat()]}


@dataclass(frozen=True)
class CellCalibration:
    """What the pipeline and the robot program need to know about a cell.

    Attributes:
        K: ``(3, 3)`` the camera matrix [px].
        distortion: ``(5,)`` OpenCV distortion coefficients (k1, k2, p1, p2, k3).
        T_base_cam: The camera at the home view, OpenCV axes [m].
        plate_z_m: Height of the fixture top in the base frame [m].
        clamp_ring_height_m: Clamp tops above the sole's top face [m].
        robot: The fixture frame, the TCP and the home joints (:class:`~deburr_env.export.robot_cell.RobotCell`).
    """

    K: NDArray[np.float64]
    distortion: NDArray[np.float64]
    T_base_cam: NDArray[np.float64]
    plate_z_m: float
    clamp_ring_height_m: float
    robot: RobotCell

    def __post_init__(self) -> None:
        K = np.asarray(self.K, dtype=np.float64)
        if K.shape != (3, 3) or not np.all(np.isfinite(K)) or K[0, 0] <= 0 or K[1, 1] <= 0:
            raise ConfigError(f"camera matrix K must be a finite 3x3 with positive focal lengths, got {self.K!r}")
        object.__setattr__(self, "K", K)
        object.__setattr__(self, "distortion", np.asarray(self.distortion, dtype=np.float64).reshape(5))
        object.__setattr__(self, "T_base_cam", check_rigid("camera.T_base_cam", self.T_base_cam))
        check_number("plate_z_m", self.plate_z_m, -2.0, 2.0)
        check_number("clamp_ring_height_m", self.clamp_ring_height_m, 0.0, 0.1)
        if self.T_base_cam[2, 3] <= self.plate_z_m + 0.05 or self.T_base_cam[2, 2] > -0.5:
            raise ConfigError("camera.T_base_cam must look down on the fixture from above it (its z axis, the "
                              f"viewing direction, points {np.round(self.T_base_cam[:3, 2], 3).tolist()} from "
                              f"{self.T_base_cam[2, 3]:.3f} m; the plate is at {self.plate_z_m:.3f} m)")

    @property
    def intrinsics(self) -> CameraIntrinsics:
        """The ideal pinhole camera the pipeline reads (640 x 480, square pixels, centred principal point)."""
        return CameraIntrinsics(*_IMAGE_SIZE, float(self.K[1, 1]), float(self.K[1, 1]))

    def ideal_image(self, image: NDArray[np.uint8]) -> NDArray[np.uint8]:
        """The photo as the ideal camera (:attr:`intrinsics`) at the same pose would see it (undistorted)."""
        import cv2

        h, w = image.shape[:2]
        if (w, h) != _IMAGE_SIZE:
            raise ConfigError(f"the photo is {w}x{h} px; the pipeline reads {_IMAGE_SIZE[0]}x{_IMAGE_SIZE[1]} colour "
                              "images (the D435i's 640x480 stream): take the photo at that size, with the calibration "
                              "of that stream")
        ideal = self.intrinsics
        K_ideal = np.array([[ideal.fx, 0.0, ideal.cx], [0.0, ideal.fy, ideal.cy], [0.0, 0.0, 1.0]])
        if np.allclose(self.K, K_ideal) and not self.distortion.any():
            return image
        return cv2.undistort(image, self.K, self.distortion, newCameraMatrix=K_ideal)

    @classmethod
    def from_scene(cls, scene, tcp_name: str = "soledeburr_blade") -> CellCalibration:
        """The simulated cell's calibration (what a perfectly calibrated real cell would write)."""
        intr = scene.config.intrinsics
        K = np.array([[intr.fx, 0.0, intr.cx], [0.0, intr.fy, intr.cy], [0.0, 0.0, 1.0]])
        layout = scene.config.layout
        return cls(K, np.zeros(5), scene.T_world_cam_home, scene.plate_z, 2 * layout.clamp_minor_radius,
                   RobotCell.from_model(scene.model, tcp_name))

    def to_yaml(self, path: str | Path) -> None:
        """Write the calibration in the layout :func:`load_calibration` reads."""
        import yaml

        K, r = self.K, self.robot
        data = {"camera": {"width": _IMAGE_SIZE[0], "height": _IMAGE_SIZE[1], "fx": float(K[0, 0]),
                           "fy": float(K[1, 1]), "cx": float(K[0, 2]), "cy": float(K[1, 2]),
                           "distortion": [float(v) for v in self.distortion],
                           "T_base_cam": _pose_yaml(self.T_base_cam)},
                "plate_z_m": float(self.plate_z_m), "clamp_ring_height_m": float(self.clamp_ring_height_m),
                "fixture": _pose_yaml(r.T_base_fixture),
                "tool": {"name": r.tcp_name, "T_flange_tcp": _pose_yaml(r.T_flange_tcp)},
                "q_home_deg": [round(float(v), 9) for v in np.degrees(r.q_home_rad)]}
        text = yaml.safe_dump(data, sort_keys=False, default_flow_style=None)
        Path(path).write_text("# SoleDeburr cell calibration (deburr_env.photo.calibration): poses in the robot "
                              "base frame, camera axes OpenCV's.\n" + text)


_KEYS = {"camera", "plate_z_m", "clamp_ring_height_m", "fixture", "tool", "q_home_deg"}
_CAMERA_KEYS = {"width", "height", "fx", "fy", "cx", "cy", "distortion", "T_base_cam"}


def load_calibration(path: str | Path) -> CellCalibration:
    """Read a calibration file (layout in the module docstring).

    Raises:
        ConfigError: The file is not YAML, misses or misspells a key, or holds a value out of range;
            the message names the key.
    """
    path = Path(path)
    data = read_yaml(path, "calibration file")
    if not isinstance(data, dict) or set(data) != _KEYS:
        got = sorted(data) if isinstance(data, dict) else type(data).__name__
        raise ConfigError(f"{path}: a calibration holds exactly the keys {sorted(_KEYS)}, got {got}")
    cam = data["camera"]
    if not isinstance(cam, dict) or set(cam) != _CAMERA_KEYS:
        got = sorted(cam) if isinstance(cam, dict) else cam
        raise ConfigError(f"{path}: camera must hold exactly {sorted(_CAMERA_KEYS)}, got {got}")
    size = (cam["width"], cam["height"])
    if size != _IMAGE_SIZE:
        raise ConfigError(f"{path}: camera is {size[0]}x{size[1]} px; the pipeline reads {_IMAGE_SIZE[0]}x"
                          f"{_IMAGE_SIZE[1]} images: calibrate the 640x480 colour stream")
    fx, fy, cx, cy = (check_number(f"camera.{k}", cam[k], 1.0, 1e5) for k in ("fx", "fy", "cx", "cy"))
    tool = data["tool"]
    if not isinstance(tool, dict) or set(tool) != {"name", "T_flange_tcp"}:
        raise ConfigError(f"{path}: tool must hold exactly 'name' and 'T_flange_tcp', got {tool!r}")
    robot = RobotCell(_pose("fixture", data["fixture"]), _pose("tool.T_flange_tcp", tool["T_flange_tcp"]),
                      np.radians(_numbers("q_home_deg", data["q_home_deg"], 6)), tool["name"])
    return CellCalibration(np.array([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]),
                           _numbers("camera.distortion", cam["distortion"], 5), _pose("camera.T_base_cam",
                                                                                      cam["T_base_cam"]),
                           check_number("plate_z_m", data["plate_z_m"]),
                           check_number("clamp_ring_height_m", data["clamp_ring_height_m"]), robot)
