"""Training the locator, the pose network and the refinement networks on the pose dataset (CPU, safetensors).

Losses: L1 on the keypoints (soft-argmax positions, in units of the input's size); the
cross-entropy of each heat-map's softmax against a Gaussian at the true keypoint (1.5 map
cells), which gives the soft-argmax a sharp, well-placed peak to read (without it the pose
network's keypoints stalled at 7 px in the crop, near the mean pose); and for the pose
network the squared Frobenius distance of the predicted to the true rotation (weight
``rotation_weight``). Augmentation per sample: brightness and contrast (the cell's exposure
range and beyond), colour balance, sensor noise. Adam with a cosine schedule; the epoch with the
lowest validation keypoint error is kept.
"""

from __future__ import annotations

import json
import platform
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from deburr_env.lfd.hand_tool import KEYPOINTS_TOOL
from deburr_env.lfd.pose_dataset import (
    CROP_SIZE,
    CROP_WINDOW,
    FINE_WINDOW,
    LOCATOR_SIZE,
    REFINE_WINDOWS,
    load_pose_dataset,
    tool_centre,
)
from deburr_env.lfd.pose_net import HeatmapNet
from deburr_env.perception.weights import save_weights
from deburr_env.validation import check_integer, check_ranges

import numpy as np
import torch
from numpy.typing import NDArray

__all__ = ["NETWORKS", "TrainConfig", "crop_targets", "fine_targets", "locator_targets", "make_network",
           "train_network"]

#: The networks of the chain, in order: name -> shipped weights file (``assets/weights``).
NETWORKS = {"locator": "tool_locator.safetensors", "pose": "tool_pose.safetensors",
            "refine_blade": "tool_refine_blade.safetensors", "refine_handle": "tool_refine_handle.safetensors"}


def make_network(kind: str) -> HeatmapNet:
    """A fresh network of the chain (a key of :data:`NETWORKS`)."""
    if kind == "locator":
        return HeatmapNet(1, rotation=False, width=24)
    if kind == "pose":
        return HeatmapNet(len(KEYPOINTS_TOOL), rotation=True, width=32)
    if kind.startswith("refine_") and kind[7:] in REFINE_WINDOWS:
        return HeatmapNet(len(REFINE_WINDOWS[kind[7:]]), rotation=False, width=32)
    raise ValueError(f"network must be one of {sorted(NETWORKS)}, got {kind!r}")


@dataclass(frozen=True)
class TrainConfig:
    """How a network trains.

    Attributes:
        epochs: Passes over the training split.
        batch_size: Samples per step.
        learning_rate: Adam's initial step (cosine to 0).
        rotation_weight: Weight of the rotation loss (pose network).
        threads: Torch CPU threads.
        seed: Initialisation and batch order.
    """

    epochs: int = 15
    batch_size: int = 32
    learning_rate: float = 2e-3
    rotation_weight: float = 0.02
    threads: int = 2
    seed: int = 0

    def __post_init__(self) -> None:
        check_integer("epochs", self.epochs, 1, 10_000)
        check_integer("batch_size", self.batch_size, 1, 4096)
        check_integer("threads", self.threads, 1, 256)
        check_ranges(self, {"learning_rate": (1e-6, 1.0), "rotation_weight": (0.0, 100.0)})


def locator_targets(data: dict[str, NDArray]) -> NDArray[np.float64]:
    """The tool centre in locator pixels ``(N, 1, 2)``."""
    sx, sy = LOCATOR_SIZE[0] / 640.0, LOCATOR_SIZE[1] / 480.0
    c = np.array([tool_centre(data["K"], T) for T in data["T_cam_tool"]])
    # INTER_AREA maps pixel centres: q_small = (q + 0.5) * s - 0.5
    return np.c_[(c[:, 0] + 0.5) * sx - 0.5, (c[:, 1] + 0.5) * sy - 0.5][:, None, :]


def crop_targets(data: dict[str, NDArray]) -> NDArray[np.float64]:
    """The keypoints in crop pixels ``(N, K, 2)``."""
    s = CROP_SIZE / CROP_WINDOW
    return (data["keypoints"] - data["origin"][:, None, :] + 0.5) * s - 0.5


def fine_targets(data: dict[str, NDArray], name: str) -> NDArray[np.float64]:
    """The keypoints of refinement window ``name`` in its pixels ``(N, k, 2)`` (full resolution)."""
    return data["keypoints"][:, list(REFINE_WINDOWS[name])] - data[f"fine_{name}_origin"][:, None, :]


def _heatmap_loss(logits: torch.Tensor, targets: torch.Tensor, sigma: float = 1.5) -> torch.Tensor:
    """Cross-entropy of the heat-maps' softmax against Gaussians at ``targets`` (input px), per keypoint."""
    b, k, h, w = logits.shape
    stride = HeatmapNet.STRIDE
    centre = (targets + 0.5) / stride - 0.5  # in map cells
    xs = torch.arange(w, dtype=logits.dtype).view(1, 1, 1, w)
    ys = torch.arange(h, dtype=logits.dtype).view(1, 1, h, 1)
    g = torch.exp(-((xs - centre[..., 0, None, None]) ** 2 + (ys - centre[..., 1, None, None]) ** 2)
                  / (2.0 * sigma ** 2))
    g = g / g.sum((2, 3), keepdim=True).clamp_min(1e-12)  # a keypoint off the map has no target
    log_p = torch.log_softmax(logits.reshape(b, k, h * w), dim=-1).reshape(b, k, h, w)
    return -(g * log_p).sum((2, 3)).mean()


