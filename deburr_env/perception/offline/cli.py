"""The offline perception commands: their options here, their work in the modules they name.

``deburr-make-seg-data``, ``deburr-train-segmenter``, ``deburr-train-reconstructor``,
``deburr-figures perception`` and ``deburr-figures matching`` parse their options in this
light module and import the heavy one (torch, the renderer) only to run, so
``--help`` answers at once. Training commands write into ``runs/<command>`` by
default and into the shipped weights folder only with ``--install``; evaluation
commands score the shipped weights, or those in ``--weights DIR``.
"""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path

from deburr_env.cli import make_parser, run
from deburr_env.results.record import command_line

__all__ = ["eval_matching", "eval_perception", "make_seg_data", "train_reconstructor", "train_segmenter"]


def _body(module: str, function: str):
    def body(args: argparse.Namespace) -> None:
        getattr(importlib.import_module(f"deburr_env.perception.offline.{module}"), function)(args)
    return body


def _doc(module: str) -> str:
    """The command module's docstring, read without importing it (it imports torch)."""
    import ast

    path = Path(__file__).with_name(f"{module}.py")
    return ast.get_docstring(ast.parse(path.read_text())) or ""


def _weights_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--weights", type=Path, default=None, metavar="DIR",
                        help="score the weights in DIR (as written by deburr-train-*); files DIR lacks, and no "
                             "--weights at all, mean the shipped ones")


def _training_options(parser: argparse.ArgumentParser, run_name: str) -> None:
    parser.add_argument("--seed", type=int, default=0, help="training seed")
    parser.add_argument("--out", type=Path, default=None, help=f"output folder (none: runs/{run_name})")
    parser.add_argument("--install", action="store_true",
                        help="write into the package's shipped weights folder, replacing the shipped files")


def make_seg_data(argv: list[str] | None = None) -> None:
    """``deburr-make-seg-data``."""
    parser = make_parser("deburr-make-seg-data", _doc("make_dataset"))
    parser.add_argument("--out", type=Path, default=Path("data/seg"), help="dataset folder")
    for split, n in (("train", 1200), ("val", 200), ("test", 200)):
        parser.add_argument(f"--{split}", type=int, default=n, help=f"images of the {split} split (0: skip it)")
    parser.add_argument("--look", choices=["plain", "workshop"], default="plain",
                        help="plain: the thesis reproduction's renders; workshop: sole colours and finishes, "
                             "shadows, clutter, sensor effects (deburr_env.sim.look.LookConfig's defaults)")
    parser.add_argument("--look-config", type=Path, default=None, metavar="YAML",
                        help="with --look workshop: LookConfig fields to change (e.g. 'exposure: [1.0, 2.0]')")
    run(parser, _body("make_dataset", "make_dataset_command"), argv)


def train_segmenter(argv: list[str] | None = None) -> None:
    """``deburr-train-segmenter``."""
    parser = make_parser("deburr-train-segmenter", _doc("train_segmenter"))
    parser.add_argument("--data", type=Path, nargs="+", default=[Path("data/seg")],
                        help="dataset folders (deburr-make-seg-data); their train splits are pooled")
    parser.add_argument("--epochs", type=int, default=20, help="U-Net epochs")
    parser.add_argument("--refiner-steps", type=int, default=3000, help="edge refiner steps (24 crops each)")
    parser.add_argument("--refiner-minutes", type=float, default=15.0, help="edge refiner wall-time budget")
    parser.add_argument("--side-weights", type=Path, default=None, metavar="FILE",
                        help="keep this side classifier (its shape-only input is the same in every look); "
                        "'shipped': the package's own")
    parser.add_argument("--batch", type=int, default=16, help="images a batch")
    parser.add_argument("--max-minutes", type=float, default=30.0, help="U-Net wall-time budget")
    parser.add_argument("--limit", type=int, default=0, help="use only the first N training images (smoke tests)")
    parser.add_argument("--side-procedural", type=int, default=6000,
                        help="extra procedural masks for the side classifier (geometry only, no rendering)")
    parser.add_argument("--side-only", action="store_true",
                        help="keep the segmenter and edge refiner of --segmenter, retrain the side classifier only")
    parser.add_argument("--refiner-only", action="store_true",
                        help="keep the coarse U-Net of --segmenter and train its edge refiner on (fine-tuning), "
                             "a share of the crops on the pixels it gets wrong")
    parser.add_argument("--hard-fraction", type=float, default=0.5,
                        help="with --refiner-only: share of the crops centred on the refiner's mistakes")
    parser.add_argument("--refiner-lr", type=float, default=3e-3,
                        help="the edge refiner's peak learning rate (one-cycle)")
    parser.add_argument("--segmenter", type=Path, default=None, metavar="DIR",
                        help="with --side-only or --refiner-only: the folder of the segmenter and refiner to "
                             "keep (none: the shipped ones)")
    _training_options(parser, "train-segmenter")
    run(parser, _body("train_segmenter", "train_segmenter_command"), argv)


def train_reconstructor(argv: list[str] | None = None) -> None:
    """``deburr-train-reconstructor``."""
    parser = make_parser("deburr-train-reconstructor", _doc("train_reconstructor"))
    parser.add_argument("--variant", choices=["aware", "thesis"], default="aware",
                        help="aware: the occluder mask is a second input; thesis: the mask alone")
    parser.add_argument("--n-train", type=int, default=1000, help="procedural training samples")
    parser.add_argument("--n-val", type=int, default=100, help="procedural validation samples")
    parser.add_argument("--steps", type=int, default=1500, help="optimiser steps")
    parser.add_argument("--batch", type=int, default=16, help="crops a batch")
    parser.add_argument("--max-minutes", type=float, default=20.0, help="wall-time budget; training stops there")
    _training_options(parser, "train-reconstructor")
    run(parser, _body("train_reconstructor", "train_reconstructor_command"), argv)


def eval_perception(argv: list[str] | None = None) -> None:
    """``deburr-figures perception``."""
    parser = make_parser("deburr-figures perception", _doc("evaluate_segmentation"))
    parser.add_argument("--data", type=Path, default=Path("data/seg"), help="dataset folder (deburr-make-seg-data)")
    parser.add_argument("--split", default="test", choices=["train", "val", "test"], help="split to score")
    parser.add_argument("--out", type=Path, default=None, help="write the scores as JSON here")
    parser.add_argument("--n-synthetic", type=int, default=100, help="procedural occlusion cases for (a)")
    _weights_option(parser)
    parser.set_defaults(command_line=command_line("deburr-figures perception", argv))  # the --out file names it
    run(parser, _body("evaluate_segmentation", "eval_perception_command"), argv)


def eval_matching(argv: list[str] | None = None) -> None:
    """``deburr-figures matching``."""
    parser = make_parser("deburr-figures matching", _doc("evaluate_matching"))
    parser.add_argument("--n", type=int, default=200, help="soles, from the test seed range")
    parser.add_argument("--first-seed", type=int, default=2_000_000, help="first seed (default: the test split's)")
    parser.add_argument("--look", choices=["plain", "workshop"], default="plain",
                        help="render the soles in the plain or the workshop look (deburr_env.sim.look)")
    parser.add_argument("--out", type=Path, default=None, help="write per-sole rows and the summary as JSON")
    _weights_option(parser)
    parser.set_defaults(command_line=command_line("deburr-figures matching", argv))  # the --out file names it
    run(parser, _body("evaluate_matching", "eval_matching_command"), argv)
