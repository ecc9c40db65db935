"""Measure the second clamping: removal and gouge per pass, the second look's perception, episode cost.

    deburr-figures reclamp [--suite dev] [--modes oracle pipeline] [--out FILE]

Each mode runs the suite's episodes with a zero action and the second clamping on (the env's
default). For every pass' home view it scores perception against the simulator's truth of that
view (:meth:`SoleDeburrEnv.truth_of_pass`: at the second look, the burr left and the clamps'
new places):

| figure | meaning |
|---|---|
| sole IoU | segmented visible sole vs the true visible sole |
| reconstructed IoU | the sole with the clamps' occlusion filled vs the true sole |
| POA | the fitted nominal inside the reconstructed sole (the thesis' figure) |
| burr recall / precision | detected burr pixels on true burr pixels, pooled over the episodes |

Oracle views are the truth (1 everywhere) and are not scored. Prints Markdown tables; ``--out``
stores them with the command, machine and date for ``docs/results/paths.md`` (``deburr-figures pages``).
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

from deburr_env.cli import make_parser, run
from deburr_env.results.record import command_line, provenance_fields
from deburr_env.results.tables import reclamp_tables

import numpy as np

__all__ = ["main", "run_episodes", "view_scores"]

_INFO_KEYS = ("removed_burr_fraction", "removed_clamp_free_fraction", "gouge_mm2", "passes", "removed_pass1_mm2",
              "removed_pass2_mm2", "gouge_pass1_mm2", "gouge_pass2_mm2", "steps_pass1", "steps_pass2",
              "burr_left_under_clamps_mm2", "burr_under_new_clamps_mm2", "reclamp_shift_mm", "reclamp_seconds",
              "burr_mm2", "failure")


def _iou(a: np.ndarray, b: np.ndarray) -> float:
    union = np.count_nonzero(a | b)
    return float(np.count_nonzero(a & b) / union) if union else 1.0


def view_scores(perceived, truth) -> dict:
    """One home view's perception against its truth (both :class:`~deburr_env.perception.pipeline.StageMasks`)."""
    return {"sole_iou": _iou(perceived.sole_mask, truth.sole_mask),
            "reconstructed_iou": _iou(perceived.reconstructed_mask, truth.reconstructed_mask),
            "poa": float(perceived.poa),
            "burr_hit_px": int(np.count_nonzero(perceived.burr_mask & truth.burr_mask)),
            "burr_true_px": int(np.count_nonzero(truth.burr_mask)),
            "burr_detected_px": int(np.count_nonzero(perceived.burr_mask))}


def run_episodes(mode: str, suite_name: str) -> list[dict]:
    """Every episode of the suite in perception ``mode``, zero action; one row each."""
    from deburr_env.benchmark.suites import suite
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    from tqdm import tqdm

    env = SoleDeburrEnv(perception=mode)
    zero = np.zeros(env.action_space.shape, np.float32)
    rows = []
    for ep in tqdm(suite(suite_name), desc=mode):
        _, info = env.reset(seed=ep.seed, options=ep.options)
        row = {"seed": ep.seed, "reset_seconds": info["reset_seconds"], "passes_planned": info["passes_planned"]}
        while True:
            _, _, term, trunc, info = env.step(zero)
            if term or trunc:
                break
        row.update({k: info[k] for k in _INFO_KEYS})
        if mode != "oracle":
            for i in range(int(info["passes"])):
                row.update({f"{k}_pass{i + 1}": v for k, v in view_scores(env.perception_of_pass(i),
                                                                          env.truth_of_pass(i)).items()})
        rows.append(row)
    env.close()
    return rows


def _bench(args: argparse.Namespace) -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}; suite {args.suite}")
    record = {**provenance_fields(command_line("deburr-figures reclamp", args.argv)),
              "modes": {mode: run_episodes(mode, args.suite) for mode in args.modes}}
    print(reclamp_tables(record))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1))


def main(argv: list[str] | None = None) -> None:
    from deburr_env.benchmark.suites import SUITES

    parser = make_parser("deburr-figures reclamp", __doc__)
    parser.add_argument("--suite", default="dev", choices=sorted(SUITES), help="fixed seed suite")
    parser.add_argument("--modes", nargs="+", default=["oracle", "pipeline"], choices=["oracle", "pipeline"],
                        help="perception modes to run")
    parser.add_argument("--out", type=Path, default=None, help="write every episode's row here (JSON)")
    parser.set_defaults(argv=argv)  # the command line, for the rows it writes
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
