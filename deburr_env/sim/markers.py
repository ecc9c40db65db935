"""Projection check: render small emissive markers and compare their centroids with the pinhole model."""

from __future__ import annotations

from deburr_env.exceptions import DeburrError
from deburr_env.sim.camera import CameraIntrinsics, T_world_cam_from_data, project_points
from deburr_env.sim.cell import build_cell_spec

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy import ndimage

__all__ = ["MARKER_POINTS", "projection_errors_px"]

#: World points [m] spread over the home view, at several depths.
MARKER_POINTS = np.array([[-0.017, 0.513, 0.05], [0.10, 0.60, 0.02], [-0.15, 0.42, 0.02],
                          [0.12, 0.43, 0.10], [-0.16, 0.62, 0.0], [0.05, 0.50, 0.2]])


def projection_errors_px(pts_world: NDArray[np.float64] = MARKER_POINTS, radius: float = 0.0012) -> NDArray:
    """Distance [px] between each projected point and its rendered marker's centroid, at ``home``."""
    spec = build_cell_spec()
    spec.add_material(name="marker", rgba=[1, 0, 0, 1], emission=1.0, specular=0.0)
    for i, p in enumerate(pts_world):
        spec.worldbody.add_geom(name=f"marker_{i}", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[radius, 0, 0],
                                pos=p, material="marker", contype=0, conaffinity=0, group=4)
    model = spec.compile()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, 0)
    mujoco.mj_forward(model, data)
    opt = mujoco.MjvOption()
    opt.geomgroup[:] = 0
    opt.geomgroup[4] = 1  # markers only
    intr = CameraIntrinsics()
    with mujoco.Renderer(model, intr.height, intr.width) as r:
        r.update_scene(data, "wrist_cam", scene_option=opt)
        weight = r.render()[:, :, 0].astype(float)
    uv = project_points(intr, T_world_cam_from_data(model, data, "wrist_cam"), pts_world)
    labels, n = ndimage.label(weight > 5)
    if n != len(pts_world):
        raise DeburrError(f"expected {len(pts_world)} markers in the image, found {n}")
    centres = np.array(ndimage.center_of_mass(weight, labels, range(1, n + 1)))[:, ::-1] + 0.5
    return np.array([np.linalg.norm(centres - c, axis=1).min() for c in uv])
