"""The D435i's depth stream, aligned to the colour image: the renderer's true depth with the stereo camera's errors.

An active stereo camera measures disparity ``d = f B / Z`` to a fraction of a pixel (the
"subpixel" RMS, Intel: about 0.08), so its depth error grows with the square of the distance:

    sigma_Z = Z^2 * subpixel / (f * B)

With the D435i's depth stream at 848 x 480 (f = 427.26 px) and its 50.09 mm baseline, that is
0.60 mm at 0.4 m and 2.4 mm at 0.8 m. The error is not independent per pixel: stereo
matching correlates a window, so the noise is a smooth field (Gaussian, ``correlation_px``).
At depth discontinuities the matcher fails (one infrared camera sees what the other cannot):
those pixels read 0, as the camera reports them. Depth comes in the camera's 1 mm unit,
aligned to the colour image (librealsense's ``align``), so a colour pixel indexes its depth.

    sigma_Z [mm] at Z with the defaults:
    | Z [m] | sigma_Z [mm] |
    | 0.3   | 0.34         |
    | 0.4   | 0.60         |
    | 0.6   | 1.35         |
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.validation import check_ranges

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["DepthCameraConfig", "depth_sigma_m", "measured_depth_mm"]


@dataclass(frozen=True)
class DepthCameraConfig:
    """The stereo depth camera's error model (defaults: RealSense D435i, sources in ``docs/lfd.md``).

    Attributes:
        focal_px: Focal length of the depth stream [px] (D435i at 848 x 480: 427.26).
        baseline_m: Distance between the infrared cameras [m] (50.09 mm).
        subpixel: RMS disparity error [px] (Intel: "best to use about 0.08").
        correlation_px: Standard deviation of the noise field's Gaussian correlation [px, colour image].
        scale_bias: Relative error of the depth scale (an uncalibrated unit: about 0.02; 0 after calibration).
        edge_m: Jump in true depth within a pixel's 3 x 3 neighbourhood above which the pixel reads 0 [m].
        max_m: Farthest depth reported [m]; beyond it, 0.
    """

    focal_px: float = 427.26
    baseline_m: float = 0.05009
    subpixel: float = 0.08
    correlation_px: float = 2.0
    scale_bias: float = 0.0
    edge_m: float = 0.01
    max_m: float = 3.0

    def __post_init__(self) -> None:
        check_ranges(self, {"focal_px": (1.0, 10_000.0), "baseline_m": (1e-3, 1.0), "subpixel": (0.0, 2.0),
                            "correlation_px": (0.0, 50.0), "scale_bias": (-0.2, 0.2), "edge_m": (1e-4, 1.0),
                            "max_m": (0.05, 65.0)})


def depth_sigma_m(z_m: NDArray[np.float64] | float, config: DepthCameraConfig | None = None) -> NDArray[np.float64]:
    """RMS depth error [m] at distance ``z_m`` [m]: ``z^2 * subpixel / (f * B)``."""
    cfg = config or DepthCameraConfig()
    return np.asarray(z_m, dtype=np.float64) ** 2 * cfg.subpixel / (cfg.focal_px * cfg.baseline_m)


def measured_depth_mm(true_depth_m: NDArray[np.float32], rng: np.random.Generator,
                      config: DepthCameraConfig | None = None) -> NDArray[np.uint16]:
    """What the camera reports for the true depth image ``(H, W)`` [m]: ``(H, W)`` uint16 [mm], 0 = no depth.

    The same generator state gives the same image, bit for bit.
    """
    cfg = config or DepthCameraConfig()
    z = np.asarray(true_depth_m, dtype=np.float32)
    if z.ndim != 2:
        raise ValueError(f"true depth must be a 2-D image, got shape {z.shape}")
    noise = rng.standard_normal(z.shape).astype(np.float32)
    if cfg.correlation_px > 0:
        noise = cv2.GaussianBlur(noise, (0, 0), cfg.correlation_px, borderType=cv2.BORDER_REFLECT)
        # A normalised 2-D Gaussian of std s keeps 1 / (2 s sqrt(pi)) of unit white noise's std.
        noise *= np.float32(2.0 * cfg.correlation_px * np.sqrt(np.pi))
    measured = z * np.float32(1.0 + cfg.scale_bias) + noise * depth_sigma_m(z, cfg).astype(np.float32)
    jump = cv2.dilate(z, np.ones((3, 3), np.uint8)) - cv2.erode(z, np.ones((3, 3), np.uint8))
    invalid = (jump > cfg.edge_m) | ~(z > 0) | (z > cfg.max_m)
    out = np.rint(np.clip(measured * 1e3, 0.0, 65535.0)).astype(np.uint16)
    out[invalid] = 0
    return out
