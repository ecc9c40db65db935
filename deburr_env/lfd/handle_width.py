"""The handle's apparent width: a depth cue from colour alone.

From colour the pose is weak along the line of sight: the keypoints lie nearly on a line, so
depth and tilt trade off (:mod:`~deburr_env.lfd.pose_estimate`). The handle is a Ø12 mm
cylinder, and its silhouette is ``w = 2 f r / Z`` pixels wide at depth ``Z`` (``f`` the focal
length, ``r`` the radius): about 19 px at 0.33 m, so a width read to 0.2 px puts the depth to
about 1 %, and widths read along the handle give its tilt too.

**Measuring.** Profiles across the detected axis, between the handle's bottom keypoint (z = 150
mm, beside the blade) and its middle one (z = 100 mm), where the fist never reaches
(:data:`~deburr_env.lfd.depth_fit._CLEAR_OF_FIST`), are sampled at 0.25 px and smoothed
(σ = 0.5 px). On each, the handle's two edges are the strongest gradients of opposite sign left
and right of the axis (the handle may be darker or lighter than what lies behind it), placed to
sub-pixel by a parabola through the peak (of the two polarities, the one whose weaker edge is the stronger);
a profile whose weaker edge is faint, or at the profile's end, has none. Profiles whose width strays more than
:data:`KEEP_FRACTION` from the median (an edge of the background taken for the handle's) are
dropped; fewer than :data:`MIN_PROFILES` kept give no cue.

**Predicting.** For a profile centred at pixel ``u``, the axis point ``P`` nearest the ray
through ``u`` is taken, and the two silhouette generators there are ``P ± r n`` with ``n`` the
unit normal to both the axis ``a`` and ``P`` (exact up to ``(r / Z)^2``). The predicted width is
the distance of their projections across the projected axis.

On 300 fresh frames (seeds outside every split, 2026-12-20), weighing one pixel of width as one
pixel of keypoint reprojection lifted ADD-S from colour alone from 69 % to 90 %.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.lfd.depth_fit import HANDLE_RADIUS_M

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["KEEP_FRACTION", "MIN_PROFILES", "HandleWidths", "measure_handle_widths",
           "predicted_widths", "profile_centres"]

#: Profiles across the handle between its bottom (0) and middle (1) keypoints, and where they lie.
_FRACTIONS = np.linspace(0.08, 0.92, 20)
#: Half-length of a profile [px] (the handle is 9-30 px wide at 0.25-0.8 m) and its sampling step [px].
_HALF_PX, _STEP_PX = 24.0, 0.25
#: Smoothing of a profile along it [px], and the band around the axis where no edge is looked for [px].
_SIGMA_PX, _CORE_PX = 0.5, 1.5
#: The weaker edge's least gradient [grey levels per sample]: below it, no edge.
_MIN_EDGE = 1.0
#: A width this far (relative) from the median width is an outlier.
KEEP_FRACTION = 0.10
#: Widths a frame needs for the cue to count.
MIN_PROFILES = 6


@dataclass(frozen=True)
class HandleWidths:
    """The handle's widths read in one image.

    Attributes:
        centres_px: ``(M, 2)`` midpoints between the two edges of each kept profile [px].
        widths_px: ``(M,)`` the widths there, across the detected axis [px].
    """

    centres_px: NDArray[np.float64]
    widths_px: NDArray[np.float64]

    def __len__(self) -> int:
        return len(self.widths_px)


_NONE = HandleWidths(np.zeros((0, 2)), np.zeros(0))


def _peaks(values: NDArray[np.float32], idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """Sub-sample places of the peaks at ``idx`` of each row of ``values`` (a parabola through each peak and
    its neighbours; a peak at a row's end, or not a maximum, stays where it is)."""
    rows = np.arange(len(values))
    inner = (idx > 0) & (idx < values.shape[1] - 1)
    k = np.clip(idx, 1, values.shape[1] - 2)
    y0, y1, y2 = (values[rows, k + d].astype(np.float64) for d in (-1, 0, 1))
    den = y0 - 2.0 * y1 + y2
    shift = np.divide(0.5 * (y0 - y2), den, out=np.zeros(len(rows)), where=inner & (den < 0.0))
    return idx + shift


def profile_centres(keypoints_px: NDArray[np.float64]) -> NDArray[np.float64]:
    """Where the profiles cross the detected axis ``(M, 2)`` [px]; none when the axis is degenerate."""
    kp = np.asarray(keypoints_px, dtype=np.float64)
    axis = kp[5] - kp[4]
    length = float(np.linalg.norm(axis))
    if not (np.isfinite(length) and length > 4.0):
        return np.zeros((0, 2))
    return kp[4] + _FRACTIONS[:, None] * axis


def measure_handle_widths(image: NDArray[np.uint8], keypoints_px: NDArray[np.float64]) -> HandleWidths:
    """Read the handle's width across its detected axis in one ``(H, W, 3)`` RGB image (module docstring).

    ``keypoints_px``: the ``(7, 2)`` detected keypoints [px]. Returns no widths when the axis is
    degenerate, runs off the image, or too few profiles agree.
    """
    centres = profile_centres(keypoints_px)
    if not len(centres):
        return _NONE
    kp = np.asarray(keypoints_px, dtype=np.float64)
    axis = (kp[5] - kp[4]) / np.linalg.norm(kp[5] - kp[4])
    normal = np.array([-axis[1], axis[0]])
    s = np.arange(-_HALF_PX, _HALF_PX + 1e-9, _STEP_PX)
    pts = centres[:, None, :] + s[None, :, None] * normal
    h, w = image.shape[:2]
    inside = ((pts[..., 0] >= 0) & (pts[..., 0] <= w - 1) & (pts[..., 1] >= 0) & (pts[..., 1] <= h - 1)).all(axis=1)
    if inside.sum() < MIN_PROFILES:
        return _NONE
    centres, pts = centres[inside], pts[inside]
    grey = cv2.cvtColor(image, cv2.COLOR_RGB2GRAY).astype(np.float32)
    prof = cv2.remap(grey, pts[..., 0].astype(np.float32), pts[..., 1].astype(np.float32), cv2.INTER_LINEAR)
    prof = cv2.GaussianBlur(prof, (0, 0), sigmaX=_SIGMA_PX / _STEP_PX, sigmaY=1e-3)
    grad = np.gradient(prof, axis=1)
    # Each edge on its side of the axis, outside the axis' core.
    left, right = (s <= -_CORE_PX)[None, :], (s >= _CORE_PX)[None, :]
    # Either polarity: the edges' gradients have opposite signs; keep the pair whose weaker edge is stronger.
    rows = np.arange(len(grad))
    pairs = []
    for sign in (1.0, -1.0):
        i = np.argmax(np.where(left, sign * grad, -np.inf), axis=1)
        j = np.argmax(np.where(right, -sign * grad, -np.inf), axis=1)
        pairs.append((np.minimum(sign * grad[rows, i], -sign * grad[rows, j]), i, j))
    darker = pairs[1][0] > pairs[0][0]
    strength, i, j = (np.where(darker, b, a) for a, b in zip(*pairs))
    # A profile of no contrast, or with an "edge" at its end, has no handle on it.
    real = (strength >= _MIN_EDGE) & (i > 0) & (j < len(s) - 1)
    if real.sum() < MIN_PROFILES:
        return _NONE
    grad, centres, i, j = grad[real], centres[real], i[real], j[real]
    mag = np.abs(grad)
    lo, hi = _peaks(mag, i), _peaks(mag, j)
    widths = (hi - lo) * _STEP_PX
    mids = centres + (s[0] + 0.5 * (lo + hi) * _STEP_PX)[:, None] * normal
    med = float(np.median(widths))
    keep = np.abs(widths - med) <= KEEP_FRACTION * med
    if keep.sum() < MIN_PROFILES:
        return _NONE
    return HandleWidths(mids[keep], widths[keep])


def predicted_widths(R: NDArray[np.float64], t: NDArray[np.float64], K: NDArray[np.float64],
                     centres_px: NDArray[np.float64]) -> NDArray[np.float64]:
    """Widths [px] of the handle of a tool at ``(R, t)`` (tool in camera, [m]) at profiles centred on
    ``centres_px`` ``(M, 2)``, measured across the projected axis (module docstring)."""
    a = R[:, 2]
    d = np.c_[centres_px, np.ones(len(centres_px))] @ np.linalg.inv(K).T
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    cos = d @ a
    # The axis point t + z a nearest the ray s d.
    z = (cos * (d @ t) - a @ t) / np.maximum(1.0 - cos ** 2, 1e-12)
    P = t + z[:, None] * a
    n = np.cross(a, P)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)

    def project(X):
        q = X @ K.T
        return q[:, :2] / q[:, 2:]

    span = project(P + HANDLE_RADIUS_M * n) - project(P - HANDLE_RADIUS_M * n)
    along = project(P + 0.01 * a) - project(P)
    along /= np.maximum(np.linalg.norm(along, axis=1, keepdims=True), 1e-12)
    return np.abs(span[:, 0] * -along[:, 1] + span[:, 1] * along[:, 0])
