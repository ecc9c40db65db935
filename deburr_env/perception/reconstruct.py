"""Occlusion reconstruction (thesis §3.4): Pix2Pix fills what the clamps hide in the sole mask.

Two variants share one generator architecture (U-Net at 320x240):

- ``thesis``: the mask alone in, the whole mask out. The thesis' network
  failed on real segmenter output because it "repaired" ragged edges
  everywhere, not only under the clamps.
- ``aware``: the mask and the occluder mask in; only occluded pixels may
  change: ``out = visible | (prediction & occluder)``. The occluders are the
  clamps the segmenter finds or, in training, drawn circles.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from deburr_env.exceptions import ConfigError, InputError
from deburr_env.perception.models.unet import UNet, fused_for_inference
from deburr_env.perception.weights import load_weights, shipped_weights

import cv2
import numpy as np
import torch
from numpy.typing import NDArray

__all__ = ["GENERATOR_WIDTHS", "Reconstructor", "circle_occlusions", "generator_input"]

Variant = Literal["thesis", "aware"]
GENERATOR_WIDTHS = (8, 16, 32, 64)
HALF = (320, 240)  # (width, height) the generator sees


def generator_input(visible: NDArray[np.bool_], occluder: NDArray[np.bool_] | None) -> NDArray[np.float32]:
    """``(C, 240, 320)`` input: the visible mask, and the occluder mask for the aware variant."""
    chans = [visible] if occluder is None else [visible, occluder]
    return np.stack([cv2.resize(c.astype(np.float32), HALF, interpolation=cv2.INTER_AREA) for c in chans])


def circle_occlusions(full: NDArray[np.bool_], rng: np.random.Generator, n: int = 10,
                      radius_px: tuple[int, int] = (10, 30)) -> NDArray[np.bool_]:
    """The thesis' training occluders: ``n`` discs of random radius centred on random contour points."""
    contours, _ = cv2.findContours(full.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    occ = np.zeros(full.shape, np.uint8)
    if not contours:
        return occ.astype(bool)
    pts = np.vstack([c[:, 0, :] for c in contours])
    for i in rng.integers(0, len(pts), n):
        cv2.circle(occ, (int(pts[i, 0]), int(pts[i, 1])), int(rng.integers(radius_px[0], radius_px[1] + 1)), 1, -1)
    return occ.astype(bool)


class Reconstructor:
    """Fill the clamp occlusions of a sole mask.

    Args:
        variant: ``"aware"`` (default) or ``"thesis"``.
        weights: Generator weights; None: the shipped ``reconstruct_<variant>.safetensors``.
        occluder_dilation_px: Growth of the occluder mask before use (aware only); 0 measured best,
            since the segmented clamps, upsampled from 160x120, already cover the rings.
    """

    def __init__(self, variant: Variant = "aware", weights: str | Path | None = None,
                 occluder_dilation_px: int = 0) -> None:
        if variant not in ("aware", "thesis"):
            raise ConfigError(f"variant must be 'aware' or 'thesis', got {variant!r}")
        self.variant = variant
        self.net = UNet(2 if variant == "aware" else 1, 1, GENERATOR_WIDTHS, dropout=0.5)
        self.manifest = load_weights(self.net, weights or shipped_weights(f"reconstruct_{variant}.safetensors"))
        self.net = fused_for_inference(self.net)
        self.dilation = occluder_dilation_px

    @classmethod
    def from_module(cls, net: UNet, variant: Variant, occluder_dilation_px: int = 0) -> "Reconstructor":
        """Wrap a generator already in memory (during training)."""
        obj = cls.__new__(cls)
        obj.variant, obj.net, obj.manifest, obj.dilation = variant, net.eval(), {}, occluder_dilation_px
        return obj

    @torch.no_grad()
    def reconstruct(self, visible: NDArray[np.bool_], occluder: NDArray[np.bool_] | None = None) -> NDArray:
        """The un-occluded sole mask ``(480, 640)`` bool from the visible one (and the occluders)."""
        visible = np.asarray(visible, dtype=bool)
        if visible.shape != (480, 640):
            raise InputError(f"expected a (480, 640) mask, got {visible.shape}")
        occ = None
        if self.variant == "aware":
            if occluder is None:
                raise InputError("the aware variant needs the occluder mask (e.g. the segmented clamps)")
            occ = np.asarray(occluder, dtype=bool)
            if self.dilation:
                k = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * self.dilation + 1,) * 2)
                occ = cv2.dilate(occ.astype(np.uint8), k) > 0
        x = torch.from_numpy(generator_input(visible, occ))[None]
        prob = torch.sigmoid(self.net(x))[0, 0].numpy()
        pred = cv2.resize(prob, (640, 480), interpolation=cv2.INTER_LINEAR) > 0.5
        if self.variant == "aware":
            return visible | (pred & occ)
        return pred
