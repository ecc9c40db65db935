"""Measure the second clamping: removal and gouge per pass, the second look's perception, episode cost.

    deburr-bench-reclamp [--suite dev] [--modes oracle pipeline] [--out FILE]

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

Oracle views are the truth (1 everywhere) and are not scored. Prints Markdown tables (the
README's are pasted from them).
"""

from __future__ import annotations

import argparse
import json
import platform
from pathlib import Path

from deburr_env.cli import make_parser, run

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


def _mean(rows, key, scale=1.0) -> str:
    x = np.array([r[key] for r in rows if key in r], dtype=float)
    return f"{scale * x.mean():.2f}" if len(x) else "–"


def tables(results: dict[str, list[dict]]) -> str:
    lines = ["| mode | episodes | second passes | removed, all burr [%] | removed in pass 1 [%] "
             "| clamp-free removed [%] | gouge pass 1 / 2 [mm²] | steps pass 1 / 2 | reset [s] "
             "| second look and plan [s] "
             "| burr left under the first clamps [mm²] | under the new ones [mm²] (episodes) | shift [mm] | failures |",
             "|" + "---|" * 14]
    for mode, rows in results.items():
        two = [r for r in rows if r["passes"] > 1]
        burr = np.array([r["burr_mm2"] for r in rows])
        p1 = np.array([r["removed_pass1_mm2"] for r in rows])
        lines.append(
            f"| {mode} | {len(rows)} | {len(two)} | {_mean(rows, 'removed_burr_fraction', 100)} | "
            f"{100 * np.mean(np.where(burr > 0, p1 / np.maximum(burr, 1e-9), 1.0)):.2f} | "
            f"{_mean(rows, 'removed_clamp_free_fraction', 100)} | {_mean(rows, 'gouge_pass1_mm2')} / "
            f"{_mean(rows, 'gouge_pass2_mm2')} | {_mean(rows, 'steps_pass1')} / {_mean(two, 'steps_pass2')} | "
            f"{_mean(rows, 'reset_seconds')} | {_mean(two, 'reclamp_seconds')} | "
            f"{_mean(two, 'burr_left_under_clamps_mm2')} | {_mean(two, 'burr_under_new_clamps_mm2')} "
            f"({sum(r['burr_under_new_clamps_mm2'] > 0 for r in two)}) | "
            f"{_mean(two, 'reclamp_shift_mm')} | {sum(bool(r['failure']) for r in rows)} |")
    scored = {m: rows for m, rows in results.items() if m != "oracle"}
    if scored:
        lines += ["", "| mode | view | episodes | sole IoU mean / min | reconstructed IoU mean / min "
                      "| POA mean / min [%] | burr recall [%] | burr precision [%] |", "|" + "---|" * 8]
        for mode, rows in scored.items():
            for i in (1, 2):
                mine = [r for r in rows if f"poa_pass{i}" in r]
                if not mine:
                    continue
                iou = np.array([r[f"sole_iou_pass{i}"] for r in mine])
                rec = np.array([r[f"reconstructed_iou_pass{i}"] for r in mine])
                poa = np.array([r[f"poa_pass{i}"] for r in mine])
                hit = sum(r[f"burr_hit_px_pass{i}"] for r in mine)
                true = sum(r[f"burr_true_px_pass{i}"] for r in mine)
                det = sum(r[f"burr_detected_px_pass{i}"] for r in mine)
                lines.append(f"| {mode} | {'first look' if i == 1 else 'second look'} | {len(mine)} | "
                             f"{iou.mean():.4f} / {iou.min():.4f} | {rec.mean():.4f} / {rec.min():.4f} | "
                             f"{100 * poa.mean():.2f} / {100 * poa.min():.2f} | {100 * hit / max(true, 1):.1f} | "
                             f"{100 * hit / max(det, 1):.1f} |")
    return "\n".join(lines)


def _bench(args: argparse.Namespace) -> None:
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}; suite {args.suite}")
    results = {mode: run_episodes(mode, args.suite) for mode in args.modes}
    print(tables(results))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=1))


def main(argv: list[str] | None = None) -> None:
    from deburr_env.benchmark.suites import SUITES

    parser = make_parser("deburr-bench-reclamp", __doc__)
    parser.add_argument("--suite", default="dev", choices=sorted(SUITES), help="fixed seed suite")
    parser.add_argument("--modes", nargs="+", default=["oracle", "pipeline"], choices=["oracle", "pipeline"],
                        help="perception modes to run")
    parser.add_argument("--out", type=Path, default=None, help="write every episode's row here (JSON)")
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
