"""How a human expert moves the manual tool: its own orientation plus slow drift, tremor and speed changes.

Per frame ``k`` (time ``t_k = k / fps``) the expert's TCP is

    T_world_tcp(k) = T_world_burr(s_k) · [ R'_expert · Exp(δ_drift(t_k) + δ_tremor(t_k)) | p_k ]

with ``T_world_burr(s)`` the true burr frame at arclength ``s`` of the clockwise stroke, ``R'_expert``
the expert's orientation in the burr frame (by default the thesis' R_final), ``δ`` rotation
vectors in the TCP frame:

- drift: an Ornstein-Uhlenbeck process, rms ``drift_deg``, time constant ``drift_s`` (a hand
  that slowly changes its wrist angle);
- tremor: white noise band-passed to 8-12 Hz (physiological tremor), rms ``tremor_deg``;

and ``p_k`` the root point plus a positional tremor (rms ``tremor_mm``). The speed along the
root is a random-walk around ``speed_mm_s`` within ``±speed_change`` of it.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray
from scipy.signal import butter, sosfiltfilt
from scipy.spatial.transform import Rotation

__all__ = ["ExpertMotionConfig", "expert_variation", "stroke_arclengths"]


@dataclass(frozen=True)
class ExpertMotionConfig:
    """The human variation of a demonstration.

    Attributes:
        fps: Video frame rate [Hz].
        speed_mm_s: Mean speed along the burr root [mm/s].
        speed_change: Largest relative change of the speed (0.4: 60-140 % of the mean).
        drift_deg: Rms of the slow orientation drift, per axis [deg].
        drift_s: Time constant of the drift [s].
        tremor_deg: Rms of the orientation tremor, per axis [deg].
        tremor_mm: Rms of the positional tremor, per axis [mm].
    """

    fps: float = 15.0
    speed_mm_s: float = 20.0
    speed_change: float = 0.4
    drift_deg: float = 2.0
    drift_s: float = 1.5
    tremor_deg: float = 0.5
    tremor_mm: float = 0.2

    def __post_init__(self) -> None:
        check_ranges(self, {"fps": (1.0, 240.0), "speed_mm_s": (1.0, 200.0), "speed_change": (0.0, 0.9),
                            "drift_deg": (0.0, 20.0), "drift_s": (0.05, 60.0), "tremor_deg": (0.0, 10.0),
                            "tremor_mm": (0.0, 5.0)})


def stroke_arclengths(n_frames: int, config: ExpertMotionConfig, rng: np.random.Generator) -> NDArray[np.float64]:
    """Distance travelled along the root at each frame [mm], from 0, at the expert's varying speed."""
    walk = np.cumsum(rng.normal(0.0, 1.0, n_frames)) / np.sqrt(np.arange(1, n_frames + 1))
    speed = config.speed_mm_s * (1.0 + config.speed_change * np.tanh(walk))
    return np.r_[0.0, np.cumsum(speed[:-1] / config.fps)]


def expert_variation(n_frames: int, config: ExpertMotionConfig, rng: np.random.Generator
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-frame rotation perturbations ``(F, 3, 3)`` (TCP frame) and position tremor ``(F, 3)`` [m]."""
    dt = 1.0 / config.fps
    a = np.exp(-dt / config.drift_s)
    drift = np.zeros((n_frames, 3))
    drift[0] = rng.normal(0.0, 1.0, 3)
    for k in range(1, n_frames):  # OU process with unit stationary variance
        drift[k] = a * drift[k - 1] + np.sqrt(1.0 - a * a) * rng.normal(0.0, 1.0, 3)
    white = rng.normal(0.0, 1.0, (n_frames + 64, 3))
    nyquist = 0.5 * config.fps
    if nyquist > 12.5:
        band = sosfiltfilt(butter(2, [8.0 / nyquist, 12.0 / nyquist], btype="band", output="sos"), white, axis=0)
    else:  # a slow camera aliases the tremor: it shows as frame-to-frame jitter
        band = white
    band = band[32:32 + n_frames]
    band /= max(float(band.std()), 1e-12)
    rotvec = np.radians(config.drift_deg) * drift + np.radians(config.tremor_deg) * band
    position = 1e-3 * config.tremor_mm * rng.normal(0.0, 1.0, (n_frames, 3))
    return Rotation.from_rotvec(rotvec).as_matrix(), position
