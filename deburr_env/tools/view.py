"""Render the home view of the wrist camera and an overview of the cell for one seed.

    deburr-view --seed 0 --out out/ [--lighting standard] [--background aluminium] [--no-clamps]

The sole and its placement are the seed's cell draw (as the env draws it);
the looks are the options'.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from deburr_env.cli import make_parser, run


def _view(args: argparse.Namespace) -> None:
    from dataclasses import replace

    from deburr_env.geometry.workpiece import make_workpiece
    from deburr_env.sim.episode import draw_cell, show_cell
    from deburr_env.sim.lighting import Lighting
    from deburr_env.sim.scene import Scene

    import numpy as np
    from PIL import Image

    lighting = Lighting(args.lighting, args.exposure)
    scene = Scene()
    draw = draw_cell(make_workpiece(args.seed), np.random.default_rng([args.seed, 1]),
                     T_world_cam=scene.T_world_cam_home, lighting=lighting)
    show_cell(scene, replace(draw, background=args.background, clamps=not args.no_clamps))
    args.out.mkdir(parents=True, exist_ok=True)
    Image.fromarray(scene.render("wrist_cam")).save(args.out / "home_view.png")
    Image.fromarray(scene.render("overview")).save(args.out / "overview.png")
    scene.close()
    wp, pl = draw.workpiece, draw.placement
    print(f"seed {args.seed}: {wp.family} {wp.side} EU {wp.size_eu}, {len(wp.burrs)} burrs, "
          f"{wp.burr_area_mm2:.0f} mm² of burr; placement x={pl.x:.3f} m y={pl.y:.3f} m "
          f"yaw={np.degrees(pl.yaw):.1f} deg")
    print(f"wrote {args.out / 'home_view.png'} and {args.out / 'overview.png'}")


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-view", __doc__)
    parser.add_argument("--seed", type=int, default=0, help="seed of the sole and its placement")
    parser.add_argument("--out", type=Path, default=Path("out"), help="output folder")
    parser.add_argument("--lighting", choices=["standard", "brighter", "darker"], default="standard",
                        help="lighting level")
    parser.add_argument("--exposure", type=float, default=1.0, help="exposure gain on every light, in [0.1, 5]")
    parser.add_argument("--background", choices=["aluminium", "felt"], default="aluminium", help="fixture-plate look")
    parser.add_argument("--no-clamps", action="store_true", help="remove the four ring clamps")
    run(parser, _view, argv)


if __name__ == "__main__":
    main()
