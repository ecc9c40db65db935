"""SoleDeburr-v0: registration, documented spaces, checkers, rewards, determinism, bad input, scores."""

from __future__ import annotations

import re

import deburr_env  # noqa: F401
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ActionError, ConfigError
from deburr_env.planning.toolpath import CUT
from deburr_env.sim.scoring import path_errors_mm

import gymnasium as gym
import numpy as np
import pytest

END_KEYS = ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2", "path_error_mm",
            "tracking_error_mm", "poa")


def _table_rows(section: str) -> list[str]:
    doc = SoleDeburrEnv.__doc__
    body = doc.split(f"## {section}")[1].split("\n## ")[0]
    return [ln for ln in body.splitlines() if re.match(r"^\| \d+ \|", ln)]


@pytest.fixture(scope="module")
def env():
    e = gym.make("SoleDeburr-v0")
    yield e
    e.close()


def test_docstring_tables_match_the_spaces():
    for mode, n_act in (("orientation", 3), ("orientation+offset", 4), ("orientation+offset+height", 5)):
        e = SoleDeburrEnv(action_mode=mode)
        assert e.action_space.shape == (n_act,)
        assert e.observation_space.shape == (39 + n_act,)
        assert max(s.stop for s in e.observation_structure.values()) == 39 + n_act
        e.close()
    assert len(_table_rows("Action Space")) == 5  # the last rows only with the offsets
    assert len(_table_rows("Observation Space")) == 44


def test_gymnasium_and_sb3_checkers():
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    e = SoleDeburrEnv()
    check_env(e, skip_render_check=True)
    sb3_check_env(e, warn=True)
    e.close()


def test_reward_is_the_sum_of_its_terms_and_deterministic():
    def roll(seed):
        e = gym.make("SoleDeburr-v0", action_mode="orientation+offset")
        obs, _ = e.reset(seed=seed)
        rng = np.random.default_rng(0)
        out = [obs]
        seen = set()
        for _ in range(1200):
            obs, r, term, trunc, info = e.step(rng.uniform(-0.3, 0.3, 4).astype(np.float32))
            terms = {k: v for k, v in info.items() if k.startswith("reward_")}
            assert set(terms) == {"reward_removed", "reward_progress", "reward_gouge", "reward_action",
                                  "reward_failure", "reward_settle"}
            assert r == pytest.approx(sum(terms.values()), abs=1e-12)
            seen |= {k for k, v in terms.items() if v}
            if info["segment"] not in (2, 4):
                assert terms["reward_action"] == 0.0  # action changes cost only while cutting
            out.append(np.r_[obs, r])
            if term or trunc:
                break
        e.close()
        seen_terms.append(seen)
        return out

    seen_terms: list[set] = []
    a, b = roll(5), roll(5)
    assert len(a) == len(b)
    assert {"reward_progress", "reward_action"} <= seen_terms[0]
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def test_oracle_episode_removes_the_burrs(env):
    _, info = env.reset(seed=1)
    # the reset's cost is a figure of deburr-figures paths / env (docs/results/paths.md), not a timed assert
    assert info["path_check"] == "" and info["reset_seconds"] > 0
    u = env.unwrapped
    zero = np.zeros(3, np.float32)
    total = progress = 0.0
    while True:
        obs, r, term, trunc, info = env.step(zero)
        total += r
        progress += info["reward_progress"]
        assert env.observation_space.contains(obs)
        if term or trunc:
            break
    assert term and not trunc and info["failure"] == ""
    for k in END_KEYS:
        assert k in info
    assert info["removed_burr_fraction"] > 0.95 and info["gouge_mm2"] < 5.0
    assert info["path_error_mm"] < 0.1 and info["tracking_error_mm"] < 1.0
    assert total == pytest.approx(u.reward_scale * (info["removed_burr_mm2"] - info["gouge_mm2"]) + progress, rel=1e-6)
    # progress pays once per mm of burr reached: at most the burrs' length along the outline
    burr_mm = sum(b.s1_mm - b.s0_mm for b in u.workpiece.burrs)
    assert 0.5 * burr_mm < progress / (u.reward_scale * u.progress_weight) <= burr_mm + 1.0
    for name in ("sole_mask", "reconstructed_mask", "nominal_mask", "burr_mask"):
        m = getattr(u.truth, name)
        assert m.shape == (480, 640) and m.dtype == bool and m.any()


def test_pipeline_reset_fills_every_stage():
    e = gym.make("SoleDeburr-v0", perception="pipeline")
    e.reset(seed=2)
    u = e.unwrapped
    per, truth = u.perception, u.truth
    for name in ("sole_mask", "reconstructed_mask", "nominal_mask", "burr_mask"):
        a, b = getattr(per, name), getattr(truth, name)
        assert a.shape == b.shape == (480, 640) and a.dtype == bool
    inter = (per.reconstructed_mask & truth.reconstructed_mask).sum()
    assert inter / (per.reconstructed_mask | truth.reconstructed_mask).sum() > 0.98
    assert per.poa > 0.98
    assert path_errors_mm(u.path.cut_points_m, u.workpiece, u.scene.T_world_sole).mean() < 1.0
    e.close()


