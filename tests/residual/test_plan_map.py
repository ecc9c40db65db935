"""The plan map: a linear map of the plan's features; zero is the zero residual; stored without pickle."""

from __future__ import annotations

import json

from deburr_env.exceptions import ConfigError, WeightsError
from deburr_env.residual.plan_map import ALL_FEATURES, FEATURES, PlanMap, plan_features
from deburr_env.residual.safe_agent import load_agent, save_plan_map

import gymnasium as gym
import numpy as np
import pytest


@pytest.fixture(scope="module")
def env():
    e = gym.make("SoleDeburrCellSevere-v3", cell=2, max_steps=60)
    e.reset(seed=3)
    yield e
    e.close()


def test_the_features_are_the_products_the_tables_name():
    f = dict(zip(ALL_FEATURES, plan_features(x=1.5, y=-0.5, nx=0.6, ny=0.8, k=0.2)))
    assert f["1"] == 1.0 and f["nx*y"] == pytest.approx(0.6 * -0.5) and f["k*ny*x"] == pytest.approx(0.2 * 0.8 * 1.5)
    assert all(t in ALL_FEATURES for names in FEATURES.values() for t in names)


def test_zero_weights_are_the_zero_residual_and_weights_act_per_component(env):
    obs, _ = env.reset(seed=3)
    zero = PlanMap.zeros(env)
    assert zero.size == 20 and np.array_equal(zero(obs), np.zeros(5, np.float32))
    theta = np.zeros(zero.size)
    theta[zero.components.index("tilt_tangent")] = 0.3  # its only weight: a constant
    a = zero.with_vector(theta)(obs)
    assert a[0] == pytest.approx(0.3) and not a[1:].any()
    big = zero.with_vector(np.full(zero.size, 50.0))(obs)
    assert np.all(np.abs(big) <= 1.0)  # clipped to the action's bounds
    assert np.array_equal(zero.with_vector(theta).vector(), theta)


def test_it_round_trips_through_the_safe_format_and_refuses_a_bad_file(env, tmp_path):
    obs, _ = env.reset(seed=5)
    plan = PlanMap.zeros(env).with_vector(np.linspace(-0.2, 0.2, 20))
    folder = save_plan_map(plan, tmp_path / "a", observation_space=env.observation_space,
                           action_space=env.action_space, env_id="SoleDeburrCellSevere-v3", env_kwargs={"cell": 2})
    agent = load_agent(folder)
    assert np.array_equal(agent(obs), plan(obs))
    assert agent.manifest["algo"] == "plan-map" and agent.manifest["env_kwargs"]["cell"] == 2
    (folder / "policy.safetensors").write_bytes(b"not tensors")
    with pytest.raises(WeightsError, match="sha256"):
        load_agent(folder)
    folder = save_plan_map(plan, tmp_path / "b", observation_space=env.observation_space,
                           action_space=env.action_space, env_id="SoleDeburrCellSevere-v3")
    manifest = json.loads((folder / "agent.json").read_text())
    manifest["components"] = ["offset", "nonsense", "turn", "tilt_normal", "height"]
    (folder / "agent.json").write_text(json.dumps(manifest))
    with pytest.raises(WeightsError, match="components"):
        load_agent(folder)


def test_it_needs_the_plan_in_the_observation_and_an_observation_of_its_size(env):
    with pytest.raises(ConfigError, match="observe_plan"):
        PlanMap.zeros(gym.make("SoleDeburrCellSevere-v1"))
    with pytest.raises(ConfigError, match="observation of shape"):
        PlanMap.zeros(env)(np.zeros(7, np.float32))
    with pytest.raises(ConfigError, match="20 weights"):
        PlanMap.zeros(env).with_vector(np.zeros(3))
    with pytest.raises(WeightsError, match="finite"):
        PlanMap.zeros(env).with_vector(np.full(20, np.nan))
