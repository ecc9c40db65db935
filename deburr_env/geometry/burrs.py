"""Flash burrs: thin slabs sticking out of the sole's side at the parting line.

A burr covers a stretch [s0, s1] of the nominal outline (arclength from
vertex 0, counter-clockwise) and reaches outward by a smooth width profile
w(u), u in [0, 1], that is zero at both ends.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.geometry.polygon import outward_normals

import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = [
    "Burr",
    "arclength_mm",
    "burr_from_profile",
    "burr_polygon",
    "points_on_outline",
    "place_stretches",
    "signed_curvature",
    "width_profile",
]

#: Samples of a drawn burr's width profile.
BURR_MESH_POINTS = 48
#: Each burr renders as this many chunks along its length, hidden as they are cut off.
BURR_CHUNKS = 8
#: Points along the root (and along the outer edge) of one chunk's mesh.
CHUNK_POINTS = 8


@dataclass(frozen=True)
class Burr:
    """One burr in the sole frame.

    Attributes:
        polygon_mm: ``(K, 2)`` counter-clockwise polygon [mm]: the root runs
            exactly along the nominal outline, the outer edge at the width.
        s0_mm: Arclength where the burr starts on the nominal outline [mm].
        s1_mm: Arclength where it ends [mm]; may exceed the perimeter (wraps).
        width_max_mm: Largest outward width [mm].
        thickness_mm: Slab thickness, centred on the parting line [mm].
        profile_s_mm: ``(P,)`` increasing arclengths from ``s0_mm`` to ``s1_mm`` [mm].
        profile_w_mm: ``(P,)`` outward width at those arclengths [mm]; the burr
            is exactly the set {outline(s) + d n(s) : 0 <= d <= w(s)}, with
            the normals of :func:`points_on_outline`.
    """

    polygon_mm: NDArray[np.float64]
    s0_mm: float
    s1_mm: float
    width_max_mm: float
    thickness_mm: float
    profile_s_mm: NDArray[np.float64]
    profile_w_mm: NDArray[np.float64]

    def chunk_rings_mm(self, outline_mm: NDArray[np.float64], chunks: int, points: int) -> NDArray:
        """Rings ``(chunks, 2 points, 2)`` of the burr cut into equal lengths along the root [mm].

        Each ring is the chunk's outer edge, then its root moved 0.3 mm into
        the sole (a hidden overlap, so no gap shows) backwards; counter-clockwise.
        """
        edges = np.linspace(self.s0_mm, self.s1_mm, chunks + 1)
        s = edges[:-1, None] + (edges[1] - edges[0]) * np.linspace(0.0, 1.0, points)[None, :]
        w = np.maximum(np.interp(s, self.profile_s_mm, self.profile_w_mm), 0.0)
        p, nrm = points_on_outline(outline_mm, s.ravel())
        p, nrm = p.reshape(chunks, points, 2), nrm.reshape(chunks, points, 2)
        outer = p + w[..., None] * nrm
        root = p - 0.3 * nrm
        return np.concatenate([outer, root[:, ::-1]], axis=1)

    @property
    def length_mm(self) -> float:
        """Length of the root along the outline [mm]."""
        return self.s1_mm - self.s0_mm

    @property
    def area_mm2(self) -> float:
        """Area outside the nominal outline [mm²]."""
        return float(shapely.Polygon(self.polygon_mm).area)


def arclength_mm(outline_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cumulative arclength at each vertex and at the closing vertex, ``(N + 1,)`` [mm]."""
    closed = np.vstack([outline_mm, outline_mm[:1]])
    return np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(closed, axis=0), axis=1))]


def signed_curvature(outline_mm: NDArray[np.float64], window: int = 8) -> NDArray[np.float64]:
    """Signed curvature at each vertex [1/mm]; negative on concave stretches.

    Uses the turning angle across ``window`` vertices on each side, divided by
    the arclength between them, which smooths resampling noise.
    """
    a = np.roll(outline_mm, window, axis=0)
    b = np.roll(outline_mm, -window, axis=0)
    t_in = outline_mm - a
    t_out = b - outline_mm
    cross = t_in[:, 0] * t_out[:, 1] - t_in[:, 1] * t_out[:, 0]
    dot = np.sum(t_in * t_out, axis=1)
    turn = np.arctan2(cross, dot)
    ds = np.linalg.norm(t_in, axis=1) + np.linalg.norm(t_out, axis=1)
    return 2.0 * turn / ds


def width_profile(u: NDArray[np.float64], width_max_mm: float, rng: np.random.Generator) -> NDArray[np.float64]:
    """Smooth random outward width at normalised positions ``u`` in [0, 1] [mm].

    sin(pi u)^p times a positive low-order Fourier modulation, scaled so that
    its maximum equals ``width_max_mm``; exactly zero at u = 0 and u = 1.
    """
    p = rng.uniform(0.5, 1.3)
    coeffs = rng.uniform(-0.25, 0.25, 3)
    base = np.sin(np.pi * np.clip(u, 0.0, 1.0)) ** p
    mod = 1.0 + sum(c * np.sin((k + 2) * np.pi * u + rng.uniform(0, np.pi)) for k, c in enumerate(coeffs))
    w = base * np.clip(mod, 0.3, None)
    return w * (width_max_mm / w.max())


