"""rl_zoo3's ``--conf-file deburr_env.zoo.<algo>``: the shipped files by module name, as rl_zoo3 resolves them."""

from __future__ import annotations

import importlib

from deburr_env.exceptions import ConfigError
from deburr_env.paths import AGENTS_DIR
from deburr_env.zoo import shipped_hyperparams

import pytest
import yaml


@pytest.mark.parametrize("algo", ["sac", "ppo"])
def test_each_module_holds_the_shipped_file_as_rl_zoo3_reads_it(algo):
    # rl_zoo3 (ExperimentManager.read_hyperparameters): a name that is no .yml/.py path is imported, and its
    # ``hyperparams`` read.
    module = importlib.import_module(f"deburr_env.zoo.{algo}")
    shipped = yaml.safe_load((AGENTS_DIR / "hyperparams" / f"{algo}.yml").read_text())
    assert module.hyperparams == shipped and "SoleDeburrCell-v0" in module.hyperparams


def test_an_unknown_name_is_refused_with_the_file_it_looked_for():
    with pytest.raises(ConfigError, match="nosuch.yml"):
        shipped_hyperparams("nosuch")


def test_rl_zoo3_resolves_the_module_when_installed(tmp_path):
    import argparse

    pytest.importorskip("rl_zoo3")
    from rl_zoo3.exp_manager import ExperimentManager

    manager = ExperimentManager(argparse.Namespace(), "sac", "SoleDeburrCell-v0", str(tmp_path),
                                config="deburr_env.zoo.sac")
    hyperparams, _ = manager.read_hyperparameters()
    shipped = yaml.safe_load((AGENTS_DIR / "hyperparams" / "sac.yml").read_text())["SoleDeburrCell-v0"]
    assert hyperparams["policy"] == shipped["policy"]
