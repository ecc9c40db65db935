"""From a ``demo_cam`` image to ``T_cam_tool``: locate, crop, keypoints, refine, PnP, disambiguate.

1. The locator finds the tool's centre on the image at 160 x 120.
2. The pose network reads the 256 px window around it (at 128 px): seven keypoints and a coarse
   rotation.
3. Two refinement networks read full-resolution 128 px windows, around the handle (its
   bottom and middle) and then around the blade (tip, heel, corners, the handle's bottom), and
   place those keypoints again. The pose is very sensitive to them: the keypoints lie nearly on
   a line (the handle's axis, and a 12 mm blade beside it), so depth and tilt trade off. With
   the true keypoints blurred by 1.5 px, only 82 % of the val split's poses pass ADD-S, against
   99.7 % at 0.5 px.
4. The keypoints are coplanar (:mod:`~deburr_env.lfd.hand_tool`), so planar PnP (IPPE, Collins
   and Bartoli 2014) returns two poses. Both are refined by Levenberg-Marquardt on a point and
   line reprojection error: full 2-D for the blade's five keypoints, and only across the
   handle's axis for its middle and top, whose place along a plain cylinder no window can see
   (their along-axis error, 3-6 px, set the depth wrong; val split: 44.6 % -> 57.2 % ADD-S).
   The one that reprojects better is kept, unless the other comes within ``ambiguity`` times
   its error and is closer to the network's rotation.
5. From colour alone, the handle's apparent width adds a depth cue
   (:mod:`~deburr_env.lfd.handle_width`): the widths read across the detected axis enter a second
   Levenberg-Marquardt fit of the planar pose kept, beside the keypoints (one pixel of width weighs
   as one pixel of reprojection). ``handle_width=False`` leaves it out.
6. With the aligned depth image (the D435i is an RGB-D camera), both poses are refined along the
   line of sight (:mod:`~deburr_env.lfd.depth_fit`), and the one the depth explains better is kept.
7. An estimate that cannot be right is flagged, not passed on (:attr:`ToolPose.flags`):
   ``"behind-camera"`` (the tool less than ``min_depth_m`` in front of the lens),
   ``"off-image"`` (a detected keypoint, or one reprojected from the pose, more than
   :data:`OFF_IMAGE_MARGIN_PX` outside the image: the tool ran off it, and its place there is a
   guess), ``"far-from-keypoints"`` (rms reprojection over ``max_reprojection_px``) and, with a
   depth image, ``"depth-unsupported"`` (no depth sample along the handle lies within the fit's
   gates of the pose, or none was read, so the colour pose is all there is; or the depth image sees
   past the blade, which nothing hides, to something behind where the pose puts it). Found on fresh
   samples, with nothing said: with the handle off the image, the tool 9 cm behind the camera at
   13.5 px; and an RGB-D pose 15 cm too far, its handle samples on the background behind it, the
   blade read 5 cm nearer than the pose put it.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.lfd.depth_fit import blade_seen_beyond, refine_with_depth
from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL
from deburr_env.lfd.handle_width import HandleWidths, measure_handle_widths, predicted_widths
from deburr_env.lfd.pose_dataset import (
    CROP_SIZE,
    CROP_WINDOW,
    FINE_WINDOW,
    LOCATOR_SIZE,
    REFINE_WINDOWS,
    crop_at,
    window_centre,
)
from deburr_env.lfd.pose_training import NETWORKS, make_network
from deburr_env.perception.weights import load_weights, weights_from
from deburr_env.validation import check_number

import cv2
import numpy as np
import torch
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

__all__ = ["POSE_FLAGS", "PoseEstimator", "ToolPose", "pose_flags"]


@dataclass(frozen=True)
class ToolPose:
    """One image's estimate.

    Attributes:
        T_cam_tool: 4x4 tool pose in the OpenCV camera frame [m].
        keypoints_px: ``(7, 2)`` detected keypoints [px, full image].
        reprojection_px: Rms reprojection error of the keypoints under ``T_cam_tool`` [px].
        rotation_net_deg: Angle between the network's coarse rotation and the PnP one [deg].
        flags: Why the estimate cannot be right (module docstring, step 7); empty when it may be.
    """

    T_cam_tool: NDArray[np.float64]
    keypoints_px: NDArray[np.float64]
    reprojection_px: float
    rotation_net_deg: float
    flags: tuple[str, ...] = ()

    @property
    def valid(self) -> bool:
        """No flag: the estimate may be right."""
        return not self.flags


#: Values of :attr:`ToolPose.flags`.
POSE_FLAGS = ("behind-camera", "off-image", "far-from-keypoints", "depth-unsupported")
#: How far past the image's edge a keypoint, detected or reprojected, may lie before the tool counts as off it [px].
OFF_IMAGE_MARGIN_PX = 2.0


def pose_flags(T_cam_tool: NDArray[np.float64], keypoints_px: NDArray[np.float64], reprojection_px: float,
               K: NDArray[np.float64], image_size: tuple[int, int] = (640, 480), min_depth_m: float = 0.05,
               max_reprojection_px: float = 5.0) -> tuple[str, ...]:
    """The :data:`POSE_FLAGS` one estimate raises (``image_size`` is ``(width, height)`` [px])."""
    flags = []
    p = T_cam_tool[:3, :3] @ KEYPOINTS_TOOL.T + T_cam_tool[:3, 3:4]
    if T_cam_tool[2, 3] < min_depth_m or (p[2] <= 0).any():
        flags.append("behind-camera")
    w, h = image_size
    with np.errstate(divide="ignore", invalid="ignore"):
        uv = (K @ p)[:2] / p[2]
    m = OFF_IMAGE_MARGIN_PX
    inside = lambda q: np.isfinite(q).all() and (q[..., 0] >= -0.5 - m).all() and (q[..., 0] <= w - 0.5 + m).all() \
        and (q[..., 1] >= -0.5 - m).all() and (q[..., 1] <= h - 0.5 + m).all()  # noqa: E731
    if not inside(np.asarray(keypoints_px)) or (not flags and not inside(uv.T)):
        flags.append("off-image")
    if not reprojection_px <= max_reprojection_px:
        flags.append("far-from-keypoints")
    return tuple(flags)


def _angle_deg(Ra: NDArray[np.float64], Rb: NDArray[np.float64]) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1.0) / 2.0, -1.0, 1.0))))


class PoseEstimator:
    """The shipped locator, pose and refinement networks (or those in ``weights_dir``), on the CPU.

    ``refine=False`` skips the refinement networks (the pose network's keypoints go to PnP);
    ``handle_width=False`` leaves the handle's width out of the colour fit (module docstring, step 5).
    Raises :class:`~deburr_env.exceptions.WeightsError` for missing or corrupt weight files.
    """

    def __init__(self, weights_dir: str | Path | None = None, K: NDArray[np.float64] | None = None,
                 refine: bool = True, ambiguity: float = 1.5, min_depth_m: float = 0.05,
                 max_reprojection_px: float = 5.0, handle_width: bool = True) -> None:
        from deburr_env.sim.camera import CameraIntrinsics

        folder = Path(weights_dir) if weights_dir is not None else None
        #: Name -> network and name -> its manifest (``locator``, ``pose``, ``refine``).
        self.nets, self.manifests = {}, {}
        for kind in NETWORKS if refine else ("locator", "pose"):  # a missing refinement file is an error too
            net = make_network(kind)
            self.manifests[kind] = load_weights(net, weights_from(folder, NETWORKS[kind]))
            self.nets[kind] = net.eval()
        self.K = CameraIntrinsics().K if K is None else np.asarray(K, dtype=np.float64)
        #: Ratio of reprojection errors within which the network's rotation picks the planar pose.
        self.ambiguity = float(ambiguity)
        #: Flag thresholds (:func:`pose_flags`): nearest tool distance [m], largest rms reprojection [px].
        self.min_depth_m = check_number("min_depth_m", min_depth_m, 0.0, 10.0)
        self.max_reprojection_px = check_number("max_reprojection_px", max_reprojection_px, 0.0, 1e3)
        if not isinstance(handle_width, bool):
            raise ConfigError(f"handle_width must be True or False, got {handle_width!r}")
        #: Whether the colour fit reads the handle's width (module docstring, step 5).
        self.handle_width = handle_width

    @torch.no_grad()
    def estimate(self, images: NDArray[np.uint8], depths: NDArray[np.uint16] | None = None) -> list[ToolPose]:
        """Estimate the tool pose in each of ``(N, 480, 640, 3)`` uint8 images (or one ``(480, 640, 3)``).

        ``depths``: the aligned depth images, ``(N, 480, 640)`` uint16 [mm] (0: no depth), as the D435i
        gives them; with them, each pose is refined in depth (:mod:`~deburr_env.lfd.depth_fit`).
        """
        images = np.asarray(images)
        if images.ndim == 3:
            images = images[None]
        if images.ndim != 4 or images.shape[1:] != (480, 640, 3) or images.dtype != np.uint8:
            raise ConfigError(f"images must be (N, 480, 640, 3) uint8 demo_cam frames, got {images.shape} "
                              f"{images.dtype}")
        if depths is not None:
            depths = np.asarray(depths)
            if depths.ndim == 2:
                depths = depths[None]
            if depths.shape != images.shape[:3] or depths.dtype != np.uint16:
                raise ConfigError(f"depths must be {images.shape[:3]} uint16 [mm] aligned to the images, got "
                                  f"{depths.shape} {depths.dtype}")
        kps, R_nets = self.keypoints(images)
        colour_only = self.handle_width and depths is None
        return [self._pnp(k, R, None if depths is None else depths[i], images[i] if colour_only else None)
                for i, (k, R) in enumerate(zip(kps, R_nets))]

    @torch.no_grad()
    def keypoints(self, images: NDArray[np.uint8]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The keypoints ``(N, 7, 2)`` [px, full image] and the network's rotations ``(N, 3, 3)``."""
        def tensor(batch):
            return torch.from_numpy(np.stack(batch)).permute(0, 3, 1, 2).float() / 255.0

        small = [cv2.resize(im, LOCATOR_SIZE, interpolation=cv2.INTER_AREA) for im in images]
        c_small, _, _ = self.nets["locator"](tensor(small))
        sx, sy = 640.0 / LOCATOR_SIZE[0], 480.0 / LOCATOR_SIZE[1]
        centres = np.c_[(c_small[:, 0, 0].numpy() + 0.5) * sx - 0.5, (c_small[:, 0, 1].numpy() + 0.5) * sy - 0.5]
        crops, origins = zip(*(crop_at(im, c) for im, c in zip(images, centres)))
        kp, _, R_net = self.nets["pose"](tensor(crops))
        scale = CROP_WINDOW / CROP_SIZE
        kp_full = (kp.numpy().astype(np.float64) + 0.5) * scale - 0.5 + np.asarray(origins)[:, None, :]
        for name in ("handle", "blade"):  # the blade last: its window places the handle's bottom best
            net = self.nets.get(f"refine_{name}")
            if net is None:
                continue
            fine, fine_origins = zip(*(crop_at(im, window_centre(k, name), FINE_WINDOW, FINE_WINDOW)
                                       for im, k in zip(images, kp_full)))
            kp_fine, _, _ = net(tensor(fine))
            placed = kp_fine.numpy().astype(np.float64) + np.asarray(fine_origins)[:, None]
            kp_full[:, list(REFINE_WINDOWS[name])] = placed
        return kp_full, R_net.numpy().astype(np.float64)

    def _pnp(self, keypoints: NDArray[np.float64], R_net: NDArray[np.float64],
             depth_mm: NDArray[np.uint16] | None = None, image: NDArray[np.uint8] | None = None) -> ToolPose:
        """The pose from the keypoints (and the depth image, or the handle's width in ``image``)."""
        obj = KEYPOINTS_TOOL.astype(np.float64)
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, keypoints, self.K, None, flags=cv2.SOLVEPNP_IPPE)
        starts = [(r.ravel(), t.ravel()) for r, t in zip(rvecs[:n], tvecs[:n]) if t[2, 0] > 0]
        if not starts:  # nothing in front of the camera: the network's rotation, the tool 0.4 m away
            starts = [(cv2.Rodrigues(R_net)[0].ravel(), np.array([0.0, 0.0, 0.4]))]
        candidates = []  # (rms [px], angle to the network's rotation [deg], depth cost, x, depth samples used)
        for rvec, tvec in starts:
            x = least_squares(_point_line_residuals, np.r_[rvec, tvec], args=(self.K, keypoints), method="lm").x
            cost, used = 0.0, -1
            if depth_mm is not None:
                x, used, cost = refine_with_depth(x, lambda y: _point_line_residuals(y, self.K, keypoints), self.K,
                                                  depth_mm, keypoints)
            candidates.append((*self._scores(x, keypoints, R_net), cost, x, used))
        if depth_mm is not None and all(np.isfinite(c[2]) for c in candidates):
            best = min(candidates, key=lambda c: c[2])  # the depth tells the two planar poses apart
        else:
            candidates.sort(key=lambda c: c[0])
            best = candidates[0]
            if len(candidates) > 1 and candidates[1][0] <= self.ambiguity * max(best[0], 1e-9) \
                    and candidates[1][1] < best[1]:
                best = candidates[1]  # both explain the keypoints: the network's rotation decides
        rms, angle, _, x, used = best
        widths = None if image is None else measure_handle_widths(image, keypoints)
        if widths is not None and len(widths):  # the planar pose chosen, its depth from the handle's width
            x = least_squares(_with_widths, x, args=(self.K, keypoints, widths), method="lm").x
            rms, angle = self._scores(x, keypoints, R_net)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = Rotation.from_rotvec(x[:3]).as_matrix(), x[3:]
        flags = pose_flags(T, keypoints, rms, self.K, min_depth_m=self.min_depth_m,
                           max_reprojection_px=self.max_reprojection_px)
        if depth_mm is not None and (used == 0 or blade_seen_beyond(T, self.K, depth_mm, keypoints)):
            flags += ("depth-unsupported",)
        return ToolPose(T, keypoints, rms, angle, flags)

    def _scores(self, x: NDArray[np.float64], keypoints: NDArray[np.float64], R_net: NDArray[np.float64]
                ) -> tuple[float, float]:
        """Pose ``x``'s rms reprojection error per keypoint (two residuals each) [px] and its angle to the
        network's rotation ``R_net`` [deg]."""
        rms = float(np.sqrt(2.0 * np.mean(_point_line_residuals(x, self.K, keypoints) ** 2)))
        return rms, _angle_deg(Rotation.from_rotvec(x[:3]).as_matrix(), R_net)


