"""ROS 2-friendly exports: metres, quaternions (x, y, z, w), frame ids, messages laid out as their ``.msg`` types.

:func:`ros_messages` gives one JSON-ready dict:

* ``path``: a ``nav_msgs/Path`` of the TCP poses (``header.frame_id`` the base frame; each
  ``PoseStamped``'s stamp is the time from the path's start, add your start time);
* ``segments`` / ``strokes``: per pose, the segment name and the stroke (what ``Path`` cannot hold);
* ``tf_static``: a ``tf2_msgs/TFMessage`` (what ``/tf_static`` carries) of two
  ``geometry_msgs/TransformStamped``: the fixture in the base frame, the TCP in the flange frame;
* ``joint_trajectory`` (when given): a ``trajectory_msgs/JointTrajectory`` whose points carry
  positions, velocities and accelerations and an empty effort: the joint trajectory's points, from
  rest to rest, and their differences (:class:`~deburr_env.export.joints.JointTrajectory`; its
  rest points come first, so its times run one or two periods behind the poses' stamps).

:func:`write_ros_csv` writes the TCP poses as a flat table: ``t_s, frame_id, child_frame_id,
x_m, y_m, z_m, qx, qy, qz, qw, segment, stroke``.
"""

from __future__ import annotations

import json
from pathlib import Path

from deburr_env.export.joints import JointTrajectory
from deburr_env.export.robot_cell import RobotCell
from deburr_env.planning.toolpath import SEGMENT_NAMES, ToolPath

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["ros_messages", "write_ros_csv", "write_ros_json"]

#: Frame ids of Doosan's ROS 2 description (``dsr_description2``) and of this package's frames.
BASE_FRAME, FLANGE_FRAME, FIXTURE_FRAME, TCP_FRAME = "base_link", "link_6", "fixture", "tcp"


def _stamp(t: float) -> dict:
    sec = int(np.floor(t))
    return {"sec": sec, "nanosec": int(round((t - sec) * 1e9))}


def _pose(T: NDArray[np.float64]) -> tuple[dict, dict]:
    x, y, z, w = Rotation.from_matrix(T[:3, :3]).as_quat()
    px, py, pz = (float(v) for v in T[:3, 3])
    return {"x": px, "y": py, "z": pz}, {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def _transform(T: NDArray[np.float64], parent: str, child: str) -> dict:
    translation, rotation = _pose(T)
    return {"header": {"stamp": _stamp(0.0), "frame_id": parent}, "child_frame_id": child,
            "transform": {"translation": translation, "rotation": rotation}}


def ros_messages(path: ToolPath, cell: RobotCell, joints: JointTrajectory | None = None,
                 base_frame: str = BASE_FRAME, tcp_frame: str = TCP_FRAME) -> dict:
    """The path (and optionally a joint trajectory) as ROS 2 messages in a JSON-ready dict (module docstring)."""
    poses = []
    for k, T in enumerate(path.T_base_tcp):
        position, orientation = _pose(T)
        poses.append({"header": {"stamp": _stamp(k * path.dt), "frame_id": base_frame},
                      "pose": {"position": position, "orientation": orientation}})
    out = {"path": {"header": {"stamp": _stamp(0.0), "frame_id": base_frame}, "poses": poses},
           "tcp_frame_id": tcp_frame, "dt_s": path.dt,
           "segments": [SEGMENT_NAMES[s] for s in path.segment], "strokes": path.stroke.tolist(),
           "tf_static": {"transforms": [_transform(cell.T_base_fixture, base_frame, FIXTURE_FRAME),
                                        _transform(cell.T_flange_tcp, FLANGE_FRAME, tcp_frame)]}}
    if joints is not None:
        pts = joints.points()
        out["joint_trajectory"] = {
            "header": {"stamp": _stamp(0.0), "frame_id": base_frame}, "joint_names": list(joints.joint_names),
            "points": [{"positions": q.tolist(), "velocities": qd.tolist(), "accelerations": qdd.tolist(),
                        "effort": [], "time_from_start": _stamp(float(t))}
                       for t, q, qd, qdd in zip(pts.t_s, pts.q_rad, pts.qd_rad_s, pts.qdd_rad_s2)]}
    return out


def write_ros_json(path: ToolPath, cell: RobotCell, file: str | Path, joints: JointTrajectory | None = None) -> None:
    """Write :func:`ros_messages` as JSON."""
    Path(file).write_text(json.dumps(ros_messages(path, cell, joints), indent=1))


def write_ros_csv(path: ToolPath, file: str | Path, base_frame: str = BASE_FRAME, tcp_frame: str = TCP_FRAME) -> None:
    """Write the TCP poses as CSV in metres and quaternions ``(x, y, z, w)`` with their frame ids."""
    q = Rotation.from_matrix(path.T_base_tcp[:, :3, :3]).as_quat() if len(path) else np.zeros((0, 4))
    p = path.T_base_tcp[:, :3, 3]
    lines = ["t_s,frame_id,child_frame_id,x_m,y_m,z_m,qx,qy,qz,qw,segment,stroke"]
    for k in range(len(path)):
        values = ",".join(f"{v:.9f}" for v in (*p[k], *q[k]))
        lines.append(f"{k * path.dt:.6f},{base_frame},{tcp_frame},{values},{SEGMENT_NAMES[path.segment[k]]},"
                     f"{path.stroke[k]}")
    Path(file).write_text("\n".join(lines) + "\n")
