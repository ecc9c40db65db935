"""The manual tool of the demonstrations, its keypoints and model points, and how the expert holds it.

Tool frame = the robot tool's base frame (``assets/deburr_blade``): z along the handle toward
the blade, the TCP (blade tip) at ``T_TOOL_TCP``. The handle is a Ø12 mm cylinder from z = 20 to
150 mm; the blade a 12 x 16 x 1 mm plate in the TCP's x-z plane from the axis to the tip
(``assets/deburr_blade/hand_tool.xml``).

The keypoints all lie in the blade's plane, which holds the handle's axis: points on the
handle's surface are not identifiable (it is a body of revolution), so only its axis carries
keypoints. A planar keypoint set leaves the pose two-fold ambiguous for PnP; the pose network's
rotation head picks the solution (:mod:`~deburr_env.lfd.pose_estimate`).
"""

from __future__ import annotations

from deburr_env.exceptions import ConfigError

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["DIAMETER_M", "KEYPOINT_NAMES", "KEYPOINTS_TOOL", "MODEL_POINTS_TOOL", "T_TOOL_TCP", "pose_hand_tool"]


def _tool_tcp() -> NDArray[np.float64]:
    # The blade.xml site "tcp": p = Rz(-theta) (12, 0, 166) mm, R = Rz(-theta), theta = 140.97 deg.
    theta = np.arctan2(0.629, -0.776)
    c, s = np.cos(-theta), np.sin(-theta)
    T = np.eye(4)
    T[:3, :3] = [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]
    T[:3, 3] = T[:3, :3] @ [0.012, 0.0, 0.166]
    return T


#: Pose of the TCP (blade tip) in the tool frame [m].
T_TOOL_TCP = _tool_tcp()
_TIP = T_TOOL_TCP[:3, 3]
_X_TCP, _Z_TCP = T_TOOL_TCP[:3, 0], T_TOOL_TCP[:3, 2]

#: Names of :data:`KEYPOINTS_TOOL`, in order.
KEYPOINT_NAMES = ("tip", "heel", "blade_top_front", "blade_bottom_back", "handle_bottom", "handle_middle",
                  "handle_top")
#: ``(7, 3)`` keypoints in the tool frame [m]: the blade's tip, heel (10 mm up the edge) and far
#: corners, then points of the handle's axis (150, 100 and 60 mm along it; the last mostly in the fist).
KEYPOINTS_TOOL = np.array([
    _TIP,
    _TIP - 0.010 * _X_TCP,
    _TIP - 0.016 * _Z_TCP,
    _TIP - 0.012 * _X_TCP,
    [0.0, 0.0, 0.150],
    [0.0, 0.0, 0.100],
    [0.0, 0.0, 0.060],
])


def _model_points(n_handle: int = 400, n_blade: int = 200) -> NDArray[np.float64]:
    """Surface samples of the handle and the blade [m] (tool frame), on a fixed grid: the ADD-S model."""
    a = np.linspace(0.0, 2.0 * np.pi, 20, endpoint=False)
    z = np.linspace(0.020, 0.150, n_handle // 20)
    handle = np.stack([0.006 * np.cos(a)[None, :].repeat(len(z), 0), 0.006 * np.sin(a)[None, :].repeat(len(z), 0),
                       z[:, None].repeat(len(a), 1)], axis=-1).reshape(-1, 3)
    u, v = np.meshgrid(np.linspace(0.0, 0.012, 20), np.linspace(0.0, 0.016, n_blade // 20))
    blade = _TIP - u.reshape(-1, 1) * _X_TCP - v.reshape(-1, 1) * _Z_TCP
    return np.vstack([handle, blade])


#: ``(600, 3)`` points on the tool's surface, tool frame [m] (for ADD and ADD-S).
MODEL_POINTS_TOOL = _model_points()
#: The tool's diameter: the largest distance between two of its points [m] (ADD-S threshold: 10 % of it).
DIAMETER_M = float(np.max(np.linalg.norm(MODEL_POINTS_TOOL[:, None] - MODEL_POINTS_TOOL[None], axis=-1)))

#: Where the hand is parked when not shown (under the table) [m].
_PARKED = np.array([0.0, 0.0, -1.0])


def _quat(R: NDArray[np.float64]) -> NDArray[np.float64]:
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R).ravel())
    return q


def pose_hand_tool(model: mujoco.MjModel, data: mujoco.MjData, T_world_tool: NDArray[np.float64] | None,
                   forearm_dir_world: NDArray[np.float64] | None = None, grip_m: float = 0.045) -> None:
    """Put the manual tool at ``T_world_tool`` and the expert's hand on its handle (mocap, in place).

    Args:
        model, data: A scene built with ``SceneConfig(demonstration=True)``.
        T_world_tool: 4x4 pose of the tool frame [m]; None parks the tool and the hand out of view.
        forearm_dir_world: Direction the forearm leaves the handle toward (world, not unit);
            None: no hand in the picture.
        grip_m: Where the fist's centre sits on the handle axis (tool z) [m].
    """
    try:
        tool, hand = model.body("hand_tool").mocapid[0], model.body("hand").mocapid[0]
    except KeyError:
        raise ConfigError("the scene has no hand tool: build it with SceneConfig(demonstration=True)") from None
    if T_world_tool is None:
        data.mocap_pos[tool] = data.mocap_pos[hand] = _PARKED
        return
    data.mocap_pos[tool] = T_world_tool[:3, 3]
    data.mocap_quat[tool] = _quat(T_world_tool[:3, :3])
    if forearm_dir_world is None:
        data.mocap_pos[hand] = _PARKED
        return
    z = T_world_tool[:3, 2]
    x = np.asarray(forearm_dir_world, dtype=float) - z * (z @ forearm_dir_world)
    if np.linalg.norm(x) < 1e-9:
        raise ConfigError("the forearm cannot run along the handle's axis")
    x /= np.linalg.norm(x)
    data.mocap_pos[hand] = T_world_tool[:3, 3] + grip_m * z
    data.mocap_quat[hand] = _quat(np.c_[x, np.cross(z, x), z])