def _point_line_residuals(x: NDArray[np.float64], K: NDArray[np.float64], keypoints: NDArray[np.float64]
                          ) -> NDArray[np.float64]:
    """Reprojection residuals [px] of pose ``x = (rotation vector, t)``: full 2-D for the blade's keypoints,
    across the handle's axis only for the handle's middle and top (:data:`_AXIS_ONLY`)."""
    R = Rotation.from_rotvec(x[:3]).as_matrix()
    p = KEYPOINTS_TOOL @ R.T + x[3:]
    e = (p @ K.T)[:, :2] / p[:, 2:] - keypoints
    axis = keypoints[_AXIS_ONLY[0]] - keypoints[4]
    normal = np.array([-axis[1], axis[0]]) / max(float(np.linalg.norm(axis)), 1e-9)
    full = [i for i in range(len(keypoints)) if i not in _AXIS_ONLY]
    return np.r_[e[full].ravel(), e[list(_AXIS_ONLY)] @ normal]


def _with_widths(x: NDArray[np.float64], K: NDArray[np.float64], keypoints: NDArray[np.float64],
                 widths: HandleWidths) -> NDArray[np.float64]:
    """:func:`_point_line_residuals` and the handle's width residuals [px] (predicted minus read)."""
    R = Rotation.from_rotvec(x[:3]).as_matrix()
    return np.r_[_point_line_residuals(x, K, keypoints),
                 predicted_widths(R, x[3:], K, widths.centres_px) - widths.widths_px]


#: Keypoints whose place along the handle's axis a window cannot see (a plain cylinder): only their
#: distance across the axis counts in the fit.
_AXIS_ONLY = (5, 6)
