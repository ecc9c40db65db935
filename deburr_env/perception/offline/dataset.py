"""Synthetic segmentation data: home-view images with ground truth, and COCO annotations.

One seed fixes one sample (sole, placement, lighting, background, clamps,
sensor noise), drawn as the env draws its cells. Splits use disjoint seed
ranges, so they never share a sole. Datasets are regenerated
(``deburr-make-seg-data``), never committed. The procedural mask sets of the
reconstructors and the side classifier come from the same draws, without
rendering.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.perception.reconstruct import circle_occlusions
from deburr_env.sim.episode import cell_truth, draw_cell, show_cell
from deburr_env.sim.look import LookConfig, sensor_effects
from deburr_env.sim.scene import Scene

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["CATEGORIES", "CLAMP_PROBABILITY", "SIDE_SEEDS_START", "SPLIT_SEEDS", "Sample", "load_split",
           "occluded_masks", "occluded_set", "procedural_side_set", "render_sample", "write_split"]

#: First seed of each split; a split of n samples uses seeds [start, start + n).
SPLIT_SEEDS = {"train": 0, "val": 1_000_000, "test": 2_000_000}
#: COCO categories.
CATEGORIES = [{"id": 1, "name": "left_sole"}, {"id": 2, "name": "right_sole"}]
#: Share of the samples with the fixture's clamps mounted.
CLAMP_PROBABILITY = 0.75
#: Seeds of the procedural masks the side classifier also learns from (no split uses them).
SIDE_SEEDS_START = 3_000_000


@dataclass(frozen=True)
class Sample:
    """One home-view image and its truth.

    Attributes:
        rgb: ``(480, 640, 3)`` uint8 image.
        visible: Sole with burrs as the camera sees it (clamps hide parts).
        full: Sole with burrs, un-occluded.
        clamps: Ring clamps and screws (all False without the fixture).
        side: ``"left"`` or ``"right"``.
        lighting: Lighting level.
        background: Fixture-plate look.
        has_clamps: Whether the clamps are mounted.
        seed: The sample's seed.
    """

    rgb: NDArray[np.uint8]
    visible: NDArray[np.bool_]
    full: NDArray[np.bool_]
    clamps: NDArray[np.bool_]
    side: str
    lighting: str
    background: str
    has_clamps: bool
    seed: int


def render_sample(scene: Scene, seed: int, noise_std: float = 2.0, look: LookConfig | None = None) -> Sample:
    """Render the sample of ``seed`` in ``scene`` (its looks are changed in place).

    The cell is drawn as the env draws it (:func:`~deburr_env.sim.episode.draw_cell`), with the
    clamps mounted in :data:`CLAMP_PROBABILITY` of the samples. ``look``: a workshop look's
    factors (:mod:`~deburr_env.sim.look`; its sensor model replaces ``noise_std``); None: the plain look.
    """
    rng = np.random.default_rng([seed, 0xDA7A])
    draw = draw_cell(make_workpiece(seed), rng, T_world_cam=scene.T_world_cam_home, layout=scene.config.layout,
                     intrinsics=scene.config.intrinsics, clamp_probability=CLAMP_PROBABILITY, look=look)
    show_cell(scene, draw)
    if draw.look is not None:
        rgb = sensor_effects(scene.render(), draw.look, rng)
    else:
        rgb = scene.render().astype(np.float32)
        rgb += rng.normal(0.0, noise_std, rgb.shape).astype(np.float32)
        rgb = np.clip(np.round(rgb), 0, 255).astype(np.uint8)
    truth = cell_truth(draw, scene.T_world_cam_home, scene.config.intrinsics)
    background = "dark_mat" if draw.look is not None and draw.look.dark_plate else draw.background
    return Sample(rgb, truth.visible_sole, truth.sole, truth.clamps, draw.workpiece.side, draw.lighting.level,
                  background, draw.clamps, int(seed))


def occluded_masks(seed: int, T_world_cam: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """(full, occluder) masks ``(480, 640)`` bool of one procedural sample, from geometry (no rendering).

    The occluders are the cell's ring clamps (half of the samples, plus up to three of the
    thesis' random discs) or the thesis' ten random discs on the contour.
    """
    rng = np.random.default_rng([seed, 0x0CC1])
    draw = draw_cell(make_workpiece(seed), rng, T_world_cam=T_world_cam, clamp_probability=0.5)
    t = cell_truth(draw, T_world_cam)
    if draw.clamps:
        occ = t.clamps | circle_occlusions(t.sole, rng, n=int(rng.integers(0, 4)))
    else:
        occ = circle_occlusions(t.sole, rng)
    return t.sole, occ


def occluded_set(seeds: range, T_world_cam: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Full and occluder masks of many samples, ``(n, 480, 640)`` bool each."""
    fulls, occs = zip(*(occluded_masks(s, T_world_cam) for s in seeds))
    return np.stack(fulls), np.stack(occs)


