"""The README of a shipped episodic-search agent (``deburr-train --algo cmaes --ship agents/NAME``), from its run.

What it says comes from the run folder alone: the chosen policy's manifest (``best/agent.json``: command,
cell, seed, search settings, the held-out scores at the generation it was chosen), the last manifest
(``agent/agent.json``: the whole run's steps and wall time) and ``eval.csv``'s first row (the start,
``force-control`` alone, on the same validation soles).
"""

from __future__ import annotations

import csv
import json
import textwrap
from pathlib import Path

from deburr_env.residual.plan_map import FEATURES
from deburr_env.text import markdown_name, one_line

__all__ = ["search_agent_readme"]


def _level(env_id: str) -> str:
    return "typical" if "Typical" in env_id else "severe" if "Severe" in env_id else "the task's"


def search_agent_readme(name: str, run_dir: str | Path, chosen: str = "best") -> str:
    """Markdown for ``agents/<name>/README.md`` of the search run in ``run_dir`` (its ``chosen`` policy)."""
    run_dir = Path(run_dir)
    manifest = json.loads((run_dir / chosen / "agent.json").read_text())
    last = json.loads((run_dir / "agent" / "agent.json").read_text())["training"]
    notes, env_id = manifest["training"], manifest["env_id"]
    held, search = notes["held_out"], notes["search"]
    with (run_dir / "eval.csv").open() as f:
        start = next(csv.DictReader(f))
    cell, level = notes["cell"], _level(env_id)
    n_weights = sum(len(FEATURES[c]) for c in manifest["components"])
    lines = [
        f"# {markdown_name(name)}", "",
        f"A plan map (`deburr_env/residual/plan_map.py`: {len(manifest['components'])} action components, "
        f"{n_weights} weights) on `force-control`, trained by episodic search (CMA-ES, "
        f"`deburr_env/training/episodic_search.py`) in **cell {cell}** of `{env_id}` ({level} errors; the cell's "
        f"errors: `docs/results/cells.md`), run seed {notes['seed']}, with the shipped defaults "
        f"(`agents/hyperparams/cmaes.yml`: {search['generations']} generations of {search['popsize']} policies, "
        f"{search['soles_per_generation']} new training soles a generation):", "",
        f"    {one_line(notes['command'], 1000)}", "",
        f"- Chosen: the mean of generation {notes['generation']} ({notes['timesteps']} training steps), the best "
        f"held-out return on the cell's {int(held['episodes'])} validation soles: removed "
        f"{100 * held['removed_burr_fraction']:.1f} %, gouge {held['gouge_mm2']:.1f} mm² (the start, "
        f"force-control alone: {100 * float(start['removed_burr_fraction']):.1f} %, "
        f"{float(start['gouge_mm2']):.1f} mm²).",
        f"- The whole run: {last['generation']} generations, {last['timesteps']} steps, "
        f"{last['wall_s'] / 60:.1f} minutes on {last['machine']} (`eval.csv`, `learning_curves.png`).",
        "- Its scores on the cell's test soles, beside `force-control`, `run-to-run` and the ceiling: "
        "`docs/results/cells.md`.", "",
        f"    deburr-bench --planner force-control residual:{one_line(name)} --cell {cell} --uncertainty {level} "
        "--single-pass",
        ""]
    return "\n".join(_wrapped(line) for line in lines)


def _wrapped(line: str) -> str:
    """A paragraph or bullet wrapped at 100 characters (code lines, indented, as they are)."""
    if line.startswith("    ") or len(line) <= 100:
        return line
    return textwrap.fill(line, 100, subsequent_indent="  " if line.startswith("- ") else "",
                         break_long_words=False, break_on_hyphens=False)
