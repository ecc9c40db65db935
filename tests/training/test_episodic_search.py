"""Episodic search in a cell: starts at force-control, logs, keeps the best, resumes, ships safe plan maps."""

from __future__ import annotations

import csv
import json

from deburr_env.exceptions import ConfigError
from deburr_env.residual.safe_agent import load_agent
from deburr_env.tools.train import main as train_main
from deburr_env.training.episodic_search import SearchConfig, load_search_config, search_plan_map

import numpy as np
import pytest

TINY = SearchConfig(generations=1, popsize=2, eval_every=1, val_soles=1, workers=1)


def test_a_tiny_search_writes_its_start_its_best_and_its_last_and_resumes(tmp_path):
    out = tmp_path / "run"
    agent = search_plan_map("SoleDeburrCellSevere-v3", 4, out, TINY, seed=1)
    rows = list(csv.DictReader((out / "eval.csv").open()))
    assert [float(r["generation"]) for r in rows] == [0.0, 1.0]
    assert float(rows[0]["timesteps"]) == 0.0 and float(rows[1]["timesteps"]) > 0
    start = load_agent(out / "start")
    assert not np.any(start.policy.vector())  # force-control alone
    assert load_agent(agent).manifest["training"]["cell"] == 4
    assert load_agent(out / "best").manifest["env_kwargs"]["cell"] == 4
    assert len((out / "monitor" / "search.monitor.csv").read_text().splitlines()) == 2
    assert (out / "learning_curves.png").is_file()
    # the same run asked for one generation more carries on from its checkpoint
    more = SearchConfig(**{**TINY.__dict__, "generations": 2})
    search_plan_map("SoleDeburrCellSevere-v3", 4, out, more, seed=1)
    progress = json.loads((out / "checkpoint" / "progress.json").read_text())
    assert progress["generation"] == 2 and progress["episodes"] == 4


def test_every_policy_of_a_generation_runs_on_each_of_its_soles(tmp_path):
    out = tmp_path / "run"
    two = SearchConfig(**{**TINY.__dict__, "soles_per_generation": 2})
    search_plan_map("SoleDeburrCellSevere-v3", 4, out, two, seed=1)
    progress = json.loads((out / "checkpoint" / "progress.json").read_text())
    assert progress["episodes"] == 4  # 2 policies x 2 soles
    returns = [float(line.split(",")[0]) for line in (out / "monitor" / "search.monitor.csv").read_text().splitlines()]
    assert len(returns) == 4 and returns[0] != returns[1]  # two different soles under the first policy


def test_the_shipped_entries_load_and_bad_settings_are_refused(tmp_path):
    from deburr_env.tools.train import resolve_conf

    conf = resolve_conf(None, "cmaes")
    for env_id in ("SoleDeburrCellSevere-v3", "SoleDeburrCellTypical-v3"):
        c = load_search_config(conf, env_id)
        assert c.max_timesteps <= 300_000 and c.exploration["offset"] > 0
    with pytest.raises(ConfigError, match="no entry"):
        load_search_config(conf, "SoleDeburr-v0")
    bad = tmp_path / "bad.yml"
    bad.write_text("SoleDeburrCellSevere-v3:\n  learning_rate: 3\n")
    with pytest.raises(ConfigError, match="unknown keys"):
        load_search_config(bad, "SoleDeburrCellSevere-v3")
    with pytest.raises(ConfigError, match="popsize"):
        SearchConfig(popsize=1)
    with pytest.raises(ConfigError, match="soles_per_generation"):
        SearchConfig(soles_per_generation=0)
    with pytest.raises(ConfigError, match="exploration"):
        SearchConfig(exploration={"wobble": 1.0})


def test_the_command_needs_a_cell_for_cmaes(capsys):
    with pytest.raises(SystemExit):
        train_main(["--algo", "cmaes", "--env", "SoleDeburrCellSevere-v3", "--out", "unused"])
    assert "--cell N" in capsys.readouterr().err


def test_a_checkpoint_it_did_not_seal_is_refused_before_it_is_read(tmp_path):
    out = tmp_path / "run"
    search_plan_map("SoleDeburrCellSevere-v3", 4, out, TINY, seed=1)
    (out / "checkpoint" / "es.pkl").write_bytes(b"planted")
    with pytest.raises(ConfigError, match="seal|SEAL|checkpoint"):
        search_plan_map("SoleDeburrCellSevere-v3", 4, out, SearchConfig(**{**TINY.__dict__, "generations": 2}), seed=1)
