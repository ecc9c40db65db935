"""Simulated demonstration videos: an expert deburrs a clamped sole with the manual tool, filmed by ``demo_cam``.

The expert follows the true burr roots clockwise (burr after burr, from a random first one)
with its own orientation ``T'_expert`` in the burr frame plus the human variation of
:mod:`~deburr_env.lfd.expert_motion`, holding the tool in a hand whose forearm comes from
where it stands (azimuth ``expert_azimuth_deg`` in the world, varied per video). The camera
is fixed; every frame keeps its truth: the tool pose, the burr frame at the tip, and how much
of the tool the hand hides. Thesis protocol: three videos of 116 frames, different poses and
burrs (``deburr-lfd demos``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from deburr_env.geometry.frames import burr_frames_sole
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.lfd.expert_motion import ExpertMotionConfig, expert_variation, stroke_arclengths
from deburr_env.lfd.hand_tool import T_TOOL_TCP, pose_hand_tool
from deburr_env.planning.orientation import R_FINAL
from deburr_env.sim.camera import CameraIntrinsics, T_world_cam_from_data
from deburr_env.sim.depth_camera import measured_depth_mm
from deburr_env.sim.episode import CellDraw, draw_cell, show_cell
from deburr_env.sim.scene import Scene, SceneConfig
from deburr_env.validation import check_integer, check_ranges

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["DEMO_CAMERA", "Demonstration", "DemonstrationConfig", "demo_scene", "record_demonstration", "tool_in_view",
           "tool_pixels"]

#: The fixed camera that films the demonstrations (``sim/cell.py``).
DEMO_CAMERA = "demo_cam"
#: Margin of a stroke before and after its burr [mm] (as the robot's expert strokes, ``sim/expert.py``).
_LEAD_MM = 3.0


@dataclass(frozen=True)
class DemonstrationConfig:
    """One video's protocol.

    Attributes:
        frames: Frames per video (thesis: 116).
        motion: The expert's human variation.
        R_expert: The expert's own TCP orientation in the burr frame, 3x3 (default the thesis' R_final).
        expert_azimuth_deg: Direction the expert's forearm comes from, about world z [deg]
            (160: across the plate from the camera).
        azimuth_spread_deg: Per-video variation of that direction, uniform ± [deg].
        grip_m: Range of the fist's position on the handle axis [m].
    """

    frames: int = 116
    motion: ExpertMotionConfig = field(default_factory=ExpertMotionConfig)
    R_expert: tuple = tuple(map(tuple, R_FINAL))
    expert_azimuth_deg: float = 160.0
    azimuth_spread_deg: float = 25.0
    grip_m: tuple[float, float] = (0.035, 0.06)

    def __post_init__(self) -> None:
        check_integer("frames", self.frames, 1, 10_000)
        check_ranges(self, {"expert_azimuth_deg": (-360.0, 360.0), "azimuth_spread_deg": (0.0, 180.0)})
        R = np.asarray(self.R_expert, dtype=float)
        if R.shape != (3, 3) or not np.allclose(R @ R.T, np.eye(3), atol=1e-2) or np.linalg.det(R) < 0:
            raise ValueError(f"R_expert must be a 3x3 rotation, got {self.R_expert!r}")


@dataclass
class Demonstration:
    """One demonstration video and its truth.

    Attributes:
        seed: The video's seed (sole, placement, lighting, motion).
        images: ``(F, H, W, 3)`` uint8 frames of ``demo_cam``.
        depths: ``(F, H, W)`` uint16 its aligned depth images [mm], 0 = no depth (the D435i's,
            :mod:`~deburr_env.sim.depth_camera`).
        T_world_cam: OpenCV pose of the demonstration camera [m].
        K: 3x3 camera matrix [px].
        T_world_tool: ``(F, 4, 4)`` true tool poses [m].
        T_world_burr: ``(F, 4, 4)`` true burr frames at the demonstrated points [m].
        T_prime_expert: 4x4 the expert's own TCP pose in the burr frame (no variation) [m].
        visible_fraction: ``(F,)`` share of the tool's pixels the hand leaves in view.
        draw: The cell of the video.
        in_view: ``(F,)`` the whole tool (its keypoints and surface points) projects inside the image,
            in front of the camera. The expert's motion is drawn for the cut, not for the camera: in
            about one seed in six it takes the tool out of view for most frames, and the frames it
            loses are these (:attr:`frames_lost`).
    """

    seed: int
    images: NDArray[np.uint8]
    depths: NDArray[np.uint16]
    T_world_cam: NDArray[np.float64]
    K: NDArray[np.float64]
    T_world_tool: NDArray[np.float64]
    T_world_burr: NDArray[np.float64]
    T_prime_expert: NDArray[np.float64]
    visible_fraction: NDArray[np.float64]
    draw: CellDraw
    in_view: NDArray[np.bool_] = None  # type: ignore[assignment]  (set from the poses when None)

    def __post_init__(self) -> None:
        if self.in_view is None:
            self.in_view = tool_in_view(self.K, self.T_cam_tool)

    @property
    def frames_lost(self) -> NDArray[np.int64]:
        """Indices of the frames whose tool is not wholly in view."""
        return np.flatnonzero(~self.in_view)

    @property
    def T_cam_tool(self) -> NDArray[np.float64]:
        """``(F, 4, 4)`` true tool poses in the camera frame [m]."""
        return np.linalg.inv(self.T_world_cam) @ self.T_world_tool

    @property
    def T_prime(self) -> NDArray[np.float64]:
        """``(F, 4, 4)`` true per-frame T' = T_burr^-1 T_world_tcp (variation included)."""
        return np.linalg.inv(self.T_world_burr) @ self.T_world_tool @ T_TOOL_TCP


