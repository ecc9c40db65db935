"""Measure the foundation's figures: compile, render, new-sole time, FK and projection errors, home IoU.

    deburr-figures foundation [--seeds 20] [--out docs/results/foundation.json]

Prints a Markdown table; ``--out`` stores it with the command, machine and date, for the page
``docs/results/foundation.md`` (``deburr-figures pages``).
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from deburr_env.cli import make_parser, run
from deburr_env.results.record import command_line, table, write_record
from deburr_env.results.tables import record_tables


def _fk_error() -> tuple[float, float]:
    """Max position / angle error of MuJoCo's flange pose vs the URDF product (1000 configurations)."""
    from deburr_env.paths import A0509_XML
    from deburr_env.sim.robot import urdf_flange_pose

    import mujoco
    import numpy as np
    from scipy.spatial.transform import Rotation

    model = mujoco.MjModel.from_xml_path(str(A0509_XML))
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    dp = da = 0.0
    for _ in range(1000):
        q = rng.uniform(model.jnt_range[:, 0], model.jnt_range[:, 1])
        T = urdf_flange_pose(q)
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        s = data.site("attachment_site")
        dp = max(dp, float(np.abs(s.xpos - T[:3, 3]).max()))
        da = max(da, float(Rotation.from_matrix(s.xmat.reshape(3, 3).T @ T[:3, :3]).magnitude()))
    return dp, da


def _bench(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError
    from deburr_env.geometry.workpiece import make_workpiece
    from deburr_env.sim.cell import build_cell_spec
    from deburr_env.sim.episode import cell_truth, draw_cell, show_cell
    from deburr_env.sim.lighting import Lighting
    from deburr_env.sim.scene import Scene

    import mujoco
    import numpy as np

    if args.seeds < 1:
        raise ConfigError(f"--seeds must be >= 1, got {args.seeds}")
    t = time.perf_counter()
    for _ in range(5):
        build_cell_spec().compile()
    compile_ms = (time.perf_counter() - t) / 5 * 1e3

    scene = Scene()
    t = time.perf_counter()
    scene.render()
    renderer_ms = (time.perf_counter() - t) * 1e3
    Tc = scene.T_world_cam_home
    new_sole, upload, render, ious = [], [], [], []
    for seed in range(args.seeds):
        t0 = time.perf_counter()
        # Standard light on the aluminium plate: the condition the dark-pixel IoU target is set for.
        draw = draw_cell(make_workpiece(seed), np.random.default_rng(seed), T_world_cam=Tc, lighting=Lighting())
        t1 = time.perf_counter()
        show_cell(scene, draw)
        scene.set_background("aluminium")
        t2 = time.perf_counter()
        img = scene.render()
        t3 = time.perf_counter()
        new_sole.append((t2 - t0) * 1e3)
        upload.append((t2 - t1) * 1e3)
        render.append((t3 - t2) * 1e3)
        tr = cell_truth(draw, Tc, scene.config.intrinsics)
        dark = img.mean(axis=2) < 128
        keep = ~tr.clamps
        ious.append(((dark & tr.visible_sole) & keep).sum() / ((dark | tr.visible_sole) & keep).sum())
    scene.close()
    dp, da = _fk_error()
    from deburr_env.sim.markers import projection_errors_px

    proj = projection_errors_px()
    cam_err = np.linalg.norm(Tc[:3, 3] - [-0.017, 0.513, 0.489]) * 1e3

    rows = [["cell compile (MjSpec build + compile)", f"{compile_ms:.1f} ms"],
            ["renderer creation (once per env)", f"{renderer_ms:.0f} ms"],
            ["new sole: generate + place + in-place update + upload, median / max",
             f"{np.median(new_sole):.1f} / {np.max(new_sole):.1f} ms"],
            ["of which mesh update + upload, median", f"{np.median(upload):.2f} ms"],
            ["render 640x480 home frame, median", f"{np.median(render):.1f} ms"],
            ["FK vs URDF product, 1000 configs, max", f"{dp:.1e} m, {da:.1e} rad"],
            ["pinhole projection vs rendered markers, max / mean (6 markers)",
             f"{proj.max():.2f} / {proj.mean():.2f} px"],
            ["home camera position error vs T_cam", f"{cam_err:.2e} mm"],
            [f"home image dark pixels vs projected truth, IoU min / mean ({args.seeds} seeds)",
             f"{np.min(ious):.4f} / {np.mean(ious):.4f}"]]
    tables = [table(["figure", "value"], rows, f"MuJoCo {mujoco.__version__}, "
                    f"MUJOCO_GL={os.environ.get('MUJOCO_GL')}")]
    print(record_tables({"tables": tables}))
    if args.out:
        write_record(args.out, command_line("deburr-figures foundation", args.argv), tables)


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures foundation", __doc__)
    parser.add_argument("--seeds", type=int, default=20, help="soles to place, render and compare with the truth")
    parser.add_argument("--out", type=Path, default=None, help="write the figures here (JSON: deburr-figures pages)")
    parser.set_defaults(argv=argv)
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