def test_bad_actions_and_arguments(env):
    env.reset(seed=0)
    with pytest.raises(ActionError, match="NaN"):
        env.step(np.array([np.nan, 0, 0], np.float32))
    with pytest.raises(ActionError, match="shape"):
        env.step(np.zeros(4, np.float32))
    for bad in ({"perception": "camera"}, {"action_mode": "position"}, {"render_mode": "human"},
                {"lighting": "dim"}, {"max_residual_deg": -1.0}, {"planner_config": {"dt": 1 / 33}},
                {"planner_config": {"cutting_speed_mm_s": float("nan")}}, {"planner_config": {"speed": 1.0}},
                {"planner_config": {"dt": 0.5}}, {"planner_config": 0.02}):
        with pytest.raises(ConfigError):
            SoleDeburrEnv(**bad)


def test_human_rendering_is_refused_through_gym_make_too():
    # Gymnasium would wrap an rgb_array env in HumanRendering and fail at reset on a missing pygame.
    for env_id in ("SoleDeburr-v0", "SoleDeburrCellSevere-v1"):
        with pytest.raises(ConfigError, match="rgb_array"):
            gym.make(env_id, render_mode="human")


def test_user_outline_and_render():
    t = np.linspace(0, 2 * np.pi, 300, endpoint=False)
    outline = np.c_[45 * np.cos(t) * (1 + 0.25 * np.sin(t)), 130 * np.sin(t)]
    e = gym.make("SoleDeburr-v0", outline=outline, render_mode="rgb_array")
    e.reset(seed=0)
    assert e.unwrapped.workpiece.family == "user"
    e.step(np.zeros(3, np.float32))
    img = e.render()
    assert img.shape == (480, 640, 3) and img.dtype == np.uint8 and img.std() > 5
    e.close()


def test_vector_envs_in_two_processes():
    from functools import partial

    from stable_baselines3.common.vec_env import SubprocVecEnv

    # "module:id" makes each worker import deburr_env, which registers the env.
    make = partial(gym.make, "deburr_env:SoleDeburr-v0")

    venv = gym.vector.AsyncVectorEnv([make, make], context="forkserver")
    obs, _ = venv.reset(seed=[0, 1])
    assert obs.shape == (2, 42)
    obs, r, term, trunc, info = venv.step(np.zeros((2, 3), np.float32))
    assert obs.shape == (2, 42) and np.all(np.isfinite(r))
    venv.close()
    sb3 = SubprocVecEnv([make, make], start_method="forkserver")
    sb3.seed(0)
    assert sb3.reset().shape == (2, 42)
    obs, r, done, info = sb3.step(np.zeros((2, 3), np.float32))
    assert obs.shape == (2, 42)
    sb3.close()


def test_short_ppo_run():
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    e = gym.make("SoleDeburr-v0")
    model = PPO("MlpPolicy", e, n_steps=64, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(total_timesteps=128)
    action, _ = model.predict(e.reset(seed=3)[0], deterministic=True)
    assert e.action_space.contains(action)
    e.close()


def test_image_observation():
    from gymnasium.utils.env_checker import check_env

    e = SoleDeburrEnv(image_obs="wrist_cam", image_size=(80, 60))
    check_env(e, skip_render_check=True)
    obs, _ = e.reset(seed=0)
    assert obs["image"].shape == (60, 80, 3) and obs["image"].dtype == np.uint8 and obs["image"].std() > 5
    assert obs["state"].shape == (42,)
    # rendered at the agent's size: the same picture as a full frame shrunk, within a few grey levels
    import cv2

    full = cv2.resize(e.scene.render("wrist_cam"), (80, 60), interpolation=cv2.INTER_AREA)
    assert np.abs(full.astype(int) - obs["image"].astype(int)).mean() < 3.0
    obs2, *_ = e.step(np.zeros(3, np.float32))
    assert obs2["image"] is not obs["image"]  # each observation owns its image
    with pytest.raises(ConfigError, match="render size"):
        e.scene.render_at("wrist_cam", 800, 600)
    e.close()
    with pytest.raises(ConfigError):
        SoleDeburrEnv(image_obs="depth")
    with pytest.raises(ConfigError, match="image_size"):
        SoleDeburrEnv(image_obs="wrist_cam", image_size=(640, 640))


def test_the_force_torque_entries_read_the_cutting_force_in_cuts_and_almost_nothing_in_the_air():
    env = gym.make("SoleDeburr-v0")
    obs, _ = env.reset(seed=3)
    s = env.unwrapped.observation_structure
    sensed, model, segment = [], [], []
    while True:
        obs, _, terminated, truncated, info = env.step(np.zeros(3))
        sensed.append(float(np.linalg.norm(obs[s["force_n"]])))
        model.append(info["cutting_force_n"])
        segment.append(info["segment"])
        if terminated or truncated:
            break
    env.close()
    sensed, model, segment = np.array(sensed), np.array(model), np.array(segment)
    in_cut = segment == CUT
    # On the root the kerf is half in flash, half in sole: (1 + κ) / 2 · G_c t, t = 1-2 mm.
    assert 1.5 < np.median(sensed[in_cut]) < 6.0
    assert np.median(sensed[~in_cut]) < 0.3
    # Each reading is the force the last step's cut put on the blade, plus the tool's inertia and noise.
    lagged = in_cut[1:] & in_cut[:-1]
    assert np.median(np.abs(sensed[1:][lagged] - model[:-1][lagged])) < 0.2