def tool_in_view(K: NDArray[np.float64], T_cam_tool: NDArray[np.float64], size: tuple[int, int] = (640, 480)
                 ) -> NDArray[np.bool_]:
    """``(F,)`` whether the tool at ``T_cam_tool`` ``(F, 4, 4)`` [m] projects wholly inside a ``size`` image."""
    from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL, MODEL_POINTS_TOOL

    pts = np.vstack([KEYPOINTS_TOOL, MODEL_POINTS_TOOL])
    p = np.einsum("fij,nj->fni", T_cam_tool[:, :3, :3], pts) + T_cam_tool[:, None, :3, 3]
    z = p[..., 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        u = K[0, 0] * p[..., 0] / z + K[0, 2]
        v = K[1, 1] * p[..., 1] / z + K[1, 2]
    w, h = size
    inside = (z > 0) & (u >= -0.5) & (u <= w - 0.5) & (v >= -0.5) & (v <= h - 0.5)
    return inside.all(axis=1)


def demo_scene() -> Scene:
    """A cell with the hand tool, the hand and ``demo_cam``."""
    return Scene(SceneConfig(demonstration=True))


def _geom_ids(model: mujoco.MjModel, prefix: str) -> NDArray[np.int64]:
    return np.array([g for g in range(model.ngeom) if (model.geom(g).name or "").startswith(prefix)])


def tool_pixels(scene: Scene, camera: str = DEMO_CAMERA) -> int:
    """How many pixels of ``camera`` show the hand tool now (a segmentation render)."""
    r = scene.renderer
    r.update_scene(scene.data, camera)
    r.enable_segmentation_rendering()
    try:
        seg = r.render()
    finally:
        r.disable_segmentation_rendering()
    ids = _geom_ids(scene.model, "demo/hand_tool")
    return int(np.count_nonzero(np.isin(seg[..., 0], ids) & (seg[..., 1] == mujoco.mjtObj.mjOBJ_GEOM)))


def _stroke_frames(draw: CellDraw, distance_mm: NDArray[np.float64], first: int) -> NDArray[np.float64]:
    """True burr frames in the world at each travelled distance, burr after burr clockwise."""
    wp = draw.workpiece
    perimeter = wp.perimeter_mm
    order = sorted(range(len(wp.burrs)), key=lambda i: -(wp.burrs[i].s0_mm % perimeter))
    k = order.index(first % len(order))
    order = order[k:] + order[:k]  # clockwise from the first burr
    starts, lengths = [], []
    for i in order:
        b = wp.burrs[i]
        starts.append(b.s1_mm + _LEAD_MM)
        lengths.append(b.s1_mm - b.s0_mm + 2 * _LEAD_MM)
    total = float(np.sum(lengths))
    d = np.mod(distance_mm, total)
    edges = np.r_[0.0, np.cumsum(lengths)]
    j = np.clip(np.searchsorted(edges, d, side="right") - 1, 0, len(order) - 1)
    s = np.asarray(starts)[j] - (d - edges[j])  # clockwise: s decreases
    return draw.T_world_sole @ burr_frames_sole(wp.nominal_mm, np.mod(s, perimeter), wp.parting_z_mm)


def record_demonstration(seed: int, config: DemonstrationConfig | None = None, scene: Scene | None = None,
                         render: bool = True) -> Demonstration:
    """Record the demonstration of ``seed``: the same seed gives the same video, bit for bit.

    Args:
        seed: Draws the sole (``make_workpiece(seed)``), its placement and lighting, the first burr,
            the expert's motion and grip.
        config: The protocol (default :class:`DemonstrationConfig`).
        scene: A :func:`demo_scene` to render in (made when None).
        render: False skips the images (truth only; ``images`` is empty).
    """
    config = config or DemonstrationConfig()
    scene = scene or demo_scene()
    rng = np.random.default_rng([seed, 0xDE30])
    wp = make_workpiece(seed)
    draw = draw_cell(wp, rng, T_world_cam=scene.T_world_cam_home)
    show_cell(scene, draw)
    n = config.frames
    first = int(rng.integers(len(wp.burrs)))
    T_burr = _stroke_frames(draw, stroke_arclengths(n, config.motion, rng), first)
    R_var, p_var = expert_variation(n, config.motion, rng)
    R_expert = np.asarray(config.R_expert, dtype=float)
    T_tcp = T_burr.copy()
    T_tcp[:, :3, :3] = T_burr[:, :3, :3] @ R_expert @ R_var
    T_tcp[:, :3, 3] += p_var
    T_tool = T_tcp @ np.linalg.inv(T_TOOL_TCP)
    azimuth = np.radians(config.expert_azimuth_deg + rng.uniform(-1.0, 1.0) * config.azimuth_spread_deg)
    forearm = np.array([np.cos(azimuth), np.sin(azimuth), 0.6])
    grip = float(rng.uniform(*config.grip_m))
    intr = CameraIntrinsics()
    m, d = scene.model, scene.data
    T_world_cam = T_world_cam_from_data(m, d, DEMO_CAMERA)
    images = np.empty((n if render else 0, intr.height, intr.width, 3), np.uint8)
    depths = np.empty((n if render else 0, intr.height, intr.width), np.uint16)
    visible = np.full(n, np.nan)
    for k in range(n if render else 0):
        pose_hand_tool(m, d, T_tool[k], None)
        mujoco.mj_forward(m, d)
        alone = tool_pixels(scene)
        pose_hand_tool(m, d, T_tool[k], forearm, grip)
        mujoco.mj_forward(m, d)
        visible[k] = tool_pixels(scene) / alone if alone else 0.0
        scene.render(DEMO_CAMERA, out=images[k])
        depth_rng = np.random.default_rng([seed, 0xDE97, k])  # its own stream: the video's draws are unchanged
        depths[k] = measured_depth_mm(scene.render_depth(DEMO_CAMERA), depth_rng)
    pose_hand_tool(m, d, None)
    mujoco.mj_forward(m, d)
    T_prime = np.eye(4)
    T_prime[:3, :3] = R_expert
    return Demonstration(seed, images, depths, T_world_cam, intr.K, T_tool, T_burr, T_prime, visible, draw)
