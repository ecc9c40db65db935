"""The synthetic 6-D pose dataset of the manual tool (the thesis rendered its with BlenderProc; here MuJoCo).

Each sample is a ``demo_cam`` render of a random cell (sole, placement, lighting level and
exposure, plate look, clamps mounted or not: :func:`~deburr_env.sim.episode.draw_cell`) with the
manual tool at a random pose within the demonstrations' spatial constraints, held by the
expert's hand in most samples:

- the tip near a random point of the outline at the parting line (``offset_mm`` rms along the
  outward normal, lifted by up to ``lift_mm``);
- the orientation the expert's, ``R_burr · R_final``, turned by a random rotation of up to
  ``tilt_deg`` about a uniform axis;
- the forearm from azimuth ``160 ± azimuth_spread_deg`` (where the expert stands), grip varied.

Stored per sample, with exact labels: the image at 160 x 120 (the locator's input), a crop
of ``CROP_WINDOW`` px of the full image around the tool, jittered as the locator errs, at
``CROP_SIZE`` px (the pose network's input), ``FINE_WINDOW`` px full-resolution windows
around the blade and around the handle, jittered as the pose network errs (the refinement
networks' inputs), the windows' origins, the true ``T_cam_tool`` and the
keypoints' projections; the test split also keeps the full 640 x 480 frames and their depth images (the
D435i's, :mod:`~deburr_env.sim.depth_camera`, uint16 mm). Splits draw
disjoint seeds (:data:`SPLIT_SEEDS`).
"""

from __future__ import annotations

import multiprocessing as mp
from dataclasses import dataclass, field
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.frames import burr_frames_sole
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.lfd.demonstration import DEMO_CAMERA, demo_scene
from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL, T_TOOL_TCP, pose_hand_tool
from deburr_env.planning.orientation import R_FINAL
from deburr_env.sim.camera import CameraIntrinsics, T_world_cam_from_data
from deburr_env.sim.depth_camera import DepthCameraConfig, measured_depth_mm
from deburr_env.sim.episode import draw_cell, show_cell
from deburr_env.validation import check_integer, check_ranges

import cv2
import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["CROP_SIZE", "CROP_WINDOW", "FINE_WINDOW", "LOCATOR_SIZE", "REFINE_WINDOWS", "SPLIT_SEEDS",
           "PoseDatasetConfig", "crop_at",
           "generate_pose_dataset", "load_pose_dataset", "tool_centre", "window_centre"]

#: First seed of each split; a split of n samples uses cells ``first + i // poses_per_cell``.
SPLIT_SEEDS = {"train": 40_000_000, "val": 41_000_000, "test": 42_000_000}
#: (width, height) of the locator's input [px].
LOCATOR_SIZE = (160, 120)
#: Side of the full-resolution window cut around the tool [px], and of the crop it is resized to.
CROP_WINDOW, CROP_SIZE = 256, 128
#: Side of the full-resolution windows that the refinement networks read [px] (not resized).
FINE_WINDOW = 128
#: The refinement windows: name -> the keypoints it places again (centred on their mean): the blade
#: (tip, heel, corners, the handle's bottom) and the handle (its bottom and middle).
REFINE_WINDOWS = {"blade": (0, 1, 2, 3, 4), "handle": (4, 5)}
#: Tool-frame point whose projection is the tool's "centre" (between the tip and the handle's middle).
_CENTRE_TOOL = 0.5 * (KEYPOINTS_TOOL[0] + KEYPOINTS_TOOL[5])


@dataclass(frozen=True)
class PoseDatasetConfig:
    """What the pose dataset draws.

    Attributes:
        poses_per_cell: Tool poses rendered per random cell.
        offset_mm: Rms of the tip's offset from the outline along its normal [mm].
        lift_mm: Largest lift of the tip above the parting line [mm].
        tilt_deg: Largest rotation away from the expert's orientation [deg].
        hand_probability: Share of samples with the hand on the handle.
        azimuth_spread_deg: Spread of the forearm's direction about the expert's side [deg].
        clamp_probability: Share of cells with the clamps mounted.
        jitter_px: Rms of the crop centre's error (the locator's) [px, full resolution].
        fine_jitter_px: Rms of the refinement window's centre error (the pose network's) [px].
        depth: The depth camera's errors, for the test split's depth images.
    """

    poses_per_cell: int = 8
    offset_mm: float = 3.0
    lift_mm: float = 25.0
    tilt_deg: float = 30.0
    hand_probability: float = 0.8
    azimuth_spread_deg: float = 60.0
    clamp_probability: float = 0.8
    jitter_px: float = 10.0
    fine_jitter_px: float = 4.0
    depth: DepthCameraConfig = field(default_factory=DepthCameraConfig)

    def __post_init__(self) -> None:
        check_integer("poses_per_cell", self.poses_per_cell, 1, 1000)
        check_ranges(self, {"offset_mm": (0.0, 50.0), "lift_mm": (0.0, 200.0), "tilt_deg": (0.0, 180.0),
                            "hand_probability": (0.0, 1.0), "azimuth_spread_deg": (0.0, 180.0),
                            "clamp_probability": (0.0, 1.0), "jitter_px": (0.0, 100.0),
                            "fine_jitter_px": (0.0, 50.0)})


