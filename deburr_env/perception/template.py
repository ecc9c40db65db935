"""The nominal sole template (thesis §4.1) and the similarity pose that places it in an image.

A template is the nominal outline normalised as the thesis does: the long
side of its oriented bounding box along +x, the box centre at the origin and
the long side of unit length. It is built from the CAD outline when that is
known (:meth:`Template.from_outline`) or from an image of the same sole
without burrs (:meth:`Template.from_image`).

Image points are continuous pixel coordinates ``(u, v)``: pixel ``(r, c)``
covers ``[c, c + 1) x [r, r + 1)``, its centre at ``(c + 0.5, r + 0.5)``;
``v`` points down. A camera above the sole looking down sees the sole-frame
``(x, y)`` as ``(u, -v)``: :meth:`Template.from_outline` flips y so that a
rotation, never a reflection, maps the template onto the image.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from deburr_env.exceptions import OutlineError
from deburr_env.geometry.polygon import outward_normals, polygon_area_mm2, resample_closed, validate_outline

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["TEMPLATE_POINTS", "SimilarityPose", "Template", "box_axes", "fill_polygon_px"]

#: Points of every template contour.
TEMPLATE_POINTS = 512
_SHIFT = 4
#: Inward shift that cancels the edge bias of ``cv2.fillPoly`` [px] (see :func:`fill_polygon_px`).
FILL_SHRINK_PX = 0.4


def box_axes(pts: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], float, float]:
    """Oriented (minimum-area) box of points: centre, unit long axis, long and short side lengths.

    Reads the box from ``cv2.boxPoints`` rather than from the angle that
    ``cv2.minAreaRect`` returns, whose range and width/height roles changed
    across OpenCV versions. The long axis is defined up to its sign.
    """
    box = cv2.minAreaRect(np.ascontiguousarray(pts, dtype=np.float32))
    corners = cv2.boxPoints(box).astype(np.float64)
    e1, e2 = corners[1] - corners[0], corners[2] - corners[1]
    n1, n2 = float(np.linalg.norm(e1)), float(np.linalg.norm(e2))
    long_axis, long_len, short_len = (e1 / n1, n1, n2) if n1 >= n2 else (e2 / n2, n2, n1)
    return corners.mean(axis=0), long_axis, long_len, short_len


@dataclass(frozen=True)
class SimilarityPose:
    """Image pose of a template: ``p_px = scale * R(theta) @ q + (tx, ty)``.

    Attributes:
        scale: Pixels per template unit (the template's long side) [px].
        theta: Rotation in image coordinates (v down) [rad].
        tx: Translation u [px].
        ty: Translation v [px].
    """

    scale: float
    theta: float
    tx: float
    ty: float

    def as_array(self) -> NDArray[np.float64]:
        """``(scale, theta, tx, ty)``."""
        return np.array([self.scale, self.theta, self.tx, self.ty])

    def apply(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map template points ``(N, 2)`` to image points [px]."""
        c, s = math.cos(self.theta), math.sin(self.theta)
        return self.scale * (q @ np.array([[c, s], [-s, c]])) + np.array([self.tx, self.ty])


@dataclass(frozen=True)
class Template:
    """A normalised nominal contour.

    Attributes:
        pts: ``(TEMPLATE_POINTS, 2)`` contour, long side of unit length along x,
            box centre at the origin, in image orientation (v down).
        normals: ``(TEMPLATE_POINTS, 2)`` outward unit normals.
        length_mm: Long side of the box [mm] when built from an outline, else nan.
        mm_to_template: 3x3 affine map from the source's coordinates (sole-frame
            mm for outlines, px for images) to template coordinates.
    """

    pts: NDArray[np.float64]
    normals: NDArray[np.float64]
    length_mm: float
    mm_to_template: NDArray[np.float64]

    @classmethod
    def from_contour(cls, contour: NDArray[np.float64], *, y_down: bool) -> "Template":
        """Normalise a closed contour given in a y-down (image) or a y-up (sole frame) system."""
        flip = np.diag([1.0, 1.0 if y_down else -1.0])
        pts = np.asarray(contour, dtype=np.float64) @ flip
        centre, axis, long_len, _ = box_axes(pts)
        c, s = axis if axis[0] >= 0 else -axis  # one fixed sign for the long axis
        A = np.array([[c, s], [-s, c]]) / long_len  # long axis onto +x, unit long side
        M = np.eye(3)
        M[:2, :2] = A @ flip
        M[:2, 2] = -A @ centre
        q = (pts - centre) @ A.T
        # One orientation for every template: positive shoelace area in (u, v), which is
        # clockwise seen from above, the direction the blade travels along the sole.
        if polygon_area_mm2(q) < 0:
            q = q[::-1]
        q = resample_closed(q, TEMPLATE_POINTS)
        return cls(q, outward_normals(q), float("nan"), M)

    @classmethod
    def from_outline(cls, outline_mm: ArrayLike) -> "Template":
        """Template from a known nominal outline in the sole frame (CAD) [mm]."""
        pts = validate_outline(outline_mm)
        t = cls.from_contour(pts, y_down=False)
        _, _, long_len, _ = box_axes(pts)
        return cls(t.pts, t.normals, long_len, t.mm_to_template)

    @classmethod
    def from_mask(cls, mask: NDArray[np.bool_]) -> "Template":
        """Template from a binary mask of a burr-free sole: its largest external contour.

        ``findContours`` returns the centres of the boundary pixels; the edge is
        half a pixel further out, so each point is pushed out by 0.5 px.
        """
        m = np.asarray(mask)
        if m.ndim != 2 or not m.any():
            raise OutlineError(f"template mask must be a non-empty 2-D array, got shape {m.shape}")
        contours, _ = cv2.findContours(m.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        c = max(contours, key=cv2.contourArea)[:, 0, :].astype(np.float64) + 0.5
        if len(c) < 16:
            raise OutlineError(f"the largest region in the template mask has only {len(c)} boundary pixels")
        c = resample_closed(c, TEMPLATE_POINTS)
        if polygon_area_mm2(c) < 0:
            c = c[::-1]
        return cls.from_contour(c + 0.5 * outward_normals(c), y_down=True)

    @classmethod
    def from_image(cls, rgb: NDArray[np.uint8], threshold: float | None = None) -> "Template":
        """Template from an image of the burr-free sole: global threshold (Otsu if None), then contour."""
        gray = cv2.cvtColor(np.ascontiguousarray(rgb), cv2.COLOR_RGB2GRAY) if rgb.ndim == 3 else rgb
        if threshold is None:
            _, binary = cv2.threshold(gray, 0, 1, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
        else:
            binary = (gray < threshold).astype(np.uint8)
        return cls.from_mask(binary > 0)

    def scale_px_at(self, fx: float, depth_m: float) -> float:
        """Image scale [px per template unit] of an outline template seen at ``depth_m`` by focal ``fx`` [px]."""
        if not np.isfinite(self.length_mm):
            raise OutlineError("this template was built from an image: its size in mm is unknown")
        return self.length_mm * fx / (depth_m * 1e3)

    def mm_to_px(self, pose: SimilarityPose) -> NDArray[np.float64]:
        """3x3 affine map from sole-frame mm to image px under ``pose`` (outline templates only)."""
        if not np.isfinite(self.length_mm):
            raise OutlineError("this template was built from an image: it has no millimetre frame")
        c, s = math.cos(pose.theta), math.sin(pose.theta)
        P = np.eye(3)
        P[:2, :2] = pose.scale * np.array([[c, -s], [s, c]])
        P[:2, 2] = (pose.tx, pose.ty)
        return P @ self.mm_to_template



def fill_polygon_px(mask: NDArray[np.uint8], pts_px: NDArray[np.float64], origin: tuple[int, int] = (0, 0)) -> None:
    """Fill a polygon in continuous pixel coordinates into ``mask`` (in place), edge bias removed.

    OpenCV's fill marks every pixel its edges touch, about half a pixel too
    much. Shrinking the polygon by :data:`FILL_SHRINK_PX` along its normals
    leaves the pixels whose centres lie inside, but for about 1 in 10 boundary
    pixels (measured against a 5x supersampled fill). ``origin`` is the
    ``(u, v)`` of ``mask[0, 0]``'s corner when ``mask`` is a crop.
    """
    n = outward_normals(pts_px) * (1.0 if polygon_area_mm2(pts_px) > 0 else -1.0)
    p = pts_px - FILL_SHRINK_PX * n - np.asarray(origin, dtype=np.float64) - 0.5
    fixed = np.round(p * (1 << _SHIFT)).astype(np.int32)
    cv2.fillPoly(mask, [fixed], 1, lineType=cv2.LINE_8, shift=_SHIFT)
