"""Refine an image-only tool pose with the aligned depth image: where along the line of sight the tool is.

From colour alone the pose is weak in depth: the keypoints lie nearly on a line, so depth and
tilt trade off (:mod:`~deburr_env.lfd.pose_estimate`). The D435i measures that depth directly,
to about 0.6 mm at 0.4 m (:mod:`~deburr_env.sim.depth_camera`). The fit adds depth residuals to
the keypoints' reprojection residuals and solves again:

- **handle**: depth is read (median of the valid pixels of a 5 x 5 window) at pixels along the
  detected handle axis, from the bottom keypoint to past the top one. The model's depth at such a
  pixel is where its ray first meets the Ø12 mm cylinder around the estimated axis. With the ray
  ``p(s) = s d`` (``d_z = 1``, so ``s`` is the depth) and the axis through ``c`` along unit
  ``a``, write ``D = d - (d.a) a`` and ``W = (c.a) a - c``; the cylinder is
  ``|s D + W|^2 = r^2``, and the smaller root is the front surface. A ray that misses it
  (the estimate is off) uses the depth of its closest approach.
- **blade**: depth at the centre of its four keypoints, against the ray's meeting with the blade's
  plane (the blade is 1 mm thick), when the plane is not seen edge-on.

The colour pose is first slid along its line of sight to where the samples the fist cannot
reach (the handle's bottom, the blade) agree best: its depth is off by a few per cent, its other
errors are small. Those samples then enter a robust solve (Cauchy loss); with all of them, the
fit would tilt the handle toward the fist. Then every sample is gated, one-sidedly: the hand
grips the top of the handle and hides it with something nearer, so a sample measured more than
2.5 mm nearer than the model is hidden, and one measured more than 4 mm farther (the tool cannot
be seen through) is an error. Both are dropped and the pose solved again by
Levenberg-Marquardt, until the kept set settles. One millimetre of depth weighs as much as one pixel.
"""

from __future__ import annotations

from typing import Callable

from deburr_env.lfd.hand_tool import T_TOOL_TCP

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

__all__ = ["HANDLE_RADIUS_M", "blade_seen_beyond", "depth_samples", "refine_with_depth"]

#: Radius of the hand tool's handle [m] (``assets/deburr_blade/hand_tool.xml``).
HANDLE_RADIUS_M = 0.006
#: Normal of the blade's plane in the tool frame (the plane holds the handle's axis and the TCP's x).
_BLADE_NORMAL = np.cross(T_TOOL_TCP[:3, 0], [0.0, 0.0, 1.0])
_BLADE_NORMAL /= np.linalg.norm(_BLADE_NORMAL)
#: Where along the detected axis (0: the bottom keypoint, 1: the top keypoint) depth is read.
_HANDLE_FRACTIONS = np.linspace(0.1, 1.35, 18)
_WINDOW = 2  # half-size of the depth window [px]
_MIN_VALID = 8  # valid depth pixels a window needs
_GATE_MM = 4.0
#: A sample whose measured depth is this much nearer than the model is taken as hidden by something [mm].
_OCCLUDER_MM = 2.5
#: Rounds of dropping the samples the fit cannot explain and solving again.
_GATE_ROUNDS = 3
#: The fist (its centre 30-65 mm from the handle's end, 36 mm half-length) does not reach the handle below
#: z = 100 mm: fraction 0.5 of the way from the bottom keypoint (z = 150) to the top one (z = 60).
_CLEAR_OF_FIST = 0.5
#: Robust loss of the first solve and of the score that picks a pose, and its scale [px or mm]. Cauchy's
#: influence falls off beyond the scale: a fist 20 mm nearer than the handle it hides pulls almost nothing.
_LOSS, _SCALE = "cauchy", 2.0
#: Scalings of the colour pose's translation tried before the fit (its depth error is a few per cent).
_SLIDES = np.linspace(0.85, 1.15, 61)  # depth residual beyond which a sample is dropped after the robust solve
#: Rays that meet the blade's plane at less than this cosine are not used.
_MIN_BLADE_COS = 0.3


def _window_depth_m(depth_mm: NDArray[np.uint16], px: NDArray[np.float64]) -> float:
    c, r = int(np.floor(px[0])), int(np.floor(px[1]))
    h, w = depth_mm.shape
    if not (_WINDOW <= r < h - _WINDOW and _WINDOW <= c < w - _WINDOW):
        return np.nan
    win = depth_mm[r - _WINDOW:r + _WINDOW + 1, c - _WINDOW:c + _WINDOW + 1]
    valid = win[win > 0]
    return float(np.median(valid)) * 1e-3 if valid.size >= _MIN_VALID else np.nan


def depth_samples(depth_mm: NDArray[np.uint16], keypoints_px: NDArray[np.float64]
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]:
    """Pixels where depth is read, their measured depth [m], which lie on the handle (else the blade),
    and which lie where the fist does not reach (the handle's bottom third, and the blade).

    Args:
        depth_mm: ``(H, W)`` uint16 depth aligned to the colour image [mm], 0 = none.
        keypoints_px: ``(7, 2)`` detected keypoints [px].
    """
    bottom, top = keypoints_px[4], keypoints_px[6]
    px = [bottom + f * (top - bottom) for f in _HANDLE_FRACTIONS] + [keypoints_px[:4].mean(axis=0)]
    px = np.asarray(px)
    z = np.array([_window_depth_m(depth_mm, p) for p in px])
    on_handle = np.r_[np.ones(len(_HANDLE_FRACTIONS), bool), False]
    clear = np.r_[_HANDLE_FRACTIONS <= _CLEAR_OF_FIST, True]
    ok = np.isfinite(z)
    return px[ok], z[ok], on_handle[ok], clear[ok]


