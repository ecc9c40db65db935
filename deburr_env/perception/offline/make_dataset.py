"""Render the segmentation dataset (train / val / test splits with COCO annotations).

    deburr-make-seg-data --out data/seg --train 1200 --val 200 --test 200
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import deburr_env  # noqa: F401
from deburr_env.perception.offline.dataset import write_split
from deburr_env.sim.scene import Scene


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("data/seg"))
    parser.add_argument("--train", type=int, default=1200)
    parser.add_argument("--val", type=int, default=200)
    parser.add_argument("--test", type=int, default=200)
    args = parser.parse_args(argv)
    scene = Scene()
    t0 = time.perf_counter()
    for split in ("train", "val", "test"):
        n = getattr(args, split)
        if n:
            print(f"wrote {write_split(args.out, split, n, scene)}")
    scene.close()
    print(f"done in {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
