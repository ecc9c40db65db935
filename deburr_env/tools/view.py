"""Render the home view of the wrist camera and an overview of the cell for one seed.

    deburr-view --seed 0 --out out/ [--lighting standard] [--background aluminium] [--no-clamps]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import deburr_env  # noqa: F401  (sets MUJOCO_GL before mujoco is imported)
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.sim.cell import BACKGROUNDS
from deburr_env.sim.lighting import LEVEL_GAIN, Lighting
from deburr_env.sim.placement import sample_placement
from deburr_env.sim.scene import Scene, SceneConfig

import numpy as np
from PIL import Image


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("out"))
    parser.add_argument("--lighting", choices=sorted(LEVEL_GAIN), default="standard")
    parser.add_argument("--exposure", type=float, default=1.0)
    parser.add_argument("--background", choices=BACKGROUNDS, default="aluminium")
    parser.add_argument("--no-clamps", action="store_true")
    args = parser.parse_args(argv)

    scene = Scene(SceneConfig(lighting=Lighting(args.lighting, args.exposure), background=args.background,
                              clamps=not args.no_clamps))
    wp = make_workpiece(args.seed)
    rng = np.random.default_rng([args.seed, 1])
    placement = sample_placement(wp, rng, centre=scene.config.layout.plate_centre, plate_z=scene.plate_z,
                                 intrinsics=scene.config.intrinsics, T_world_cam=scene.T_world_cam_home)
    scene.set_workpiece(wp, placement)
    args.out.mkdir(parents=True, exist_ok=True)
    Image.fromarray(scene.render("wrist_cam")).save(args.out / "home_view.png")
    Image.fromarray(scene.render("overview")).save(args.out / "overview.png")
    scene.close()
    print(f"seed {args.seed}: {wp.family} {wp.side} EU {wp.size_eu}, {len(wp.burrs)} burrs, "
          f"{wp.burr_area_mm2:.0f} mm² of burr; placement x={placement.x:.3f} m y={placement.y:.3f} m "
          f"yaw={np.degrees(placement.yaw):.1f} deg")
    print(f"wrote {args.out / 'home_view.png'} and {args.out / 'overview.png'}")


if __name__ == "__main__":
    main()
