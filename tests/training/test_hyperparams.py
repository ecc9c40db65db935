"""rl-zoo hyperparameter files: read as rl_zoo3 reads them, without evaluating anything."""

from __future__ import annotations

from deburr_env.envs.sole_deburr import ACTION_COMPONENTS
from deburr_env.exceptions import ConfigError
from deburr_env.paths import AGENTS_DIR
from deburr_env.training.hyperparams import ALGOS, build_algo_kwargs, load_hyperparams, parse_call_dict
from deburr_env.training.train import effective_env_kwargs

import pytest
import yaml

#: The rl-zoo files (cmaes.yml holds episodic-search settings: tests/training/test_episodic_search.py reads it).
SHIPPED = sorted(p for p in (AGENTS_DIR / "hyperparams").glob("*.yml") if p.stem != "cmaes")


def test_every_shipped_file_names_an_algorithm_and_every_entry_loads():
    assert {p.stem for p in SHIPPED} >= {"sac", "ppo"}
    for path in SHIPPED:
        assert path.stem in ALGOS
        for env_id in yaml.safe_load(path.read_text()):
            hp = load_hyperparams(path, env_id, path.stem)
            assert hp.n_timesteps > 0 and hp.policy == "MlpPolicy"
            mode = effective_env_kwargs(env_id, hp.env_kwargs).get("action_mode", "orientation")
            kwargs = build_algo_kwargs(hp, len(ACTION_COMPONENTS[mode]))
            assert isinstance(kwargs.get("policy_kwargs", {}), dict)


def test_python_strings_are_read_as_literals_and_activation_names():
    got = parse_call_dict("dict(log_std_init=-2, net_arch=dict(pi=[64, 64], vf=[64]), activation_fn=nn.Tanh)", "x")
    assert got == {"log_std_init": -2, "net_arch": {"pi": [64, 64], "vf": [64]}, "activation_fn": "Tanh"}
    assert parse_call_dict("{'norm_obs': True}", "x") == {"norm_obs": True}
    for hostile in ("dict(a=__import__('os').system('true'))", "dict(a=open('f'))", "os.system('x')", "dict(**k)"):
        with pytest.raises(ConfigError):
            parse_call_dict(hostile, "policy_kwargs")


def test_entries_are_split_as_rl_zoo_does(tmp_path):
    f = tmp_path / "sac.yml"
    f.write_text("SoleDeburr-v0:\n  n_timesteps: !!float 1e3\n  policy: MlpPolicy\n  gamma: 0.9\n"
                 "  normalize: \"dict(norm_obs=True, norm_reward=False)\"\n  learning_rate: lin_1e-3\n"
                 "  train_freq: [1, episode]\n  noise_type: normal\n  noise_std: 0.1\n"
                 "  env_kwargs:\n    max_steps: 50\n")
    hp = load_hyperparams(f, "SoleDeburr-v0", "sac")
    assert hp.n_timesteps == 1000 and hp.env_kwargs == {"max_steps": 50}
    assert hp.normalize == {"norm_obs": True, "norm_reward": False, "gamma": 0.9}
    kw = build_algo_kwargs(hp, 3)
    assert kw["learning_rate"](0.5) == pytest.approx(5e-4) and kw["train_freq"] == (1, "episode")
    assert kw["action_noise"] is not None and "noise_std" not in kw


def test_bad_files_get_a_clear_error(tmp_path):
    f = tmp_path / "sac.yml"
    with pytest.raises(ConfigError, match="not found"):
        load_hyperparams(f, "SoleDeburr-v0", "sac")
    f.write_text("SoleDeburr-v0: {env_wrapper: gymnasium.wrappers.TimeLimit}\n")
    with pytest.raises(ConfigError, match="env_wrapper"):
        load_hyperparams(f, "SoleDeburr-v0", "sac")
    with pytest.raises(ConfigError, match="no entry"):
        load_hyperparams(f, "Other-v0", "sac")
    with pytest.raises(ConfigError, match="algorithm"):
        load_hyperparams(f, "SoleDeburr-v0", "dqn")
    f.write_text("SoleDeburr-v0: [unclosed\n")
    with pytest.raises(ConfigError, match="YAML"):
        load_hyperparams(f, "SoleDeburr-v0", "sac")


def test_noise_std_may_be_one_per_component():
    from dataclasses import replace

    from deburr_env.exceptions import ConfigError
    from deburr_env.paths import AGENTS_DIR
    from deburr_env.training.hyperparams import build_algo_kwargs, load_hyperparams

    hp = load_hyperparams(AGENTS_DIR / "hyperparams" / "td3bc.yml", "SoleDeburrCellSevere-v1", "td3bc")
    noise = build_algo_kwargs(hp, 2)["action_noise"]
    assert noise._sigma.tolist() == [0.1, 0.02]  # the height explores less: 1 mm too low cuts nothing
    for bad in ([0.1], [0.1, -0.1], "x"):
        with pytest.raises(ConfigError, match="noise_std"):
            build_algo_kwargs(replace(hp, algo_kwargs={**hp.algo_kwargs, "noise_std": bad}), 2)
