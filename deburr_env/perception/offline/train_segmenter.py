"""Train the learned segmenter (U-Net at 160x120) and the side classifier on the rendered dataset.

    deburr-train-segmenter --data data/seg --epochs 20

Writes ``segmenter.safetensors`` and ``side_classifier.safetensors`` with
manifests (command, data seeds, metrics on the val split, wall time, sha256)
into ``runs/train-segmenter`` (``--out``; ``--install``: the shipped weights folder).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from deburr_env.perception.models.unet import UNet
from deburr_env.perception.offline.dataset import SIDE_SEEDS_START, SPLIT_SEEDS, load_split, procedural_side_set
from deburr_env.perception.segment import (
    COARSE,
    SEGMENTER_WIDTHS,
    SIDE_INPUT,
    SideClassifier,
    canonical_mask,
    network_input,
)
from deburr_env.perception.weights import load_weights, save_weights, shipped_weights, training_out_dir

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


def train_segmenter_command(args: argparse.Namespace) -> None:
    """Train (or, with ``--side-only``, keep) the segmenter and train the side classifier; save both."""
    from deburr_env.exceptions import ConfigError

    for name in ("epochs", "batch"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name} must be >= 1, got {getattr(args, name)}")
    if args.segmenter is not None and not args.side_only:
        raise ConfigError("--segmenter names the segmenter to keep: it needs --side-only")
    out = training_out_dir(args.out, args.install, "train-segmenter")
    torch.set_num_threads(max(torch.get_num_threads(), 1))
    t0 = time.perf_counter()
    meta, imgs, masks = load_split(args.data, "train")
    if args.limit:
        meta, imgs, masks = meta[: args.limit], imgs[: args.limit], masks[: args.limit]
    if args.side_only:
        net = UNet(3, 3, SEGMENTER_WIDTHS)
        seg_manifest = load_weights(net, args.segmenter or shipped_weights("segmenter.safetensors"))
        net.eval()
    else:
        x = np.stack([network_input(im) for im in imgs]).astype(np.float32)
        y = np.stack([coarse_labels(m) for m in masks])
        net = train_unet(x, y, args.epochs, args.batch, args.seed, args.max_minutes)
    visible = (masks & 1).astype(bool)
    sides = np.array([0 if m["side"] == "left" else 1 for m in meta])
    if args.side_procedural and not args.limit:
        from deburr_env.sim.scene import Scene

        pm, ps = procedural_side_set(args.side_procedural, Scene().T_world_cam_home)
        visible, sides = np.concatenate([visible, pm]), np.concatenate([sides, ps])
    side_net = train_side(visible, sides, args.seed, epochs=12 if not args.limit else 1)
    wall = time.perf_counter() - t0

    metrics = {}
    try:  # metrics of the trained pair on the val split
        from deburr_env.perception.offline.evaluate_segmentation import segmentation_ious

        metrics = segmentation_ious(args.data, "val", net, side_net)
    except FileNotFoundError:
        pass
    common = {
        "command": " ".join(["deburr-train-segmenter", *sys.argv[1:]]),
        "data": {"generator": "deburr-make-seg-data", "train_seeds": [SPLIT_SEEDS["train"],
                 SPLIT_SEEDS["train"] + len(meta)], "val_seeds_start": SPLIT_SEEDS["val"],
                 "side_procedural_seeds": [SIDE_SEEDS_START, SIDE_SEEDS_START + args.side_procedural]},
        "train_seed": args.seed, "wall_time_s": round(wall, 1),
        "machine": "2-core x86_64 CPU (torch threads: %d)" % torch.get_num_threads(),
    }
    if args.side_only:  # the kept segmenter, with its own training record and fresh val metrics
        seg_meta = {k: v for k, v in seg_manifest.items() if k not in ("file", "sha256")}
        save_weights(out / "segmenter.safetensors", net, dict(seg_meta, metrics_val=metrics))
    else:
        save_weights(out / "segmenter.safetensors", net,
                     dict(common, model=f"UNet(3, 3, widths={SEGMENTER_WIDTHS}) at 160x120", metrics_val=metrics))
    save_weights(out / "side_classifier.safetensors", side_net,
                 dict(common, model="SideClassifier on canonical 32x64 masks",
                      metrics_val={k: v for k, v in metrics.items() if k.startswith("side")}))
    print(json.dumps({"weights": str(out), "wall_time_s": round(wall, 1), **metrics}, indent=2))
