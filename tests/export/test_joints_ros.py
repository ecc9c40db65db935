"""Joint trajectory and ROS 2 exports: units, frames and columns as documented."""

from __future__ import annotations

import json

from deburr_env.exceptions import ConfigError
from deburr_env.export.files import write_path_exports
from deburr_env.export.joints import JointTrajectory
from deburr_env.export.robot_cell import RobotCell
from deburr_env.export.ros import ros_messages

import gymnasium as gym
import numpy as np
import pytest
from scipy.spatial.transform import Rotation


@pytest.fixture(scope="module")
def planned():
    env = gym.make("SoleDeburr-v0")
    env.reset(seed=3)
    u = env.unwrapped
    yield u.path, u.robot_cell
    env.close()


def test_every_export_is_written_and_consistent(planned, tmp_path):
    path, cell = planned
    files = write_path_exports(path, cell, tmp_path, "p")
    assert [f.name for f in files] == ["p.csv", "p.json", "p.drl", "p_ros.json", "p_ros.csv", "p_joints.csv",
                                      "p_joints.json"]
    ros = json.loads((tmp_path / "p_ros.json").read_text())
    poses = ros["path"]["poses"]
    assert len(poses) == len(path) == len(ros["segments"]) and ros["path"]["header"]["frame_id"] == "base_link"
    k = len(path) // 2
    p = poses[k]["pose"]
    xyzw = [p["orientation"][a] for a in "xyzw"]
    assert np.allclose(Rotation.from_quat(xyzw).as_matrix(), path.T_base_tcp[k, :3, :3], atol=1e-9)
    assert np.allclose([p["position"][a] for a in "xyz"], path.T_base_tcp[k, :3, 3])  # metres
    stamp = poses[k]["header"]["stamp"]
    assert stamp["sec"] + stamp["nanosec"] * 1e-9 == pytest.approx(k * path.dt)
    fixture, tcp = ros["tf_static"]["transforms"]
    assert (fixture["header"]["frame_id"], fixture["child_frame_id"]) == ("base_link", "fixture")
    assert (tcp["header"]["frame_id"], tcp["child_frame_id"]) == ("link_6", "tcp")
    assert tcp["transform"]["translation"]["z"] == pytest.approx(cell.T_flange_tcp[2, 3])
    rows = (tmp_path / "p_ros.csv").read_text().splitlines()
    assert rows[0] == "t_s,frame_id,child_frame_id,x_m,y_m,z_m,qx,qy,qz,qw,segment,stroke"
    values = rows[k + 1].split(",")
    assert values[1:3] == ["base_link", "tcp"] and float(values[3]) == pytest.approx(path.T_base_tcp[k, 0, 3])
    joints = (tmp_path / "p_joints.csv").read_text().splitlines()
    assert joints[0] == "t_s,step,pass,joint_1,joint_2,joint_3,joint_4,joint_5,joint_6" and len(joints) == len(path) + 1
    q = cell.joint_path(path.T_base_tcp)
    assert np.allclose([float(v) for v in joints[k + 1].split(",")[3:]], q[k], atol=1e-8)
    traj = ros["joint_trajectory"]
    assert traj["joint_names"] == ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]
    assert np.allclose(traj["points"][k]["positions"], q[k])


def test_joint_trajectory_json_and_validation(tmp_path):
    q = np.zeros((3, 6))
    JointTrajectory(q, 0.02, np.array([0, 0, 1]), t0_s=0.02).to_json(tmp_path / "j.json")
    data = json.loads((tmp_path / "j.json").read_text())
    assert data["units"] == {"positions": "rad", "velocities": "rad/s", "accelerations": "rad/s2", "time": "s"}
    assert [p["t_s"] for p in data["points"]] == [0.02, 0.04, 0.06]
    assert [p["pass"] for p in data["points"]] == [0, 0, 1]
    with pytest.raises(ConfigError, match="finite"):
        JointTrajectory(np.full((2, 6), np.nan), 0.02, np.zeros(2))
    with pytest.raises(ConfigError, match="one entry per sample"):
        JointTrajectory(q, 0.02, np.zeros(2))
    with pytest.raises(ConfigError, match="dt"):
        JointTrajectory(q, 0.0, np.zeros(3))


def test_velocities_and_accelerations_are_the_samples_differences_within_each_pass():
    t = np.arange(7) * 0.02
    q = np.outer(t ** 2, np.ones(6))  # q = t², so q' = 2 t and q'' = 2 within a pass
    q[4:] += 1.0  # the second clamping starts elsewhere: no jump in the derivatives
    traj = JointTrajectory(q, 0.02, np.array([0, 0, 0, 0, 1, 1, 1]))
    assert np.allclose(traj.qd_rad_s[:4, 0], 2 * t[:4]) and np.allclose(traj.qd_rad_s[4:, 0], 2 * t[4:])
    assert np.allclose(traj.qdd_rad_s2[:4], 2.0) and np.allclose(traj.qdd_rad_s2[4:], 2.0)
    assert np.all(JointTrajectory(np.zeros((1, 6)), 0.02, np.zeros(1)).qd_rad_s == 0.0)


def test_ros_messages_without_joints(planned):
    path, cell = planned
    msg = ros_messages(path, RobotCell(cell.T_base_fixture, cell.T_flange_tcp, cell.q_home_rad))
    assert "joint_trajectory" not in msg and msg["tcp_frame_id"] == "tcp"
