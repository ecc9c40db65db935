"""The segmenter's second stage: the sole's exact edge at full resolution (640 x 480).

The U-Net of :mod:`~deburr_env.perception.segment` sees the image at 160 x 120, so its edge is
good to a few full-resolution pixels: enough to find the sole among clutter, not for an IoU of
99 % (a sole of 45 000 px with a 1 000 px outline loses 2 % for each pixel of edge error). The
refiner is a small U-Net that runs at full resolution on the box around the coarse sole. It
reads the colour image and the coarse class probabilities, and decides every pixel within
:data:`REFINE_REACH_PX` of the coarse sole; outside that band nothing becomes sole.

Input channels: the image's RGB standardised per channel (the statistics of the whole image,
as the coarse stage's), then the coarse sole and clamp probabilities, bilinearly upsampled.

The box it runs on (``box``):

- ``"tight"``: the band's own box, widened to multiples of 4 px. Every sole gives a new input size,
  and PyTorch's oneDNN backend keeps the primitives it builds for each size (up to 1 024 of them):
  a pipeline env's resident memory grows by about 90 MiB over 200 resets.
- ``"fixed"``: that box grown, about its centre and inside the image, to a multiple of
  :data:`FIXED_BOX_STEP_PX` in each direction (the image's own width or height where it reaches it),
  so the refiner sees at most 20 sizes. The grown box holds the image itself, not padding, so the
  band's pixels see more of their surroundings, as the refiner's training crops (squares cut from
  whole images) did; its answers differ from ``"tight"``'s only near the tight box's edge.
"""

from __future__ import annotations

from collections.abc import Sequence

from deburr_env.exceptions import ConfigError
from deburr_env.perception.models.unet import UNet

import cv2
import numpy as np
import torch
from numpy.typing import NDArray

__all__ = ["FIXED_BOX_STEP_PX", "REFINER_BOXES", "REFINER_WIDTHS", "REFINE_REACH_PX", "refine_edge",
           "refiner_input"]

#: U-Net widths of the refiner: three levels (full, half, quarter resolution), so its receptive
#: field (about 40 px) spans the band it decides, and it costs about 15 ms on the sole's box.
REFINER_WIDTHS = (8, 16, 32)
#: How far from the coarse sole [px, full resolution] the refiner may add sole: the coarse edge
#: is within 2-3 coarse pixels (4 full-resolution pixels each) of the truth.
REFINE_REACH_PX = 12
_ALIGN = 4  # the refiner halves its input twice
#: Step of the ``"fixed"`` boxes' sides [px]: 640 x 480 then holds 5 widths and 4 heights.
FIXED_BOX_STEP_PX = 128
#: The boxes :func:`refine_edge` may run the refiner on (module docstring).
REFINER_BOXES = ("tight", "fixed")


def refiner_input(rgb: NDArray[np.uint8], mean: NDArray[np.float32], std: NDArray[np.float32],
                  prob: Sequence[NDArray[np.float32]], box: tuple[int, int, int, int]) -> NDArray[np.float32]:
    """The refiner's ``(5, h, w)`` input on ``box`` = ``(x0, y0, x1, y1)`` [px] of the full image.

    Args:
        rgb: ``(480, 640, 3)`` uint8 image.
        mean, std: ``(3,)`` per-channel statistics of the image in [0, 1].
        prob: The coarse sole and clamp probabilities at full resolution, ``(480, 640)`` each.
    """
    x0, y0, x1, y1 = box
    crop = (rgb[y0:y1, x0:x1].astype(np.float32) * np.float32(1.0 / 255.0) - mean) / std
    return np.concatenate([crop.transpose(2, 0, 1), np.stack([p[y0:y1, x0:x1] for p in prob])], axis=0)


def _reach(coarse: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Pixels within :data:`REFINE_REACH_PX` of ``coarse`` (a disc's dilation), dilated on the box around it only."""
    region = np.zeros_like(coarse)
    if not coarse.any():
        return region
    r = REFINE_REACH_PX
    x, y, w, h = cv2.boundingRect(coarse.view(np.uint8))
    H, W = coarse.shape
    x0, y0, x1, y1 = max(x - r, 0), max(y - r, 0), min(x + w + r, W), min(y + h + r, H)
    disc = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * r + 1, 2 * r + 1))
    # Zeros beyond the image's border, as cv2.dilate's default border (the image's own, no larger) reads them.
    region[y0:y1, x0:x1] = cv2.dilate(coarse[y0:y1, x0:x1].view(np.uint8), disc, borderType=cv2.BORDER_CONSTANT,
                                      borderValue=0) > 0
    return region


def _band_box(region: NDArray[np.bool_]) -> tuple[int, int, int, int] | None:
    """``(x0, y0, x1, y1)`` [px] around ``region``, widened to multiples of 4 inside the image; None if empty."""
    if not region.any():
        return None
    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(region).view(np.uint8))
    H, W = region.shape
    x1 = min(-(-(x + w) // _ALIGN) * _ALIGN, W // _ALIGN * _ALIGN)
    y1 = min(-(-(y + h) // _ALIGN) * _ALIGN, H // _ALIGN * _ALIGN)
    return x // _ALIGN * _ALIGN, y // _ALIGN * _ALIGN, x1, y1


def _fixed_box(box: tuple[int, int, int, int], width: int, height: int) -> tuple[int, int, int, int]:
    """``box`` grown about its centre to sides of a multiple of :data:`FIXED_BOX_STEP_PX` (or the image's own side),
    shifted inside the ``width`` x ``height`` image; its corners stay on multiples of 4."""
    out = []
    for lo, hi, size in ((box[0], box[2], width), (box[1], box[3], height)):
        side = min(-(-(hi - lo) // FIXED_BOX_STEP_PX) * FIXED_BOX_STEP_PX, size // _ALIGN * _ALIGN)
        start = min(max((lo + hi - side) // 2 // _ALIGN * _ALIGN, 0), size // _ALIGN * _ALIGN - side)
        out.append((start, start + side))
    (x0, x1), (y0, y1) = out
    return x0, y0, x1, y1


@torch.no_grad()
def refine_edge(refiner: UNet, rgb: NDArray[np.uint8], mean: NDArray[np.float32], std: NDArray[np.float32],
                prob: Sequence[NDArray[np.float32]], coarse: NDArray[np.bool_], box: str = "tight"
                ) -> NDArray[np.bool_]:
    """The sole ``(480, 640)`` bool at full resolution: the refiner's answer within reach of ``coarse``.

    Args:
        refiner: ``UNet(5, 1, REFINER_WIDTHS)`` in eval mode.
        rgb, mean, std, prob: As :func:`refiner_input` takes them (``prob`` over the whole image).
        coarse: ``(480, 640)`` bool, the coarse stage's sole.
        box: The box the refiner runs on, one of :data:`REFINER_BOXES` (module docstring).
    """
    if box not in REFINER_BOXES:
        raise ConfigError(f"the refiner's box must be one of {REFINER_BOXES}, got {box!r}")
    mask = np.zeros_like(coarse)
    region = _reach(coarse)
    tight = _band_box(region)
    if tight is None:
        return mask
    x0, y0, x1, y1 = tight if box == "tight" else _fixed_box(tight, coarse.shape[1], coarse.shape[0])
    x = torch.from_numpy(refiner_input(rgb, mean, std, prob, (x0, y0, x1, y1)))[None]
    mask[y0:y1, x0:x1] = (refiner(x)[0, 0] > 0).numpy() & region[y0:y1, x0:x1]
    return mask
