"""``deburr-figures cells``: the benchmark's cells, their errors, their reach, and the room a residual has in each.

For every cell of :data:`~deburr_env.sim.cells.BENCHMARK_CELLS` at a level: the drawn cell-level
errors (:func:`~deburr_env.sim.cells.describe_cell`), and on the cell's soles of one split
(``val`` by default, the soles a training run may look at; ``test`` for the scores) the
planners' removal and gouge (``deburr-bench --cell N``: the controllers in the in-cell task),
the share of cut decisions at which the privileged correction lies beyond the task's reach, and
the gap between the ceiling (``oracle-correction``) and ``force-control`` with its paired 95 %
t-interval and signed-rank p. A cell whose ceiling is clipped in more than 5 % of its cut
decisions (:data:`~deburr_env.benchmark.episode_task.BEYOND_REACH`) is flagged beyond reach.

    deburr-figures cells --level severe --out docs/results/cells_severe.json
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

__all__ = ["main", "measure_cells"]


def measure_cells(level: str, cells: list[int], planners: list[str], split: str = "val", workers: int = 2,
                  out_dir: Path | None = None) -> dict:
    """Run ``planners`` on ``split`` soles of each cell at ``level``; per cell its errors, means and the gap."""
    from deburr_env.benchmark.compare import paired_difference
    from deburr_env.benchmark.episode_task import BEYOND_REACH
    from deburr_env.benchmark.run import run_benchmark
    from deburr_env.sim.cells import cell_suite_name, describe_cell

    result = {"level": level, "split": split, "planners": planners, "beyond_reach": BEYOND_REACH, "cells": {}}
    for cell in cells:
        rows_path = None if out_dir is None else Path(out_dir) / f"cell{cell}_{level}_{split}.jsonl"
        rows = run_benchmark(planners, cell_suite_name(cell, split), workers, progress=False, rows_path=rows_path,
                             uncertainty=level, reclamp=False, cell=cell)
        entry = {"errors": describe_cell(cell, level), "means": {}}
        by = {p: sorted((r for r in rows if r["planner"] == p), key=lambda r: r["seed"]) for p in planners}
        for p, mine in by.items():
            entry["means"][p] = {"removed_burr_fraction": float(np.mean([r["removed_burr_fraction"] for r in mine])),
                                 "gouge_mm2": float(np.mean([r["gouge_mm2"] for r in mine])),
                                 "failures": int(sum(bool(r["failure"]) for r in mine)), "episodes": len(mine)}
        clipped = [r["ceiling_clipped_fraction"] for r in rows if r["planner"] == planners[0]]
        entry["ceiling_clipped_fraction"] = float(np.mean(clipped))
        entry["beyond_reach"] = bool(entry["ceiling_clipped_fraction"] > BEYOND_REACH)
        if "oracle-correction" in by and "force-control" in by:
            entry["ceiling_minus_fc"] = paired_difference(
                [r["removed_burr_fraction"] for r in by["oracle-correction"]],
                [r["removed_burr_fraction"] for r in by["force-control"]])
        result["cells"][str(cell)] = entry
    return result


def main(argv: list[str] | None = None) -> None:
    from deburr_env.cli import make_parser, run
    from deburr_env.sim.cell_errors import UNCERTAINTY_LEVELS
    from deburr_env.sim.cells import BENCHMARK_CELLS

    parser = make_parser("deburr-figures cells", __doc__)
    parser.add_argument("--level", default="severe", choices=[k for k in UNCERTAINTY_LEVELS if k != "none"],
                        help="the cells' error level")
    parser.add_argument("--cells", type=int, nargs="+", default=list(BENCHMARK_CELLS), metavar="N",
                        help="the cells to measure (default: the benchmark's)")
    parser.add_argument("--planners", nargs="+", default=["force-control", "oracle-correction"],
                        help="planners to run in each cell (deburr-bench names)")
    parser.add_argument("--split", default="val", choices=["val", "test"],
                        help="the cells' soles to run on (val: what training may see; test: the scores)")
    parser.add_argument("--workers", type=int, default=2, help="processes")
    parser.add_argument("--out", type=Path, default=None, help="JSON file to write (rows beside it, resumable)")

    def go(args: argparse.Namespace) -> None:
        from deburr_env.exceptions import ConfigError
        from deburr_env.results.cell_tables import cells_table
        from deburr_env.results.record import provenance_fields

        if args.workers < 1:
            raise ConfigError(f"--workers must be >= 1, got {args.workers}")
        rows_dir = None if args.out is None else args.out.with_suffix("")
        result = measure_cells(args.level, args.cells, args.planners, args.split, args.workers, rows_dir)
        print(cells_table(result))
        if args.out is not None:
            import json

            args.out.parent.mkdir(parents=True, exist_ok=True)
            result.update(provenance_fields(args.command_line))
            args.out.write_text(json.dumps(result, indent=1) + "\n")

    from deburr_env.results.record import command_line

    parser.set_defaults(command_line=command_line("deburr-figures cells", argv))
    run(parser, go, argv)
