"""Fixed-topology render meshes: prisms extruded from polygon rings.

A ring of K vertices always gives the same counts (2K vertices, 4K - 4
faces, K + 2 normals), so a new workpiece only rewrites arrays that MuJoCo
already holds: nothing is recompiled and the renderer is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.geometry.polygon import outward_normals, polygon_area_mm2

import mapbox_earcut
import numpy as np
import trimesh
from numpy.typing import NDArray

__all__ = ["PrismMesh", "prism_mesh"]


@dataclass(frozen=True)
class PrismMesh:
    """Arrays of one prism mesh, in the frame of its ring [m].

    Attributes:
        vertices: ``(2K, 3)``: top ring, then bottom ring [m].
        faces: ``(4K - 4, 3)`` vertex indices, counter-clockwise seen from outside.
        normals: ``(K + 2, 3)``: up, down, then the K horizontal side normals.
        face_normals: ``(4K - 4, 3)`` indices into ``normals`` per face corner.
    """

    vertices: NDArray[np.float64]
    faces: NDArray[np.int32]
    normals: NDArray[np.float64]
    face_normals: NDArray[np.int32]

    def to_trimesh(self) -> trimesh.Trimesh:
        """The same mesh as a :class:`trimesh.Trimesh` (for checks and export)."""
        return trimesh.Trimesh(self.vertices, self.faces, process=False)


def prism_mesh(ring_mm: NDArray[np.float64], z0_mm: float, z1_mm: float) -> PrismMesh:
    """Extrude a simple counter-clockwise ring between heights ``z0_mm < z1_mm``.

    Args:
        ring_mm: ``(K, 2)`` simple polygon [mm]; clockwise rings are reversed.
        z0_mm: Bottom height [mm].
        z1_mm: Top height [mm].

    Returns:
        The prism in metres, with a flat top and bottom and smooth sides.
    """
    ring = np.asarray(ring_mm, dtype=np.float64)
    if polygon_area_mm2(ring) < 0:
        ring = ring[::-1]
    k = len(ring)
    caps = mapbox_earcut.triangulate_float64(ring, np.array([k], dtype=np.uint32)).reshape(-1, 3)
    if len(caps) != k - 2:
        raise ValueError(f"ring of {k} vertices triangulated into {len(caps)} triangles; is it simple?")
    a, b, c = ring[caps[:, 0]], ring[caps[:, 1]], ring[caps[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    caps = np.where((cross < 0)[:, None], caps[:, ::-1], caps)
    i = np.arange(k)
    j = (i + 1) % k
    top, bottom = i, i + k
    faces = np.vstack(
        [
            caps,
            caps[:, ::-1] + k,
            np.c_[bottom, j + k, j],
            np.c_[bottom, j, top],
        ]
    ).astype(np.int32)
    vertices = np.vstack([np.c_[ring, np.full(k, z1_mm)], np.c_[ring, np.full(k, z0_mm)]]) * 1e-3
    side = outward_normals(ring)
    normals = np.vstack([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], np.c_[side, np.zeros(k)]])
    side_n = np.c_[i, j, j] + 2, np.c_[i, j, i] + 2
    face_normals = np.vstack(
        [np.zeros((k - 2, 3), np.int32), np.ones((k - 2, 3), np.int32), side_n[0], side_n[1]]
    ).astype(np.int32)
    return PrismMesh(vertices, faces, normals, face_normals)
