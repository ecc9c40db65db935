"""Measure the cutting model: per-step cost, resolution convergence, and a partly cut sole.

    deburr-figures cutting [--seeds 10] [--figure docs/partly_cut.png] [--out docs/results/cutting.json]

Strokes follow each burr's true root clockwise (the burr frame's tangent)
with the demonstrated orientation (R_final) at 20 mm/s and 100 Hz (0.2 mm a
step), from 3 mm before the burr to 3 mm after it. The figure runs ``SoleDeburr-v0`` on its planned
path until two burrs are off and renders the wrist view with the cut-off chunks hidden.
Prints Markdown tables; ``--out`` stores them with the command, machine and date, for the page
``docs/results/cutting.md`` (``deburr-figures pages``).
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path
from typing import TYPE_CHECKING

from deburr_env.cli import make_parser, run
from deburr_env.results.record import command_line, table, write_record
from deburr_env.results.tables import record_tables

if TYPE_CHECKING:
    from deburr_env.geometry.workpiece import Workpiece
    from deburr_env.sim.cutting import CuttingConfig, CuttingScores


def run_strokes(wp: Workpiece, config: CuttingConfig, times: list[float] | None = None) -> CuttingScores:
    """Cut every burr of ``wp`` with an expert stroke; append each step's cost to ``times`` [s]."""
    from deburr_env.sim.cutting import CuttingModel
    from deburr_env.sim.expert import expert_edges

    model = CuttingModel(wp, config)
    for k in range(len(wp.burrs)):
        model.lift()
        for tip, heel in expert_edges(wp, k):
            t0 = time.perf_counter()
            model.step(tip, heel)
            if times is not None:
                times.append(time.perf_counter() - t0)
    return model.scores()


def partly_cut_figure(path: Path, seed: int = 0, n_burrs: int = 2) -> dict[str, float]:
    """Run ``SoleDeburr-v0`` (oracle perception, one pass, zero residual) on ``seed`` until ``n_burrs`` burrs
    are off, then render the wrist camera's home view beside the overview taken mid-way.

    The env's planned path drives the arm (mink IK, servos, physics, the path check): the expert strokes
    of :func:`run_strokes` follow the roots with the blade alone and would put the blade into the plate.
    Returns the TCP tracking errors over the cutting steps and the scores so far.
    """
    from deburr_env.envs.sole_deburr import SoleDeburrEnv
    from deburr_env.planning.toolpath import CUT

    import mujoco
    import numpy as np
    from PIL import Image

    env = SoleDeburrEnv(perception="oracle", reclamp=False, lighting="standard")
    env.reset(seed=seed)
    scene, cutting = env.scene, env.cutting
    # Burrs in red for the picture, so that what was cut off shows.
    scene.model.geom_matid[scene.burr_chunk_geoms] = -1
    scene.model.geom_rgba[scene.burr_chunk_geoms] = (0.75, 0.12, 0.1, 1.0)
    zero, overview, errors_mm = np.zeros(env.action_space.shape), None, []
    while True:
        _, _, terminated, truncated, info = env.step(zero)
        if info["segment"] == CUT:
            errors_mm.append(info["tracking_error_mm_now"])
        done = int(np.sum(cutting.scores().per_burr_removed_mm2 > 0.5 * cutting.scores().per_burr_mm2))
        if overview is None and done == n_burrs - 1 and info["cutting"]:
            mujoco.mj_camlight(scene.model, scene.data)
            scene.hide_burr_chunks(cutting.chunk_removed())
            overview = scene.render("overview").copy()
        if done >= n_burrs or terminated or truncated:
            break
    if env.driver.failure:
        raise RuntimeError(f"the arm failed ({env.driver.failure}) while drawing the figure")
    scores = env.episode_scores()
    scene.hide_burr_chunks(cutting.chunk_removed())
    scene.reset_robot()
    home = scene.render("wrist_cam").copy()
    if overview is None:
        overview = scene.render("overview").copy()
    env.close()
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(np.concatenate([home, overview], axis=1)).save(path)
    sc = cutting.scores()
    return {"tracking_mm_max": max(errors_mm, default=0.0), "tracking_deg": scores["tracking_error_deg"],
            "removed_fraction": sc.removed_fraction, "gouge_mm2": sc.gouge_mm2}


def _bench(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError
    from deburr_env.geometry.workpiece import make_workpiece
    from deburr_env.sim.cutting import CuttingConfig

    import numpy as np

    if args.seeds < 2:
        raise ConfigError(f"--seeds must be >= 2, got {args.seeds}")

    workpieces = [make_workpiece(s) for s in range(args.seeds)]
    for wp in workpieces[:2]:
        run_strokes(wp, CuttingConfig())  # compile (or load) the kernels before timing
    times: list[float] = []
    rows = []
    for res in (0.25, 0.125, 0.0625):
        cfg = CuttingConfig(res_mm=res)
        scores = [run_strokes(wp, cfg, times if res == 0.25 else None) for wp in workpieces]
        rows.append((res, np.mean([s.removed_fraction for s in scores]),
                     np.sum([s.remaining_mm2 for s in scores]), np.sum([s.gouge_mm2 for s in scores]),
                     np.sum([s.scored_burr_mm2 for s in scores])))
    us = np.array(times) * 1e6
    tables = [table(["figure", "value"], [["steps timed", str(len(us))],
                                          ["per-step update, median / p95 / max",
                                           f"{np.median(us):.0f} / {np.percentile(us, 95):.0f} / {us.max():.0f} µs"]],
                    f"{platform.machine()}, {os.cpu_count()} cores"),
              table(["res_mm", "removed fraction (mean)", "remaining (sum, mm²)", "gouge (sum, mm²)",
                     "scored burr (sum, mm²)"],
                    [[f"{res}", f"{frac:.4f}", f"{rem:.1f}", f"{gouge:.2f}", f"{burr:.1f}"]
                     for res, frac, rem, gouge, burr in rows],
                    f"Expert strokes (R_final along the true root) on seeds 0-{args.seeds - 1}")]
    if args.figure:
        info = partly_cut_figure(args.figure)
        tables.append(table(["figure", "value"], [
            ["mink tracking in cuts, max / mean angle",
             f"{info['tracking_mm_max']:.3f} mm / {info['tracking_deg']:.3f}°"],
            ["after 2 burrs: removed fraction of the sole's burr", f"{info['removed_fraction']:.3f}"],
            ["after 2 burrs: gouge", f"{info['gouge_mm2']:.2f} mm²"]], f"the picture {args.figure.name}"))
    print(record_tables({"tables": tables}))
    if args.out:
        write_record(args.out, command_line("deburr-figures cutting", args.argv), tables)


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures cutting", __doc__)
    parser.add_argument("--seeds", type=int, default=10, help="soles (seeds 0..n-1) cut with expert strokes")
    parser.add_argument("--figure", type=Path, default=None, help="write the partly cut sole picture here")
    parser.add_argument("--out", type=Path, default=None, help="write the figures here (JSON: deburr-figures pages)")
    parser.set_defaults(argv=argv)
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
