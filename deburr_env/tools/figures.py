"""The figure commands, behind one entry point: each measures one part of SoleDeburr.

    deburr-figures list                      # the commands and what each measures
    deburr-figures <command> --help          # one command's options
    deburr-figures <command> [options]       # run it
    deburr-figures pages [--check]           # write docs/results/ from the stored rows

Each command prints its figures and, with ``--out`` where it has one, writes its rows as JSON
with the command, the machine and the date; ``pages`` turns the stored rows into the pages of
``docs/results/`` (``deburr_env/results``). The leaderboard is ``deburr-bench``.
"""

from __future__ import annotations

import argparse
import importlib

from deburr_env.cli import make_parser, run

__all__ = ["FIGURE_COMMANDS", "main"]

#: Command -> (``module:function`` that runs it, what it measures). The README's table lists them all.
FIGURE_COMMANDS: dict[str, tuple[str, str]] = {
    "foundation": ("deburr_env.tools.bench_foundation:main",
                   "compile and render time, new-sole time, FK and projection errors, home-view IoU"),
    "cutting": ("deburr_env.tools.bench_cutting:main",
                "the cutting model: cost per step, convergence with resolution, a partly cut sole"),
    "perception": ("deburr_env.perception.offline.cli:eval_perception",
                   "segmentation AP and IoU, occlusion reconstruction, against the thesis (ch. 3)"),
    "matching": ("deburr_env.perception.offline.cli:eval_matching",
                 "template fit: POA, contour error, burr recall and precision (ch. 4)"),
    "env": ("deburr_env.tools.bench_env:main",
            "SoleDeburr-v0 with zero residual: removal, gouge, path and tracking error, reset time, steps/s"),
    "paths": ("deburr_env.tools.bench_paths:main",
              "are planned paths executable: check verdicts, re-plans, retimes, losses over many outlines"),
    "noise": ("deburr_env.tools.bench_noise:main",
              "removal and gouge under residual noise and constant residuals; exploration noise"),
    "reclamp": ("deburr_env.tools.bench_reclamp:main",
                "the second clamping: removal and gouge per pass, the second look, its cost"),
    "light": ("deburr_env.tools.bench_light:main",
              "the segmenter in any light: IoU on fresh images of every light level, the clamp rings fitted or not"),
    "look": ("deburr_env.tools.bench_look:main",
             "what the workshop look costs: render, segmentation and reset time against the plain look"),
    "task": ("deburr_env.tools.bench_task:main",
             "is the residual task learnable: rank of the ceiling, probes, search, exploration noise"),
    "cells": ("deburr_env.tools.bench_cells:main",
              "the benchmark's cells: their errors, the ceiling's reach, force-control and the ceiling in each"),
    "in-cell": ("deburr_env.tools.bench_in_cell:main",
                "RL trained in a cell on the cell's test soles: against force-control, run-to-run and the ceiling"),
    "export": ("deburr_env.tools.bench_export:main",
               "DRL programs of many episodes, read back against the DRL API: refusals, splines, edits"),
    "photo": ("deburr_env.tools.bench_photo:main",
              "deburr-plan on saved home images: what it accepts, refuses, and how its plans score"),
    "pages": ("deburr_env.results.write:main",
              "write docs/results/*.md from the stored rows and JSON (--check: fail where a page is stale)"),
}


def _listing() -> str:
    width = max(map(len, FIGURE_COMMANDS))
    return "\n".join(f"  {name:<{width}}  {what}" for name, (_, what) in FIGURE_COMMANDS.items())


def _dispatch(args: argparse.Namespace) -> None:
    if args.command == "list":
        print(_listing())
        return
    module, function = FIGURE_COMMANDS[args.command][0].split(":")
    getattr(importlib.import_module(module), function)(args.options)


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures", __doc__ + "\ncommands:\n" + _listing())
    parser.add_argument("command", choices=["list", *FIGURE_COMMANDS], metavar="COMMAND",
                        help="'list', or the figure command to run (see the list above)")
    parser.add_argument("options", nargs=argparse.REMAINDER, help="the command's options (COMMAND --help)")
    run(parser, _dispatch, argv)

