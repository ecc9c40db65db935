from deburr_env.exceptions import ConfigError
from deburr_env.residual.force_control import ForceControl

import gymnasium as gym
import numpy as np
import pytest


def _run(env, policy, seed, steps):
    obs, _ = env.reset(seed=seed)
    if policy is not None:
        policy.on_reset(env)
    rewards, forces = [], []
    for _ in range(steps):
        a = policy(obs) if policy is not None else np.zeros(env.action_space.shape, np.float32)
        obs, r, term, trunc, info = env.step(a)
        rewards.append(r)
        forces.append(info["cutting_force_n"])
        if term or trunc:
            break
    return np.array(rewards), np.array(forces)


def test_a_zero_action_on_force_control_is_force_control_bit_for_bit():
    on_base = gym.make("SoleDeburrCellForce-v0", max_steps=1200)
    plain = gym.make("SoleDeburrCell-v0", max_steps=1200)
    r_base, f_base = _run(on_base, None, 3, 1200)
    r_fc, f_fc = _run(plain, ForceControl(), 3, 1200)
    assert np.array_equal(r_base, r_fc) and np.array_equal(f_base, f_fc)
    assert f_fc.max() > 0.5  # it cut: the comparison covers the force loop
    r_zero, _ = _run(plain, None, 3, 1200)
    assert not np.array_equal(r_zero, r_fc)


def test_the_action_adds_to_the_controllers():
    env = gym.make("SoleDeburrCellForce-v0", max_steps=50)
    env.reset(seed=3)
    nudge = np.array([0.0, 0.0, 0.0, 0.0, 0.5], np.float32)  # height: force-control leaves it at 0
    for _ in range(50):
        env.step(nudge)
    assert env.unwrapped._residual[4] > 0.4


def test_bad_base_policies_are_refused():
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    with pytest.raises(ConfigError, match="base_policy must be"):
        SoleDeburrEnv(base_policy="pid")
    with pytest.raises(ConfigError, match="orientation\\+offset"):
        SoleDeburrEnv(base_policy="force-control", action_mode="orientation")
