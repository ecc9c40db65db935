"""Run one scored episode of SoleDeburr-v0 and draw it.

    deburr-episode [--seed 0] [--perception pipeline] [--out runs/episode]

Prints the end-of-episode scores and writes ``stages.png`` (home image,
segmented and reconstructed masks, fitted template, burrs, the planned path
with burr frames and clockwise arrows), ``episode.gif`` (the overview camera
while the arm cuts) and the path as ``path.csv``, ``path.json`` and
``path.drl`` (a Doosan DRL script).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import deburr_env  # noqa: F401  (registers the env, sets MUJOCO_GL)
from deburr_env.planning.path import CUT

import gymnasium as gym
import numpy as np


def stages_axes(env, ax) -> None:
    """One panel: the home image with the fitted nominal (cyan), burrs (red) and the cut path (green)."""
    from deburr_env.sim.camera import project_points

    u = env.unwrapped
    rgb = u.home_image
    if rgb is None:
        u.scene.reset_robot()
        rgb = u.scene.render().copy()
    img = rgb.astype(float) / 255.0
    per = u.perception
    edge = per.nominal_mask ^ np.roll(per.nominal_mask, 1, axis=0) | per.nominal_mask ^ np.roll(per.nominal_mask, 1, 1)
    img[edge] = (0.0, 1.0, 1.0)
    img[per.burr_mask] = 0.5 * img[per.burr_mask] + 0.5 * np.array([1.0, 0.1, 0.1])
    ax.imshow(img)
    p = u.path
    for k in range(p.n_strokes):
        idx = np.flatnonzero((p.burr == k) & (p.segment == CUT))
        if len(idx):
            uv = project_points(u.scene.config.intrinsics, u.scene.T_world_cam_home, p.T_base_tcp[idx, :3, 3])
            ax.plot(uv[:, 0], uv[:, 1], "-", color="lime", lw=1.2)
    ax.set_axis_off()


def stages_figure(env, path: Path) -> None:
    """Draw the pipeline stages of the current episode into ``path`` (PNG)."""
    import matplotlib

    matplotlib.use("Agg")
    from deburr_env.sim.camera import project_points

    import matplotlib.pyplot as plt

    u = env.unwrapped
    rgb = getattr(u, "home_image", None)
    if rgb is None:
        u.scene.reset_robot()
        rgb = u.scene.render().copy()
    per = u.perception
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.4))
    axes[0, 0].imshow(rgb)
    axes[0, 0].set_title("home image (wrist camera)")
    axes[0, 1].imshow(per.sole_mask, cmap="gray")
    axes[0, 1].set_title("segmented sole")
    axes[0, 2].imshow(per.reconstructed_mask, cmap="gray")
    axes[0, 2].set_title("reconstructed (occlusions filled)")
    over = np.dstack([per.reconstructed_mask, per.nominal_mask, per.nominal_mask]).astype(float) * 0.8
    axes[1, 0].imshow(over)
    axes[1, 0].set_title(f"fitted nominal template, POA {100 * per.poa:.2f} %")
    burrs = np.zeros((*per.burr_mask.shape, 3))
    burrs[per.nominal_mask] = 0.3
    burrs[per.burr_mask] = (1.0, 0.3, 0.1)
    axes[1, 1].imshow(burrs)
    axes[1, 1].set_title("identified burrs")
    ax = axes[1, 2]
    ax.imshow(rgb)
    p = u.path
    cam = u.scene.T_world_cam_home
    intr = u.scene.config.intrinsics
    for k in range(p.n_strokes):
        idx = np.flatnonzero((p.burr == k) & (p.segment == CUT))
        uv = project_points(intr, cam, p.T_base_tcp[idx, :3, 3])
        ax.plot(uv[:, 0], uv[:, 1], "-", color="lime", lw=1.5)
        for j in idx[:: max(len(idx) // 3, 1)][:3]:  # burr frames: tangent (red), outward normal (blue)
            o = p.T_base_burr[j, :3, 3]
            for col, c in ((0, "red"), (1, "deepskyblue")):
                q = project_points(intr, cam, np.stack([o, o + 0.012 * p.T_base_burr[j, :3, col]]))
                ax.annotate("", q[1], q[0], arrowprops={"arrowstyle": "->", "color": c, "lw": 1.2})
        if len(idx) > 2:
            m = len(idx) // 2
            q = project_points(intr, cam, p.T_base_tcp[idx[[m, m + 1]], :3, 3])
            ax.annotate(str(k + 1), q[1], q[0], color="yellow",
                        arrowprops={"arrowstyle": "-|>", "color": "yellow", "lw": 2})
    ax.set_title("planned strokes, clockwise (frames: tangent red, normal blue)")
    for a in axes.ravel():
        a.set_axis_off()
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--perception", default="pipeline", choices=["oracle", "pipeline"])
    parser.add_argument("--out", type=Path, default=Path("runs/episode"))
    parser.add_argument("--gif-every", type=int, default=25, help="control steps between GIF frames (0: no GIF)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    env = gym.make("SoleDeburr-v0", perception=args.perception, render_mode="rgb_array")
    _, info = env.reset(seed=args.seed)
    u = env.unwrapped
    stages_figure(env, args.out / "stages.png")
    u.path.to_csv(args.out / "path.csv")
    u.path.to_json(args.out / "path.json")
    u.path.to_drl(args.out / "path.drl")
    frames, n = [], 0
    zero = np.zeros(env.action_space.shape, np.float32)
    while True:
        _, _, term, trunc, info = env.step(zero)
        if args.gif_every and n % args.gif_every == 0:
            frames.append(env.render()[::2, ::2].copy())
        n += 1
        if term or trunc:
            break
    if frames:
        from PIL import Image

        imgs = [Image.fromarray(f) for f in frames]
        imgs[0].save(args.out / "episode.gif", save_all=True, append_images=imgs[1:], duration=80, loop=0)
    keys = ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2", "path_error_mm",
            "path_error_max_mm", "tracking_error_mm", "tracking_error_max_mm", "tracking_error_deg", "poa", "failure")
    scores = {k: info[k] for k in keys}
    print(json.dumps({"seed": args.seed, "perception": args.perception, "steps": n, **scores}, indent=1))
    (args.out / "scores.json").write_text(json.dumps(scores, indent=1))
    env.close()


if __name__ == "__main__":
    main()
