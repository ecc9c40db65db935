"""``deburr-train``'s manifest command: reproducible from the run's folder, never the trainer's absolute paths."""

from __future__ import annotations

import os

from deburr_env.tools.train import portable_command


def test_path_options_are_recorded_relative_to_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    command = portable_command(["--algo", "sac", "--out", str(tmp_path / "runs" / "x"),
                                f"--conf={tmp_path / 'agents' / 'sac.yml'}", "--ship", "agents/y", "--seed", "3"])
    assert command == "deburr-train --algo sac --out runs/x --conf=agents/sac.yml --ship agents/y --seed 3"
    assert str(tmp_path) not in command
    outside = portable_command(["--out", os.path.dirname(str(tmp_path))])
    assert outside == "deburr-train --out .."


def test_shipped_hyperparameter_files_are_found_by_name_from_any_directory(tmp_path, monkeypatch):
    from deburr_env.exceptions import ConfigError
    from deburr_env.paths import AGENTS_DIR
    from deburr_env.tools.train import resolve_conf

    import pytest

    monkeypatch.chdir(tmp_path)
    shipped = AGENTS_DIR / "hyperparams"
    assert resolve_conf("sac", "ppo") == shipped / "sac.yml"
    assert resolve_conf("td3bc.yml", "td3bc") == shipped / "td3bc.yml"
    assert resolve_conf(None, "ppo") == shipped / "ppo.yml"
    (tmp_path / "sac").write_text("mine")  # a file of that name here wins: paths first
    assert resolve_conf("sac", "sac").resolve() == tmp_path / "sac"
    with pytest.raises(ConfigError, match="shipped: .*sac"):
        resolve_conf("nosuch", "sac")
    with pytest.raises(ConfigError, match="nosuch"):
        resolve_conf(None, "nosuch")
