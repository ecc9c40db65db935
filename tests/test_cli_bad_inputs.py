"""Every console script ends a bad input with one ``PROG: error:`` line and exit status 2, never a traceback.

Each command gets a handful of inputs a careless or hostile user gives: a folder where a file goes, a
binary file, a file that does not exist, a count out of range, a YAML file of the wrong shape.
"""

from __future__ import annotations

import importlib
import json
import tomllib
from pathlib import Path

from deburr_env.tools.figures import FIGURE_COMMANDS

import pytest

REPO = Path(__file__).resolve().parents[1]
SCRIPTS = tomllib.loads((REPO / "pyproject.toml").read_text())["project"]["scripts"]
FIGURES = {f"deburr-figures {c}": c for c in FIGURE_COMMANDS}
PHOTO = REPO / "docs" / "example_photo"


@pytest.fixture(scope="module")
def bad(tmp_path_factory) -> dict[str, str]:
    d = tmp_path_factory.mktemp("bad")
    (d / "folder").mkdir()
    (d / "binary.yaml").write_bytes(bytes(range(256)) * 8)
    (d / "list.yaml").write_text("- 1\n- 2\n")
    (d / "entry5.yml").write_text("SoleDeburrCell-v0: 5\n")
    (d / "steps.yml").write_text("SoleDeburrCell-v0:\n  n_timesteps: abc\n")
    (d / "blocker").write_text("")
    (d / "outline.csv").write_text("x,y\n0,0\n1,nan\n")
    (d / "photo.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 100)
    (d / "look_nan.yml").write_text("exposure: .nan\n")
    (d / "look_text.yml").write_text("exposure: 1e400\nblur_px: -3\n")  # YAML 1.1 reads 1e400 as text
    (d / "zoo_run").mkdir()
    (d / "zoo_run" / "SoleDeburrCell-v0.zip").write_bytes(b"PK")
    agent = d / "agent"
    agent.mkdir()
    (agent / "agent.json").write_text(json.dumps({"format": "nope"}))
    return {k: str(d / v) for k, v in {"folder": "folder", "binary": "binary.yaml", "list": "list.yaml",
                                      "entry5": "entry5.yml", "steps": "steps.yml", "blocker": "blocker",
                                      "outline": "outline.csv", "photo": "photo.png", "agent": "agent",
                                      "look_nan": "look_nan.yml", "look_text": "look_text.yml", "zoo_run": "zoo_run",
                                      "missing": "no/such/file"}.items()}


CASES = {
    "deburr-view": [["--exposure", "-1"], ["--out", "{blocker}/x"], ["--seed", "-5"]],
    "deburr-figures foundation": [["--seeds", "0"]],
    "deburr-figures cutting": [["--seeds", "0"]],
    "deburr-make-seg-data": [["--look", "workshop", "--look-config", "{binary}"],
                             ["--look", "workshop", "--look-config", "{folder}"],
                             ["--look", "workshop", "--look-config", "{list}"], ["--train", "-1"],
                             ["--look", "workshop", "--look-config", "{look_nan}"],
                             ["--look", "workshop", "--look-config", "{look_text}"]],
    "deburr-train-segmenter": [["--data", "{missing}"], ["--data", "{blocker}"], ["--max-minutes", "0"]],
    "deburr-train-reconstructor": [["--data", "{missing}"], ["--data", "{folder}"]],
    "deburr-figures perception": [["--weights", "{missing}"], ["--data", "{folder}"], ["--weights", "{blocker}"]],
    "deburr-figures matching": [["--weights", "{missing}"], ["--weights", "{blocker}"]],
    "deburr-figures env": [["--seeds", "0"], ["--memory-resets", "-1"]],
    "deburr-figures reclamp": [["--seeds", "0"]],
    "deburr-figures look": [["--seeds", "0"]],
    "deburr-figures light": [["--soles", "0"], ["--data", "{folder}"], ["--gallery-size", "0"]],
    "deburr-episode": [["--outline", "{missing}"], ["--outline", "{folder}"], ["--outline", "{binary}"],
                       ["--outline", "{outline}"], ["--gif-every", "-3"], ["--seed", "99999999999999999999999"],
                       ["--out", "/proc/p9"]],
    "deburr-bench": [["--workers", "0"], ["--planner", "residual:{agent}"], ["--planner", "residual:{folder}"],
                     ["--out", "{blocker}/x"], ["--cell", "-1", "--uncertainty", "severe"],
                     ["--cell", "2", "--planner", "run-to-run:0", "--uncertainty", "severe"],
                     ["--seeds", "0:100000000000000000000"]],
    "deburr-convert-agent": [["{missing}", "{folder}"], ["{binary}", "{folder}/o", "--allow-pickle"],
                             ["--allow-pickle", "{zoo_run}", "{folder}/o"]],
    "deburr-figures paths": [["--oracle", "-1"]],
    "deburr-figures noise": [["--episodes", "0"]],
    "deburr-figures task": [["--rank", "-1"], ["--env", "NoSuchEnv-v9", "--rank", "1"], ["--search", "-1"],
                          ["--env", "SoleDeburr-v0", "--search", "1"]],
    "deburr-train": [["--conf", "{binary}"], ["--conf", "{folder}"], ["--conf", "{entry5}"], ["--conf", "{steps}"],
                     ["--conf", "{missing}"], ["--conf", "{list}"], ["--algo", "cmaes", "--cell", "-4"],
                     ["--algo", "cmaes", "--env", "SoleDeburrCellSevere-v3", "--conf", "{entry5}", "--cell", "1"]],
    "deburr-lfd": [["eval", "--weights", "{missing}"], ["learn", "--videos", "0"], ["data", "--workers", "0"],
                   ["learn", "--min-frames", "0"], ["learn", "--install", "--first-seed", "5"]],
    "deburr-figures export": [["--episodes", "-1"]],
    "deburr-figures cells": [["--workers", "0"], ["--cells", "-3"]],
    "deburr-figures in-cell": [["2:runs/x"], ["--workers", "0", "2=runs/x"], ["2={agent}"]],
    "deburr-plan": [["{photo}", "--outline", str(PHOTO / "outline.csv"), "--calibration", str(PHOTO / "cell.yaml")],
                    ["{folder}", "--outline", str(PHOTO / "outline.csv"), "--calibration", str(PHOTO / "cell.yaml")],
                    [str(PHOTO / "home.png"), "--outline", "{binary}", "--calibration", str(PHOTO / "cell.yaml")],
                    [str(PHOTO / "home.png"), "--outline", str(PHOTO / "outline.csv"), "--calibration", "{binary}"],
                    [str(PHOTO / "home.png"), "--outline", str(PHOTO / "outline.csv"), "--calibration", "{folder}"],
                    [str(PHOTO / "home.png"), "--outline", str(PHOTO / "outline.csv"), "--calibration", "{list}"],
                    [str(PHOTO / "home.png"), "--outline", str(PHOTO / "outline.csv"), "--calibration",
                     str(PHOTO / "cell.yaml"), "--out", "/proc/p9"]],
    "deburr-figures photo": [["--episodes", "-1"]],
    "deburr-figures": [["no-such-command"], []],
    "deburr-figures pages": [["--docs", "{missing}"], ["--docs", "{blocker}"]],
    "deburr-tune": [["--conf", "{binary}"], ["--sweep", "{folder}"], ["--sweep", "{list}"]],
}


def test_every_command_has_bad_inputs_here():
    assert set(CASES) == set(SCRIPTS) | set(FIGURES)


@pytest.mark.parametrize("name, argv", [(n, a) for n, cases in CASES.items() for a in cases],
                         ids=[f"{n}:{i}" for n, cases in CASES.items() for i in range(len(cases))])
def test_a_bad_input_is_one_error_line_and_exit_2(name, argv, bad, capsys, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    if name in FIGURES:  # as typed: through deburr-figures
        name, argv = "deburr-figures", [FIGURES[name], *argv]
    module, func = SCRIPTS[name].split(":")
    main = getattr(importlib.import_module(module), func)
    with pytest.raises(SystemExit) as exit_:
        main([a.format(**bad) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2, err
    assert len(err) >= 1 and "error:" in err[-1] and "unexpected" not in err[-1], err
    assert not any("Traceback" in line for line in err), err


#: Inputs whose error must name what is wrong (issue 44's list), and the words it must hold.
NAMED = [
    ("deburr-make-seg-data", ["--look", "workshop", "--look-config", "{look_nan}"], "LookConfig.exposure"),
    ("deburr-make-seg-data", ["--look", "workshop", "--look-config", "{look_text}"], "LookConfig.exposure"),
    ("deburr-episode", ["--gif-every", "-3"], "--gif-every"),
    ("deburr-episode", ["--seed", "99999999999999999999999"], "--seed"),
    ("deburr-bench", ["--seeds", "0:100000000000000000000"], "at most 100,000 episodes"),
    ("deburr-plan", [str(PHOTO / "home.png"), "--outline", str(PHOTO / "outline.csv"), "--calibration",
                     str(PHOTO / "cell.yaml"), "--out", "/proc/p9"], "--out /proc/p9"),
    ("deburr-convert-agent", ["--allow-pickle", "{zoo_run}", "{folder}/o"], "is a folder"),
]


@pytest.mark.parametrize("name, argv, words", NAMED, ids=[f"{n}:{w}" for n, _, w in NAMED])
def test_the_error_names_the_field_at_once(name, argv, words, bad, capsys, monkeypatch, tmp_path):
    import deburr_env.photo.plan

    def no_work(*args, **kwargs):
        raise AssertionError("planned before the output folder was checked")

    monkeypatch.setattr(deburr_env.photo.plan, "plan_from_photo", no_work)  # deburr-plan: refused before it plans
    monkeypatch.chdir(tmp_path)
    module, func = SCRIPTS[name].split(":")
    main = getattr(importlib.import_module(module), func)
    with pytest.raises(SystemExit) as exit_:
        main([a.format(**bad) for a in argv])
    err = capsys.readouterr().err.strip().splitlines()
    assert exit_.value.code == 2 and words in err[-1], err
