"""``deburr-figures in-cell``: does RL trained in a cell close the gap to the ceiling on the cell's new soles?

For each trained run (``CELL=RUN``: a ``deburr-train --cell CELL`` folder, or an agent folder) the
cell's test soles (:func:`~deburr_env.sim.cells.cell_seeds`, seen by no training run) are scored
by ``deburr-bench --cell CELL`` with: the zero residual (``oracle``), ``force-control``,
``run-to-run`` (the feed-forward a process engineer fits on the cell's training soles),
``oracle-correction`` (the privileged ceiling), the run's starting policy (``RUN/start``: for the
episodic search, force-control itself) and its chosen one (``RUN``: its ``best``). Then, per cell
and pooled over the cells (each test sole once, the first run of a cell), the paired differences
of removed burr: RL − force-control against ceiling − force-control (the share of the gap RL
closes), with the paired 95 % t-interval and the signed-rank test, and RL − run-to-run. A sole
beyond the task's reach (``beyond_reach`` in its row) is counted apart.

    deburr-figures in-cell --level severe 0=runs/cmaes-severe-cell0-seed0 1=runs/cmaes-severe-cell1-seed0 \\
        --out docs/results/in_cell_severe.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

__all__ = ["gap_figures", "main", "score_runs"]

#: The baselines every cell is scored with, beside the run's policies.
BASELINES = ("oracle", "force-control", "run-to-run", "oracle-correction")


def _removed(rows: list[dict], planner: str) -> dict[int, float]:
    return {r["seed"]: r["removed_burr_fraction"] for r in rows if r["planner"] == planner
            and not str(r["failure"]).startswith("error")}


def gap_figures(rows: list[dict], rl: str, fc: str = "force-control", ceiling: str = "oracle-correction",
                r2r: str = "run-to-run") -> dict:
    """The paired figures of one set of rows (the same soles under each planner): RL − FC, ceiling − FC,
    the share of the gap, RL − run-to-run, and the same for gouge."""
    from deburr_env.benchmark.compare import paired_difference

    a, f, c, r = (_removed(rows, p) for p in (rl, fc, ceiling, r2r))
    seeds = sorted(set(a) & set(f) & set(c))
    out = {"episodes": len(seeds),
           "rl_minus_fc": paired_difference([a[s] for s in seeds], [f[s] for s in seeds]),
           "ceiling_minus_fc": paired_difference([c[s] for s in seeds], [f[s] for s in seeds])}
    gap = out["ceiling_minus_fc"]["mean"]
    out["share_of_gap"] = float(out["rl_minus_fc"]["mean"] / gap) if gap > 0 else float("nan")
    if r:
        both = [s for s in seeds if s in r]
        out["rl_minus_run_to_run"] = paired_difference([a[s] for s in both], [r[s] for s in both])
    gouge = {p: {x["seed"]: x["gouge_mm2"] for x in rows if x["planner"] == p} for p in (rl, fc)}
    out["gouge_rl_minus_fc"] = paired_difference([gouge[rl][s] for s in seeds], [gouge[fc][s] for s in seeds])
    out["beyond_reach"] = int(sum(bool(x.get("beyond_reach")) for x in rows if x["planner"] == fc))
    out["means"] = {name: float(np.mean([d[s] for s in seeds])) if seeds else float("nan")
                    for name, d in (("rl", a), ("force-control", f), ("oracle-correction", c))}
    return out


def score_runs(level: str, runs: list[tuple[int, str]], workers: int = 2, rows_dir: Path | None = None) -> dict:
    """Score every run on its cell's test soles beside the baselines; per run, per cell and pooled figures."""
    from deburr_env.benchmark.registry import agent_folder
    from deburr_env.benchmark.run import run_benchmark
    from deburr_env.residual.safe_agent import load_agent
    from deburr_env.sim.cells import cell_suite_name

    result: dict = {"level": level, "runs": []}
    pooled: list[dict] = []
    first_of_cell: set[int] = set()
    for cell, run in runs:
        folder = Path(run)
        chosen = f"residual:{run}"
        start = folder / "start"
        planners = list(BASELINES) + ([f"residual:{start}"] if (start / "agent.json").is_file() else []) + [chosen]
        # One rows file a cell: the baselines of a cell's second run are read back, not run again.
        rows_path = None if rows_dir is None else Path(rows_dir) / f"cell{cell}.jsonl"
        rows = run_benchmark(planners, cell_suite_name(cell, "test"), workers, progress=False, rows_path=rows_path,
                             uncertainty=level, reclamp=False, cell=cell)
        training = load_agent(agent_folder(run)).manifest.get("training", {})
        # The whole run (its last policy, RUN/agent), beside the point its chosen policy comes from.
        last = folder / "agent" / "agent.json"
        whole = load_agent(folder / "agent").manifest["training"] if last.is_file() else training
        entry = {"cell": cell, "run": run, "planners": planners, "seed": training.get("seed"),
                 "chosen_at": training.get("timesteps"), "timesteps": whole.get("timesteps"),
                 "wall_s": whole.get("wall_s"), "command": whole.get("command"), "figures": gap_figures(rows, chosen)}
        if f"residual:{start}" in planners:
            entry["start_figures"] = gap_figures(rows, f"residual:{start}")
        result["runs"].append(entry)
        if cell not in first_of_cell:
            first_of_cell.add(cell)
            pooled += [dict(r, planner="RL" if r["planner"] == chosen else r["planner"], seed=(cell, r["seed"]))
                       for r in rows]
    result["pooled"] = gap_figures(pooled, "RL")
    result["pooled"]["cells"] = sorted(first_of_cell)
    return result


def main(argv: list[str] | None = None) -> None:
    from deburr_env.cli import make_parser, run
    from deburr_env.results.record import command_line

    parser = make_parser("deburr-figures in-cell", __doc__)
    parser.add_argument("runs", nargs="+", metavar="CELL=RUN", help="a cell and the run (or agent) trained in it")
    parser.add_argument("--level", default="severe", choices=["typical", "severe"],
                        help="the cells' error level (the runs' task's)")
    parser.add_argument("--workers", type=int, default=2, help="processes")
    parser.add_argument("--out", type=Path, default=None, help="JSON file to write (the rows beside it, resumable)")
    parser.set_defaults(command_line=command_line("deburr-figures in-cell", argv))

    def go(args: argparse.Namespace) -> None:
        import json

        from deburr_env.exceptions import ConfigError
        from deburr_env.results.cell_tables import in_cell_table
        from deburr_env.results.record import provenance_fields

        runs = []
        for spec in args.runs:
            cell, sep, folder = spec.partition("=")
            if not (sep and cell.isdigit() and folder):
                raise ConfigError(f"{spec!r} is not CELL=RUN (a cell number, '=', a run or agent folder)")
            runs.append((int(cell), folder))
        if args.workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {args.workers}")
        rows_dir = None if args.out is None else args.out.with_suffix("")
        result = score_runs(args.level, runs, args.workers, rows_dir)
        print(in_cell_table(result))
        if args.out is not None:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            result.update(provenance_fields(args.command_line))
            args.out.write_text(json.dumps(result, indent=1) + "\n")

    run(parser, go, argv)
