"""The fixture's ring clamps found by their known shape: each ring's centre fitted to its edges, its mask drawn.

Where a light ring lies on a light sole there is no intensity edge between them, and a segmenter's
mask takes in ring pixels (or leaves sole out) for a few pixels around every clamp: on fresh
workshop images most of the segmenter's wrong pixels lie within 4 px of its clamps. But a clamp is
no unknown object: it is the fixture's own ring (a torus of major radius ``R`` and tube radius ``r``,
:class:`~deburr_env.sim.cell.CellLayout`) lying on the sole's top face. Only its centre is unknown.
Where the ring meets the dark plate, or its dark hole, its silhouette has a sharp edge, and the
known radii carry those edges round the stretch where the sole hides them. So, for each clamp the
segmenter saw:

1. its pixels are cast onto the plane of the ring's tube centres (the sole's top face + ``r``, seen
   by the believed camera), and a first centre is fitted to them (the circle of radius ``R`` through
   the tube's middle);
2. the image's edges near it (Canny, each moved to its gradient's sub-pixel peak) are cast onto the
   same plane, and the centre is fitted again to those within 1.5 mm of the outer (``R + r``) or
   inner (``R - r``) silhouette, by least squares on the trimmed set, a few times;
3. the ring, screw and head are drawn at that centre by the same projection the camera model uses.

Pixel (column c, row r) of an image covers [c, c + 1) x [r, r + 1) of the camera model
(:mod:`~deburr_env.sim.camera`): an edge found at pixel index c lies at c + 0.5.

A clamp whose edges do not pin a centre (fewer than ``min_edges`` on the silhouette, or a centre
that moved more than ``max_shift_mm`` from the first fit) keeps the segmenter's pixels.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.perception.segment import SegmentResult, segment_result
from deburr_env.sim.camera import CameraIntrinsics, backproject_to_plane, project_points
from deburr_env.sim.cell import CellLayout
from deburr_env.sim.truth import clamp_meshes, fill_triangles
from deburr_env.validation import check_ranges

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["RingFitConfig", "RingView", "clamp_rings_mask", "fit_clamp_rings", "with_fitted_rings"]


@dataclass(frozen=True)
class RingView:
    """What the fit knows of the cell: the believed camera and the height the rings lie at.

    Attributes:
        intrinsics: The camera's intrinsics.
        T_world_cam: The camera's pose at the home view [m] (OpenCV axes).
        z_top_m: The sole's top face, where the rings lie [m, world z].
        layout: The cell's geometry (the rings' radii).
    """

    intrinsics: CameraIntrinsics
    T_world_cam: NDArray[np.float64]
    z_top_m: float
    layout: CellLayout = CellLayout()


@dataclass(frozen=True)
class RingFitConfig:
    """Settings of :func:`fit_clamp_rings`.

    Attributes:
        merge_px: The segmenter's clamp pixels this close belong to one clamp [px].
        min_area_px: Smaller groups of clamp pixels are no clamp [px].
        band_mm: Edges within this distance of a silhouette circle are the ring's [mm].
        min_edges: Fewest silhouette edges that pin a centre.
        max_shift_mm: A centre that moved farther from the first fit is refused [mm].
        canny: Canny's two thresholds on the grey image.
    """

    merge_px: int = 7
    min_area_px: int = 150
    band_mm: float = 1.5
    min_edges: int = 60
    max_shift_mm: float = 4.0
    canny: tuple[int, int] = (30, 90)

    def __post_init__(self) -> None:
        check_ranges(self, {"merge_px": (0, 100), "min_area_px": (1, 100_000), "band_mm": (0.05, 10.0),
                            "min_edges": (3, 100_000), "max_shift_mm": (0.1, 50.0)})


def _subpixel_edges(gray: NDArray[np.uint8], near: NDArray[np.bool_], canny: tuple[int, int]
                    ) -> NDArray[np.float64]:
    """``(N, 2)`` edge points [px, camera model coordinates] of ``gray`` within ``near``: Canny's pixels, each
    moved along its gradient's dominant axis to the parabola's peak of the gradient magnitude."""
    g = gray.astype(np.float32)
    gx, gy = cv2.Sobel(g, cv2.CV_32F, 1, 0, ksize=3), cv2.Sobel(g, cv2.CV_32F, 0, 1, ksize=3)
    mag = np.hypot(gx, gy)
    edges = (cv2.Canny(gray, *canny) > 0) & near
    edges[[0, -1], :] = edges[:, [0, -1]] = False
    y, x = np.nonzero(edges)
    along_x = np.abs(gx[y, x]) >= np.abs(gy[y, x])
    dx, dy = along_x.astype(np.int64), (~along_x).astype(np.int64)
    m0, lo, hi = mag[y, x], mag[y - dy, x - dx], mag[y + dy, x + dx]
    curve = lo - 2.0 * m0 + hi
    shift = np.where(curve < 0, 0.5 * (lo - hi) / np.where(curve < 0, curve, -1.0), 0.0).clip(-0.5, 0.5)
    return np.c_[x + shift * dx, y + shift * dy] + 0.5


def _fit_centre(points: NDArray[np.float64], centre: NDArray[np.float64], radii: tuple[float, ...],
                band: float, iterations: int) -> tuple[NDArray[np.float64], int]:
    """The centre [m] whose circles of ``radii`` pass nearest ``points`` ``(N, 2)`` (each to its nearest circle,
    those within ``band`` of it), by Gauss-Newton from ``centre``; and how many points it kept."""
    radii_arr = np.asarray(radii)
    kept = 0
    for _ in range(iterations):
        d = points - centre
        rho = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
        target = radii_arr[np.argmin(np.abs(rho[:, None] - radii_arr[None, :]), axis=1)]
        res = rho - target
        use = np.abs(res) < band
        kept = int(np.count_nonzero(use))
        if kept < 3:
            break
        step = np.linalg.lstsq(-d[use] / rho[use, None], -res[use], rcond=None)[0]
        centre = centre + step
        if np.hypot(*step) < 1e-7:
            break
    return centre, kept


def fit_clamp_rings(clamps: NDArray[np.bool_], gray: NDArray[np.uint8], view: RingView,
                    config: RingFitConfig | None = None) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    """The centres ``(n, 2)`` [m, world xy] of the rings the segmenter's ``clamps`` ``(H, W)`` show (module
    docstring), and the ``(H, W)`` mask of the clamp pixels whose ring was fitted (the others' stay unfitted)."""
    cfg = config or RingFitConfig()
    R, r = view.layout.clamp_major_radius, view.layout.clamp_minor_radius
    z = view.z_top_m + r
    grown = cv2.dilate(clamps.astype(np.uint8), np.ones((2 * cfg.merge_px + 1,) * 2, np.uint8))
    n, labels, stats, _ = cv2.connectedComponentsWithStats(grown, connectivity=8)
    centres, fitted = [], np.zeros(clamps.shape, bool)
    near_all = cv2.dilate(grown, np.ones((9, 9), np.uint8)).astype(bool)
    edges = _subpixel_edges(gray, near_all, cfg.canny) if n > 1 else np.zeros((0, 2))
    edge_label = labels[np.clip(edges[:, 1].astype(np.int64), 0, clamps.shape[0] - 1),
                        np.clip(edges[:, 0].astype(np.int64), 0, clamps.shape[1] - 1)]
    for k in range(1, n):
        own = (labels == k) & clamps
        if np.count_nonzero(own) < cfg.min_area_px:
            continue
        ys, xs = np.nonzero(own)
        pts = backproject_to_plane(view.intrinsics, view.T_world_cam, np.c_[xs, ys] + 0.5, z)[:, :2]
        first, _ = _fit_centre(pts, pts.mean(axis=0), (R,), 2.0 * r, 10)
        ring_edges = backproject_to_plane(view.intrinsics, view.T_world_cam, edges[edge_label == k], z)[:, :2]
        centre, kept = _fit_centre(ring_edges, first, (R + r, R - r), cfg.band_mm * 1e-3, 20)
        if kept >= cfg.min_edges and np.hypot(*(centre - first)) <= cfg.max_shift_mm * 1e-3:
            centres.append(centre)
            fitted |= labels == k
    return np.asarray(centres, np.float64).reshape(-1, 2), fitted


def clamp_rings_mask(centres: NDArray[np.float64], view: RingView, shape: tuple[int, int] = (480, 640)
                     ) -> NDArray[np.bool_]:
    """The ``(H, W)`` mask of the clamps (ring, screw, head) at ``centres`` [m, world xy], lying on the top face."""
    mesh = clamp_meshes(view.layout)
    mask = np.zeros(shape, np.uint8)
    for c in np.asarray(centres).reshape(-1, 2):
        uv = project_points(view.intrinsics, view.T_world_cam, mesh.vertices + np.array([c[0], c[1], view.z_top_m]))
        fill_triangles(mask, uv[mesh.faces])
    return mask > 0


def with_fitted_rings(seg: SegmentResult, rgb: NDArray[np.uint8], view: RingView) -> SegmentResult:
    """``seg`` with its clamps fitted by their known shape in the ``(H, W, 3)`` image ``rgb``: the drawn clamps leave
    the sole's mask and stand for the clamps they were fitted to (the others keep the segmenter's pixels)."""
    if seg.clamps is None or not seg.clamps.any():
        return seg
    centres, fitted = fit_clamp_rings(seg.clamps, cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), view)
    rings = clamp_rings_mask(centres, view, seg.mask.shape)
    return segment_result(seg.mask & ~rings, (seg.clamps & ~fitted) | rings, seg.side, seg.score)
