"""Closed simple polygons in millimetres: validation, orientation, resampling.

Outlines are ``(N, 2)`` float64 arrays of vertices in mm, without the closing
repeat of the first vertex, counter-clockwise seen from above (z up).
"""

from __future__ import annotations

from pathlib import Path

from deburr_env.exceptions import OutlineError

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "load_outline",
    "outward_normals",
    "polygon_area_mm2",
    "resample_closed",
    "validate_outline",
]

#: Plausible sole size: the longest side of the outline's oriented box [mm].
MIN_LENGTH_MM = 120.0
MAX_LENGTH_MM = 360.0
#: A sole is at least this wide (the short side of the oriented box) [mm]: a narrow child's insole is ~50.
MIN_WIDTH_MM = 35.0
#: and at most this many times longer than wide (adult soles: 2.5-3.5).
MAX_ASPECT = 6.0


def polygon_area_mm2(pts_mm: NDArray[np.float64]) -> float:
    """Signed shoelace area of a closed polygon [mm²]; positive when counter-clockwise."""
    x, y = pts_mm[:, 0], pts_mm[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def validate_outline(
    pts_mm: ArrayLike,
    *,
    min_length_mm: float = MIN_LENGTH_MM,
    max_length_mm: float = MAX_LENGTH_MM,
) -> NDArray[np.float64]:
    """Check an outline and return it as a counter-clockwise ``(N, 2)`` array [mm].

    A repeated closing vertex is dropped. Raises :class:`OutlineError` when the
    outline is not a finite ``(N, 2)`` array with N >= 8, is not simple
    (self-intersecting), has no positive area, or is not sole-sized.
    """
    pts = np.asarray(pts_mm, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise OutlineError(f"outline must have shape (N, 2) in mm, got {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise OutlineError("outline contains NaN or inf; give finite x, y in mm")
    if len(pts) > 1 and np.allclose(pts[0], pts[-1]):
        pts = pts[:-1]
    if len(pts) < 8:
        raise OutlineError(f"outline needs at least 8 distinct vertices, got {len(pts)}")
    ring = shapely.LinearRing(pts)
    if not ring.is_simple:
        raise OutlineError(
            "outline is not a simple polygon (its edges cross); remove the "
            "self-intersection or reorder the vertices along the contour"
        )
    area = polygon_area_mm2(pts)
    if abs(area) < 1.0:
        raise OutlineError(f"outline has no area ({area:.3g} mm²); is it a closed contour in mm?")
    if area < 0:
        pts = pts[::-1].copy()
    box = shapely.oriented_envelope(shapely.Polygon(pts))
    corners = shapely.get_coordinates(box)[:4]
    sides = np.linalg.norm(np.diff(corners[:3], axis=0), axis=1)
    length, width = float(sides.max()), float(sides.min())
    if not (min_length_mm <= length <= max_length_mm):
        raise OutlineError(
            f"outline is {length:.1f} mm long; a sole is {min_length_mm:.0f}-{max_length_mm:.0f} mm "
            "(are the units mm, not m or inches?)"
        )
    if width < MIN_WIDTH_MM or length / width > MAX_ASPECT:
        raise OutlineError(
            f"outline is {length:.1f} x {width:.1f} mm: nothing like a sole, which is at least "
            f"{MIN_WIDTH_MM:.0f} mm wide and at most {MAX_ASPECT:.0f} times longer than wide"
        )
    return pts


def resample_closed(pts_mm: NDArray[np.float64], n: int) -> NDArray[np.float64]:
    """Resample a closed polyline to ``n`` points equally spaced in arclength [mm]."""
    closed = np.vstack([pts_mm, pts_mm[:1]])
    seg = np.linalg.norm(np.diff(closed, axis=0), axis=1)
    s = np.r_[0.0, np.cumsum(seg)]
    t = np.linspace(0.0, s[-1], n, endpoint=False)
    return np.c_[np.interp(t, s, closed[:, 0]), np.interp(t, s, closed[:, 1])]


def outward_normals(pts_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit outward normals ``(N, 2)`` at the vertices of a counter-clockwise polygon.

    Central differences of the neighbours: for a counter-clockwise contour the
    outward normal is the tangent turned clockwise, (t_y, -t_x).
    """
    tangent = np.roll(pts_mm, -1, axis=0) - np.roll(pts_mm, 1, axis=0)
    tangent /= np.linalg.norm(tangent, axis=1, keepdims=True)
    return np.c_[tangent[:, 1], -tangent[:, 0]]


def load_outline(source: str | Path | ArrayLike) -> NDArray[np.float64]:
    """Load a user outline: a CSV path of ``x,y`` rows in mm (header allowed) or an array.

    Returns the validated counter-clockwise outline; raises :class:`OutlineError`.
    """
    if isinstance(source, (str, Path)):
        import io

        from deburr_env.exceptions import ConfigError
        from deburr_env.text_file import read_text

        path = Path(source)
        if not path.exists():
            raise OutlineError(f"outline file {str(path)!r} does not exist")
        try:
            text = read_text(path, "outline file")
        except ConfigError as exc:
            raise OutlineError(str(exc)) from None
        try:
            pts = np.loadtxt(io.StringIO(text), delimiter=",", dtype=np.float64, comments="#", ndmin=2)
        except ValueError:
            try:
                pts = np.loadtxt(io.StringIO(text), delimiter=",", dtype=np.float64, comments="#", ndmin=2,
                                 skiprows=1)
            except ValueError as exc:
                raise OutlineError(
                    f"outline file {str(path)!r} is not a CSV of x,y numbers in mm: {exc}"
                ) from None
        return validate_outline(pts)
    return validate_outline(source)
