"""The pose network: keypoint heat-maps with integral regression, and a coarse rotation head.

Why not EfficientPose (the thesis' network): its EfficientNet backbone and BiFPN need a GPU to
train, and it regresses the rotation directly (axis-angle), which the 6-D representation
study of Zhou et al. (CVPR 2019) shows is discontinuous. Here, sized for a 2-core CPU:

- **Locator** (``HeatmapNet(1)``) on the whole image at 160 x 120: where the tool is (the
  projection of its centre), so that the pose network sees the tool large.
- **Pose network** (``HeatmapNet(7, rotation=True)``) on a 256 px window around it, at 128 px:
  heat-maps of the seven keypoints of :mod:`~deburr_env.lfd.hand_tool` at stride 2, read out
  by a soft-argmax (integral regression, Sun et al., ECCV 2018: sub-pixel, differentiable),
  and a rotation in the camera frame in the continuous 6-D representation (two columns,
  Gram-Schmidt). The keypoints give the pose by PnP; the rotation only picks between the two
  poses a planar keypoint set allows and seeds the refinement (:mod:`~deburr_env.lfd.pose_estimate`).

Both are a strided stem to stride 4, three dilated residual blocks (receptive field over the
whole crop), and a decoder back to stride 2 with a skip from the stem.
"""

from __future__ import annotations

import torch
from torch import nn
from torch.nn import functional as F

__all__ = ["HeatmapNet", "rotation_from_6d", "soft_argmax"]


def _conv(c_in: int, c_out: int, stride: int = 1, dilation: int = 1) -> nn.Sequential:
    return nn.Sequential(nn.Conv2d(c_in, c_out, 3, stride, padding=dilation, dilation=dilation, bias=False),
                         nn.BatchNorm2d(c_out), nn.ReLU(inplace=True))


class _Residual(nn.Module):
    def __init__(self, c: int, dilation: int) -> None:
        super().__init__()
        self.body = nn.Sequential(_conv(c, c, dilation=dilation),
                                  nn.Conv2d(c, c, 3, padding=dilation, dilation=dilation, bias=False),
                                  nn.BatchNorm2d(c))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return F.relu(x + self.body(x))


def soft_argmax(logits: torch.Tensor) -> torch.Tensor:
    """Expected (x, y) position [px of the map] of each heat-map, ``(B, K, H, W) -> (B, K, 2)``."""
    b, k, h, w = logits.shape
    p = torch.softmax(logits.reshape(b, k, h * w), dim=-1).reshape(b, k, h, w)
    xs = torch.arange(w, dtype=logits.dtype, device=logits.device)
    ys = torch.arange(h, dtype=logits.dtype, device=logits.device)
    return torch.stack([(p.sum(2) * xs).sum(-1), (p.sum(3) * ys).sum(-1)], dim=-1)


def rotation_from_6d(x: torch.Tensor) -> torch.Tensor:
    """Rotation matrices ``(B, 3, 3)`` from the 6-D representation ``(B, 6)`` (Zhou et al. 2019), columns b1 b2 b3."""
    a1, a2 = x[:, :3], x[:, 3:]
    b1 = F.normalize(a1, dim=-1)
    b2 = F.normalize(a2 - (b1 * a2).sum(-1, keepdim=True) * b1, dim=-1)
    return torch.stack([b1, b2, torch.cross(b1, b2, dim=-1)], dim=-1)


class HeatmapNet(nn.Module):
    """Keypoint heat-maps at stride 2 (and a 6-D rotation when ``rotation``).

    ``forward(images)`` takes ``(B, 3, H, W)`` floats in [0, 1] and returns the keypoints
    ``(B, K, 2)`` in input pixels (x right, y down, pixel centres at integers), the heat-map
    logits, and the rotation ``(B, 3, 3)`` (or None).
    """

    STRIDE = 2

    def __init__(self, n_keypoints: int, rotation: bool = False, width: int = 32) -> None:
        super().__init__()
        c1 = width // 2
        self.n_keypoints, self.width, self.has_rotation = n_keypoints, width, rotation
        self.stem1 = _conv(3, c1, stride=2)
        self.stem2 = _conv(c1, width, stride=2)
        self.blocks = nn.Sequential(*[_Residual(width, d) for d in (1, 2, 4)])
        self.reduce = nn.Conv2d(width, c1, 1)  # the decoder runs at stride 2 on few channels
        self.decode = _conv(2 * c1, c1)
        self.heads = nn.Conv2d(c1, n_keypoints, 1)
        self.rotation = nn.Sequential(_conv(width, 64, stride=2), _conv(64, 64, stride=2), nn.AdaptiveAvgPool2d(1),
                                      nn.Flatten(), nn.Linear(64, 6)) if rotation else None
        self.register_buffer("mean", torch.tensor([0.45, 0.45, 0.45]).view(1, 3, 1, 1))

    def forward(self, images: torch.Tensor):
        x = images - self.mean
        s1 = self.stem1(x)
        f = self.blocks(self.stem2(s1))
        up = F.interpolate(self.reduce(f), size=s1.shape[-2:], mode="bilinear", align_corners=False)
        logits = self.heads(self.decode(torch.cat([up, s1], dim=1)))
        keypoints = (soft_argmax(logits) + 0.5) * self.STRIDE - 0.5
        rotation = rotation_from_6d(self.rotation(f)) if self.rotation is not None else None
        return keypoints, logits, rotation
