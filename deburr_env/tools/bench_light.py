"""The segmenter in any light: IoU on fresh workshop images at every light level, the clamps' rings fitted or not.

    deburr-figures light [--soles 12] [--first-seed 9000000] [--data data/seg_workshop] [--gallery DIR]
                         [--out docs/results/light.json]

``--soles N`` fresh soles (seeds from ``--first-seed``, outside every split and suite), each clamped
in the workshop look under each of the three light levels, are rendered and segmented by the
shipped segmenter; ``--data DIR`` scores a dataset's test split too (``deburr-make-seg-data``).
Each image's IoU against the true visible sole is measured for the segmenter's mask, and for that
mask with the clamps fitted by their known shape taken out (:mod:`~deburr_env.perception.clamp_rings`,
what ``SoleDeburr-v2``'s pipeline does). ``--gallery DIR`` writes the worst images with their
wrong pixels (red: taken in, blue: left out) as JPEG.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deburr_env.cli import check_out_dir, make_parser, run
from deburr_env.results.perception_light import light_table
from deburr_env.results.record import command_line, provenance_fields

import numpy as np

__all__ = ["fresh_images", "main", "score_image"]

_LEVELS = ("brighter", "darker", "standard")


def fresh_images(scene, soles: int, first_seed: int):
    """Yield ``(seed, light, rgb, visible_sole, z_top_m)`` for each fresh sole under each light level, clamped, in the
    workshop look, rendered in ``scene`` (each image drawn from its own generator: any subset is the same images)."""
    from deburr_env.geometry.workpiece import make_workpiece
    from deburr_env.sim.episode import cell_truth, draw_cell, show_cell
    from deburr_env.sim.lighting import Lighting
    from deburr_env.sim.look import LookConfig, sensor_effects

    layout, intr, T = scene.config.layout, scene.config.intrinsics, scene.T_world_cam_home
    for seed in range(first_seed, first_seed + soles):
        workpiece = make_workpiece(seed)
        for level in _LEVELS:
            rng = np.random.default_rng([seed, 0xF2E5])
            draw = draw_cell(workpiece, rng, T_world_cam=T, layout=layout, intrinsics=intr,
                             lighting=Lighting(level), clamp_probability=1.0, look=LookConfig())
            show_cell(scene, draw)
            rgb = sensor_effects(scene.render(), draw.look, rng)
            truth = cell_truth(draw, T, intr)
            yield seed, level, rgb, truth.visible_sole, layout.plate_top_z + workpiece.thickness_mm * 1e-3


def score_image(segmenter, rgb, truth, view) -> tuple[float, float, np.ndarray]:
    """The segmenter's IoU, the IoU with the rings fitted in ``view``
    (:class:`~deburr_env.perception.clamp_rings.RingView`) taken out, and that mask."""
    from deburr_env.perception.clamp_rings import with_fitted_rings
    from deburr_env.perception.metrics import iou

    res = segmenter.segment(rgb)
    fitted = with_fitted_rings(res, rgb, view).mask
    return iou(res.mask, truth), iou(fitted, truth), fitted


def _gallery(folder: Path, worst: list[tuple]) -> None:
    import cv2

    folder.mkdir(parents=True, exist_ok=True)
    for name, seed, light, rgb, truth, mask, value in worst:
        img = rgb.copy()
        img[mask & ~truth] = (255, 0, 0)
        img[~mask & truth] = (0, 0, 255)
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
        # JPEG (about 60 kB a frame, a tenth of a PNG of a noisy render): the marks stay visible.
        cv2.imwrite(str(folder / f"{safe}_{seed}_{light}_{100 * value:.2f}.jpg"), cv2.cvtColor(img, cv2.COLOR_RGB2BGR),
                    [cv2.IMWRITE_JPEG_QUALITY, 92])


def _bench(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError
    from deburr_env.geometry.workpiece import make_workpiece
    from deburr_env.perception.clamp_rings import RingView
    from deburr_env.perception.offline.dataset import load_split
    from deburr_env.perception.segment import LearnedSegmenter
    from deburr_env.sim.scene import Scene

    from tqdm import tqdm

    if args.soles < 0 or args.gallery_size < 1:
        raise ConfigError(f"--soles must be >= 0 and --gallery-size >= 1, got {args.soles} and {args.gallery_size}")
    if args.out is not None:
        check_out_dir("--out", args.out.parent)
    for d in args.data:
        if not (d / "test").is_dir():
            raise ConfigError(f"--data {d} has no test split: render one with deburr-make-seg-data --out {d} "
                              "--look workshop --train 0 --val 0")
    segmenter = LearnedSegmenter(refiner_box="fixed")
    sets: dict[str, list[dict]] = {}
    keep: list[tuple] = []

    scene = Scene()
    intrinsics, T_world_cam, plate = scene.config.intrinsics, scene.T_world_cam_home, scene.config.layout.plate_top_z

    def add(name, seed, light, rgb, truth, z_top):
        view = RingView(intrinsics, T_world_cam, z_top, scene.config.layout)
        seg_iou, fit_iou, mask = score_image(segmenter, rgb, truth, view)
        sets.setdefault(name, []).append({"seed": int(seed), "light": light, "iou_segmenter": seg_iou,
                                          "iou_rings": fit_iou})
        if args.gallery is not None:
            keep.append((name, seed, light, rgb, truth, mask, fit_iou))
            keep.sort(key=lambda k: k[-1])
            del keep[args.gallery_size:]

    name = f"fresh (seeds {args.first_seed} to {args.first_seed + args.soles - 1})"
    for seed, light, rgb, truth, z_top in tqdm(fresh_images(scene, args.soles, args.first_seed),
                                               total=3 * args.soles, desc="fresh"):
        add(name, seed, light, rgb, truth, z_top)
    for d in args.data:
        meta, imgs, masks = load_split(d, "test")
        for m, rgb, packed in tqdm(list(zip(meta, imgs, masks)), desc=str(d)):
            z_top = plate + make_workpiece(m["seed"]).thickness_mm * 1e-3
            add(f"{d} test", m["seed"], m["lighting"], rgb, (packed & 1).astype(bool), z_top)
    if not sets:
        raise ConfigError("nothing to score: give --soles above 0 or a --data folder")
    record = {"sets": sets, **provenance_fields(command_line("deburr-figures light", args.argv))}
    print(light_table(record))
    if args.gallery is not None:
        _gallery(args.gallery, keep)
        print(f"wrote the {len(keep)} worst images to {args.gallery}")
    if args.out is not None:
        args.out.write_text(json.dumps(record, indent=1))


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures light", __doc__)
    parser.add_argument("--soles", type=int, default=12, help="fresh soles, each under the three light levels")
    parser.add_argument("--first-seed", type=int, default=9_000_000,
                        help="seed of the first fresh sole (the defaults lie outside every split and suite)")
    parser.add_argument("--data", type=Path, nargs="*", default=[],
                        help="dataset folders whose test split is scored too (deburr-make-seg-data)")
    parser.add_argument("--gallery", type=Path, default=None, help="write the worst images here (JPEG)")
    parser.add_argument("--gallery-size", type=int, default=6, help="how many of the worst images --gallery writes")
    parser.add_argument("--out", type=Path, default=None, help="write every image's scores here (JSON)")
    parser.set_defaults(argv=argv)
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
