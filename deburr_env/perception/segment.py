"""Sole segmentation (thesis §3.1-3.3): classical baselines and a learned segmenter.

Every segmenter takes an RGB home image ``(480, 640, 3)`` uint8 and returns a
:class:`SegmentResult`: the sole as the camera sees it (with burrs, without
what the clamps hide), the clamps (learned segmenter only), box, class.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

from deburr_env.exceptions import ConfigError, InputError
from deburr_env.perception.edge_refine import REFINER_BOXES, REFINER_WIDTHS, refine_edge
from deburr_env.perception.models.unet import UNet, fused_for_inference
from deburr_env.perception.weights import load_weights, shipped_weights

import cv2
import numpy as np
import torch
from numpy.typing import NDArray
from torch import nn

__all__ = [
    "AdaptiveThresholdSegmenter",
    "GlobalThresholdSegmenter",
    "LearnedSegmenter",
    "OtsuSegmenter",
    "SegmentResult",
    "Segmenter",
    "SideClassifier",
    "canonical_mask",
    "check_image",
    "segment_result",
]

IMAGE_SHAPE = (480, 640, 3)
COARSE = (160, 120)  # (width, height) the network sees
#: U-Net widths of the segmenter: small, since a dark sole on a bright plate is an easy
#: pattern and the boundary is refined at full resolution anyway.
SEGMENTER_WIDTHS = (8, 16, 32, 64)


@dataclass(frozen=True)
class SegmentResult:
    """What a segmenter found in one image.

    Attributes:
        mask: ``(H, W)`` bool, the visible sole with its burrs.
        clamps: ``(H, W)`` bool, the clamps (all False if not estimated).
        box: ``(x, y, w, h)`` [px] of ``mask``.
        side: ``"left"``, ``"right"`` or ``"unknown"``.
        score: Confidence in [0, 1].
    """

    mask: NDArray[np.bool_]
    clamps: NDArray[np.bool_]
    box: tuple[int, int, int, int]
    side: str
    score: float


class Segmenter(Protocol):
    """Image in, :class:`SegmentResult` out."""

    def segment(self, rgb: NDArray[np.uint8]) -> SegmentResult: ...


def check_image(rgb: NDArray) -> NDArray[np.uint8]:
    """Validate a home image: ``(480, 640, 3)`` uint8 RGB; raise InputError naming the fix otherwise."""
    arr = np.asarray(rgb)
    if arr.shape != IMAGE_SHAPE:
        raise InputError(f"expected an RGB image of shape {IMAGE_SHAPE}, got {arr.shape}; resize to 640x480")
    if arr.dtype != np.uint8:
        raise InputError(f"expected dtype uint8 (0-255), got {arr.dtype}")
    return arr


def segment_result(mask: NDArray[np.bool_], clamps: NDArray[np.bool_] | None = None, side: str = "unknown",
                   score: float = 1.0) -> SegmentResult:
    """A :class:`SegmentResult` of ``mask`` and ``clamps`` (None: none), its box computed."""
    box = (0, 0, 0, 0)
    if mask.any():
        box = tuple(int(v) for v in cv2.boundingRect(np.ascontiguousarray(mask).view(np.uint8)))
    return SegmentResult(mask, clamps if clamps is not None else np.zeros_like(mask), box, side, score)


def _gray(rgb: NDArray[np.uint8]) -> NDArray[np.uint8]:
    return cv2.cvtColor(check_image(rgb), cv2.COLOR_RGB2GRAY)


@dataclass(frozen=True)
class GlobalThresholdSegmenter:
    """Dark pixels below one fixed grey level (thesis' simple global threshold)."""

    threshold: float = 128.0

    def segment(self, rgb: NDArray[np.uint8]) -> SegmentResult:
        return segment_result(_gray(rgb) < self.threshold)


@dataclass(frozen=True)
class OtsuSegmenter:
    """Dark pixels below Otsu's threshold of the grey histogram."""

    def segment(self, rgb: NDArray[np.uint8]) -> SegmentResult:
        _, m = cv2.threshold(_gray(rgb), 0, 1, cv2.THRESH_BINARY_INV + cv2.THRESH_OTSU)
        return segment_result(m > 0)


@dataclass(frozen=True)
class AdaptiveThresholdSegmenter:
    """Pixels darker than their neighbourhood mean minus ``offset`` (cv2.adaptiveThreshold, mean)."""

    block: int = 101
    offset: float = 10.0

    def segment(self, rgb: NDArray[np.uint8]) -> SegmentResult:
        m = cv2.adaptiveThreshold(_gray(rgb), 1, cv2.ADAPTIVE_THRESH_MEAN_C, cv2.THRESH_BINARY_INV,
                                  self.block, self.offset)
        return segment_result(m > 0)


def canonical_mask(mask: NDArray[np.bool_], size: tuple[int, int] = (32, 64)) -> NDArray[np.float32]:
    """The mask turned so its oriented box stands upright with the wider end (the toe) up, ``(h, w)``.

    Rotations only, never a mirror, so left and right stay apart.
    """
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    if not contours:
        return np.zeros(size[::-1], np.float32)
    pts = np.concatenate(contours)  # the outline has the pixels' hull, at a fraction of the points
    (cx, cy), (w, h), angle = cv2.minAreaRect(pts)
    if w > h:  # make the long side vertical
        angle += 90.0
        w, h = h, w
    M = cv2.getRotationMatrix2D((cx, cy), angle, 1.0)
    M[:, 2] += np.array([w / 2 - cx, h / 2 - cy])
    upright = cv2.warpAffine(mask.astype(np.float32), M, (int(np.ceil(w)) + 1, int(np.ceil(h)) + 1))
    rows = upright.sum(axis=1)
    third = max(len(rows) // 3, 1)
    if (upright[:third] > 0.5).sum(axis=1).max(initial=0) < (upright[-third:] > 0.5).sum(axis=1).max(initial=0):
        upright = upright[::-1, ::-1]  # half turn: toe up
    return cv2.resize(np.ascontiguousarray(upright), size, interpolation=cv2.INTER_AREA)


#: Canonical mask size (width, height) the side classifier sees.
SIDE_INPUT = (48, 96)


class SideClassifier(nn.Module):
    """Left or right sole from its canonical mask ``(B, 1, 96, 48)``: logits ``(B, 2)`` (0 left, 1 right)."""

    def __init__(self) -> None:
        super().__init__()
        self.net = nn.Sequential(
            nn.Conv2d(1, 16, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(16, 32, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(32, 64, 3, padding=1), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(64, 64, 3, padding=1), nn.ReLU(), nn.AdaptiveAvgPool2d((4, 2)),
            nn.Flatten(), nn.Dropout(0.3), nn.Linear(512, 2),
        )

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


def network_input(rgb: NDArray[np.uint8]) -> NDArray[np.float32]:
    """``(3, 120, 160)`` float input: area-downsampled, standardised per image and channel."""
    return network_input_and_stats(rgb)[0]


def network_input_and_stats(rgb: NDArray[np.uint8]) -> tuple[NDArray[np.float32], NDArray[np.float32],
                                                              NDArray[np.float32]]:
    """:func:`network_input` and the ``(3,)`` channel mean and std [0-1] it standardised with."""
    small = cv2.resize(rgb, COARSE, interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0
    mean = small.mean(axis=(0, 1))
    std = small.std(axis=(0, 1)) + np.float32(1e-3)
    return np.ascontiguousarray(((small - mean) / std).transpose(2, 0, 1)), mean, std


#: Least step between the sole's and the surroundings' grey levels, in units of their 10-90 % spreads, for the
#: refinement to trust it. Plain renders step by 5 or more (val and test); workshop renders with shadows,
#: grain or a washed-out plate often by less, and there the refinement made the edge worse (val IoU
#: 86.3 % coarse against 79.0 % refined).
_MIN_LEVEL_CONTRAST = 2.0


def refine_boundary(gray: NDArray[np.uint8], sole: NDArray[np.bool_], clamps: NDArray[np.bool_],
                    reach_px: int = 8) -> NDArray[np.bool_]:
    """Exact sole pixels at full resolution around the network's coarse answer.

    Within ``reach_px`` of the coarse sole or clamps, a pixel is sole when it
    lies on the sole's side of the midpoint between this image's sole level
    (median of the confidently inner sole) and surroundings level (median
    outside that region): darker for a dark sole, lighter for a light one (and
    not in the network's clamps: the steel rings are light). The
    network says where the sole is (robust to clutter); the grey levels say
    exactly where its edge is (robust to lighting, since both levels come from
    the same image). Where the two levels do not step clearly apart
    (:data:`_MIN_LEVEL_CONTRAST`), the network's own edge is kept.
    """
    size = 2 * reach_px + 1
    region = cv2.dilate((sole | clamps).astype(np.uint8), np.ones((size, size), np.uint8)) > 0
    inner = cv2.erode(sole.astype(np.uint8), np.ones((9, 9), np.uint8)) > 0
    if not inner.any() or region.all():
        return sole.copy()
    inside, outside = gray[inner], gray[~region]
    sole_level, around = float(np.median(inside)), float(np.median(outside))
    spread = float(np.subtract(*np.percentile(inside, [90, 10])) + np.subtract(*np.percentile(outside, [90, 10])))
    if abs(sole_level - around) < _MIN_LEVEL_CONTRAST * (spread + 1.0):
        return sole.copy()  # no clear grey-level step (a textured or shadowed scene): keep the network's edge
    threshold = (sole_level + around) / 2.0
    if sole_level <= around:
        return region & (gray < threshold)
    return region & (gray > threshold) & ~clamps  # the steel rings are light too


class LearnedSegmenter:
    """U-Net at 160x120 (background / sole / clamp), edge by a second U-Net at 640x480, side from the mask shape.

    Args:
        weights: Segmenter weights (safetensors with its manifest); None: the shipped ones.
        side_weights: Side classifier weights; None: the shipped ones.
        refiner_weights: Edge refiner weights (:mod:`~deburr_env.perception.edge_refine`); None: the shipped ones.
        min_area_px: Smaller pieces of the mask are dropped (noise).
        refiner_box: The box the edge refiner runs on (:data:`~deburr_env.perception.edge_refine.REFINER_BOXES`):
            ``"tight"``, the band's own (a new input size per sole), or ``"fixed"``, grown to one of at most 20
            sizes, so that the memory PyTorch keeps per input size stays bounded.
    """

    def __init__(self, weights: str | Path | None = None, side_weights: str | Path | None = None,
                 refiner_weights: str | Path | None = None, min_area_px: int = 20, refiner_box: str = "tight") -> None:
        if refiner_box not in REFINER_BOXES:
            raise ConfigError(f"refiner_box must be one of {REFINER_BOXES}, got {refiner_box!r}")
        self.net = UNet(3, 3, SEGMENTER_WIDTHS)
        self.manifest = load_weights(self.net, weights or shipped_weights("segmenter.safetensors"))
        self.net = fused_for_inference(self.net)
        self.side_net = SideClassifier()
        self.side_manifest = load_weights(self.side_net, side_weights or shipped_weights("side_classifier.safetensors"))
        self.side_net.eval()
        self.refiner: UNet | None = UNet(5, 1, REFINER_WIDTHS)
        self.refiner_manifest = load_weights(self.refiner, refiner_weights or shipped_weights(
            "edge_refiner.safetensors"))
        self.refiner = fused_for_inference(self.refiner)
        self.min_area_px, self.refiner_box = min_area_px, refiner_box

    @classmethod
    def from_modules(cls, net: UNet, side_net: SideClassifier, refiner: UNet | None = None,
                     min_area_px: int = 20, refiner_box: str = "tight") -> "LearnedSegmenter":
        """Wrap networks already in memory (during training), skipping the weight files.

        Without a ``refiner`` the edge is found from the grey levels (:func:`refine_boundary`).
        """
        obj = cls.__new__(cls)
        obj.net, obj.side_net, obj.min_area_px, obj.refiner_box = net.eval(), side_net.eval(), min_area_px, refiner_box
        obj.refiner = refiner.eval() if refiner is not None else None
        obj.manifest = obj.side_manifest = obj.refiner_manifest = {}
        return obj

    @torch.no_grad()
    def coarse_probabilities(self, rgb: NDArray[np.uint8]) -> tuple[tuple[NDArray[np.float32], ...],
                                                                     NDArray[np.float32], NDArray[np.float32]]:
        """The coarse stage: the background, sole and clamp probabilities, each ``(480, 640)`` (upsampled),
        and the image's ``(3,)`` channel mean and std [0-1]."""
        x, mean, std = network_input_and_stats(check_image(rgb))
        prob = torch.softmax(self.net(torch.from_numpy(x)[None]), dim=1)[0].numpy()  # (3, 120, 160)
        full = cv2.resize(np.ascontiguousarray(prob.transpose(1, 2, 0)), (640, 480), interpolation=cv2.INTER_LINEAR)
        return tuple(cv2.split(full)), mean, std

    @torch.no_grad()
    def segment(self, rgb: NDArray[np.uint8]) -> SegmentResult:
        rgb = check_image(rgb)
        (p_back, p_sole, p_clamp), mean, std = self.coarse_probabilities(rgb)
        coarse = (p_sole > p_back) & (p_sole >= p_clamp)  # the argmax (ties to the lower class), without
        clamps = (p_clamp > p_sole) & (p_clamp > p_back)  # numpy's slow one over axis 0
        if self.refiner is not None:
            mask = refine_edge(self.refiner, rgb, mean, std, (p_sole, p_clamp), coarse, self.refiner_box)
        else:
            mask = refine_boundary(cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY), coarse, clamps)
        n, lab, stats, _ = cv2.connectedComponentsWithStats(mask.astype(np.uint8), connectivity=8)
        keep = np.zeros(n, bool)
        keep[1:] = stats[1:, cv2.CC_STAT_AREA] >= self.min_area_px
        if not keep[1:].all():  # most frames have no specks: skip the relabelling
            mask = keep[lab]
        side_logits = self.side_net(torch.from_numpy(canonical_mask(mask, SIDE_INPUT))[None, None])
        p_side = torch.softmax(side_logits, dim=1)[0].numpy()
        side = "right" if p_side[1] > 0.5 else "left"
        score = float(cv2.mean(p_sole, mask.view(np.uint8))[0] * p_side.max()) if mask.any() else 0.0
        return segment_result(mask, clamps, side, score)
