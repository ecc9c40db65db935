"""Run one scored episode of SoleDeburr-v0 and draw it.

    deburr-episode [--seed 0] [--perception pipeline] [--outline my_sole.csv] [--out runs/episode]

Prints the end-of-episode scores and writes ``stages.png`` (home image,
segmented and reconstructed masks, fitted template, burrs, the planned path
with burr frames and clockwise arrows), ``episode.gif`` (the overview camera
while the arm cuts), the planned path in every export (``path.csv``, ``path.json``,
``path.drl`` a Doosan DRL program, ``path_ros.json`` / ``path_ros.csv`` for ROS 2,
``path_joints.*`` the planned joint path; :func:`~deburr_env.export.files.write_path_exports`)
and ``joints.csv`` / ``joints.json``: the joint angles the simulated arm followed, one row
per control step [rad].
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deburr_env.cli import check_out_dir, make_parser, run


def build_parser() -> argparse.ArgumentParser:
    parser = make_parser("deburr-episode", __doc__)
    parser.add_argument("--seed", type=int, default=0, help="reset seed of the episode")
    parser.add_argument("--perception", default="pipeline", choices=["oracle", "pipeline"],
                        help="where the planner's outline and burrs come from: the truth or the pipeline")
    parser.add_argument("--outline", type=Path, default=None,
                        help="a user outline: CSV of x,y rows in mm (closed simple polygon); none: procedural soles")
    parser.add_argument("--out", type=Path, default=Path("runs/episode"), help="output folder")
    parser.add_argument("--gif-every", type=int, default=25, help="control steps between GIF frames (0: no GIF)")
    return parser


def _episode(args: argparse.Namespace) -> None:
    from deburr_env.export.files import write_path_exports
    from deburr_env.export.joints import JointTrajectory
    from deburr_env.viz import stages_figure

    import gymnasium as gym
    import numpy as np

    check_out_dir("--out", args.out)  # before the episode, not after it
    env = gym.make("SoleDeburr-v0", perception=args.perception, outline=args.outline, render_mode="rgb_array")
    _, info = env.reset(seed=args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    u = env.unwrapped
    stages_figure(env, args.out / "stages.png")
    cell = u.robot_cell
    write_path_exports(u.path, cell, args.out, "path", title=f"SoleDeburr-v0 seed {args.seed}, pass 1")
    frames, n = [], 0
    zero = np.zeros(env.action_space.shape, np.float32)
    q, passes = [], []
    q_reset = u.data.qpos[:6].copy()  # where the arm stands before its first step
    while True:
        _, _, term, trunc, info = env.step(zero)
        q.append(u.data.qpos[:6].copy())
        passes.append(u.pass_index)
        if info.get("new_pass"):  # clamped again: the second pass has its own path
            write_path_exports(u.path, cell, args.out, "path_pass2", title=f"SoleDeburr-v0 seed {args.seed}, pass 2")
            stages_figure(env, args.out / "stages_pass2.png")
        if args.gif_every and n % args.gif_every == 0:
            frames.append(env.render()[::2, ::2].copy())
        n += 1
        if term or trunc:
            break
    followed = JointTrajectory(np.array(q), u.dt, np.array(passes), start_rad=q_reset)
    followed.to_csv(args.out / "joints.csv")
    followed.to_json(args.out / "joints.json")
    if frames:
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(args.out / "episode.gif", save_all=True, append_images=imgs[1:], duration=80, loop=0)
    keys = ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2", "path_error_mm",
            "path_error_max_mm", "tracking_error_mm", "tracking_error_max_mm", "tracking_error_deg", "poa", "failure",
            "passes", "removed_pass1_mm2", "removed_pass2_mm2", "gouge_pass2_mm2")
    scores = {k: info[k] for k in keys}
    print(json.dumps({"seed": args.seed, "perception": args.perception, "steps": n, **scores}, indent=1))
    (args.out / "scores.json").write_text(json.dumps(scores, indent=1))
    env.close()


def main(argv: list[str] | None = None) -> None:
    run(build_parser(), _episode, argv)


if __name__ == "__main__":
    main()
