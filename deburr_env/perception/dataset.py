"""Synthetic segmentation data: home-view images with ground truth, and COCO annotations.

One seed fixes one sample (sole, placement, lighting, background, clamps,
sensor noise). Splits use disjoint seed ranges, so they never share a sole.
Datasets are regenerated (``deburr-make-seg-data``), never committed.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.workpiece import make_workpiece
from deburr_env.sim.cell import BACKGROUNDS
from deburr_env.sim.lighting import Lighting
from deburr_env.sim.placement import sample_placement
from deburr_env.sim.scene import Scene
from deburr_env.sim.truth import image_truth

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["CATEGORIES", "SPLIT_SEEDS", "Sample", "load_split", "render_sample", "write_split"]

#: First seed of each split; a split of n samples uses seeds [start, start + n).
SPLIT_SEEDS = {"train": 0, "val": 1_000_000, "test": 2_000_000}
#: COCO categories.
CATEGORIES = [{"id": 1, "name": "left_sole"}, {"id": 2, "name": "right_sole"}]
LEVELS = ("standard", "brighter", "darker")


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


def render_sample(scene: Scene, seed: int, noise_std: float = 2.0) -> Sample:
    """Render the sample of ``seed`` in ``scene`` (its looks are changed in place)."""
    rng = np.random.default_rng([seed, 0xDA7A])
    level = str(rng.choice(LEVELS))
    exposure = float(rng.uniform(0.85, 1.2))
    background = str(rng.choice(BACKGROUNDS))
    has_clamps = bool(rng.uniform() < 0.75)
    wp = make_workpiece(seed)
    pl = sample_placement(wp, rng, centre=scene.config.layout.plate_centre, plate_z=scene.plate_z,
                          intrinsics=scene.config.intrinsics, T_world_cam=scene.T_world_cam_home)
    scene.set_lighting(Lighting(level, exposure))  # type: ignore[arg-type]
    scene.set_background(background)
    scene.set_clamps_visible(has_clamps)
    scene.set_workpiece(wp, pl)
    rgb = scene.render().astype(np.float32)
    rgb += rng.normal(0.0, noise_std, rgb.shape).astype(np.float32)
    rgb = np.clip(np.round(rgb), 0, 255).astype(np.uint8)
    centres = scene.clamp_centres_mm if has_clamps else None
    truth = image_truth(wp, pl.T_world_sole(scene.plate_z), scene.T_world_cam_home, scene.config.intrinsics,
                        clamp_centres_mm=centres, layout=scene.config.layout)
    return Sample(rgb, truth.visible_sole, truth.sole, truth.clamps, wp.side, level, background,
                  has_clamps, int(seed))


def _coco_annotation(sample: Sample, image_id: int) -> dict:
    from pycocotools import mask as mask_utils

    rle = mask_utils.encode(np.asfortranarray(sample.visible.astype(np.uint8)))
    rle["counts"] = rle["counts"].decode("ascii")
    x, y, w, h = mask_utils.toBbox(rle).tolist()
    return {"id": image_id, "image_id": image_id, "category_id": 1 if sample.side == "left" else 2,
            "segmentation": rle, "area": float(mask_utils.area(rle)), "bbox": [x, y, w, h], "iscrowd": 0}


def write_split(root: Path, split: str, n: int, scene: Scene | None = None, progress: bool = True) -> Path:
    """Render ``n`` samples of ``split`` into ``root/split``: images, packed masks, COCO json.

    Masks are one PNG per sample: bit 0 visible sole, bit 1 un-occluded sole, bit 2 clamps.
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
        s = render_sample(scene, seed)
        name = f"{i:05d}"
        cv2.imwrite(str(out / f"{name}.png"), cv2.cvtColor(s.rgb, cv2.COLOR_RGB2BGR))
        packed = s.visible.astype(np.uint8) | (s.full.astype(np.uint8) << 1) | (s.clamps.astype(np.uint8) << 2)
        cv2.imwrite(str(out / f"{name}_mask.png"), packed)
        images.append({"id": i, "file_name": f"{name}.png", "width": 640, "height": 480})
        annotations.append(_coco_annotation(s, i))
        meta.append({"id": i, "seed": s.seed, "lighting": s.lighting, "background": s.background,
                     "clamps": s.has_clamps, "side": s.side})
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
