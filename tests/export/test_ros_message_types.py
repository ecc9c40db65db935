"""The ROS 2 JSON holds each message exactly as its ``.msg`` type lays it out: no missing, extra or renamed field.

The field lists are transcribed from ``ros2/common_interfaces`` (std_msgs, geometry_msgs, nav_msgs,
trajectory_msgs), ``ros2/geometry2`` (tf2_msgs) and ``ros2/rcl_interfaces`` (builtin_interfaces),
Humble to Jazzy, where these types did not change. A name followed by ``[]`` is an array of that type.
"""

from __future__ import annotations

import json

from deburr_env.export.files import write_path_exports

import gymnasium as gym
import pytest

NUMBER, TEXT = "float64", "string"
MESSAGES = {
    "builtin_interfaces/Time": {"sec": "int32", "nanosec": "uint32"},
    "builtin_interfaces/Duration": {"sec": "int32", "nanosec": "uint32"},
    "std_msgs/Header": {"stamp": "builtin_interfaces/Time", "frame_id": TEXT},
    "geometry_msgs/Vector3": {"x": NUMBER, "y": NUMBER, "z": NUMBER},
    "geometry_msgs/Point": {"x": NUMBER, "y": NUMBER, "z": NUMBER},
    "geometry_msgs/Quaternion": {"x": NUMBER, "y": NUMBER, "z": NUMBER, "w": NUMBER},
    "geometry_msgs/Transform": {"translation": "geometry_msgs/Vector3", "rotation": "geometry_msgs/Quaternion"},
    "geometry_msgs/TransformStamped": {"header": "std_msgs/Header", "child_frame_id": TEXT,
                                       "transform": "geometry_msgs/Transform"},
    "tf2_msgs/TFMessage": {"transforms": "geometry_msgs/TransformStamped[]"},
    "geometry_msgs/Pose": {"position": "geometry_msgs/Point", "orientation": "geometry_msgs/Quaternion"},
    "geometry_msgs/PoseStamped": {"header": "std_msgs/Header", "pose": "geometry_msgs/Pose"},
    "nav_msgs/Path": {"header": "std_msgs/Header", "poses": "geometry_msgs/PoseStamped[]"},
    "trajectory_msgs/JointTrajectoryPoint": {"positions": "float64[]", "velocities": "float64[]",
                                             "accelerations": "float64[]", "effort": "float64[]",
                                             "time_from_start": "builtin_interfaces/Duration"},
    "trajectory_msgs/JointTrajectory": {"header": "std_msgs/Header", "joint_names": "string[]",
                                        "points": "trajectory_msgs/JointTrajectoryPoint[]"},
}


def check(value, type_name: str, where: str) -> None:
    """Raise AssertionError naming the first field of ``value`` that does not match ``type_name``."""
    if type_name.endswith("[]"):
        assert isinstance(value, list), f"{where}: an array, got {type(value).__name__}"
        for i, item in enumerate(value):
            check(item, type_name[:-2], f"{where}[{i}]")
    elif type_name in MESSAGES:
        fields = MESSAGES[type_name]
        assert isinstance(value, dict) and set(value) == set(fields), \
            f"{where}: {type_name} has {sorted(fields)}, got {sorted(value) if isinstance(value, dict) else value}"
        for name, field_type in fields.items():
            check(value[name], field_type, f"{where}.{name}")
    elif type_name == TEXT:
        assert isinstance(value, str), f"{where}: a string"
    elif type_name == NUMBER:
        assert isinstance(value, (int, float)) and not isinstance(value, bool), f"{where}: a number"
    else:  # the integer types of a stamp
        low = 0 if type_name.startswith("u") else -2 ** 31
        assert isinstance(value, int) and not isinstance(value, bool) and value >= low, f"{where}: {type_name}"


def test_the_checker_catches_a_missing_or_extra_field():
    good = {"sec": 1, "nanosec": 2}
    check(good, "builtin_interfaces/Time", "t")
    for bad in ({"sec": 1}, {"sec": 1, "nanosec": 2, "extra": 0}, {"sec": 1.5, "nanosec": 2}):
        with pytest.raises(AssertionError):
            check(bad, "builtin_interfaces/Time", "t")


def test_every_exported_message_matches_its_type(tmp_path):
    env = gym.make("SoleDeburr-v0")
    env.reset(seed=3)
    u = env.unwrapped
    write_path_exports(u.path, u.robot_cell, tmp_path, "p")
    env.close()
    ros = json.loads((tmp_path / "p_ros.json").read_text())
    check(ros["path"], "nav_msgs/Path", "path")
    check(ros["tf_static"], "tf2_msgs/TFMessage", "tf_static")
    check(ros["joint_trajectory"], "trajectory_msgs/JointTrajectory", "joint_trajectory")
    point = ros["joint_trajectory"]["points"][len(ros["joint_trajectory"]["points"]) // 2]
    assert len(point["positions"]) == len(point["velocities"]) == len(point["accelerations"]) == 6
