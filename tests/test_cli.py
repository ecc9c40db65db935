"""Every console script: help on every option with its default, --version, one-line errors with exit 2,
light --help (no torch, no renderer), repeatable options, and training that never overwrites the shipped
weights unless asked."""

from __future__ import annotations

import argparse
import importlib
import os
import subprocess
import sys
import tomllib
from pathlib import Path

import deburr_env
import deburr_env.cli
from deburr_env.paths import WEIGHTS_DIR
from deburr_env.tools.figures import FIGURE_COMMANDS

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
#: Every command a user types, console scripts and figure commands, -> the ``module:function`` that parses it.
COMMANDS = {**SCRIPTS, **{f"deburr-figures {c}": entry for c, (entry, _) in FIGURE_COMMANDS.items()}}


def _call(name: str, args: str) -> str:
    """Python code that runs command ``name`` as a user types it (a figure command through deburr-figures),
    ``args`` the code of its argument list."""
    if name.startswith("deburr-figures "):
        return f"from deburr_env.tools.figures import main; main([{name.split()[1]!r}, *{args}])"
    module, func = SCRIPTS[name].split(":")
    return f"from {module} import {func}; {func}({args})"


def _entry(name: str):
    module, func = COMMANDS[name].split(":")
    return getattr(importlib.import_module(module), func)


def _parser_of(name: str, monkeypatch):
    """The parser a script builds (its body is not run)."""
    seen = {}
    modules = [importlib.import_module(m) for m in {COMMANDS[n].split(":")[0] for n in COMMANDS}]  # before the patch:
    # a module first imported under it would keep the stand-in as its own `run` after the test
    monkeypatch.setattr(deburr_env.cli, "run", lambda parser, body, argv=None: seen.setdefault("p", parser))
    for mod in modules:
        if hasattr(mod, "run"):
            monkeypatch.setattr(mod, "run", deburr_env.cli.run)
    _entry(name)([])
    return seen["p"]


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_every_option_has_help_and_the_help_shows_defaults(name, monkeypatch):
    parser = _parser_of(name, monkeypatch)
    assert "--version" in parser.format_help()
    parsers = [parser] + [p for a in parser._actions if isinstance(a, argparse._SubParsersAction)
                          for p in a.choices.values()]
    for p in parsers:  # the command and each of its subcommands
        for action in p._actions:
            assert action.help, f"{p.prog}: option {action.option_strings} has no help"
        if any(a.default not in (None, False, argparse.SUPPRESS) and a.option_strings
               for a in p._actions if a.dest != "help"):
            assert "(default:" in p.format_help(), p.prog


@pytest.mark.parametrize("name", sorted(COMMANDS))
def test_help_and_version_import_no_heavy_module(name):
    code = ("import sys\n"
            "for argv in (['--help'], ['--version']):\n"
            f"    try:\n        {_call(name, 'argv')}\n"
            "    except SystemExit as e:\n        assert e.code == 0, e.code\n"
            "heavy = [m for m in ('torch', 'cv2', 'mujoco', 'trimesh', 'numba') if m in sys.modules]\n"
            "print('heavy:', heavy)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0, out.stderr[-2000:]
    assert out.stdout.strip().endswith("heavy: []"), out.stdout[-500:]
    assert f"(sole-deburr) {deburr_env.__version__}" in out.stdout


@pytest.mark.parametrize("argv, message", [
    (["deburr-bench", "--planner", "no-such", "--suite", "smoke"], "unknown planner"),
    (["deburr-bench", "--workers", "0"], "--workers"),
    (["deburr-bench", "--plugin", "no_such_module_xyz"], "does not import"),
    (["deburr-episode", "--outline", "/no/such/outline.csv"], "does not exist"),
    (["deburr-figures perception", "--weights", "/no/such/dir"], "does not exist"),
    (["deburr-make-seg-data", "--train", "-1"], "--train"),
    (["deburr-figures look", "--seeds", "0"], "--seeds"),
    (["deburr-train-segmenter", "--refiner-minutes", "0"], "--refiner-minutes"),
    (["deburr-train-segmenter", "--refiner-steps", "0"], "--refiner-steps"),
])
def test_configuration_errors_are_one_error_line_and_exit_2(argv, message, tmp_path):
    name, *args = argv
    out = subprocess.run([sys.executable, "-c", _call(name, repr(args))],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2, (out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"{name}: error:") and message in lines[0], out.stderr
    assert "Traceback" not in out.stderr


@pytest.mark.parametrize("command", sorted(FIGURE_COMMANDS))
def test_each_figure_command_answers_under_its_own_name(command, monkeypatch):
    assert _parser_of(f"deburr-figures {command}", monkeypatch).prog == f"deburr-figures {command}"


def test_the_figure_listing_names_every_command_and_what_it_measures():
    code = "from deburr_env.tools.figures import main; main(['list'])"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0, out.stderr
    for command, (_, what) in FIGURE_COMMANDS.items():
        assert f"{command}  " in out.stdout and what in out.stdout, command
    readme = (REPO / "README.md").read_text()
    for command in FIGURE_COMMANDS:  # the README's table of figure commands lists them all
        assert f"| `{command}` |" in readme, f"the README's figure table lacks {command}"


def test_planner_lists_and_repeats_both_run_every_planner(monkeypatch):
    parser = _parser_of("deburr-bench", monkeypatch)
    a = parser.parse_args(["--planner", "oracle", "none"])
    b = parser.parse_args(["--planner", "oracle", "--planner", "none"])
    assert a.planner == b.planner == ["oracle", "none"]
    assert parser.parse_args([]).planner is None  # the body runs "pipeline"


def test_training_writes_a_run_folder_and_the_shipped_folder_only_when_asked():
    from deburr_env.exceptions import ConfigError
    from deburr_env.perception.weights import training_out_dir

    assert training_out_dir(None, False, "train-x") == Path("runs") / "train-x"
    assert training_out_dir(None, True, "train-x") == WEIGHTS_DIR
    with pytest.raises(ConfigError, match="--install"):
        training_out_dir(WEIGHTS_DIR, False, "train-x")
    with pytest.raises(ConfigError, match="drop --out"):
        training_out_dir(Path("elsewhere"), True, "train-x")


def test_a_training_command_refuses_the_shipped_folder(tmp_path):
    out = subprocess.run([sys.executable, "-c", "from deburr_env.perception.offline.cli import train_reconstructor;"
                          f"train_reconstructor(['--out', {str(WEIGHTS_DIR)!r}])"],
                         capture_output=True, text=True, cwd=tmp_path, env=dict(os.environ))
    assert out.returncode == 2 and "--install" in out.stderr, out.stderr
