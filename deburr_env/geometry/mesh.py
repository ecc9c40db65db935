"""Fixed-topology render meshes: prisms extruded from polygon rings.

A ring of K vertices always gives the same counts (2K vertices, 4K - 4
faces, K + 2 normals), so a new workpiece only rewrites arrays that MuJoCo
already holds: nothing is recompiled and the renderer is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.exceptions import OutlineError
from deburr_env.geometry.polygon import outward_normals, polygon_area_mm2

import mapbox_earcut
import numpy as np
import trimesh
from numpy.typing import NDArray

__all__ = ["PrismMesh", "ladder_prism_meshes", "prism_mesh"]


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


def _prism_topology(caps: NDArray[np.int64], k: int) -> tuple[NDArray[np.int32], NDArray[np.int32]]:
    """Faces and face-normal indices of a prism whose top cap is triangulated by ``caps``."""
    i = np.arange(k)
    j = (i + 1) % k
    faces = np.vstack([caps, caps[:, ::-1] + k, np.c_[i + k, j + k, j], np.c_[i + k, j, i]]).astype(np.int32)
    face_normals = np.vstack([
        np.zeros((k - 2, 3), np.int64), np.ones((k - 2, 3), np.int64), np.c_[i, j, j] + 2, np.c_[i, j, i] + 2,
    ]).astype(np.int32)
    return faces, face_normals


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
        raise OutlineError(f"ring of {k} vertices triangulated into {len(caps)} triangles; is it simple?")
    a, b, c = ring[caps[:, 0]], ring[caps[:, 1]], ring[caps[:, 2]]
    cross = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    caps = np.where((cross < 0)[:, None], caps[:, ::-1], caps)
    faces, face_normals = _prism_topology(caps, k)
    vertices = np.vstack([np.c_[ring, np.full(k, z1_mm)], np.c_[ring, np.full(k, z0_mm)]]) * 1e-3
    side = outward_normals(ring)
    normals = np.vstack([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0], np.c_[side, np.zeros(k)]])
    return PrismMesh(vertices, faces, normals, face_normals)


def ladder_prism_meshes(rings_mm: NDArray[np.float64], z0_mm: float, z1_mm: float) -> list[PrismMesh]:
    """Prisms of many thin strips at once, ``rings_mm`` ``(C, 2P, 2)`` counter-clockwise [mm].

    Each ring is one side of P points followed by the other side backwards
    (as burr chunks are: the outer edge, then the root), so vertex i faces
    vertex 2P - 1 - i and the cap is a ladder of quads: one topology for all,
    no triangulation per strip.
    """
    rings = np.asarray(rings_mm, dtype=np.float64)
    c, k, _ = rings.shape
    half = k // 2
    i = np.arange(half - 1)
    caps = np.vstack([np.c_[i, i + 1, k - 2 - i], np.c_[i, k - 2 - i, k - 1 - i]])
    faces, face_normals = _prism_topology(caps, k)
    tangent = np.roll(rings, -1, axis=1) - np.roll(rings, 1, axis=1)
    tangent /= np.linalg.norm(tangent, axis=2, keepdims=True)
    side = np.concatenate([tangent[..., 1:], -tangent[..., :1], np.zeros((c, k, 1))], axis=2)
    up_down = np.broadcast_to(np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]), (c, 2, 3))
    normals = np.concatenate([up_down, side], axis=1)
    vertices = np.concatenate([
        np.concatenate([rings, np.full((c, k, 1), z1_mm)], axis=2),
        np.concatenate([rings, np.full((c, k, 1), z0_mm)], axis=2),
    ], axis=1) * 1e-3
    return [PrismMesh(vertices[n], faces, normals[n], face_normals) for n in range(c)]