def tool_centre(K: NDArray[np.float64], T_cam_tool: NDArray[np.float64]) -> NDArray[np.float64]:
    """Projection of the tool's centre point [px] for ``T_cam_tool`` (4x4 [m])."""
    p = T_cam_tool[:3, :3] @ _CENTRE_TOOL + T_cam_tool[:3, 3]
    return (K @ p)[:2] / p[2]


def crop_at(image: NDArray[np.uint8], centre_px: NDArray[np.float64], window_px: int = CROP_WINDOW,
            size_px: int = CROP_SIZE) -> tuple[NDArray[np.uint8], NDArray[np.float64]]:
    """The ``window_px`` window of ``image`` around ``centre_px`` at ``size_px``, and the window's origin [px].

    Outside the image the window is black. Pixel centres map as
    ``q_crop = (q_image - origin + 0.5) * size_px / window_px - 0.5``.
    """
    h, w = image.shape[:2]
    x0, y0 = (np.round(np.asarray(centre_px, dtype=float)) - window_px // 2).astype(int)
    window = np.zeros((window_px, window_px, 3), np.uint8)
    xa, ya, xb, yb = max(x0, 0), max(y0, 0), min(x0 + window_px, w), min(y0 + window_px, h)
    if xa < xb and ya < yb:
        window[ya - y0:yb - y0, xa - x0:xb - x0] = image[ya:yb, xa:xb]
    crop = window if size_px == window_px else cv2.resize(window, (size_px, size_px), interpolation=cv2.INTER_AREA)
    return crop, np.array([x0, y0], dtype=np.float64)


def window_centre(keypoints_px: NDArray[np.float64], name: str) -> NDArray[np.float64]:
    """Where refinement window ``name`` is centred: the mean of its :data:`REFINE_WINDOWS` keypoints [px]."""
    return np.asarray(keypoints_px)[list(REFINE_WINDOWS[name])].mean(axis=0)


def _random_rotation(rng: np.random.Generator, max_deg: float) -> NDArray[np.float64]:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(axis * np.radians(max_deg) * rng.uniform() ** 0.5).as_matrix()


def _cell_samples(args: tuple[int, PoseDatasetConfig]) -> dict[str, NDArray]:
    """All the samples of one random cell."""
    seed, cfg, keep_full = args
    scene = _SCENE.get("scene")
    if scene is None:
        scene = _SCENE["scene"] = demo_scene()
    rng = np.random.default_rng([seed, 0x905E])
    rng_fine = np.random.default_rng([seed, 0xF1E])  # its own stream: adding a window changes no other draw
    wp = make_workpiece(seed)
    draw = draw_cell(wp, rng, T_world_cam=scene.T_world_cam_home, clamp_probability=cfg.clamp_probability)
    show_cell(scene, draw)
    m, d = scene.model, scene.data
    intr = CameraIntrinsics()
    K = intr.K
    T_world_cam = T_world_cam_from_data(m, d, DEMO_CAMERA)
    T_cam_world = np.linalg.inv(T_world_cam)
    keys = ["locator", "crop", "origin", "T_cam_tool", "keypoints", "hand", "seed"]
    keys += [f"fine_{n}{suffix}" for n in REFINE_WINDOWS for suffix in ("", "_origin")]
    out: dict[str, list] = {k: [] for k in keys}
    if keep_full:
        out["image"], out["depth"] = [], []
    image = np.empty((intr.height, intr.width, 3), np.uint8)
    while len(out["seed"]) < cfg.poses_per_cell:
        s = rng.uniform(0.0, wp.perimeter_mm)
        T_b = draw.T_world_sole @ burr_frames_sole(wp.nominal_mm, np.array([s]), wp.parting_z_mm)[0]
        T_tcp = T_b.copy()
        T_tcp[:3, :3] = T_b[:3, :3] @ R_FINAL @ _random_rotation(rng, cfg.tilt_deg)
        offset_mm = rng.normal(0.0, cfg.offset_mm)  # then the lift: the generator's order
        T_tcp[:3, 3] += T_b[:3, 1] * 1e-3 * offset_mm + T_b[:3, 2] * 1e-3 * rng.uniform(0, cfg.lift_mm)
        T_tool = T_tcp @ np.linalg.inv(T_TOOL_TCP)
        T_cam_tool = T_cam_world @ T_tool
        kp_cam = KEYPOINTS_TOOL @ T_cam_tool[:3, :3].T + T_cam_tool[:3, 3]
        kp = (kp_cam @ K.T)[:, :2] / kp_cam[:, 2:]
        centre = tool_centre(K, T_cam_tool)
        if not (40 <= centre[0] < intr.width - 40 and 40 <= centre[1] < intr.height - 40):
            continue  # the tool out of view: draw again
        hand = bool(rng.uniform() < cfg.hand_probability)
        azimuth = np.radians(160.0 + rng.uniform(-1.0, 1.0) * cfg.azimuth_spread_deg)
        forearm = np.array([np.cos(azimuth), np.sin(azimuth), rng.uniform(0.3, 1.0)])
        pose_hand_tool(m, d, T_tool, forearm if hand else None, float(rng.uniform(0.03, 0.065)))
        mujoco.mj_forward(m, d)
        scene.render(DEMO_CAMERA, out=image)
        crop, origin = crop_at(image, centre + rng.normal(0.0, cfg.jitter_px, 2))
        for name in REFINE_WINDOWS:
            jitter = rng_fine.normal(0.0, cfg.fine_jitter_px, 2)
            fine, fine_origin = crop_at(image, window_centre(kp, name) + jitter, FINE_WINDOW, FINE_WINDOW)
            out[f"fine_{name}"].append(fine)
            out[f"fine_{name}_origin"].append(fine_origin)
        out["locator"].append(cv2.resize(image, LOCATOR_SIZE, interpolation=cv2.INTER_AREA))
        out["crop"].append(crop)
        out["origin"].append(origin)
        out["T_cam_tool"].append(T_cam_tool)
        out["keypoints"].append(kp)
        out["hand"].append(hand)
        out["seed"].append(seed)
        if keep_full:
            out["image"].append(image.copy())
            depth_rng = np.random.default_rng([seed, 0xDE97, len(out["seed"])])  # its own stream, per sample
            out["depth"].append(measured_depth_mm(scene.render_depth(DEMO_CAMERA), depth_rng, cfg.depth))
    pose_hand_tool(m, d, None)
    return {k: np.asarray(v) for k, v in out.items()}


_SCENE: dict = {}  # one scene per worker process


def generate_pose_dataset(split: str, n_samples: int, out: str | Path, config: PoseDatasetConfig | None = None,
                          workers: int = 2, first_seed: int | None = None) -> Path:
    """Render ``n_samples`` samples of ``split`` into ``out/<split>.npz``; the same arguments give the same file.

    ``first_seed``: the first cell's seed instead of the split's (:data:`SPLIT_SEEDS`), for fresh samples
    drawn outside every split.

    Raises:
        ConfigError: an unknown split or a bad count.
    """
    if split not in SPLIT_SEEDS:
        raise ConfigError(f"split must be one of {sorted(SPLIT_SEEDS)}, got {split!r}")
    check_integer("n_samples", n_samples, 1, 10_000_000)
    first = SPLIT_SEEDS[split] if first_seed is None else check_integer("first_seed", first_seed, 0, 2**31 - 1)
    cfg = config or PoseDatasetConfig()
    cells = -(-n_samples // cfg.poses_per_cell)
    # The test split keeps the full frames too: its evaluation runs the whole chain (locator first).
    tasks = [(first + i, cfg, split == "test") for i in range(cells)]
    if workers > 1:
        with mp.get_context("forkserver").Pool(workers) as pool:
            parts = pool.map(_cell_samples, tasks, chunksize=4)
    else:
        parts = [_cell_samples(t) for t in tasks]
    data = {k: np.concatenate([p[k] for p in parts])[:n_samples] for k in parts[0]}
    path = Path(out) / f"{split}.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp.npz")
    np.savez(tmp, K=CameraIntrinsics().K, **data)
    tmp.replace(path)
    return path


def load_pose_dataset(path: str | Path) -> dict[str, NDArray]:
    """The arrays of a split file written by :func:`generate_pose_dataset`; ConfigError when missing or not one."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"no pose dataset at {path}: make it with 'deburr-lfd data --out {path.parent}'")
    try:
        with np.load(path) as f:
            data = {k: f[k] for k in f.files}
    except (OSError, ValueError) as exc:
        raise ConfigError(f"{path} is not a pose dataset file ({exc}); make it again with 'deburr-lfd data'") from None
    missing = {"locator", "crop", "origin", "T_cam_tool", "keypoints", "K"} - set(data)
    if missing:
        raise ConfigError(f"{path} lacks {sorted(missing)}: make it again with 'deburr-lfd data'")
    return data
