"""Closed-form IK of the A0509: exact against the URDF chain and the MuJoCo model, continuous along a path."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.control.kinematics import ArmKinematics, flange_ik
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.sim.robot import urdf_flange_pose

import mujoco
import numpy as np
import pytest


def test_one_of_the_eight_solutions_is_the_configuration_that_made_the_pose():
    rng = np.random.default_rng(3)
    for _ in range(200):
        q = rng.uniform(-np.pi, np.pi, 6)
        q[2] = rng.uniform(-2.7, 2.7)
        T = urdf_flange_pose(q)[None]
        found = []
        for shoulder in (1, -1):
            for elbow in (1, -1):
                qa, qb, ok = flange_ik(T, shoulder, elbow)
                assert ok.all()
                for sol in (qa[0], qb[0]):
                    assert np.allclose(urdf_flange_pose(sol), T[0], atol=1e-9)  # every answer is exact
                    found.append(np.abs(np.angle(np.exp(1j * (sol - q)))).max())
        assert min(found) < 1e-9


def test_a_pose_out_of_reach_is_flagged():
    T = np.eye(4)[None].copy()
    T[0, :3, 3] = (1.2, 0.0, 0.3)
    assert not flange_ik(T, 1, 1)[2][0]


@pytest.fixture(scope="module")
def env():
    e = SoleDeburrEnv(check_paths=False)
    e.reset(seed=4)
    yield e
    e.close()


def test_joint_path_puts_the_mujoco_tcp_on_every_pose_and_starts_at_home(env):
    kin = ArmKinematics.from_model(env.model)
    home = env.model.key("home").qpos
    q, reachable = kin.joint_path(env.path.T_base_tcp, home)
    assert reachable.all() and np.abs(q[0] - home[:6]).max() < 0.05  # the first sample is one step from home
    d = mujoco.MjData(env.model)
    tcp = env.model.site("tcp").id
    for i in range(0, len(q), 37):
        d.qpos[:6] = q[i]
        mujoco.mj_kinematics(env.model, d)
        assert np.linalg.norm(d.site_xpos[tcp] - env.path.T_base_tcp[i, :3, 3]) < 1e-9
        assert np.allclose(d.site_xmat[tcp].reshape(3, 3), env.path.T_base_tcp[i, :3, :3], atol=1e-9)
    assert np.abs(np.diff(q, axis=0)).max() < 0.2  # continuous: no branch jumps, no 2π wraps


def test_the_simulated_arm_follows_the_closed_form_configuration(env):
    kin = ArmKinematics.from_model(env.model)
    q, _ = kin.joint_path(env.path.T_base_tcp, env.model.key("home").qpos)
    zero = np.zeros(3, np.float32)
    for k in range(min(600, len(q))):
        env.step(zero)
        assert np.abs(env.data.qpos[:6] - q[k]).max() < 0.05  # servo lag only, same branch and turn
