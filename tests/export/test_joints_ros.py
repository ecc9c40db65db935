"""Joint trajectory and ROS 2 exports: units, frames and columns as documented."""

from __future__ import annotations

import json

from deburr_env.exceptions import ConfigError
from deburr_env.export.files import write_path_exports
from deburr_env.export.joints import JointTrajectory, read_points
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
    assert joints[0] == "t_s,step,pass,joint_1,joint_2,joint_3,joint_4,joint_5,joint_6"
    steps = [int(r.split(",")[1]) for r in joints[1:]]
    # Two rest points at home, the samples, one rest point repeating the last.
    assert steps == [-1, -1, *range(len(path)), -1]
    q = cell.joint_path(path.T_base_tcp)
    assert np.allclose([float(v) for v in joints[k + 3].split(",")[3:]], q[k], atol=1e-8)
    assert np.allclose([float(v) for v in joints[1].split(",")[3:]], cell.q_home_rad, atol=1e-8)
    traj = ros["joint_trajectory"]
    assert traj["joint_names"] == ["joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6"]
    assert np.allclose(traj["points"][k + 2]["positions"], q[k]) and len(traj["points"]) == len(path) + 3


@pytest.mark.parametrize("profile", [None, "drcf"])
def test_exported_joint_trajectories_run_from_rest_to_rest_within_the_limits(planned, tmp_path, profile):
    from deburr_env.export.limits import DRCF, PROFILES

    path, cell = planned
    write_path_exports(path, cell, tmp_path, "p", profile=profile)
    limits = PROFILES[profile] if profile else DRCF
    data = json.loads((tmp_path / "p_joints.json").read_text())
    ros = json.loads((tmp_path / "p_ros.json").read_text())["joint_trajectory"]["points"]
    for points in (data["points"], ros):
        read = read_points(points, data["dt_s"], limits.speed_rad_s, limits.accel_rad_s2)
        assert read["rest"] == 0.0
        assert read["velocity_vs_positions"] < 1e-6 and read["acceleration_vs_positions"] < 1e-4  # rounding only
        assert read["speed"] <= 1.0 + 1e-6 and read["acceleration"] <= 1.0 + 1e-6


def test_read_points_sees_a_trajectory_that_starts_moving():
    dt = 0.01
    q = np.outer(np.arange(5) * 0.01, np.ones(6))  # moving from its first point on
    points = [{"positions": p.tolist(), "velocities": [1.0] * 6, "accelerations": [0.0] * 6} for p in q]
    read = read_points(points, dt, np.full(6, 2.0), np.full(6, 100.0))
    assert read["rest"] == pytest.approx(0.5)  # 1 rad/s at the ends, of 2
    assert read["velocity_vs_positions"] == pytest.approx(0.25)  # the ends' differences are 0.5, not 1


def test_joint_trajectory_json_and_validation(tmp_path):
    q = np.zeros((3, 6))
    JointTrajectory(q, 0.02, np.array([0, 0, 1]), t0_s=0.02).to_json(tmp_path / "j.json")
    data = json.loads((tmp_path / "j.json").read_text())
    assert data["units"] == {"positions": "rad", "velocities": "rad/s", "accelerations": "rad/s2", "time": "s"}
    # Each pass: its first sample held once before (the rest is the sample itself), the last once after.
    assert [p["t_s"] for p in data["points"]] == pytest.approx(0.02 * np.arange(1, 8))
    assert [p["pass"] for p in data["points"]] == [0, 0, 0, 0, 1, 1, 1]
    assert [p["step"] for p in data["points"]] == [-1, 0, 1, -1, -1, 2, -1]
    with pytest.raises(ConfigError, match="finite"):
        JointTrajectory(np.full((2, 6), np.nan), 0.02, np.zeros(2))
    with pytest.raises(ConfigError, match="one entry per sample"):
        JointTrajectory(q, 0.02, np.zeros(2))
    with pytest.raises(ConfigError, match="dt"):
        JointTrajectory(q, 0.0, np.zeros(3))
    with pytest.raises(ConfigError, match="K >= 1"):
        JointTrajectory(np.zeros((0, 6)), 0.02, np.zeros(0))
    with pytest.raises(ConfigError, match="start_rad"):
        JointTrajectory(q, 0.02, np.zeros(3), start_rad=np.zeros(5))


def test_velocities_and_accelerations_are_the_points_differences_within_each_pass():
    dt = 0.02
    t = np.arange(7) * dt
    q = np.outer(t ** 2, np.ones(6))  # q = t²: central differences 2 t, second differences 2, inside a pass
    q[4:] += 1.0  # the second clamping starts elsewhere: no difference across it
    traj = JointTrajectory(q, dt, np.array([0, 0, 0, 0, 1, 1, 1]), start_rad=np.full(6, -1e-3))
    pts = traj.points()
    assert list(pts.step) == [-1, -1, 0, 1, 2, 3, -1, -1, 4, 5, 6, -1]
    assert np.allclose(traj.qd_rad_s[1:3, 0], 2 * t[1:3]) and np.allclose(traj.qd_rad_s[5, 0], 2 * t[5])
    assert np.allclose(traj.qdd_rad_s2[1:3], 2.0) and np.allclose(traj.qdd_rad_s2[5], 2.0)
    first, last = [0, 7], [6, 11]
    assert np.all(pts.qd_rad_s[first + last] == 0.0) and np.all(pts.qdd_rad_s2[first + last] == 0.0)
    # Leaving the start: the step from start to sample 0 over dt², the acceleration joint_rates checks.
    assert np.allclose(pts.qdd_rad_s2[1], (q[0] + 1e-3) / dt**2)
    single = JointTrajectory(np.zeros((1, 6)), dt, np.zeros(1)).points()
    assert np.all(single.qd_rad_s == 0.0) and len(single.step) == 3


def test_ros_messages_without_joints(planned):
    path, cell = planned
    msg = ros_messages(path, RobotCell(cell.T_base_fixture, cell.T_flange_tcp, cell.q_home_rad))
    assert "joint_trajectory" not in msg and msg["tcp_frame_id"] == "tcp"
