"""Train the learned segmenter (U-Net at 160x120, edge refiner at 640x480) and the side classifier.

    deburr-train-segmenter --data data/seg data/seg_workshop --epochs 20

Writes ``segmenter.safetensors``, ``edge_refiner.safetensors`` and ``side_classifier.safetensors`` with
manifests (command, data seeds, metrics on the val split, wall time, sha256)
into ``runs/train-segmenter`` (``--out``; ``--install``: the shipped weights folder).
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from dataclasses import dataclass

from deburr_env.perception.edge_refine import REFINER_WIDTHS, refiner_input
from deburr_env.perception.models.unet import UNet
from deburr_env.perception.offline.dataset import SIDE_SEEDS_START, SPLIT_SEEDS, load_split, procedural_side_set
from deburr_env.perception.segment import (
    COARSE,
    SEGMENTER_WIDTHS,
    SIDE_INPUT,
    SideClassifier,
    canonical_mask,
    network_input,
    network_input_and_stats,
)
from deburr_env.perception.weights import load_weights, save_weights, training_out_dir

import cv2
import numpy as np
import torch
from torch import nn


def coarse_labels(packed: np.ndarray) -> np.ndarray:
    """Per-pixel class at 160x120: 0 background, 1 visible sole, 2 clamp (majority of the 4x4 block)."""
    vis = cv2.resize((packed & 1).astype(np.float32), COARSE, interpolation=cv2.INTER_AREA)
    clamp = cv2.resize(((packed >> 2) & 1).astype(np.float32), COARSE, interpolation=cv2.INTER_AREA)
    lab = np.zeros(vis.shape, np.int64)
    lab[vis > 0.5] = 1
    lab[clamp > 0.5] = 2
    return lab


def _augment(x: torch.Tensor, y: torch.Tensor, gen: torch.Generator) -> tuple[torch.Tensor, torch.Tensor]:
    """Random flips (the segmenter is side-agnostic) and a brightness/contrast jitter."""
    if torch.rand(1, generator=gen) < 0.5:
        x, y = x.flip(-1), y.flip(-1)
    if torch.rand(1, generator=gen) < 0.5:
        x, y = x.flip(-2), y.flip(-2)
    gain = 0.8 + 0.4 * torch.rand(x.shape[0], 1, 1, 1, generator=gen)
    return x * gain, y


def train_unet(x: np.ndarray, y: np.ndarray, epochs: int, batch: int, seed: int, max_minutes: float,
               log=print) -> UNet:
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    net = UNet(3, 3, SEGMENTER_WIDTHS)
    opt = torch.optim.AdamW(net.parameters(), lr=3e-3, weight_decay=1e-4)
    steps = epochs * int(np.ceil(len(x) / batch))
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=3e-3, total_steps=max(steps, 1))
    weight = torch.tensor([1.0, 1.0, 3.0])  # clamps are small
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    t0 = time.perf_counter()
    step = 0
    for epoch in range(epochs):
        order = torch.randperm(len(x), generator=gen)
        net.train()
        total = 0.0
        for i in range(0, len(x), batch):
            idx = order[i:i + batch]
            xb, yb = _augment(xt[idx], yt[idx], gen)
            loss = nn.functional.cross_entropy(net(xb), yb, weight=weight)
            opt.zero_grad()
            loss.backward()
            opt.step()
            if step < steps - 1:
                sched.step()
            step += 1
            total += float(loss.detach()) * len(idx)
        log(f"epoch {epoch + 1}/{epochs} loss {total / len(x):.4f} ({time.perf_counter() - t0:.0f} s)")
        if (time.perf_counter() - t0) / 60 > max_minutes:
            log("time budget reached")
            break
    return net.eval()


#: Side of the square crops the edge refiner learns on [px, full resolution].
REFINER_CROP = 96
#: Largest shift [px] of the coarse probabilities against the image in the refiner's crops: on the
#: training images the coarse stage is better than on new ones, so the refiner must not trust it.
PRIOR_SHIFT_PX = 4


def coarse_priors(net: UNet, imgs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The coarse stage's sole and clamp probabilities ``(n, 2, 120, 160)`` float16 and channel stats ``(n, 2, 3)``."""
    probs, stats = np.empty((len(imgs), 2, *COARSE[::-1]), np.float16), np.empty((len(imgs), 2, 3), np.float32)
    with torch.no_grad():
        for i, im in enumerate(imgs):
            x, mean, std = network_input_and_stats(im)
            probs[i] = torch.softmax(net(torch.from_numpy(x)[None]), dim=1)[0, 1:].numpy()
            stats[i] = mean, std
    return probs, stats


