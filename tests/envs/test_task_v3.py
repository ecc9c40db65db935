"""The in-cell task (version 3): a cell, the plan in the observation, a feed-forward the controller adopts."""

from __future__ import annotations

import deburr_env
from deburr_env import CELL_REACH_MM, CELL_TASK_V3_KWARGS, ENV_IDS
from deburr_env.envs.observation import PLAN_BLOCKS
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ConfigError
from deburr_env.planning.toolpath import CUT

import gymnasium as gym
import numpy as np
import pytest


def test_the_v3_ids_are_the_in_cell_task_at_their_level():
    for env_id, level in deburr_env.CELL_TASK_V3_LEVELS.items():
        assert ENV_IDS[env_id] == {**CELL_TASK_V3_KWARGS, "uncertainty": level, "max_offset_mm": CELL_REACH_MM[level]}
    assert CELL_TASK_V3_KWARGS["residual_on"] == "feedforward" and CELL_TASK_V3_KWARGS["observe_plan"]


def test_a_cell_holds_its_errors_across_soles_and_none_draws_them_per_sole():
    env = gym.make("SoleDeburrCellSevere-v3", cell=5, max_steps=1)
    env.reset(seed=1)
    a = env.unwrapped.cell_errors
    env.reset(seed=2)
    b = env.unwrapped.cell_errors
    assert np.array_equal(a.cam_rotvec, b.cam_rotvec) and a.plate_dz_m == b.plate_dz_m
    assert a.sole_dz_m != b.sole_dz_m
    free = gym.make("SoleDeburrCellSevere-v3", max_steps=1)
    free.reset(seed=1)
    c = free.unwrapped.cell_errors
    free.reset(seed=2)
    assert not np.array_equal(c.cam_rotvec, free.unwrapped.cell_errors.cam_rotvec)
    with pytest.raises(ConfigError, match="cell must be None"):
        gym.make("SoleDeburrCellSevere-v3", cell=-2)


def test_the_plan_blocks_end_the_observation_and_place_the_plan_in_the_fixture_frame():
    env = gym.make("SoleDeburrCellTypical-v3", cell=1, max_steps=40)
    obs, _ = env.reset(seed=4)
    core = env.unwrapped
    s = core.observation_structure
    assert list(s)[-3:] == list(PLAN_BLOCKS) and s["lap_progress"].stop == obs.shape[0]
    T = np.linalg.inv(core.robot_cell.T_base_fixture)
    for _ in range(30):
        obs, *_ = env.step(np.zeros(env.action_space.shape, np.float32))
    k = min(core._k, len(core.path) - 1)
    p = T[:3, :3] @ core.path.T_base_burr[k, :3, 3] + T[:3, 3]
    assert np.allclose(obs[s["plan_position_dm"]], p * 10.0, atol=1e-5)
    assert np.allclose(obs[s["plan_normal"]], (T[:3, :3] @ core.path.T_base_burr[k, :3, 1])[:2], atol=1e-6)
    assert obs[s["lap_progress"]][0] == pytest.approx(core._k / len(core.path), abs=1e-6)


def _trajectory(residual_on: str, action, steps: int = 400):
    kwargs = {**ENV_IDS["SoleDeburrCellSevere-v1"], "residual_on": residual_on, "max_steps": steps, "cell": 2}
    env = SoleDeburrEnv(**kwargs)
    obs, _ = env.reset(seed=9)
    out = []
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(np.asarray(action, np.float32))
        out.append((obs.copy(), r))
        if term or trunc:
            break
    return out, env


def test_a_zero_feed_forward_is_the_plain_controller_bit_for_bit():
    ff, _ = _trajectory("feedforward", [0.0, 0.0])
    sp, _ = _trajectory("setpoint", [0.0, 0.0])
    assert len(ff) == len(sp)
    assert all(np.array_equal(a, b) and ra == rb for (a, ra), (b, rb) in zip(ff, sp))


def test_a_feed_forward_reaches_the_blade_as_the_controllers_offset():
    out, env = _trajectory("feedforward", [0.4, 0.0], steps=12)
    core = env.unwrapped
    segments = core.path.segment[:core._k]
    assert not (segments == CUT).any()  # still on the way in: the loop has nothing to add
    applied = out[-1][0][core.observation_structure["offset"]][0]
    assert applied == pytest.approx(0.4, abs=0.02)  # in action units: 0.4 * max_offset_mm


def test_feed_forward_and_set_point_need_a_base_policy():
    with pytest.raises(ConfigError, match="base_policy"):
        SoleDeburrEnv(residual_on="feedforward", action_mode="offset")
    with pytest.raises(ConfigError, match="max_height_mm"):
        SoleDeburrEnv(max_height_mm=-1.0)