def points_on_outline(
    outline_mm: NDArray[np.float64], s: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Points ``(N, 2)`` and unit outward normals ``(N, 2)`` at arclengths ``s`` [mm] (wrapping).

    Points interpolate the polyline; normals interpolate the vertex normals
    of :func:`~deburr_env.geometry.polygon.outward_normals` and are renormalised.
    """
    s_cum = arclength_mm(outline_mm)
    perimeter = s_cum[-1]
    closed = np.vstack([outline_mm, outline_mm[:1]])
    normals = outward_normals(outline_mm)
    normals_closed = np.vstack([normals, normals[:1]])
    sw = np.mod(s, perimeter)
    pts = np.c_[np.interp(sw, s_cum, closed[:, 0]), np.interp(sw, s_cum, closed[:, 1])]
    nrm = np.c_[np.interp(sw, s_cum, normals_closed[:, 0]), np.interp(sw, s_cum, normals_closed[:, 1])]
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    return pts, nrm


def burr_from_profile(
    outline_mm: NDArray[np.float64],
    profile_s_mm: NDArray[np.float64],
    profile_w_mm: NDArray[np.float64],
    thickness_mm: float,
) -> Burr | None:
    """Build the burr {outline(s) + d n(s) : 0 <= d <= w(s)} of a counter-clockwise outline.

    Returns None when its polygon would not be simple (too wide for a tight
    convex curve); the caller then tries a narrower burr.
    """
    s_prof = np.asarray(profile_s_mm, dtype=np.float64)
    w_prof = np.asarray(profile_w_mm, dtype=np.float64)
    s0, s1 = float(s_prof[0]), float(s_prof[-1])
    s_cum = arclength_mm(outline_mm)
    perimeter = s_cum[-1]
    # Root: the exact outline vertices inside the stretch, plus its two ends.
    inside = [v for v in np.r_[s_cum[:-1], s_cum[:-1] + perimeter] if s0 < v < s1]
    root, _ = points_on_outline(outline_mm, np.r_[s0, np.sort(np.asarray(inside)), s1])
    p, n = points_on_outline(outline_mm, s_prof)
    outer = p + w_prof[:, None] * n
    # Walking the root counter-clockwise leaves the burr on the right, so the
    # ring root -> outer reversed is clockwise: reverse it. Outer points of
    # zero width coincide with the root ends and are dropped.
    keep = w_prof[::-1] > 1e-9
    ring = np.vstack([root, outer[::-1][keep]])[::-1]
    poly = shapely.Polygon(ring)
    if not poly.is_valid or poly.area <= 0:
        return None
    return Burr(ring, s0, s1, float(w_prof.max()), float(thickness_mm), s_prof, w_prof)


def burr_polygon(
    outline_mm: NDArray[np.float64],
    s0_mm: float,
    s1_mm: float,
    width_max_mm: float,
    thickness_mm: float,
    rng: np.random.Generator,
) -> Burr | None:
    """Draw a burr with a random smooth profile (:func:`width_profile`) on [s0, s1]."""
    s = np.linspace(s0_mm, s1_mm, 4 * BURR_MESH_POINTS)
    w = width_profile((s - s0_mm) / (s1_mm - s0_mm), width_max_mm, rng)
    return burr_from_profile(outline_mm, s, w, thickness_mm)


def place_stretches(
    perimeter_mm: float,
    lengths_mm: NDArray[np.float64],
    centres_hint_mm: list[float],
    rng: np.random.Generator,
    gap_mm: float = 6.0,
) -> list[tuple[float, float]]:
    """Non-overlapping stretches [s0, s1] on a closed contour of length ``perimeter_mm``.

    The first ``len(centres_hint_mm)`` stretches are centred on the hints
    (jittered by a quarter of their length); the others are drawn uniformly.
    Stretches that cannot be placed after 200 draws are dropped.
    """
    placed: list[tuple[float, float]] = []

    def free(s0: float, s1: float) -> bool:
        for a, b in placed:
            for shift in (-perimeter_mm, 0.0, perimeter_mm):
                if s0 < b + shift + gap_mm and a + shift < s1 + gap_mm:
                    return False
        return True

    for k, length in enumerate(lengths_mm):
        for _ in range(200):
            if k < len(centres_hint_mm):
                c = centres_hint_mm[k] + rng.uniform(-0.25, 0.25) * length
            else:
                c = rng.uniform(0.0, perimeter_mm)
            s0 = float(np.mod(c - length / 2.0, perimeter_mm))
            s1 = s0 + float(length)
            if free(s0, s1):
                placed.append((s0, s1))
                break
    return sorted(placed)
