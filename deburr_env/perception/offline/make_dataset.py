"""Render the segmentation dataset (train / val / test splits with COCO annotations).

    deburr-make-seg-data --out data/seg --train 1200 --val 200 --test 200 [--look plain|workshop]

``--look workshop`` (its factors changed by ``--look-config FILE.yaml``, any field of
:class:`~deburr_env.sim.look.LookConfig`) renders each seed with a drawn workshop look (:mod:`deburr_env.sim.look`:
sole colours and finishes, shadows, light colour and exposure, clutter, sensor effects); the
cells (sole, placement, lighting level, clamps) are those of the plain look.
"""

from __future__ import annotations

import argparse
import time

from deburr_env.exceptions import ConfigError
from deburr_env.perception.offline.dataset import write_split
from deburr_env.sim.scene import Scene


def make_dataset_command(args: argparse.Namespace) -> None:
    """Render the splits named by ``args`` (see :func:`deburr_env.perception.offline.cli.make_seg_data`)."""
    for split in ("train", "val", "test"):
        if getattr(args, split) < 0:
            raise ConfigError(f"--{split} must be >= 0, got {getattr(args, split)}")
    from deburr_env.sim.look import LookConfig, look_config_from_yaml

    workshop = getattr(args, "look", "plain") == "workshop"
    config_file = getattr(args, "look_config", None)
    if config_file is not None and not workshop:
        raise ConfigError("--look-config needs --look workshop")
    look = (look_config_from_yaml(config_file) if config_file else LookConfig()) if workshop else None
    scene = Scene()
    t0 = time.perf_counter()
    for split in ("train", "val", "test"):
        n = getattr(args, split)
        if n:
            print(f"wrote {write_split(args.out, split, n, scene, look=look)}")
    scene.close()
    print(f"done in {time.perf_counter() - t0:.0f} s")
