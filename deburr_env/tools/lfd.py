"""``deburr-lfd``: the tool orientation learned from demonstration videos (thesis ch. 5, §6.2.2).

    deburr-lfd data  [--out data/lfd_pose] [--train 6000] [--val 500] [--test 500] [--workers 2]
                     [--depth-scale-bias 0] [--test-first-seed S]
    deburr-lfd train locator|pose|refine_blade|refine_handle [--data data/lfd_pose]
                     [--out runs/lfd | --install] [--epochs N]
    deburr-lfd eval  [--data data/lfd_pose] [--weights DIR] [--videos 3] [--json FILE]
    deburr-lfd learn [--videos 3] [--weights DIR] [--out runs/lfd/lfd_orientation.json | --install]

``data`` renders the synthetic pose dataset (disjoint seeds per split); ``train`` trains the
locator, the pose network or a refinement network (CPU) into ``runs/lfd`` or, with
``--install``, the shipped weights; ``eval`` prints ADD-S and the pose errors on the test split
(colour, and colour with the aligned depth) and on demonstration frames beside the thesis'
figure; ``learn`` records the demonstration videos, estimates the tool in every frame and
averages T' (``--install`` writes the shipped file the ``lfd`` planner uses). The modules:
``deburr_env/lfd``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from deburr_env.cli import make_parser, run

__all__ = ["main"]


def _dispatch(args: argparse.Namespace) -> None:
    from deburr_env.lfd import commands

    getattr(commands, f"{args.command}_command")(args)


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-lfd", __doc__)
    sub = parser.add_subparsers(dest="command", required=True, help="what to do (each has its own --help)")
    fmt = {"formatter_class": parser.formatter_class}
    data = sub.add_parser("data", help="render the pose dataset", **fmt)
    data.add_argument("--out", type=Path, default=Path("data/lfd_pose"), help="dataset folder")
    for split, n in (("train", 6000), ("val", 500), ("test", 500)):
        data.add_argument(f"--{split}", type=int, default=n, help=f"samples of the {split} split (0: skip it)")
    data.add_argument("--workers", type=int, default=2, help="render processes")
    data.add_argument("--depth-scale-bias", type=float, default=0.0,
                      help="relative scale error of the test split's depth images (uncalibrated D435: ~0.02)")
    data.add_argument("--test-first-seed", type=int, default=None,
                      help="the test split's first cell seed (default: its own, 42 000 000); another gives fresh "
                           "samples outside every split")
    train = sub.add_parser("train", help="train the locator or the pose network", **fmt)
    train.add_argument("network", choices=("locator", "pose", "refine_blade", "refine_handle"),
                       help="which network (the chain runs them in this order)")
    train.add_argument("--data", type=Path, default=Path("data/lfd_pose"), help="dataset folder")
    train.add_argument("--out", type=Path, default=None, help="output folder (none: runs/lfd)")
    train.add_argument("--install", action="store_true", help="write into the shipped weights folder")
    train.add_argument("--epochs", type=int, default=0,
                       help="epochs (0: 15 for the pose network, 10 for the others)")
    train.add_argument("--threads", type=int, default=2, help="torch threads")
    train.add_argument("--seed", type=int, default=0, help="training seed")
    ev = sub.add_parser("eval", help="ADD-S and pose errors, the thesis' figure beside", **fmt)
    ev.add_argument("--data", type=Path, default=Path("data/lfd_pose"), help="dataset folder (its test split)")
    ev.add_argument("--weights", type=Path, default=None, metavar="DIR",
                    help="networks in DIR (as deburr-lfd train writes them); none: the shipped ones")
    ev.add_argument("--videos", type=int, default=3, help="evaluation videos (0: the test split only)")
    ev.add_argument("--json", type=Path, default=None, help="also write the figures here")
    learn = sub.add_parser("learn", help="learn T' from the demonstration videos", **fmt)
    learn.add_argument("--videos", type=int, default=3, help="videos (thesis: 3)")
    learn.add_argument("--weights", type=Path, default=None, metavar="DIR", help="networks in DIR; none: shipped")
    learn.add_argument("--max-reprojection-px", type=float, default=3.0,
                       help="frames whose keypoints reproject worse are left out")
    learn.add_argument("--first-seed", type=int, default=None,
                       help="seed of the first video (default: the shipped videos' 43 000 000); other seeds "
                       "test how T' depends on the videos")
    learn.add_argument("--min-frames", type=int, default=20,
                       help="refuse a video that keeps fewer frames (the tool out of view, or estimates flagged)")
    learn.add_argument("--out", type=Path, default=Path("runs/lfd/lfd_orientation.json"), help="where to write T'")
    learn.add_argument("--install", action="store_true", help="write the shipped file (assets/weights)")
    run(parser, _dispatch, argv)


if __name__ == "__main__":
    main()
