"""The residual task v1: action repeat, removal paid at the kerf, memory, the set-point residual."""

from __future__ import annotations

import deburr_env
from deburr_env import CELL_TASK_V1_KWARGS, CELL_TASK_V1_LEVELS
from deburr_env.exceptions import ConfigError
from deburr_env.residual.force_control import ForceControl

import gymnasium as gym
import numpy as np
import pytest

SEED = 720_003


def _episode(env, action, seed=SEED, policy=None):
    obs, _ = env.reset(seed=seed)
    if policy is not None:
        policy.on_reset(env)
    rewards, infos = [], []
    while True:
        a = action if policy is None else policy(obs)
        obs, r, terminated, truncated, info = env.step(a)
        rewards.append(r)
        infos.append(info)
        assert np.all(np.isfinite(obs))
        if terminated or truncated:
            return np.array(rewards), infos


def test_v1_ids_name_their_level():
    assert deburr_env.CELL_TASK_V1_LEVELS == {"SoleDeburrCellTypical-v1": "typical",
                                               "SoleDeburrCellSevere-v1": "severe"}
    for env_id, level in CELL_TASK_V1_LEVELS.items():
        env = gym.make(env_id)
        core = env.unwrapped
        assert core.uncertainty == deburr_env.sim.cell_errors.cell_error_config(level)
        assert env.action_space.shape == (2,)
        assert core.action_slot("offset") == 0 and core.action_slot("height") == 1 and core.action_slot("turn") is None
        assert core.action_slot("tilt_tangent") is None
        assert "estimate_mm" in core.observation_structure and "history" in core.observation_structure
        env.close()


def test_action_repeat_is_the_same_control_run():
    """Held for 5 control steps, a zero action runs the same physics as 5 single steps: same scores, same return."""
    kwargs = dict(CELL_TASK_V1_KWARGS, uncertainty="typical", max_steps=400)
    one = gym.make("SoleDeburr-v0", **dict(kwargs, action_repeat=1))
    five = gym.make("SoleDeburr-v0", **dict(kwargs, action_repeat=5))
    r1, i1 = _episode(one, np.zeros(2, np.float32))
    r5, i5 = _episode(five, np.zeros(2, np.float32))
    assert len(r5) == -(-len(r1) // 5)
    assert i5[-1]["removed_burr_mm2"] == i1[-1]["removed_burr_mm2"]
    assert i5[-1]["gouge_mm2"] == i1[-1]["gouge_mm2"]
    assert r5.sum() == pytest.approx(r1.sum(), abs=1e-9)
    assert i5[0]["control_steps"] == 5


def test_kerf_reward_pays_the_score_by_the_end():
    """Removal is paid as the kerf parts the burr; the settlement makes the episode's pay the removed area."""
    env = gym.make("SoleDeburrCellSevere-v1")
    _, infos = _episode(env, np.zeros(2, np.float32))
    core = env.unwrapped
    paid = sum(i["reward_removed"] + i["reward_settle"] for i in infos)
    assert paid == pytest.approx(core.reward_scale * infos[-1]["removed_burr_mm2"], rel=1e-9, abs=1e-12)
    assert sum(i["reward_progress"] for i in infos) == 0.0
    # Paid early: before the last step, the kerf's pay is at least what has fallen.
    assert sum(i["reward_removed"] for i in infos[:-1]) >= core.reward_scale * (
        infos[-1]["removed_burr_mm2"] - sum(i["removed_mm2"] for i in infos[-1:])) - 1e-9
    assert core.cutting.separated_mm2() >= core.cutting.scores().removed_mm2 - 1e-9


def test_zero_setpoint_residual_is_force_control():
    """With a zero agent, the v1 task runs force-control (every control step), as the v0 baseline does."""
    v1 = gym.make("SoleDeburr-v0", **dict(CELL_TASK_V1_KWARGS, uncertainty="typical", action_repeat=1, history=0))
    plain_kwargs = {k: v for k, v in CELL_TASK_V1_KWARGS.items() if k not in ("base_policy", "residual_on")}
    plain = gym.make("SoleDeburr-v0", **dict(plain_kwargs, uncertainty="typical", action_repeat=1, history=0))
    _, a = _episode(v1, np.zeros(2, np.float32))
    _, b = _episode(plain, None, policy=ForceControl())
    assert a[-1]["removed_burr_mm2"] == b[-1]["removed_burr_mm2"]
    assert a[-1]["gouge_mm2"] == b[-1]["gouge_mm2"]


def test_setpoint_offset_moves_the_controller():
    """A steady outward push moves force-control's offset outward: less burr cut than with none."""
    env = gym.make("SoleDeburr-v0", **dict(CELL_TASK_V1_KWARGS, uncertainty="typical", max_steps=1500))
    _, zero = _episode(env, np.zeros(2, np.float32))
    _, out = _episode(env, np.array([1.0, 0.0], np.float32))
    assert out[-1]["removed_burr_mm2"] < zero[-1]["removed_burr_mm2"]


@pytest.mark.parametrize("kwargs, match", [
    ({"action_repeat": 0}, "action_repeat"), ({"action_repeat": 2.5}, "action_repeat"),
    ({"removal_reward": "later"}, "removal_reward"), ({"history": -1}, "history"),
    ({"residual_on": "setpoint"}, "base_policy"), ({"residual_on": "input"}, "residual_on"),
    ({"action_mode": "turn+offset+height", "base_policy": "typo"}, "base_policy"),
])
def test_bad_task_arguments_are_named(kwargs, match):
    with pytest.raises(ConfigError, match=match):
        gym.make("SoleDeburr-v0", **kwargs)


def test_memory_remembers_the_episode():
    env = gym.make("SoleDeburrCellTypical-v1")
    core = env.unwrapped
    obs, _ = env.reset(seed=SEED)
    s = core.observation_structure
    assert np.all(obs[s["history"]] == 0.0) and np.all(obs[s["estimate_mm"]] == 0.0)
    for _ in range(150):
        obs, *_ = env.step(np.zeros(2, np.float32))
    assert obs[s["estimate_mm"]][3] > 0  # on-root samples in the rigid fit
    assert np.any(obs[s["history"]] != 0.0)
    assert len(obs) == s["history"].stop == 48 + 5 * CELL_TASK_V1_KWARGS["history"]


def test_turn_offset_height_mode_orders_its_components():
    env = gym.make("SoleDeburrCellSevere-v1", action_mode="turn+offset+height")
    core = env.unwrapped
    assert env.action_space.shape == (3,)
    assert core.action_slot("turn") == 0 and core.action_slot("offset") == 1 and core.action_slot("height") == 2


def test_offset_mode_holds_the_offset_alone():
    env = gym.make("SoleDeburrCellSevere-v1", action_mode="offset")
    core = env.unwrapped
    assert env.action_space.shape == (1,) and core.action_slot("offset") == 0 and core.action_slot("turn") is None
    env.reset(seed=SEED)
    obs, *_ = env.step(np.ones(1, np.float32))
    assert np.all(np.isfinite(obs)) and core._residual[[0, 1, 2, 4]].tolist() == [0.0] * 4
