"""``force-control``: holds the blade on the root by the cutting force, and wins back what the cell's errors lose."""

from __future__ import annotations

import deburr_env  # noqa: F401
from deburr_env.benchmark.registry import make_planner
from deburr_env.exceptions import ConfigError
from deburr_env.residual.force_control import ForceControl, ForceControlConfig

import gymnasium as gym
import numpy as np
import pytest


def run(env, policy, seed):
    obs, _ = env.reset(seed=seed)
    if policy is not None:
        policy.on_reset(env)
    while True:
        action = np.zeros(env.action_space.shape, np.float32) if policy is None else policy(obs)
        assert action.shape == env.action_space.shape and np.all(np.abs(action) <= 1.0)
        obs, _, terminated, truncated, info = env.step(action)
        if terminated or truncated:
            return info


def test_under_typical_errors_it_beats_the_zero_residual_on_removal_and_gouge():
    env = gym.make("SoleDeburrCell-v0")
    zero = [run(env, None, s) for s in (1, 2, 3)]
    force = [run(env, ForceControl(), s) for s in (1, 2, 3)]
    env.close()
    assert all(i["failure"] == "" for i in zero + force)
    removed = [np.mean([i["removed_clamp_free_fraction"] for i in r]) for r in (zero, force)]
    gouge = [np.mean([i["gouge_mm2"] for i in r]) for r in (zero, force)]
    assert removed[1] > removed[0] + 0.05
    assert gouge[1] < 0.5 * gouge[0]


def test_it_needs_an_offset_and_a_reset():
    with pytest.raises(ConfigError, match="on_reset"):
        ForceControl()(np.zeros(44, np.float32))
    env = gym.make("SoleDeburr-v0")  # rotation only
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="offset"):
        ForceControl().on_reset(env)
    env.close()
    with pytest.raises(ConfigError, match="target_force_n"):
        ForceControlConfig(target_force_n=-1.0)


def test_the_registry_entry_runs_on_the_cell_task_settings():
    bench = make_planner("force-control")
    assert isinstance(bench.policy, ForceControl)
    assert bench.env_kwargs["action_mode"] == "orientation+offset+height"
    assert make_planner("force-control:3.0").policy.config.target_force_n == 3.0


def test_with_nothing_planned_it_holds_still():
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    env = SoleDeburrEnv(planner=make_planner("none").planner, **make_planner("force-control").env_kwargs)
    obs, _ = env.reset(seed=0)
    policy = ForceControl()
    policy.on_reset(env)
    assert not policy(obs).any()
    env.close()


def _score(env, episode, config):
    env.unwrapped.base_policy.config = config
    obs, _ = env.reset(seed=episode.seed, options=episode.options)
    zero = np.zeros(env.action_space.shape, np.float32)
    while True:
        obs, _, terminated, truncated, info = env.step(zero)
        if terminated or truncated:
            return info


def test_a_blade_off_the_flash_height_finds_it_by_the_height_search():
    from deburr_env.benchmark.suites import seed_range

    # Severe errors put the blade of this sole outside the flash's height: no force at any offset.
    episode = seed_range(871000, 871012)[11]
    env = gym.make("SoleDeburrCellSevere-v1")
    without = _score(env, episode, ForceControlConfig(search_rate_mm_s=0.0))
    searched = _score(env, episode, ForceControlConfig())
    env.close()
    assert without["removed_burr_fraction"] < 0.01
    assert searched["removed_burr_fraction"] > 0.5 and searched["gouge_mm2"] < 20.0
    assert searched["failure"] == ""