def _rays(px: NDArray[np.float64], K: NDArray[np.float64]) -> NDArray[np.float64]:
    """The camera rays ``(N, 3)`` through pixels ``px`` ``(N, 2)``, scaled to ``z = 1``."""
    return np.c_[(px - K[:2, 2]) / np.diag(K)[:2], np.ones(len(px))]


def _model_depth(x: NDArray[np.float64], rays: NDArray[np.float64], on_handle: NDArray[np.bool_]
                 ) -> NDArray[np.float64]:
    """Depth [m] at which each ray (``(N, 3)``, ``z = 1``) meets the tool posed at ``x`` (rotvec, t)."""
    R = Rotation.from_rotvec(x[:3]).as_matrix()
    c, a = x[3:], R[:, 2]
    D = rays - np.outer(rays @ a, a)
    W = (c @ a) * a - c
    dd, dw, ww = np.einsum("ij,ij->i", D, D), D @ W, W @ W
    disc = dw ** 2 - dd * (ww - HANDLE_RADIUS_M ** 2)
    s = np.where(disc >= 0, (-dw - np.sqrt(np.maximum(disc, 0.0))) / dd, -dw / dd)
    n = R @ _BLADE_NORMAL
    s_blade = (n @ c) / (rays @ n)
    return np.where(on_handle, s, s_blade)


def refine_with_depth(x0: NDArray[np.float64], residuals: Callable[[NDArray[np.float64]], NDArray[np.float64]],
                      K: NDArray[np.float64], depth_mm: NDArray[np.uint16], keypoints_px: NDArray[np.float64],
                      ) -> tuple[NDArray[np.float64], int, float]:
    """The pose ``x = (rotation vector, t [m])`` that explains both the keypoints and the depth image.

    Args:
        x0: Start (the colour-only pose).
        residuals: The keypoints' reprojection residuals [px] of a pose.
        K: 3x3 camera matrix [px] (the depth is aligned to this camera).
        depth_mm: ``(H, W)`` uint16 aligned depth [mm], 0 = none.
        keypoints_px: ``(7, 2)`` detected keypoints [px].

    Returns:
        The refined pose, the number of depth samples it used (0: ``x0`` unchanged), and its robust cost:
        the mean Cauchy loss (scale 2) of all its residuals, keypoints [px] and every depth sample [mm].
    """
    px, z, on_handle, clear = depth_samples(depth_mm, keypoints_px)
    rays = _rays(px, K)
    if not (on_handle & clear).any():  # the blade alone cannot set the tilt: keep the colour pose
        return x0, 0, np.inf

    def depth_res_mm(x, keep=slice(None)):
        return 1e3 * (_model_depth(x, rays[keep], on_handle[keep]) - z[keep])

    def stacked(x, keep):
        return np.r_[residuals(x), depth_res_mm(x, keep)]

    # Slide the colour pose along its line of sight first, judged by the samples the fist cannot
    # hide: its depth is tens of millimetres off, beyond the robust loss's reach; its other errors are small.
    slides = [np.r_[x0[:3], x0[3:] * k] for k in _SLIDES]
    x = min(slides, key=lambda y: _robust_cost(depth_res_mm(y, clear)))
    x = least_squares(stacked, x, args=(clear,), method="trf", loss=_LOSS, f_scale=_SCALE).x
    keep = np.zeros(len(z), bool)
    for _ in range(_GATE_ROUNDS):
        r = depth_res_mm(x)
        # The model nearer than the measurement is an error; farther, something hides the tool.
        new_keep = (r >= -_GATE_MM) & (r <= _OCCLUDER_MM)
        if not (new_keep & on_handle).any():
            return x0, 0, _robust_cost(stacked(x0, np.ones(len(z), bool)))
        if np.array_equal(new_keep, keep):
            break
        keep = new_keep
        x = least_squares(stacked, x, args=(keep,), method="lm").x
    return x, int(keep.sum()), _robust_cost(stacked(x, np.ones(len(z), bool)))


def _robust_cost(r: NDArray[np.float64]) -> float:
    return float(np.mean(_SCALE ** 2 * np.log1p((r / _SCALE) ** 2)))  # least_squares' "cauchy" rho


def blade_seen_beyond(T_cam_tool: NDArray[np.float64], K: NDArray[np.float64], depth_mm: NDArray[np.uint16],
                      keypoints_px: NDArray[np.float64]) -> bool:
    """Whether the depth image reads the blade's sample more than the gate (4 mm) beyond where the pose
    ``T_cam_tool`` [m] puts the blade: the camera sees past a blade nothing hides, so the pose is wrong.

    (A sample read *nearer* than the model may be a finger in front; one read beyond cannot be.)
    """
    px, z, on_handle, _ = depth_samples(depth_mm, keypoints_px)
    blade = ~on_handle
    if not blade.any():
        return False
    rays = _rays(px[blade], K)
    x = np.r_[Rotation.from_matrix(T_cam_tool[:3, :3]).as_rotvec(), T_cam_tool[:3, 3]]
    model = _model_depth(x, rays, on_handle[blade])
    return bool(np.any(1e3 * (model - z[blade]) < -_GATE_MM))
