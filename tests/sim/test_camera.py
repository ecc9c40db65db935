"""Wrist camera: home pose at T_cam, intrinsics, and pinhole projection against the renderer."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.exceptions import ConfigError
from deburr_env.sim.camera import CameraIntrinsics
from deburr_env.sim.markers import projection_errors_px

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

T_CAM = np.array([[1, 0, 0, -0.017], [0, -1, 0, 0.513], [0, 0, -1, 0.489], [0, 0, 0, 1.0]])


def test_camera_sits_at_the_thesis_T_cam_at_home(scene):
    T = scene.T_world_cam_home
    assert np.linalg.norm(T[:3, 3] - T_CAM[:3, 3]) < 1e-3
    angle = Rotation.from_matrix(T[:3, :3].T @ T_CAM[:3, :3]).magnitude()
    assert np.degrees(angle) < 0.5


def test_intrinsics_match_the_d435i_colour_stream(scene):
    intr = scene.config.intrinsics
    assert (intr.width, intr.height, intr.fx, intr.cx, intr.cy) == (640, 480, 615.0, 320.0, 240.0)
    cam = scene.model.camera("wrist_cam")
    assert cam.fovy[0] == pytest.approx(intr.fovy_deg, abs=1e-9)


def test_intrinsics_reject_non_square_pixels():
    with pytest.raises(ConfigError, match="fx == fy"):
        CameraIntrinsics(fx=600.0, fy=615.0)


def test_tool_tcp_is_166_mm_along_z_and_12_mm_off_axis(scene):
    scene.reset_robot()
    f, t = scene.data.site("attachment_site"), scene.data.site("tcp")
    p = f.xmat.reshape(3, 3).T @ (t.xpos - f.xpos)
    assert p[2] == pytest.approx(0.166, abs=1e-9)
    assert np.hypot(p[0], p[1]) == pytest.approx(0.012, abs=1e-6)


def test_pinhole_projection_matches_rendered_markers_within_half_a_pixel():
    errors = projection_errors_px()
    assert errors.max() < 0.5, errors