def _refiner_batch(imgs: np.ndarray, masks: np.ndarray, probs: np.ndarray, stats: np.ndarray,
                   edges: list[np.ndarray], rng: np.random.Generator, batch: int,
                   hard: HardPixels | None = None) -> tuple[torch.Tensor, torch.Tensor]:
    """Crops centred near the true sole's edge (nine in ten) or anywhere near the sole, with the coarse
    probabilities shifted by up to :data:`PRIOR_SHIFT_PX` and random flips. With ``hard``, a fraction
    ``hard.fraction`` of the crops is centred on a pixel the starting refiner got wrong instead, its image
    drawn in proportion to those pixels."""
    c, half = REFINER_CROP, REFINER_CROP // 2
    xs, ys = np.empty((batch, 5, c, c), np.float32), np.empty((batch, 1, c, c), np.float32)
    for b in range(batch):
        if hard is not None and rng.uniform() < hard.fraction:
            i = int(rng.choice(len(imgs), p=hard.image_p))
            cx, cy = hard.pixels[i][rng.integers(len(hard.pixels[i]))] + rng.integers(-half // 2, half // 2 + 1, 2)
        else:
            i = int(rng.integers(len(imgs)))
            pts = edges[i]
            cx, cy = pts[rng.integers(len(pts))] + rng.integers(-half // 2, half // 2 + 1, 2) * (rng.uniform() < 0.9)
        x0 = int(np.clip(cx - half, 0, imgs.shape[2] - c))
        y0 = int(np.clip(cy - half, 0, imgs.shape[1] - c))
        dx, dy = rng.integers(-PRIOR_SHIFT_PX, PRIOR_SHIFT_PX + 1, 2)
        prob = cv2.resize(np.ascontiguousarray(probs[i].astype(np.float32).transpose(1, 2, 0)), (640, 480),
                          interpolation=cv2.INTER_LINEAR).transpose(2, 0, 1)
        prob = np.roll(prob, (int(dy), int(dx)), axis=(1, 2))
        xs[b] = refiner_input(imgs[i], stats[i, 0], stats[i, 1], prob, (x0, y0, x0 + c, y0 + c))
        ys[b, 0] = masks[i, y0:y0 + c, x0:x0 + c] & 1
        if rng.uniform() < 0.5:
            xs[b], ys[b] = xs[b, :, :, ::-1], ys[b, :, :, ::-1]
        if rng.uniform() < 0.5:
            xs[b], ys[b] = xs[b, :, ::-1], ys[b, :, ::-1]
    return torch.from_numpy(xs), torch.from_numpy(ys)


@dataclass(frozen=True)
class HardPixels:
    """Where a refiner is wrong on the training images, for hard-example crops.

    Attributes:
        pixels: Per image, ``(n_i, 2)`` ``(x, y)`` [px] of the pixels its mask gets wrong (at least one: the
            image's centre when none is wrong, drawn with probability 0).
        image_p: ``(N,)`` probability of each image, in proportion to its wrong pixels.
        fraction: Share of the crops centred on them.
    """

    pixels: list[np.ndarray]
    image_p: np.ndarray
    fraction: float


def hard_pixels(segmenter, imgs: np.ndarray, masks: np.ndarray, fraction: float) -> HardPixels:
    """The pixels ``segmenter`` (a :class:`~deburr_env.perception.segment.LearnedSegmenter`) gets wrong on
    each training image, against the visible sole ``masks & 1``."""
    pixels, counts = [], []
    for im, m in zip(imgs, masks):
        wrong = segmenter.segment(im).mask != (m & 1).astype(bool)
        yx = np.argwhere(wrong)
        counts.append(len(yx))
        pixels.append(yx[:, ::-1] if len(yx) else np.array([[im.shape[1] // 2, im.shape[0] // 2]]))
    counts = np.asarray(counts, np.float64)
    p = counts / counts.sum() if counts.sum() > 0 else np.full(len(counts), 1.0 / len(counts))
    return HardPixels(pixels, p, fraction)


def train_refiner(imgs: np.ndarray, masks: np.ndarray, probs: np.ndarray, stats: np.ndarray, steps: int, seed: int,
                  max_minutes: float, batch: int = 24, log=print, start: UNet | None = None,
                  hard: HardPixels | None = None, max_lr: float = 3e-3) -> UNet:
    """The edge refiner (:mod:`~deburr_env.perception.edge_refine`) on crops along the true edges.

    ``start``: a refiner to go on training (fine-tuning; None: a new one); ``hard``: its mistakes, where a
    share of the crops is centred (:func:`hard_pixels`).
    """
    torch.manual_seed(seed)
    rng = np.random.default_rng([seed, 0xED6E])
    edges = []
    for m in masks:
        contours, _ = cv2.findContours((m & 1).astype(np.uint8), cv2.RETR_LIST, cv2.CHAIN_APPROX_NONE)
        pts = np.concatenate([c[:, 0] for c in contours]) if contours else np.array([[320, 240]])
        edges.append(pts)
    net = UNet(5, 1, REFINER_WIDTHS)
    if start is not None:
        net.load_state_dict(start.state_dict())
    opt = torch.optim.AdamW(net.parameters(), lr=max_lr, weight_decay=1e-4)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=max_lr, total_steps=max(steps, 1))
    t0, total = time.perf_counter(), 0.0
    for step in range(steps):
        net.train()
        xb, yb = _refiner_batch(imgs, masks, probs, stats, edges, rng, batch, hard)
        loss = nn.functional.binary_cross_entropy_with_logits(net(xb), yb)
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
        total += float(loss.detach())
        if (step + 1) % 200 == 0:
            log(f"refiner step {step + 1}/{steps} loss {total / 200:.4f} ({time.perf_counter() - t0:.0f} s)")
            total = 0.0
        if (time.perf_counter() - t0) / 60 > max_minutes:
            log("refiner time budget reached")
            break
    return net.eval()


def train_side(masks: np.ndarray, sides: np.ndarray, seed: int, epochs: int = 12) -> SideClassifier:
    """Side classifier on canonical masks, each also turned by half a turn.

    The half turn keeps a sole's side, so the classifier learns not to rely on
    the toe-up guess of :func:`canonical_mask` (clamps can hide the toe's width).
    """
    torch.manual_seed(seed)
    gen = torch.Generator().manual_seed(seed)
    net = SideClassifier()
    opt = torch.optim.Adam(net.parameters(), lr=2e-3)
    canon = np.stack([canonical_mask(m, SIDE_INPUT) for m in masks])
    x = torch.from_numpy(np.concatenate([canon, canon[:, ::-1, ::-1].copy()]))[:, None]
    y = torch.from_numpy(np.concatenate([sides, sides]))
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=gen)
        for i in range(0, len(x), 64):
            idx = order[i:i + 64]
            loss = nn.functional.cross_entropy(net(x[idx]), y[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
    return net.eval()


def _load_train(dirs: list, limit: int) -> tuple[list[dict], np.ndarray, np.ndarray]:
    parts = [load_split(d, "train") for d in dirs]
    meta = [m for p in parts for m in p[0]]
    imgs, masks = np.concatenate([p[1] for p in parts]), np.concatenate([p[2] for p in parts])
    if limit:
        meta, imgs, masks = meta[:limit], imgs[:limit], masks[:limit]
    return meta, imgs, masks


def train_segmenter_command(args: argparse.Namespace) -> None:
    """Train the coarse U-Net, the edge refiner and the side classifier (each may be kept instead); save all three.

    ``--side-only`` keeps the segmenter and refiner of ``--segmenter DIR`` (none: the shipped ones);
    ``--refiner-only`` keeps its coarse U-Net and trains its refiner on, ``--hard-fraction`` of the crops
    centred on the pixels it gets wrong on the training images (hard examples);
    ``--side-weights FILE`` keeps that side classifier.
    """
    from deburr_env.exceptions import ConfigError
    from deburr_env.perception.weights import weights_from

    for name in ("epochs", "batch", "refiner_steps"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    for name in ("max_minutes", "refiner_minutes"):
        if not getattr(args, name) > 0:
            raise ConfigError(f"--{name.replace('_', '-')} must be > 0, got {getattr(args, name)}")
    if args.segmenter is not None and not (args.side_only or args.refiner_only):
        raise ConfigError("--segmenter names the segmenter to keep: it needs --side-only or --refiner-only")
    if args.side_only and args.refiner_only:
        raise ConfigError("--side-only and --refiner-only each keep what the other trains: give one")
    if not 0.0 <= args.hard_fraction <= 1.0:
        raise ConfigError(f"--hard-fraction must be in [0, 1], got {args.hard_fraction}")
    if not 0.0 < args.refiner_lr <= 0.1:
        raise ConfigError(f"--refiner-lr must be in (0, 0.1], got {args.refiner_lr}")
    out = training_out_dir(args.out, args.install, "train-segmenter")
    torch.set_num_threads(max(torch.get_num_threads(), 1))
    t0 = time.perf_counter()
    dirs = list(args.data)
    meta, imgs, masks = _load_train(dirs, args.limit)
    net, refiner = UNet(3, 3, SEGMENTER_WIDTHS), UNet(5, 1, REFINER_WIDTHS)
    if args.side_only or args.refiner_only:
        seg_manifest = load_weights(net, weights_from(args.segmenter, "segmenter.safetensors"))
        ref_manifest = load_weights(refiner, weights_from(args.segmenter, "edge_refiner.safetensors"))
        net.eval(), refiner.eval()
    if args.refiner_only:  # the coarse U-Net kept; its refiner trained on, a share of the crops on its mistakes
        from deburr_env.perception.segment import LearnedSegmenter

        kept_side = SideClassifier()
        load_weights(kept_side, weights_from(args.segmenter, "side_classifier.safetensors"))
        hard = hard_pixels(LearnedSegmenter.from_modules(net, kept_side.eval(), refiner), imgs, masks,
                           args.hard_fraction)
        print(f"hard pixels: {sum(len(p) for p in hard.pixels)} on {int((hard.image_p > 0).sum())} images "
              f"({time.perf_counter() - t0:.0f} s)")
        probs, stats = coarse_priors(net, imgs)
        refiner = train_refiner(imgs, masks, probs, stats, args.refiner_steps, args.seed, args.refiner_minutes,
                                start=refiner, hard=hard, max_lr=args.refiner_lr)
    elif not args.side_only:
        x = np.stack([network_input(im) for im in imgs]).astype(np.float32)
        y = np.stack([coarse_labels(m) for m in masks])
        net = train_unet(x, y, args.epochs, args.batch, args.seed, args.max_minutes)
        del x, y
        probs, stats = coarse_priors(net, imgs)
        refiner = train_refiner(imgs, masks, probs, stats, args.refiner_steps, args.seed, args.refiner_minutes)
    if args.side_weights is not None:
        side_net = SideClassifier()
        if str(args.side_weights) == "shipped":
            from deburr_env.paths import WEIGHTS_DIR

            args.side_weights = WEIGHTS_DIR / "side_classifier.safetensors"
        side_manifest = load_weights(side_net, args.side_weights)
        side_net.eval()
    else:
        visible = (masks & 1).astype(bool)
        sides = np.array([0 if m["side"] == "left" else 1 for m in meta])
        if args.side_procedural and not args.limit:
            from deburr_env.sim.scene import Scene

            pm, ps = procedural_side_set(args.side_procedural, Scene().T_world_cam_home)
            visible, sides = np.concatenate([visible, pm]), np.concatenate([sides, ps])
        side_net = train_side(visible, sides, args.seed, epochs=12 if not args.limit else 1)
    wall = time.perf_counter() - t0

    metrics: dict = {}
    from deburr_env.perception.offline.evaluate_segmentation import segmentation_ious

    for d in dirs:  # metrics of the trained networks on each val split
        try:
            val = segmentation_ious(d, "val", net, side_net, refiner)
        except FileNotFoundError:
            continue
        metrics.update(val if len(dirs) == 1 else {f"{d}:{k}": v for k, v in val.items()})
    common = {
        "command": " ".join(["deburr-train-segmenter", *sys.argv[1:]]),
        "data": {"generator": "deburr-make-seg-data", "folders": [str(d) for d in dirs],
                 "train_seeds": [SPLIT_SEEDS["train"], SPLIT_SEEDS["train"] + len(meta) // len(dirs)],
                 "val_seeds_start": SPLIT_SEEDS["val"],
                 "side_procedural_seeds": [SIDE_SEEDS_START, SIDE_SEEDS_START + args.side_procedural]},
        "train_seed": args.seed, "wall_time_s": round(wall, 1),
        "machine": "2-core x86_64 CPU (torch threads: %d)" % torch.get_num_threads(),
    }

    def kept(manifest: dict) -> dict:  # a kept network's own training record, with fresh val metrics
        return dict({k: v for k, v in manifest.items() if k not in ("file", "sha256")}, metrics_val=metrics)

    trained_refiner = dict(common, model=f"UNet(5, 1, widths={REFINER_WIDTHS}) at 640x480 on the sole's box",
                           crop_px=REFINER_CROP, prior_shift_px=PRIOR_SHIFT_PX, steps=args.refiner_steps,
                           metrics_val=metrics)
    if args.side_only:
        save_weights(out / "segmenter.safetensors", net, kept(seg_manifest))
        save_weights(out / "edge_refiner.safetensors", refiner, kept(ref_manifest))
    elif args.refiner_only:
        save_weights(out / "segmenter.safetensors", net, kept(seg_manifest))
        save_weights(out / "edge_refiner.safetensors", refiner, dict(
            trained_refiner, started_from={k: v for k, v in ref_manifest.items() if k in ("command", "sha256")},
            hard_fraction=args.hard_fraction, max_lr=args.refiner_lr))
    else:
        save_weights(out / "segmenter.safetensors", net,
                     dict(common, model=f"UNet(3, 3, widths={SEGMENTER_WIDTHS}) at 160x120", metrics_val=metrics))
        save_weights(out / "edge_refiner.safetensors", refiner, trained_refiner)
    side_metrics = {k: v for k, v in metrics.items() if "side" in k}
    if args.side_weights is not None:
        save_weights(out / "side_classifier.safetensors", side_net, dict(kept(side_manifest), metrics_val=side_metrics))
    else:
        save_weights(out / "side_classifier.safetensors", side_net,
                     dict(common, model="SideClassifier on canonical 32x64 masks", metrics_val=side_metrics))
    print(json.dumps({"weights": str(out), "wall_time_s": round(wall, 1), **metrics}, indent=2))