def _augment(x: torch.Tensor, gen: torch.Generator) -> torch.Tensor:
    b = x.shape[0]
    gain = 0.6 + 0.8 * torch.rand(b, 1, 1, 1, generator=gen)
    colour = 1.0 + 0.1 * (torch.rand(b, 3, 1, 1, generator=gen) - 0.5)
    bias = 0.1 * (torch.rand(b, 1, 1, 1, generator=gen) - 0.5)
    noise = 0.02 * torch.rand(b, 1, 1, 1, generator=gen) * torch.randn(x.shape, generator=gen)
    return (x * gain * colour + bias + noise).clamp(0.0, 1.0)


def _to_tensor(images: NDArray[np.uint8]) -> torch.Tensor:
    return torch.from_numpy(images).permute(0, 3, 1, 2).float().div_(255.0)


def _evaluate(net: HeatmapNet, images: NDArray[np.uint8], targets: NDArray, rotations: NDArray | None) -> dict:
    net.eval()
    errs, rot_errs = [], []
    with torch.no_grad():
        for i in range(0, len(images), 64):
            kp, _, R = net(_to_tensor(images[i:i + 64]))
            errs.append(np.linalg.norm(kp.numpy() - targets[i:i + 64], axis=-1))
            if R is not None and rotations is not None:
                cos = (np.einsum("bij,bij->b", R.numpy(), rotations[i:i + 64]) - 1.0) / 2.0
                rot_errs.append(np.degrees(np.arccos(np.clip(cos, -1.0, 1.0))))
    net.train()
    e = np.concatenate(errs)
    out = {"keypoint_error_px": float(e.mean()), "keypoint_error_median_px": float(np.median(e))}
    if rot_errs:
        out["rotation_error_deg"] = float(np.median(np.concatenate(rot_errs)))
    return out


def train_network(kind: str, data_dir: str | Path, out_dir: str | Path, config: TrainConfig = TrainConfig(),
                  command: str = "", progress: bool = True) -> Path:
    """Train network ``kind`` (a key of :data:`NETWORKS`) on ``data_dir/{train,val}.npz`` into ``out_dir``.

    Returns the weights file (:data:`NETWORKS`, manifest beside).
    """
    torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    data_dir = Path(data_dir)
    train, val = load_pose_dataset(data_dir / "train.npz"), load_pose_dataset(data_dir / "val.npz")
    net = make_network(kind)
    r_tr = r_va = None
    if kind == "pose":
        x_tr, y_tr, x_va, y_va = train["crop"], crop_targets(train), val["crop"], crop_targets(val)
        r_tr, r_va = train["T_cam_tool"][:, :3, :3], val["T_cam_tool"][:, :3, :3]
        size = CROP_SIZE
    elif kind.startswith("refine_"):
        name = kind[7:]
        x_tr, y_tr = train[f"fine_{name}"], fine_targets(train, name)
        x_va, y_va = val[f"fine_{name}"], fine_targets(val, name)
        size = FINE_WINDOW
    else:
        x_tr, y_tr, x_va, y_va = train["locator"], locator_targets(train), val["locator"], locator_targets(val)
        size = LOCATOR_SIZE[0]
    opt = torch.optim.Adam(net.parameters(), lr=config.learning_rate)
    steps_per_epoch = -(-len(x_tr) // config.batch_size)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, config.epochs * steps_per_epoch)
    gen = torch.Generator().manual_seed(config.seed)
    y_tr_t = torch.from_numpy(y_tr).float()
    r_tr_t = torch.from_numpy(r_tr).float() if r_tr is not None else None
    t0 = time.perf_counter()
    best, best_state, history = np.inf, None, []
    for epoch in range(config.epochs):
        order = torch.randperm(len(x_tr), generator=gen)
        for i in range(steps_per_epoch):
            idx = order[i * config.batch_size:(i + 1) * config.batch_size]
            x = _augment(_to_tensor(x_tr[idx.numpy()]), gen)
            kp, logits, R = net(x)
            loss = (kp - y_tr_t[idx]).abs().mean() / size + 0.1 * _heatmap_loss(logits, y_tr_t[idx])
            if R is not None:
                loss = loss + config.rotation_weight * ((R - r_tr_t[idx]) ** 2).sum((1, 2)).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            sched.step()
        scores = _evaluate(net, x_va, y_va, r_va)
        scores.update(epoch=epoch + 1, seconds=round(time.perf_counter() - t0, 1))
        history.append(scores)
        if progress:
            print(json.dumps(scores), flush=True)
        if scores["keypoint_error_px"] < best:
            best = scores["keypoint_error_px"]
            best_state = {k: v.clone() for k, v in net.state_dict().items()}
    net.load_state_dict(best_state)
    net.eval()
    file_name = NETWORKS[kind]
    best_row = min(history, key=lambda r: r["keypoint_error_px"])
    inputs = {"locator": "whole image at 160 x 120", "pose": "crop of 256 px around the located tool, at 128 px",
              "refine_blade": "full-resolution 128 px window around the blade",
              "refine_handle": "full-resolution 128 px window around the handle's bottom and middle"}
    manifest = {
        "model": f"HeatmapNet({net.n_keypoints}, rotation={net.has_rotation}, width={net.width})",
        "input": inputs[kind],
        "command": command, "train_config": asdict(config),
        "data": {"generator": "deburr-lfd data", "dir": str(data_dir), "train_samples": int(len(x_tr)),
                 "val_samples": int(len(x_va)),
                 "train_cells": [int(train["seed"].min()), int(train["seed"].max())]},
        "metrics_val": best_row, "history": history,
        "wall_time_s": round(time.perf_counter() - t0, 1),
        "machine": f"{platform.machine()} CPU, torch threads {config.threads}",
    }
    return save_weights(Path(out_dir) / file_name, net, manifest)
