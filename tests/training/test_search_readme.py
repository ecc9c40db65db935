"""The README ``deburr-train --algo cmaes --ship`` writes: every figure read from the run folder."""

from __future__ import annotations

import csv
import json
import shutil
from pathlib import Path

from deburr_env.training.search_readme import search_agent_readme

SHIPPED = Path(__file__).resolve().parents[2] / "agents" / "cmaes-severe-cell2"


def _run(tmp_path: Path) -> Path:
    run = tmp_path / "run"
    for folder in ("best", "agent"):
        shutil.copytree(SHIPPED, run / folder)
    shutil.copy2(SHIPPED / "eval.csv", run / "eval.csv")
    return run


def test_the_readme_says_what_the_run_folder_holds(tmp_path):
    run = _run(tmp_path)
    notes = json.loads((run / "best" / "agent.json").read_text())["training"]
    with (run / "eval.csv").open() as f:
        start = next(csv.DictReader(f))
    text = search_agent_readme("my-agent", run)
    assert text.startswith("# my-agent\n")
    assert f"**cell {notes['cell']}**" in text and notes["command"] in text
    assert f"the mean of generation {notes['generation']} ({notes['timesteps']} training steps)" in text
    assert f"{100 * notes['held_out']['removed_burr_fraction']:.1f} %" in text
    assert f"force-control alone: {100 * float(start['removed_burr_fraction']):.1f} %" in text
    assert f"residual:my-agent --cell {notes['cell']} --uncertainty severe" in text


def test_a_name_from_outside_cannot_break_the_readme(tmp_path):
    text = search_agent_readme("x\n# injected `code`", _run(tmp_path))
    assert "\n# injected" not in text and text.count("\n# ") == 0
