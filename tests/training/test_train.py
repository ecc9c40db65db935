"""Training smoke runs of every shipped algorithm: a few hundred steps, resumed, saved, loaded, same actions."""

from __future__ import annotations

import csv
import json
from dataclasses import replace

from deburr_env.paths import AGENTS_DIR
from deburr_env.residual.safe_agent import load_agent
from deburr_env.training.hyperparams import load_hyperparams
from deburr_env.training.train import TrainSettings, _algo_class, effective_env_kwargs, train

import numpy as np
import pytest

#: Few enough steps to run in seconds, with updates in them.
SMOKE = {"sac": {"learning_starts": 64, "batch_size": 32, "buffer_size": 2000},
         "ppo": {"n_steps": 64, "batch_size": 32, "n_epochs": 1},
         "td3bc": {"learning_starts": 64, "batch_size": 32, "buffer_size": 2000}}


# cmaes.yml is episodic search's, not an rl-zoo file: its short run is in tests/training/test_episodic_search.py.
RL_ZOO_FILES = sorted(p.stem for p in (AGENTS_DIR / "hyperparams").glob("*.yml") if p.stem != "cmaes")


@pytest.mark.parametrize("algo", RL_ZOO_FILES)
def test_a_short_run_trains_resumes_and_ships_an_agent_that_acts_like_the_model(algo, tmp_path):
    import yaml
    from stable_baselines3.common.vec_env import VecNormalize

    conf = AGENTS_DIR / "hyperparams" / f"{algo}.yml"
    env_id = next(iter(yaml.safe_load(conf.read_text())))  # each file's first task
    hp = load_hyperparams(conf, env_id, algo)
    hp = replace(hp, algo_kwargs={**hp.algo_kwargs, **SMOKE.get(algo, {})}, env_kwargs={"max_steps": 40})
    settings = TrainSettings(seed=1, timesteps=100, eval_every=0, eval_episodes=1, checkpoint_every=50)
    train(hp, tmp_path, settings)
    folder = train(hp, tmp_path, replace(settings, timesteps=150))  # resumes from the checkpoint at 100
    train(hp, tmp_path, replace(settings, timesteps=150))  # nothing left to train: no new evaluation
    progress = json.loads((tmp_path / "checkpoint" / "progress.json").read_text())
    assert progress["timesteps"] >= 150
    with (tmp_path / "eval.csv").open() as f:
        evals = list(csv.DictReader(f))
    steps = [int(e["timesteps"]) for e in evals]
    assert steps == sorted(set(steps)) and steps[0] == 0  # in order, once each, from the start
    agent = load_agent(folder)
    t = agent.manifest["training"]
    assert t["timesteps"] >= 150 and t["wall_s"] > 0 and "cores" in t["machine"] and t["held_out"]["episodes"] == 1
    # The registered task's own arguments.
    assert agent.manifest["env_kwargs"]["uncertainty"] == effective_env_kwargs(env_id, {})["uncertainty"]
    assert (tmp_path / "learning_curves.png").stat().st_size > 0
    best = load_agent(tmp_path / "best").manifest["training"]["held_out"]  # the best evaluation is kept
    assert best["return"] == max(float(e["return"]) for e in evals)
    model = _algo_class(algo).load(tmp_path / "checkpoint" / "model.zip", device="cpu")
    with open(tmp_path / "checkpoint" / "vecnormalize.pkl", "rb") as f:
        import pickle

        vec: VecNormalize = pickle.load(f)  # noqa: S301  (this test's own checkpoint)
    obs = np.random.default_rng(0).normal(size=(8, *agent.observation_space.shape)).astype(np.float32)
    for o in obs:
        expected, _ = model.predict(vec.normalize_obs(o), deterministic=True)
        assert np.allclose(agent(o), expected, atol=1e-6)


@pytest.mark.parametrize("algo", ["sac", "ppo", "td3"])
def test_a_fresh_policy_acts_as_the_zero_residual(algo):
    from deburr_env.training.train import start_at_zero_residual

    import gymnasium as gym
    import stable_baselines3 as sb3

    env = gym.make("SoleDeburrCell-v0", max_steps=5)
    model = getattr(sb3, algo.upper())("MlpPolicy", env, device="cpu", **({"use_sde": True} if algo != "td3" else {}))
    obs, _ = env.reset(seed=0)
    assert np.abs(model.predict(obs, deterministic=True)[0]).max() > 1e-3  # SB3's own start is not zero
    start_at_zero_residual(model)
    assert np.array_equal(model.predict(obs, deterministic=True)[0], np.zeros(5, np.float32))
    env.close()


