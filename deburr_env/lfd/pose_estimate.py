"""From a ``demo_cam`` image to ``T_cam_tool``: locate, crop, keypoints, PnP, disambiguate, refine.

1. The locator finds the tool's centre on the image at 160 x 120.
2. The pose network reads the 256 px window around it (at 128 px): seven keypoints and a coarse
   rotation.
3. The keypoints are coplanar (:mod:`~deburr_env.lfd.hand_tool`), so planar PnP (IPPE, Collins
   and Bartoli 2014) returns two poses; the one whose rotation is closer to the network's is
   kept, then refined by Levenberg-Marquardt on the reprojection error (OpenCV).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL
from deburr_env.lfd.pose_dataset import CROP_SIZE, CROP_WINDOW, LOCATOR_SIZE, crop_at
from deburr_env.lfd.pose_net import HeatmapNet
from deburr_env.lfd.pose_training import LOCATOR_WEIGHTS, POSE_WEIGHTS
from deburr_env.perception.weights import load_weights, weights_from

import cv2
import numpy as np
import torch
from numpy.typing import NDArray

__all__ = ["PoseEstimator", "ToolPose"]


@dataclass(frozen=True)
class ToolPose:
    """One image's estimate.

    Attributes:
        T_cam_tool: 4x4 tool pose in the OpenCV camera frame [m].
        keypoints_px: ``(7, 2)`` detected keypoints [px, full image].
        reprojection_px: Rms reprojection error of the keypoints under ``T_cam_tool`` [px].
        rotation_net_deg: Angle between the network's coarse rotation and the PnP one [deg].
    """

    T_cam_tool: NDArray[np.float64]
    keypoints_px: NDArray[np.float64]
    reprojection_px: float
    rotation_net_deg: float


def _angle_deg(Ra: NDArray[np.float64], Rb: NDArray[np.float64]) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(Ra.T @ Rb) - 1.0) / 2.0, -1.0, 1.0))))


class PoseEstimator:
    """The shipped locator and pose network (or those in ``weights_dir``), on the CPU.

    Raises :class:`~deburr_env.exceptions.WeightsError` for missing or corrupt weight files.
    """

    def __init__(self, weights_dir: str | Path | None = None, K: NDArray[np.float64] | None = None) -> None:
        from deburr_env.sim.camera import CameraIntrinsics

        folder = Path(weights_dir) if weights_dir is not None else None
        self.locator = HeatmapNet(1, rotation=False, width=24)
        self.locator_manifest = load_weights(self.locator, weights_from(folder, LOCATOR_WEIGHTS))
        self.net = HeatmapNet(len(KEYPOINTS_TOOL), rotation=True, width=32)
        self.manifest = load_weights(self.net, weights_from(folder, POSE_WEIGHTS))
        self.locator.eval()
        self.net.eval()
        self.K = CameraIntrinsics().K if K is None else np.asarray(K, dtype=np.float64)

    @torch.no_grad()
    def estimate(self, images: NDArray[np.uint8]) -> list[ToolPose]:
        """Estimate the tool pose in each of ``(N, 480, 640, 3)`` uint8 images (or one ``(480, 640, 3)``)."""
        images = np.asarray(images)
        if images.ndim == 3:
            images = images[None]
        if images.ndim != 4 or images.shape[1:] != (480, 640, 3) or images.dtype != np.uint8:
            raise ConfigError(f"images must be (N, 480, 640, 3) uint8 demo_cam frames, got {images.shape} "
                              f"{images.dtype}")
        small = np.stack([cv2.resize(im, LOCATOR_SIZE, interpolation=cv2.INTER_AREA) for im in images])
        c_small, _, _ = self.locator(torch.from_numpy(small).permute(0, 3, 1, 2).float() / 255.0)
        sx, sy = 640.0 / LOCATOR_SIZE[0], 480.0 / LOCATOR_SIZE[1]
        centres = np.c_[(c_small[:, 0, 0].numpy() + 0.5) * sx - 0.5, (c_small[:, 0, 1].numpy() + 0.5) * sy - 0.5]
        crops, origins = zip(*(crop_at(im, c) for im, c in zip(images, centres)))
        kp, _, R_net = self.net(torch.from_numpy(np.stack(crops)).permute(0, 3, 1, 2).float() / 255.0)
        scale = CROP_WINDOW / CROP_SIZE
        kp_full = (kp.numpy().astype(np.float64) + 0.5) * scale - 0.5 + np.asarray(origins)[:, None, :]
        return [self._pnp(k, R.numpy().astype(np.float64)) for k, R in zip(kp_full, R_net)]

    def _pnp(self, keypoints: NDArray[np.float64], R_net: NDArray[np.float64]) -> ToolPose:
        obj = KEYPOINTS_TOOL.astype(np.float64)
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, keypoints, self.K, None, flags=cv2.SOLVEPNP_IPPE)
        best = None
        for rvec, tvec in zip(rvecs[:n], tvecs[:n]):
            R, _ = cv2.Rodrigues(rvec)
            if tvec[2, 0] <= 0:
                continue  # behind the camera
            score = _angle_deg(R, R_net)
            if best is None or score < best[0]:
                best = (score, rvec, tvec)
        if best is None:  # no planar solution in front: the network's rotation, translation by PnP
            rvec, _ = cv2.Rodrigues(R_net)
            _, rvec, tvec = cv2.solvePnP(obj, keypoints, self.K, None, rvec, np.array([[0.0], [0.0], [0.4]]),
                                         useExtrinsicGuess=True, flags=cv2.SOLVEPNP_ITERATIVE)
        else:
            rvec, tvec = best[1], best[2]
        rvec, tvec = cv2.solvePnPRefineLM(obj, keypoints, self.K, None, rvec, tvec)
        R, _ = cv2.Rodrigues(rvec)
        T = np.eye(4)
        T[:3, :3], T[:3, 3] = R, tvec.ravel()
        proj, _ = cv2.projectPoints(obj, rvec, tvec, self.K, None)
        rms = float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - keypoints) ** 2, axis=1))))
        return ToolPose(T, keypoints, rms, _angle_deg(R, R_net))