def procedural_side_set(n: int, T_world_cam: NDArray[np.float64]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    """Visible sole masks and sides (0 left, 1 right) of ``n`` procedural soles, from geometry.

    Seeds start at :data:`SIDE_SEEDS_START`, which no split uses; the clamps hide
    parts in :data:`CLAMP_PROBABILITY` of them.
    """
    masks, sides = [], []
    for seed in range(SIDE_SEEDS_START, SIDE_SEEDS_START + n):
        draw = draw_cell(make_workpiece(seed), np.random.default_rng([seed, 0x51DE]), T_world_cam=T_world_cam,
                         clamp_probability=CLAMP_PROBABILITY)
        masks.append(cell_truth(draw, T_world_cam).visible_sole)
        sides.append(0 if draw.workpiece.side == "left" else 1)
    return np.stack(masks), np.array(sides)


def _coco_annotation(sample: Sample, image_id: int) -> dict:
    from pycocotools import mask as mask_utils

    rle = mask_utils.encode(np.asfortranarray(sample.visible.astype(np.uint8)))
    rle["counts"] = rle["counts"].decode("ascii")
    x, y, w, h = mask_utils.toBbox(rle).tolist()
    return {"id": image_id, "image_id": image_id, "category_id": 1 if sample.side == "left" else 2,
            "segmentation": rle, "area": float(mask_utils.area(rle)), "bbox": [x, y, w, h], "iscrowd": 0}


def write_split(root: Path, split: str, n: int, scene: Scene | None = None, progress: bool = True,
                look: LookConfig | None = None) -> Path:
    """Render ``n`` samples of ``split`` into ``root/split``: images, packed masks, COCO json.

    Masks are one PNG per sample: bit 0 visible sole, bit 1 un-occluded sole, bit 2 clamps.
    ``look``: the workshop look's factors (None: the plain look).
    """
    if split not in SPLIT_SEEDS:
        raise ConfigError(f"split {split!r} is not one of {sorted(SPLIT_SEEDS)}")
    out = Path(root) / split
    out.mkdir(parents=True, exist_ok=True)
    own = scene is None
    scene = scene or Scene()
    images, annotations, meta = [], [], []
    seeds = range(SPLIT_SEEDS[split], SPLIT_SEEDS[split] + n)
    if progress:
        from tqdm import tqdm

        seeds = tqdm(seeds, desc=f"render {split}")
    for i, seed in enumerate(seeds):
        s = render_sample(scene, seed, look=look)
        name = f"{i:05d}"
        cv2.imwrite(str(out / f"{name}.png"), cv2.cvtColor(s.rgb, cv2.COLOR_RGB2BGR))
        packed = s.visible.astype(np.uint8) | (s.full.astype(np.uint8) << 1) | (s.clamps.astype(np.uint8) << 2)
        cv2.imwrite(str(out / f"{name}_mask.png"), packed)
        images.append({"id": i, "file_name": f"{name}.png", "width": 640, "height": 480})
        annotations.append(_coco_annotation(s, i))
        meta.append({"id": i, "seed": s.seed, "lighting": s.lighting, "background": s.background,
                     "clamps": s.has_clamps, "side": s.side, "look": "plain" if look is None else "workshop"})
    (out / "annotations.json").write_text(json.dumps(
        {"images": images, "annotations": annotations, "categories": CATEGORIES, "meta": meta}))
    if own:
        scene.close()
    return out


def load_split(root: Path, split: str) -> tuple[list[dict], NDArray[np.uint8], NDArray[np.uint8]]:
    """Read a written split: (meta rows, images ``(n, 480, 640, 3)`` RGB, packed masks ``(n, 480, 640)``)."""
    d = Path(root) / split
    ann_path = d / "annotations.json"
    if not ann_path.is_file():
        raise FileNotFoundError(f"{ann_path} not found; generate it with `deburr-make-seg-data --out {root}`")
    meta = json.loads(ann_path.read_text())["meta"]
    imgs = np.stack([cv2.cvtColor(cv2.imread(str(d / f"{m['id']:05d}.png")), cv2.COLOR_BGR2RGB) for m in meta])
    masks = np.stack([cv2.imread(str(d / f"{m['id']:05d}_mask.png"), cv2.IMREAD_UNCHANGED) for m in meta])
    return meta, imgs, masks