def test_sac_without_gsde_starts_at_the_configured_noise():
    from deburr_env.training.train import start_at_zero_residual

    import gymnasium as gym
    import stable_baselines3 as sb3
    import torch

    env = gym.make("SoleDeburrCell-v0", max_steps=5)
    model = sb3.SAC("MlpPolicy", env, device="cpu", seed=0, policy_kwargs={"log_std_init": -2.5})
    start_at_zero_residual(model)
    obs, _ = env.reset(seed=0)
    with torch.no_grad():
        mean, log_std, _ = model.actor.get_action_dist_params(torch.as_tensor(obs[None]))
    assert torch.all(mean == 0) and torch.allclose(log_std, torch.full_like(log_std, -2.5))
    env.close()


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_pretrained_policy_imitates_the_teacher(algo, tmp_path):
    from deburr_env.benchmark.registry import make_planner
    from deburr_env.training.pretrain import behaviour_clone, record_demonstrations

    import gymnasium as gym
    import stable_baselines3 as sb3
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    env = gym.make("SoleDeburrCell-v0", max_steps=150)
    obs, actions = record_demonstrations(env, make_planner("force-control").policy, [3])
    assert obs.shape == (150, 44) and actions.shape == (150, 5)
    vec = VecNormalize(DummyVecEnv([lambda: gym.make("SoleDeburrCell-v0", max_steps=5)]), norm_reward=False)
    vec.obs_rms.mean, vec.obs_rms.var = obs.mean(0), obs.var(0)
    model = getattr(sb3, algo.upper())("MlpPolicy", vec, device="cpu", seed=0)
    x = vec.normalize_obs(obs)
    before = np.mean((model.predict(x, deterministic=True)[0] - np.clip(actions, -1, 1)) ** 2)
    loss = behaviour_clone(model, x, actions, epochs=200, batch_size=64)
    after = np.mean((model.predict(x, deterministic=True)[0] - np.clip(actions, -1, 1)) ** 2)
    assert after < 0.25 * before and loss < 0.25 * before
    env.close()


def test_a_cloned_run_keeps_the_normaliser_it_was_fitted_to(tmp_path):
    import pickle

    hp = load_hyperparams(AGENTS_DIR / "hyperparams" / "ppo.yml", "SoleDeburrCell-v0", "ppo")
    hp = replace(hp, algo_kwargs={**hp.algo_kwargs, **SMOKE["ppo"]}, env_kwargs={"max_steps": 40})
    settings = TrainSettings(seed=2, timesteps=128, eval_every=0, eval_episodes=1, checkpoint_every=64,
                             pretrain="force-control", pretrain_episodes=1)
    folder = train(hp, tmp_path, settings)
    pretrain = json.loads((tmp_path / "pretrain.json").read_text())
    assert pretrain["samples"] == 40 and pretrain["policy"] == "force-control"
    with open(tmp_path / "checkpoint" / "vecnormalize.pkl", "rb") as f:
        vec = pickle.load(f)  # noqa: S301  (this test's own checkpoint)
    assert vec.obs_rms.count == 40  # the demonstrations' statistics, not updated by the 128 RL steps
    assert load_agent(folder).manifest["training"]["pretrain"]["episodes"] == 1


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_the_residual_on_force_control_trains_and_its_agent_keeps_the_base(algo, tmp_path):
    from deburr_env.benchmark import make_planner

    hp = load_hyperparams(AGENTS_DIR / "hyperparams" / f"{algo}.yml", "SoleDeburrCellForce-v0", algo)
    hp = replace(hp, algo_kwargs={**hp.algo_kwargs, **SMOKE.get(algo, {})}, env_kwargs={"max_steps": 40})
    folder = train(hp, tmp_path, TrainSettings(seed=1, timesteps=100, eval_every=0, eval_episodes=1,
                                               checkpoint_every=100))
    agent = load_agent(folder)
    assert agent.manifest["env_kwargs"]["base_policy"] == "force-control"
    assert make_planner(f"residual:{folder}").env_kwargs["base_policy"] == "force-control"  # the benchmark's env


def test_a_planted_checkpoint_is_refused_before_anything_is_unpickled(tmp_path, monkeypatch):
    import pickle

    from deburr_env.exceptions import ConfigError
    from deburr_env.training.checkpoint_seal import SEAL_NAME, check_seal, write_seal

    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    marker = tmp_path / "ran"

    class Payload:
        def __reduce__(self):
            return (open, (str(marker), "w"))

    hp = load_hyperparams(AGENTS_DIR / "hyperparams" / "sac.yml", "SoleDeburrCell-v0", "sac")
    hp = replace(hp, algo_kwargs={**hp.algo_kwargs, **SMOKE["sac"]}, env_kwargs={"max_steps": 40})
    settings = TrainSettings(seed=1, timesteps=60, eval_every=0, eval_episodes=1, checkpoint_every=50)
    run = tmp_path / "run"
    (run / "checkpoint").mkdir(parents=True)
    for name in ("model.zip", "vecnormalize.pkl"):
        (run / "checkpoint" / name).write_bytes(pickle.dumps(Payload()))
    (run / "checkpoint" / "progress.json").write_text('{"timesteps": 10, "wall_s": 0}')
    with pytest.raises(ConfigError, match="no SEAL.json"):
        train(hp, run, settings)
    # A seal made with another user's key is refused too, and so is a sealed file changed afterwards.
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "other"))
    write_seal(run / "checkpoint")
    monkeypatch.setenv("XDG_CONFIG_HOME", str(tmp_path / "config"))
    with pytest.raises(ConfigError, match="not made with this user's key"):
        train(hp, run, settings)
    write_seal(run / "checkpoint")
    check_seal(run / "checkpoint")
    (run / "checkpoint" / "replay_buffer.pkl").write_bytes(b"planted")
    with pytest.raises(ConfigError, match="replay_buffer.pkl changed"):
        check_seal(run / "checkpoint")
    assert not marker.exists() and (run / "checkpoint" / SEAL_NAME).is_file()
