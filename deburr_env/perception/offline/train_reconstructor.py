"""Train the Pix2Pix occlusion reconstructors (thesis and aware variants) on procedural sole masks.

    deburr-train-reconstructor --variant aware --steps 1500

Masks come straight from the simulator's geometry (no rendering): the
un-occluded sole of a random workpiece and placement, occluded half of the
time by the thesis' ten random discs on the contour and half of the time by
the cell's four ring clamps (plus up to three discs). Adam (lr 2e-4, beta1
0.5), L1 weight 100, PatchGAN. To fit a 2-core CPU the networks train on
96x96 crops (at 320x240) centred on occluded pixels, where all the signal is;
the fully convolutional generator then runs on whole frames. Writes
``reconstruct_<variant>.safetensors`` and its manifest (with the IoU on held-out
synthetic masks) into ``runs/train-reconstructor`` (``--out``; ``--install``: the
shipped weights folder).
"""

from __future__ import annotations

import argparse
import json
import sys
import time

from deburr_env.perception.metrics import iou
from deburr_env.perception.models.unet import PatchDiscriminator, UNet
from deburr_env.perception.offline.dataset import SPLIT_SEEDS, occluded_set
from deburr_env.perception.reconstruct import GENERATOR_WIDTHS, HALF, Reconstructor
from deburr_env.perception.weights import save_weights, training_out_dir

import cv2
import numpy as np
import torch
from torch import nn


def _half(m: np.ndarray) -> np.ndarray:
    return cv2.resize(m.astype(np.float32), HALF, interpolation=cv2.INTER_AREA)


CROP = 96


def train(variant: str, full: np.ndarray, occ: np.ndarray, steps: int, batch: int, seed: int,
          max_minutes: float, log=print) -> UNet:
    torch.manual_seed(seed)
    rng = np.random.default_rng(seed)
    aware = variant == "aware"
    visible = full & ~occ
    to8 = lambda m: np.round(_half(m) * 255).astype(np.uint8)  # noqa: E731
    x = np.stack([np.stack([to8(v), to8(o)]) if aware else to8(v)[None] for v, o in zip(visible, occ)])
    y = np.stack([to8(f)[None] for f in full])
    # Crop centres: occluded pixels near the sole (half resolution).
    near_sole = [cv2.dilate(y[i, 0], np.ones((9, 9), np.uint8)) > 127 for i in range(len(y))]
    centres = [np.argwhere((to8(occ[i]) > 127) & near_sole[i]) for i in range(len(x))]
    usable = [i for i, c in enumerate(centres) if len(c)]
    H, W = x.shape[2:]
    G = UNet(x.shape[1], 1, GENERATOR_WIDTHS, dropout=0.5)
    D = PatchDiscriminator(x.shape[1] + 1, width=16)
    opt_g = torch.optim.Adam(G.parameters(), lr=2e-4, betas=(0.5, 0.999))
    opt_d = torch.optim.Adam(D.parameters(), lr=2e-4, betas=(0.5, 0.999))
    bce = nn.BCEWithLogitsLoss()
    t0 = time.perf_counter()
    for step in range(steps):
        xs, ys = [], []
        for i in rng.choice(usable, batch):
            r, c = centres[i][rng.integers(len(centres[i]))]
            r0 = int(np.clip(r - CROP // 2, 0, H - CROP))
            c0 = int(np.clip(c - CROP // 2, 0, W - CROP))
            xs.append(x[i, :, r0:r0 + CROP, c0:c0 + CROP])
            ys.append(y[i, :, r0:r0 + CROP, c0:c0 + CROP])
        xb = torch.from_numpy(np.stack(xs).astype(np.float32) / 255.0)
        yb = torch.from_numpy(np.stack(ys).astype(np.float32) / 255.0)
        if rng.uniform() < 0.5:
            xb, yb = xb.flip(-1), yb.flip(-1)
        fake = torch.sigmoid(G(xb))
        # Discriminator: real pairs vs generated pairs.
        d_real = D(torch.cat([xb, yb], 1))
        d_fake = D(torch.cat([xb, fake.detach()], 1))
        loss_d = 0.5 * (bce(d_real, torch.ones_like(d_real)) + bce(d_fake, torch.zeros_like(d_fake)))
        opt_d.zero_grad()
        loss_d.backward()
        opt_d.step()
        # Generator: fool D and stay close to the truth (L1 x 100).
        d_fake = D(torch.cat([xb, fake], 1))
        loss_g = bce(d_fake, torch.ones_like(d_fake)) + 100.0 * nn.functional.l1_loss(fake, yb)
        opt_g.zero_grad()
        loss_g.backward()
        opt_g.step()
        if step % 100 == 0 or step == steps - 1:
            log(f"{variant} step {step}/{steps} loss_g {float(loss_g.detach()):.3f} "
                f"loss_d {float(loss_d.detach()):.3f} ({time.perf_counter() - t0:.0f} s)")
        if (time.perf_counter() - t0) / 60 > max_minutes:
            log("time budget reached")
            break
    return G.eval()


def synthetic_iou(net: UNet, variant: str, full: np.ndarray, occ: np.ndarray) -> float:
    """Mean IoU of the reconstruction against the un-occluded truth on held-out masks."""
    rec = Reconstructor.from_module(net, variant, occluder_dilation_px=0)  # type: ignore[arg-type]
    return float(np.mean([iou(rec.reconstruct(f & ~o, o), f) for f, o in zip(full, occ)]))


def train_reconstructor_command(args: argparse.Namespace) -> None:
    """Train, score and save one reconstructor (``deburr-train-reconstructor``)."""
    from deburr_env.exceptions import ConfigError
    from deburr_env.sim.scene import Scene

    for name in ("n_train", "n_val", "steps", "batch"):
        if getattr(args, name) < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be >= 1, got {getattr(args, name)}")
    out = training_out_dir(args.out, args.install, "train-reconstructor")
    t0 = time.perf_counter()
    T_world_cam = Scene().T_world_cam_home
    train_seeds = range(SPLIT_SEEDS["train"], SPLIT_SEEDS["train"] + args.n_train)
    val_seeds = range(SPLIT_SEEDS["val"], SPLIT_SEEDS["val"] + args.n_val)
    full, occ = occluded_set(train_seeds, T_world_cam)
    net = train(args.variant, full, occ, args.steps, args.batch, args.seed, args.max_minutes)
    wall = time.perf_counter() - t0
    vfull, vocc = occluded_set(val_seeds, T_world_cam)
    metrics = {"iou_synthetic_val": synthetic_iou(net, args.variant, vfull, vocc),
               "iou_occluded_input_val": float(np.mean([iou(f & ~o, f) for f, o in zip(vfull, vocc)]))}
    command = " ".join(["deburr-train-reconstructor", *sys.argv[1:]])
    path = save_weights(out / f"reconstruct_{args.variant}.safetensors", net, {
        "command": command, "model": f"Pix2Pix generator UNet({2 if args.variant == 'aware' else 1}, 1, "
                                     f"widths={GENERATOR_WIDTHS}, dropout=0.5) at 320x240; PatchGAN width 16",
        "data": {"source": "procedural masks (draw_cell + cell_truth)",
                 "train_seeds": [train_seeds.start, train_seeds.stop], "val_seeds": [val_seeds.start, val_seeds.stop]},
        "train_seed": args.seed, "steps": args.steps, "wall_time_s": round(wall, 1),
        "machine": "2-core x86_64 CPU", "metrics_val": metrics,
    })
    print(json.dumps({"weights": str(path), "wall_time_s": round(wall, 1), **metrics}, indent=2))

