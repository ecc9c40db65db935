"""The shipped agents: manifests complete, weights intact, loadable without pickle, runnable by name."""

from __future__ import annotations

import shutil

from deburr_env.benchmark.run import run_episode
from deburr_env.benchmark.suites import suite
from deburr_env.exceptions import WeightsError
from deburr_env.paths import AGENTS_DIR
from deburr_env.residual.safe_agent import load_agent

import numpy as np
import pytest

SHIPPED = sorted(p.parent for p in AGENTS_DIR.glob("*/agent.json"))


def test_an_sac_and_a_ppo_agent_are_shipped_for_the_cell_task():
    algos = {load_agent(f).manifest["algo"] for f in SHIPPED if load_agent(f).manifest["env_id"] == "SoleDeburrCell-v0"}
    assert {"sac", "ppo"} <= algos


@pytest.mark.parametrize("folder", SHIPPED, ids=lambda p: p.name)
def test_each_manifest_records_its_training_and_each_folder_says_what_it_is(folder):
    agent = load_agent(folder)  # checks the sha256
    t = agent.manifest["training"]
    searched = agent.manifest["algo"] == "plan-map"  # episodic search: its settings are under "search"
    for key in ("command", "seed", "timesteps", "wall_s", "machine", "held_out",
                "search" if searched else "hyperparams"):
        assert key in t, f"{folder.name}: training.{key} missing"
    assert t["timesteps"] > 0 and t["held_out"]["episodes"] > 0
    if searched:  # a plan map reads the plan's place raw; it is trained in one cell
        assert t["cell"] == agent.manifest["env_kwargs"]["cell"]
    else:
        assert agent.manifest["normalization"] is not None
    assert (folder / "README.md").is_file() and (folder / "learning_curves.png").is_file()


def test_a_tampered_weights_file_is_refused(tmp_path):
    copy = tmp_path / "agent"
    shutil.copytree(SHIPPED[0], copy)
    data = bytearray((copy / "policy.safetensors").read_bytes())
    data[-1] ^= 0xFF
    (copy / "policy.safetensors").write_bytes(bytes(data))
    with pytest.raises(WeightsError, match="sha256"):
        load_agent(copy)


def test_the_benchmark_runs_a_shipped_agent_by_name():
    name = SHIPPED[0].name
    row = run_episode(f"residual:{name}", suite("smoke")[0], "typical")
    assert row["failure"] == "" and np.isfinite(row["removed_burr_fraction"]) and row["steps"] > 100
