"""Ground-truth masks in image pixels, by projecting the workpiece's triangles through the camera model.

Each mask is the silhouette of real 3D geometry (sole prism, burr slabs,
clamp rings and screws): a pixel belongs to it when its centre is covered,
the rule of the GPU rasteriser. OpenCV's polygon fill also marks every pixel
its edges touch, a bias of about half a pixel; filling at 5x and reading the
fine pixel at each coarse centre cuts it to a tenth of a pixel.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

from deburr_env.geometry.mesh import prism_mesh
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.sim.camera import CameraIntrinsics, project_points
from deburr_env.sim.cell import CellLayout

import cv2
import numpy as np
import trimesh
from numpy.typing import NDArray

__all__ = ["ImageTruth", "clamp_meshes", "fill_triangles", "image_truth"]

_SHIFT = 4
_SUPER = 5  # odd, so that a fine pixel centre falls on each coarse pixel centre


def fill_triangles(
    mask: NDArray[np.uint8], tris_px: NDArray[np.float64]
) -> NDArray[np.uint8]:
    """Set to 1 the pixels of ``mask`` whose centres lie in any of the ``(T, 3, 2)`` triangles.

    Triangles are in continuous pixel coordinates (pixel c spans [c, c + 1)).
    Works in the triangles' bounding box only; returns ``mask`` (filled in place).
    """
    tris = tris_px[np.all(np.isfinite(tris_px), axis=(1, 2))]
    if len(tris) == 0:
        return mask
    h, w = mask.shape
    x0 = max(int(np.floor(tris[..., 0].min())) - 1, 0)
    y0 = max(int(np.floor(tris[..., 1].min())) - 1, 0)
    x1 = min(int(np.ceil(tris[..., 0].max())) + 1, w)
    y1 = min(int(np.ceil(tris[..., 1].max())) + 1, h)
    if x1 <= x0 or y1 <= y0:
        return mask
    fine = np.zeros(((y1 - y0) * _SUPER, (x1 - x0) * _SUPER), np.uint8)
    # Fine pixel k spans [k, k + 1) / _SUPER in coarse units; OpenCV puts pixel centres on integers.
    pts = (tris - np.array([x0, y0])) * _SUPER - 0.5
    fixed = np.round(pts * (1 << _SHIFT)).astype(np.int32)
    for tri in fixed:
        cv2.fillConvexPoly(fine, tri, 1, lineType=cv2.LINE_8, shift=_SHIFT)
    mask[y0:y1, x0:x1] |= fine[_SUPER // 2 :: _SUPER, _SUPER // 2 :: _SUPER]
    return mask


def _fill_mesh(mask, verts_world, faces, intr, T_world_cam):
    uv = project_points(intr, T_world_cam, verts_world)
    return fill_triangles(mask, uv[faces])


@lru_cache(maxsize=4)
def clamp_meshes(layout: CellLayout) -> trimesh.Trimesh:
    """One clamp (ring, screw and head) in its body frame [m], as built by the cell."""
    r = layout.clamp_minor_radius
    ring = trimesh.creation.torus(layout.clamp_major_radius, r, major_sections=48, minor_sections=16)
    ring.apply_translation([0, 0, r])
    screw = trimesh.creation.cylinder(radius=0.003, height=0.024, sections=24)
    screw.apply_translation([0, 0, -0.004])
    head = trimesh.creation.cylinder(radius=0.005, height=0.004, sections=24)
    head.apply_translation([0, 0, 2 * r + 0.002])
    return trimesh.util.concatenate([ring, screw, head])


@dataclass(frozen=True)
class ImageTruth:
    """Boolean ``(H, W)`` masks of one home image.

    Attributes:
        sole: Sole with burrs, un-occluded by the clamps.
        nominal: The nominal sole alone.
        burrs: Burrs alone (outside the nominal silhouette).
        clamps: The ring clamps and screws.
        visible_sole: ``sole`` minus what the clamps hide.
        burr_ids: ``(H, W)`` int16, 0 = no burr, k + 1 = burr k of the workpiece.
    """

    sole: NDArray[np.bool_]
    nominal: NDArray[np.bool_]
    burrs: NDArray[np.bool_]
    clamps: NDArray[np.bool_]
    visible_sole: NDArray[np.bool_]
    burr_ids: NDArray[np.int16]


def image_truth(
    workpiece: Workpiece,
    T_world_sole: NDArray[np.float64],
    T_world_cam: NDArray[np.float64],
    intrinsics: CameraIntrinsics,
    *,
    clamp_centres_mm: NDArray[np.float64] | None = None,
    layout: CellLayout | None = None,
) -> ImageTruth:
    """Project the workpiece (and clamps, if their centres are given) into the image.

    Args:
        workpiece: The sole, in its sole frame.
        T_world_sole: 4x4 pose of the sole frame (bottom face at its z) [m].
        T_world_cam: 4x4 OpenCV pose of the camera [m].
        intrinsics: Camera intrinsics.
        clamp_centres_mm: ``(4, 2)`` clamp centres in the sole frame [mm], or None.
        layout: Cell layout (clamp sizes).
    """
    shape = (intrinsics.height, intrinsics.width)
    R, t = T_world_sole[:3, :3], T_world_sole[:3, 3]

    def to_world(v):
        return v @ R.T + t

    nominal = np.zeros(shape, np.uint8)
    pm = prism_mesh(workpiece.nominal_mm, 0.0, workpiece.thickness_mm)
    _fill_mesh(nominal, to_world(pm.vertices), pm.faces, intrinsics, T_world_cam)
    ids = np.zeros(shape, np.int16)
    one = np.zeros(shape, np.uint8)
    for k, b in enumerate(workpiece.burrs):
        half = 0.5 * b.thickness_mm
        bm = prism_mesh(b.polygon_mm, workpiece.parting_z_mm - half, workpiece.parting_z_mm + half)
        one[:] = 0
        _fill_mesh(one, to_world(bm.vertices), bm.faces, intrinsics, T_world_cam)
        ids[(one > 0) & (nominal == 0)] = k + 1
    clamps = np.zeros(shape, np.uint8)
    if clamp_centres_mm is not None:
        mesh = clamp_meshes(layout or CellLayout())
        for c in clamp_centres_mm:
            offset = np.array([c[0] * 1e-3, c[1] * 1e-3, workpiece.thickness_mm * 1e-3])
            _fill_mesh(clamps, to_world(mesh.vertices + offset), mesh.faces, intrinsics, T_world_cam)
    nominal_b = nominal > 0
    burrs_b = ids > 0
    sole = nominal_b | burrs_b
    clamps_b = clamps > 0
    return ImageTruth(sole, nominal_b, burrs_b, clamps_b, sole & ~clamps_b, ids)
