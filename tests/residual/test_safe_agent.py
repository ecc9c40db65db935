"""Agents load without executing anything: safetensors + JSON round trip, crafted and corrupt files refused."""

from __future__ import annotations

import base64
import json
import pickle
import zipfile

import deburr_env  # noqa: F401
from deburr_env.benchmark.registry import make_planner
from deburr_env.exceptions import ConfigError, WeightsError
from deburr_env.residual.safe_agent import MANIFEST_NAME, WEIGHTS_NAME, convert_sb3_zip, load_agent, save_agent

import gymnasium as gym
import numpy as np
import pytest


class _Payload:
    """Unpickling this writes a marker file: proof that code ran."""

    def __init__(self, marker: str) -> None:
        self.marker = marker

    def __reduce__(self):
        return (open, (self.marker, "w"))


def _crafted_zip(path, marker) -> None:
    blob = base64.b64encode(pickle.dumps(_Payload(str(marker)))).decode()
    data = {"policy_class": {":type:": "<class 'abc.ABCMeta'>", ":serialized:": blob}}
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps(data))
        z.writestr("_stable_baselines3_version", "2.9.2")


@pytest.fixture(scope="module")
def models():
    import stable_baselines3 as sb3

    env = gym.make("SoleDeburr-v0")
    out = {"ppo": sb3.PPO("MlpPolicy", env, n_steps=16, batch_size=16, policy_kwargs={"net_arch": [32, 32]},
                          device="cpu", seed=0),
           "sac": sb3.SAC("MlpPolicy", env, policy_kwargs={"net_arch": [32, 32]}, device="cpu", seed=0)}
    yield env, out
    env.close()


@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_an_agent_round_trips_through_the_safe_format(models, algo, tmp_path):
    env, m = models
    folder = save_agent(m[algo], tmp_path / algo, env_kwargs={"action_mode": "orientation"},
                        training={"steps": 0})
    manifest = json.loads((folder / MANIFEST_NAME).read_text())
    assert manifest["algo"] == algo and manifest["observation_space"]["shape"] == [42]
    agent = load_agent(folder)
    obs = np.random.default_rng(0).normal(size=(5, 42)).astype(np.float32)
    for o in obs:
        expected, _ = m[algo].predict(o, deterministic=True)
        np.testing.assert_allclose(agent(o), expected, atol=1e-6)


def test_a_crafted_zip_runs_nothing_anywhere(tmp_path):
    marker = tmp_path / "pwned"
    crafted = tmp_path / "model.zip"
    _crafted_zip(crafted, marker)
    with pytest.raises(ConfigError, match="unpickles"):
        load_agent(crafted)
    with pytest.raises(ConfigError, match="unpickles"):
        make_planner(f"residual:{crafted}")
    with pytest.raises(ConfigError, match="allow_pickle"):
        convert_sb3_zip(crafted, tmp_path / "out")
    assert not marker.exists()
    # A folder holding the zip under the agent's names is no agent either.
    fake = tmp_path / "fake"
    fake.mkdir()
    (fake / WEIGHTS_NAME).write_bytes(crafted.read_bytes())
    with pytest.raises(WeightsError):
        load_agent(fake)
    assert not marker.exists()
    # Control: the payload is live; unpickling it, as Stable-Baselines3's load would, runs it.
    data = json.loads(zipfile.ZipFile(crafted).read("data"))
    pickle.loads(base64.b64decode(data["policy_class"][":serialized:"]))  # noqa: S301
    assert marker.exists()


def test_corrupt_and_invalid_agent_files_are_weights_errors(models, tmp_path):
    env, m = models
    folder = save_agent(m["ppo"], tmp_path / "a")
    (folder / WEIGHTS_NAME).write_bytes((folder / WEIGHTS_NAME).read_bytes()[:-10])
    with pytest.raises(WeightsError, match="sha256"):
        load_agent(folder)
    for text in ("{not json", "[1, 2]", json.dumps({"format": "other"})):
        (folder / MANIFEST_NAME).write_text(text)
        with pytest.raises(WeightsError):
            load_agent(folder)
    with pytest.raises(WeightsError, match="does not exist"):
        load_agent(tmp_path / "missing")


def test_a_manifest_cannot_name_arbitrary_classes(models, tmp_path):
    env, m = models
    folder = save_agent(m["ppo"], tmp_path / "b")
    manifest = json.loads((folder / MANIFEST_NAME).read_text())
    manifest["policy_kwargs"]["activation_fn"] = "os.system"
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest))
    with pytest.raises(WeightsError, match="activation"):
        load_agent(folder)


def test_the_benchmark_runs_a_safe_agent(models, tmp_path):
    from deburr_env.benchmark.run import run_episode
    from deburr_env.benchmark.suites import suite

    env, m = models
    folder = save_agent(m["sac"], tmp_path / "sac", env_kwargs={"action_mode": "orientation"})
    bench = make_planner(f"residual:{folder}")
    assert bench.policy is not None and bench.env_kwargs == {"action_mode": "orientation"}
    row = run_episode(f"residual:{folder}", suite("smoke")[0])
    assert 0.0 <= row["removed_burr_fraction"] <= 1.0
