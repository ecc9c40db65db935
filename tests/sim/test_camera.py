"""Wrist camera: home pose at T_cam, intrinsics, and pinhole projection against the renderer."""

from __future__ import annotations

import deburr_env  # noqa: F401
import mujoco
import numpy as np
import pytest
from scipy import ndimage
from scipy.spatial.transform import Rotation

from deburr_env.exceptions import ConfigError
from deburr_env.sim.camera import CameraIntrinsics, T_world_cam_from_data, project_points
from deburr_env.sim.cell import build_cell_spec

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
    spec = build_cell_spec()
    pts = np.array([[-0.017, 0.513, 0.05], [0.10, 0.60, 0.02], [-0.15, 0.42, 0.02],
                    [0.12, 0.43, 0.10], [-0.16, 0.62, 0.0], [0.05, 0.50, 0.2]])
    spec.add_material(name="marker", rgba=[1, 0, 0, 1], emission=1.0, specular=0.0)
    for i, p in enumerate(pts):
        spec.worldbody.add_geom(name=f"marker_{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.0012, 0, 0],
                                pos=p, material="marker", contype=0, conaffinity=0, group=4)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    opt.geomgroup[4] = 1
    with mujoco.Renderer(model, 480, 640) as r:
        r.update_scene(data, "wrist_cam", scene_option=opt)
        img = r.render().astype(float)
    uv = project_points(CameraIntrinsics(), T_world_cam_from_data(model, data, "wrist_cam"), pts)
    weight = img[:, :, 0]
    labels, n = ndimage.label(weight > 5)
    assert n == len(pts)
    centres = np.array(ndimage.center_of_mass(weight, labels, range(1, n + 1)))[:, ::-1] + 0.5
    for c in uv:
        err = np.linalg.norm(centres - c, axis=1).min()
        assert err < 0.5, f"marker at {c} rendered {err:.2f} px away"
