"""T' from the videos (thesis §6.2.2, eq. 6.3) and the learned orientation file the ``lfd`` planner uses.

Per frame ``k`` with the estimated tool pose ``T_cam_tool(k)``:

    T'_k = T_burr(k)^-1 · T_world_cam · T_cam_tool(k) · T_tool_tcp

where ``T_burr(k)`` is the burr frame at the outline point nearest to the estimated tip (the
sole's pose on the fixture is known: the cell clamped it there), at the parting line.

**The tip on the root.** A free 6-D pose of this tool is poorly conditioned: its keypoints lie
nearly on a line, so depth and tilt trade off (:mod:`~deburr_env.lfd.pose_estimate`). But a
demonstrating expert cuts: the blade's tip is on the burr root, a curve the cell knows.
:func:`pose_with_tip_on_root` therefore keeps the tip on that curve and fits the rotation and
where along the curve the tip is (4 unknowns instead of 6) to the keypoints, starting from the
root point under the detected tip. The thesis' T' assumes the same contact.

The orientations of all frames of all videos are averaged by the L1 geodesic median
(:func:`~deburr_env.lfd.rotation_average.geodesic_median`): robust to the frames where the
network failed. Frames whose keypoints reproject worse than ``max_reprojection_px``, and frames
whose estimate is flagged (:attr:`~deburr_env.lfd.pose_estimate.ToolPose.flags`: behind the camera,
off the image), are dropped first: refused, not averaged. T' comes with its spread (the kept
frames' geodesic distance to it: median and 90th percentile) and the frames it rests on, and a
video that keeps fewer than ``min_frames`` frames is refused (:class:`TooFewFramesError`), naming
the frames it lost and why.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import DeburrError, WeightsError
from deburr_env.geometry.burrs import points_on_outline
from deburr_env.geometry.frames import burr_frames_sole
from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL, T_TOOL_TCP
from deburr_env.lfd.rotation_average import chordal_mean, geodesic_median
from deburr_env.paths import WEIGHTS_DIR
from deburr_env.sim.episode import CellDraw
from deburr_env.validation import check_integer

import numpy as np
from numpy.typing import NDArray
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

__all__ = ["LEARNED_ORIENTATION", "LearnedOrientation", "TooFewFramesError", "frame_orientations", "learn_orientation",
           "load_learned_orientation", "nearest_burr_frame", "pose_with_tip_on_root", "save_learned_orientation"]

#: The shipped learned orientation (``assets/weights``).
LEARNED_ORIENTATION = WEIGHTS_DIR / "lfd_orientation.json"


def nearest_burr_frame(draw: CellDraw, p_world: NDArray[np.float64], step_mm: float = 0.25) -> NDArray[np.float64]:
    """The burr frame (world, 4x4 [m]) at the outline point nearest to ``p_world`` (in the plate's plane)."""
    wp = draw.workpiece
    s = np.arange(0.0, wp.perimeter_mm, step_mm)
    pts, _ = points_on_outline(wp.nominal_mm, s)
    T_sole_world = np.linalg.inv(draw.T_world_sole)
    p = (T_sole_world[:3, :3] @ p_world + T_sole_world[:3, 3]) * 1e3
    k = int(np.argmin(np.sum((pts - p[:2]) ** 2, axis=1)))
    return draw.T_world_sole @ burr_frames_sole(wp.nominal_mm, s[k:k + 1], wp.parting_z_mm)[0]


def _root_world(draw: CellDraw, s_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Root points (world [m], ``(N, 3)``) at arclengths ``s_mm`` of the nominal outline, at the parting line."""
    wp = draw.workpiece
    pts, _ = points_on_outline(wp.nominal_mm, np.atleast_1d(s_mm))
    local = np.c_[pts * 1e-3, np.full(len(pts), wp.parting_z_mm * 1e-3)]
    return local @ draw.T_world_sole[:3, :3].T + draw.T_world_sole[:3, 3]


def _root_under_tip(draw: CellDraw, T_world_cam: NDArray[np.float64], K: NDArray[np.float64],
                    tip_px: NDArray[np.float64], tip_world: NDArray[np.float64], radius_px: float = 2.0,
                    step_mm: float = 0.25) -> float:
    """The arclength [mm] of the root point under the detected tip: of the root points whose images lie
    within ``radius_px`` of the nearest one to ``tip_px``, the closest to the estimated tip ``tip_world``.

    The image places the tip well across the line of sight and poorly along it, so the pixel
    chooses; where the line of sight meets the root twice (near and far side of the sole), the
    3-D estimate does.
    """
    s = np.arange(0.0, draw.workpiece.perimeter_mm, step_mm)
    roots = _root_world(draw, s)
    T_cam_world = np.linalg.inv(T_world_cam)
    p = roots @ T_cam_world[:3, :3].T + T_cam_world[:3, 3]
    d_px = np.linalg.norm((p @ K.T)[:, :2] / p[:, 2:] - tip_px, axis=1)
    near = np.flatnonzero(d_px <= d_px.min() + radius_px)
    return float(s[near[int(np.argmin(np.linalg.norm(roots[near] - tip_world, axis=1)))]])


def _tool_on_root(x: NDArray[np.float64], draw: CellDraw, T_cam_world: NDArray[np.float64]) -> NDArray[np.float64]:
    """The tool pose (camera frame) for ``x = (rotation vector of R_cam_tool, arclength of the tip [mm])``."""
    T = np.eye(4)
    T[:3, :3] = Rotation.from_rotvec(x[:3]).as_matrix()
    tip = T_cam_world[:3, :3] @ _root_world(draw, x[3:4])[0] + T_cam_world[:3, 3]
    T[:3, 3] = tip - T[:3, :3] @ T_TOOL_TCP[:3, 3]
    return T


def _reprojection(x, draw, T_cam_world, K, keypoints_px):
    T = _tool_on_root(x, draw, T_cam_world)
    p = KEYPOINTS_TOOL @ T[:3, :3].T + T[:3, 3]
    return ((p @ K.T)[:, :2] / p[:, 2:] - keypoints_px).ravel()


def pose_with_tip_on_root(draw: CellDraw, T_world_cam: NDArray[np.float64], K: NDArray[np.float64],
                          keypoints_px: NDArray[np.float64], T_cam_tool: NDArray[np.float64]
                          ) -> tuple[NDArray[np.float64], float]:
    """The tool pose (camera frame, 4x4 [m]) with its tip on the burr root, and its rms reprojection [px].

    Unknowns: the rotation and where along the root the tip is (4, against 14 keypoint
    coordinates). The tip starts at the root point under the detected tip
    (:func:`_root_under_tip`) and the rotation at the estimate's, and at the estimate turned by
    25 deg about the camera's x and y axes both ways; the best of the five fits is kept.
    """
    T = np.asarray(T_cam_tool, dtype=np.float64)
    kp = np.asarray(keypoints_px, dtype=np.float64)
    T_cam_world = np.linalg.inv(T_world_cam)
    s0 = _root_under_tip(draw, T_world_cam, K, kp[0], (T_world_cam @ T @ T_TOOL_TCP)[:3, 3])
    R0 = Rotation.from_matrix(T[:3, :3])
    starts = [R0] + [Rotation.from_rotvec(np.radians(25.0) * np.array(a, dtype=float)) * R0
                     for a in ((1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0))]
    best = min((least_squares(_reprojection, np.r_[r.as_rotvec(), s0], args=(draw, T_cam_world, K, kp),
                              method="lm", diff_step=1e-6) for r in starts), key=lambda f: f.cost)
    rms = float(np.sqrt(np.mean(np.sum(best.fun.reshape(-1, 2) ** 2, axis=1))))
    return _tool_on_root(best.x, draw, T_cam_world), rms


def frame_orientations(draw: CellDraw, T_world_cam: NDArray[np.float64], T_cam_tool: NDArray[np.float64]
                       ) -> NDArray[np.float64]:
    """``(F, 4, 4)`` T' of each frame from the estimated tool poses ``(F, 4, 4)``."""
    T_world_tcp = T_world_cam @ T_cam_tool @ T_TOOL_TCP
    return np.stack([np.linalg.inv(nearest_burr_frame(draw, T[:3, 3])) @ T for T in T_world_tcp])


@dataclass(frozen=True)
class LearnedOrientation:
    """The orientation learned from the videos.

    Attributes:
        R: 3x3 TCP orientation in the burr frame (the geodesic median over all kept frames).
        R_chordal: The L2 chordal mean of the same frames, for comparison.
        per_video: ``(V, 3, 3)`` the median of each video alone.
        frames_used: Frames kept per video.
        frames_total: Frames per video.
        frames_flagged: Frames per video whose estimate was flagged (dropped whatever their reprojection).
        spread_deg: Geodesic distance of the kept frames' T' to ``R``: median [deg].
        spread_p90_deg: The same, 90th percentile [deg].
    """

    R: NDArray[np.float64]
    R_chordal: NDArray[np.float64]
    per_video: NDArray[np.float64]
    frames_used: tuple[int, ...]
    frames_total: tuple[int, ...]
    frames_flagged: tuple[int, ...] = ()
    spread_deg: float = float("nan")
    spread_p90_deg: float = float("nan")

    @property
    def euler_xyz_deg(self) -> NDArray[np.float64]:
        """Extrinsic XYZ Euler angles of ``R`` [deg] (the thesis' convention for R_final)."""
        return Rotation.from_matrix(self.R).as_euler("xyz", degrees=True)


class TooFewFramesError(DeburrError, ValueError):
    """A video keeps too few frames to rest T' on (the tool out of view, or its estimates refused)."""


def learn_orientation(videos: list[tuple], max_reprojection_px: float = 3.0, min_frames: int = 20
                      ) -> LearnedOrientation:
    """Average T' over ``videos``: each ``(draw, T_world_cam, T_cam_tool (F, 4, 4), reprojection_px (F,))``, and
    optionally a fifth entry, ``(F,)`` bool: the estimate is valid (not flagged).

    Raises:
        TooFewFramesError: a video keeps fewer than ``min_frames`` frames.
    """
    check_integer("min_frames", min_frames, 1)
    kept, totals, flagged = [], [], []
    for i, video in enumerate(videos):
        draw, T_world_cam, T_cam_tool, reproj = video[:4]
        valid = np.ones(len(reproj), bool) if len(video) < 5 else np.asarray(video[4], bool)
        ok = (np.asarray(reproj) <= max_reprojection_px) & valid
        if ok.sum() < min_frames:
            raise TooFewFramesError(
                f"video {i}: {int(ok.sum())} of {len(ok)} frames kept, fewer than min_frames={min_frames} "
                f"({int((~valid).sum())} flagged: the tool behind the camera or off the image; "
                f"{int((valid & (np.asarray(reproj) > max_reprojection_px)).sum())} reproject worse than "
                f"{max_reprojection_px} px): record a video that keeps the tool in view, or lower min_frames")
        kept.append(frame_orientations(draw, T_world_cam, np.asarray(T_cam_tool)[ok])[:, :3, :3])
        totals.append(len(ok))
        flagged.append(int((~valid).sum()))
    per_video = np.stack([geodesic_median(R) for R in kept])
    all_R = np.concatenate(kept)
    R = geodesic_median(all_R)
    spread = np.degrees(Rotation.from_matrix(np.einsum("ji,njk->nik", R, all_R)).magnitude())
    return LearnedOrientation(R, chordal_mean(all_R), per_video, tuple(len(R) for R in kept), tuple(totals),
                              tuple(flagged), float(np.median(spread)), float(np.percentile(spread, 90)))


def load_learned_orientation(path: str | Path = LEARNED_ORIENTATION) -> tuple[NDArray[np.float64], dict]:
    """The learned T' rotation (3x3) and its manifest; WeightsError when missing, corrupt or not a rotation."""
    path = Path(path)
    if not path.is_file():
        raise WeightsError(f"learned orientation {path} not found; learn it with 'deburr-lfd learn' or restore it")
    try:
        manifest = json.loads(path.read_text())
        R = np.asarray(manifest["R"], dtype=np.float64)
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError, ValueError) as exc:
        raise WeightsError(f"{path} is not a learned-orientation file ({exc!r}); learn it again with "
                           f"'deburr-lfd learn'") from None
    digest = hashlib.sha256(json.dumps(manifest["R"]).encode()).hexdigest()
    if manifest.get("sha256_R") != digest:
        raise WeightsError(f"{path}: R does not match its sha256_R: the file was edited or is corrupt")
    if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-6) or np.linalg.det(R) <= 0:
        raise WeightsError(f"{path}: R is not a rotation matrix")
    return R, manifest


def save_learned_orientation(path: str | Path, learned: LearnedOrientation, manifest: dict) -> Path:
    """Write ``learned`` with ``manifest`` (command, videos, figures) and a checksum of R as JSON."""
    R = [[float(v) for v in row] for row in learned.R]
    out = dict(manifest, R=R, euler_xyz_deg=[float(v) for v in learned.euler_xyz_deg],
               sha256_R=hashlib.sha256(json.dumps(R).encode()).hexdigest())
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(out, indent=2, sort_keys=True) + "\n")
    return path
