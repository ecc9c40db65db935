"""Measure ``deburr-plan``'s pipeline on saved home images: what it accepts, what it refuses, and whether it plans
what the env plans.

    deburr-figures photo [--suite dev] [--look plain] [--out runs/bench_photo]

For each episode of the suite the env (``perception="pipeline"``) resets; its home image (sensor
noise included), the sole's CAD data and the simulated cell's calibration then go to
:func:`~deburr_env.photo.plan.plan_from_photo`, as a user's photo would, in five variants:

| variant | expected |
|---|---|
| the photo with its sole's outline | accepted; the env's path where the env planned once (no replan for contacts) |
| the photo with the next episode's outline | refused: the outline does not fit |
| the overview camera's image | refused: no sole in view |
| the photo rolled so that the sole's centre is on the left border | refused: the sole leaves the view |
| sensor noise only | refused: no sole in view |

Prints a Markdown table and writes ``summary.json`` and ``rows.json`` to ``--out``.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

from deburr_env.cli import check_counts, make_parser, run

import numpy as np

__all__ = ["main"]

_VARIANTS = ("own_outline", "other_outline", "overview", "shifted", "noise")


def build_parser() -> argparse.ArgumentParser:
    parser = make_parser("deburr-figures photo", __doc__)
    parser.add_argument("--suite", default="dev", help="benchmark suite (deburr_env.benchmark.suites.SUITES)")
    parser.add_argument("--episodes", type=int, default=0, help="first N episodes of the suite only (0: all)")
    parser.add_argument("--look", default="plain", choices=["plain", "workshop"], help="the scene's look")
    parser.add_argument("--out", type=Path, default=Path("runs/bench_photo"), help="output folder")
    return parser


def _attempt(photo, cad, calibration, pipeline) -> tuple[str, object, float]:
    from deburr_env.exceptions import DeburrError
    from deburr_env.photo.plan import plan_from_photo

    t0 = time.perf_counter()
    try:
        plan = plan_from_photo(photo, cad, calibration, pipeline=pipeline)
    except DeburrError as exc:
        return f"{type(exc).__name__}: {exc}", None, time.perf_counter() - t0
    return "", plan, time.perf_counter() - t0


def _bench(args: argparse.Namespace) -> None:
    check_counts(args, episodes=0)
    from deburr_env.benchmark.suites import suite
    from deburr_env.photo.calibration import CellCalibration
    from deburr_env.photo.plan import SoleCad
    from deburr_env.results.record import command_line
    from deburr_env.tools.bench_output import machine, write_summary

    import cv2
    import gymnasium as gym
    from tqdm import tqdm

    episodes = suite(args.suite)[:args.episodes or None]
    env = gym.make("SoleDeburr-v0", perception="pipeline", render_mode="rgb_array",
                   look=None if args.look == "plain" else args.look)
    u = env.unwrapped
    rows, cads = [], []
    for e in episodes:  # the next episode's outline is the wrong one
        env.reset(seed=e.seed, options=e.options)
        cads.append(SoleCad(u.workpiece.nominal_mm, u.workpiece.thickness_mm, u.workpiece.parting_z_mm))
    pipeline = u.planner.pipeline
    noise = np.random.default_rng(0).integers(0, 256, (480, 640, 3), dtype=np.uint8)
    for i, e in enumerate(tqdm(episodes, desc="photo")):
        _, info = env.reset(seed=e.seed, options=e.options)
        calibration = CellCalibration.from_scene(u.scene)
        photo = u.home_image.copy()
        photos = {"own_outline": (photo, cads[i]), "other_outline": (photo, cads[(i + 1) % len(cads)]),
                  "overview": (cv2.resize(env.render(), (640, 480), interpolation=cv2.INTER_AREA), cads[i]),
                  "shifted": (np.roll(photo, -int(np.nonzero(u.truth.sole_mask)[1].mean()), axis=1), cads[i]),
                  "noise": (noise, cads[i])}
        row = {"seed": e.seed, "env_single_plan": info["path_replans"] == 0}
        for name, (img, cad) in photos.items():
            refused, plan, seconds = _attempt(img, cad, calibration, pipeline)
            row[name] = refused
            if name == "own_outline":
                row["seconds"] = seconds
                same = plan is not None and len(plan.path) == len(u.path)
                row["path_diff_mm"] = float(np.abs(plan.path.T_base_tcp[:, :3, 3] - u.path.T_base_tcp[:, :3, 3])
                                            .max() * 1e3) if same else None
        rows.append(row)
    env.close()
    accepted = [r for r in rows if not r["own_outline"]]
    single = [r for r in accepted if r["env_single_plan"]]
    summary = {"suite": args.suite, "look": args.look, "episodes": len(rows),
               "machine": machine(),
               "own_outline_accepted": len(accepted),
               "env_path_reproduced": sum(r["path_diff_mm"] is not None and r["path_diff_mm"] < 1e-6 for r in single),
               "env_single_plan": len(single),
               **{f"{v}_refused": sum(bool(r[v]) for r in rows) for v in _VARIANTS[1:]},
               "plan_seconds_median": float(np.median([r["seconds"] for r in rows]))}
    write_summary(args.out, rows, summary, command_line("deburr-figures photo", args.argv))


def main(argv: list[str] | None = None) -> None:
    parser = build_parser()
    parser.set_defaults(argv=argv)  # the command line, for the summary it writes
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
