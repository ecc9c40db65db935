"""What a look costs: render and segmentation time per frame and env reset time, plain against workshop.

    deburr-figures look [--seeds 20] [--out FILE]

For each look it draws the cells of seeds ``0..n-1`` (as the env draws its episodes) and
times the home view's render (the first render of a scene, which builds the renderer, is left
out) and the shipped learned segmenter on that frame. Then it resets ``SoleDeburrEnv``
(pipeline planner, one pass) on the same seeds and times the reset (segmentation,
reconstruction, matching, planning, path check), and each perception stage within it. Medians
and 90th percentiles, in ms. Prints a Markdown table.

| look | meaning |
|---|---|
| plain | the thesis reproduction's renders |
| workshop, no shadows | the workshop look with its lamp off |
| workshop, shadows | the lamp on in every cell (its shadow map: ``visual.quality.shadowsize``) |
| workshop | the default draw (lamp on in 70 % of the cells) |
| SoleDeburr-v1 | its arguments (the workshop look; a re-plan reuses its home image): the reset only |
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

from deburr_env.cli import make_parser, run

import numpy as np

__all__ = ["LOOKS", "main", "time_renders", "time_resets"]


def _looks() -> dict:
    from deburr_env.sim.look import LookConfig

    return {"plain": None, "workshop, no shadows": LookConfig(shadow_probability=0.0),
            "workshop, shadows": LookConfig(shadow_probability=1.0), "workshop": LookConfig()}


LOOKS = ("plain", "workshop, no shadows", "workshop, shadows", "workshop")


def time_renders(look, seeds: int) -> tuple[list[float], list[float]]:
    """Seconds of each home-view render (``look`` a :class:`LookConfig` or None), after one warm-up render,
    and of the shipped learned segmenter on each of those frames."""
    from deburr_env.geometry.workpiece import make_workpiece
    from deburr_env.perception.segment import LearnedSegmenter
    from deburr_env.sim.episode import draw_cell, show_cell
    from deburr_env.sim.scene import Scene

    scene = Scene()
    segmenter = LearnedSegmenter()
    segmenter.segment(scene.render())  # builds the renderer and its context, warms the networks up
    out, seg = [], []
    for seed in range(seeds):
        draw = draw_cell(make_workpiece(seed), np.random.default_rng([seed, 0xB00C]),
                         T_world_cam=scene.T_world_cam_home, layout=scene.config.layout,
                         intrinsics=scene.config.intrinsics, look=look)
        show_cell(scene, draw)
        t0 = time.perf_counter()
        rgb = scene.render()
        out.append(time.perf_counter() - t0)
        t0 = time.perf_counter()
        segmenter.segment(rgb)
        seg.append(time.perf_counter() - t0)
    scene.close()
    return out, seg


def time_resets(look, seeds: int, **env_kwargs) -> tuple[list[float], dict[str, list[float]]]:
    """Seconds of each ``SoleDeburrEnv.reset`` (pipeline planner, one pass) on seeds ``0..n-1``, after a warm-up,
    and of its perception stages (:attr:`~deburr_env.perception.pipeline.PerceptionResult.seconds`, the last
    plan's: a re-plan runs them again) per stage name. ``env_kwargs``: more ``SoleDeburrEnv`` arguments."""
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    env = SoleDeburrEnv(look=look, perception="pipeline", reclamp=False, **env_kwargs)
    env.reset(seed=seeds)  # loads the networks, builds the renderer
    out, stages = [], {}
    for seed in range(seeds):
        t0 = time.perf_counter()
        env.reset(seed=seed)
        out.append(time.perf_counter() - t0)
        for name, sec in (env.perception.seconds or {}).items():
            stages.setdefault(name, []).append(sec)
        stages.setdefault("plans", []).append(float(env.path_replans + 1))
    env.close()
    return out, stages


def _bench(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError

    if args.seeds < 1:
        raise ConfigError(f"--seeds must be >= 1, got {args.seeds}")
    looks = _looks()
    rows = {}
    from deburr_env import NEXT_VERSION_KWARGS

    def timed(renders, segments, resets, stages) -> dict:
        return {"render_ms": [1e3 * t for t in renders], "segment_ms": [1e3 * t for t in segments],
                "reset_ms": [1e3 * t for t in resets],
                "reset_stages_ms": {k: [1e3 * t if k != "plans" else t for t in v] for k, v in stages.items()}}

    for name in LOOKS:
        renders, segments = time_renders(looks[name], args.seeds)
        resets, stages = time_resets(looks[name], args.seeds) if name in ("plain", "workshop") else ([], {})
        rows[name] = timed(renders, segments, resets, stages)
    # SoleDeburr-v1: the workshop look, a re-plan on the same home image (the renders are the workshop row's)
    v1 = dict(NEXT_VERSION_KWARGS)
    rows["SoleDeburr-v1"] = timed([], [], *time_resets(v1.pop("look"), args.seeds, **v1))
    print(f"{args.seeds} cells a look; {platform.machine()} CPU, {os.cpu_count()} cores\n")
    print("| look | render median / p90 [ms] | learned segmenter median / p90 [ms] | reset median / p90 [ms] |\n"
          "|---|---|---|---|")
    def median_p90(ms: list[float]) -> str:
        return f"{np.median(ms):.0f} / {np.percentile(ms, 90):.0f}" if ms else "–"

    for name, r in rows.items():
        cells = " | ".join(median_p90(r[k]) for k in ("render_ms", "segment_ms", "reset_ms"))
        print(f"| {name} | {cells} |")
    print("\nThe reset's perception stages (the last plan's), median [ms], and the plans a reset made (mean):\n")
    names = ("segment", "reconstruct", "match", "burrs")
    print("| look | " + " | ".join(names) + " | plans |\n|---|" + "---|" * (len(names) + 1))
    for name, r in rows.items():
        st = r["reset_stages_ms"]
        if st:
            print(f"| {name} | " + " | ".join(f"{np.median(st[k]):.0f}" for k in names)
                  + f" | {np.mean(st['plans']):.2f} |")
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(rows, indent=1))


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures look", __doc__)
    parser.add_argument("--seeds", type=int, default=20, help="cells a look")
    parser.add_argument("--out", type=Path, default=None, help="write every timing here (JSON)")
    run(parser, _bench, argv)
