"""Burr identification (thesis §4.4): what lies between the burred mask and the fitted nominal one.

The thesis takes the XOR of the two filled masks and erodes it with a 5 px
square, keeping the eroded pixels. Erosion alone shrinks every burr by 2 px on
each side, detaches it from the contour it grows on and deletes burrs
narrower than 5 px (about 4 mm here), so the default is different:

* ``combine="difference"``: burred AND NOT nominal. A burr sticks out of the
  sole; pixels of the nominal mask the segmenter missed are not burrs.
* ``clean="open"`` with a 3 px square: erode, then dilate back inside the
  difference, so slivers thinner than the kernel go and burrs keep their full
  extent and touch the contour again.

Each connected component of at least ``min_area_px`` is one burr. Its root is
the stretch of the fitted nominal contour it touches: the contour points whose
short outward probes land on it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.polygon import outward_normals, polygon_area_mm2
from deburr_env.perception.template import fill_polygon_px

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["BurrConfig", "BurrDetection", "BurrRegion", "identify_burrs"]


@dataclass(frozen=True)
class BurrConfig:
    """How burrs are cut out of the two masks.

    Attributes:
        combine: ``"difference"`` (burred and not nominal) or ``"xor"`` (thesis).
        clean: ``"open"`` (erode, then dilate inside the raw burrs) or ``"erode"`` (thesis).
        kernel_px: Side of the square structuring element [px] (thesis: 5).
        min_area_px: Smallest component kept as a burr [px].
        probe_px: Outward probe distances that find a burr's root on the contour [px].
    """

    combine: Literal["difference", "xor"] = "difference"
    clean: Literal["extent", "open", "erode"] = "extent"
    kernel_px: int = 3
    min_extent_px: float = 1.9
    min_area_px: int = 10
    probe_px: tuple[float, ...] = (0.75, 1.5, 2.5, 3.5)

    def __post_init__(self) -> None:
        if self.combine not in ("difference", "xor"):
            raise ConfigError(f"combine must be 'difference' or 'xor', got {self.combine!r}")
        if self.clean not in ("extent", "open", "erode"):
            raise ConfigError(f"clean must be 'extent', 'open' or 'erode', got {self.clean!r}")
        if self.min_extent_px <= 0:
            raise ConfigError(f"min_extent_px must be positive, got {self.min_extent_px}")
        if self.kernel_px < 1:
            raise ConfigError(f"kernel_px must be >= 1, got {self.kernel_px}")
        if self.min_area_px < 1:
            raise ConfigError(f"min_area_px must be >= 1, got {self.min_area_px}")
        if not self.probe_px or min(self.probe_px) <= 0:
            raise ConfigError(f"probe_px must be positive distances, got {self.probe_px}")

    @classmethod
    def thesis(cls) -> "BurrConfig":
        """The thesis' recipe: XOR, erosion with a 5 px square."""
        return cls(combine="xor", clean="erode", kernel_px=5)


@dataclass(frozen=True)
class BurrRegion:
    """One identified burr.

    Attributes:
        label: Its value in :attr:`BurrDetection.labels` (1-based).
        area_px: Pixels.
        root_idx: Indices into the fitted contour of its root, in contour order
            (clockwise seen from above); empty when it touches no contour point.
        root_px: ``(M, 2)`` the root's contour points [px].
    """

    label: int
    area_px: int
    root_idx: NDArray[np.int64]
    root_px: NDArray[np.float64]


@dataclass(frozen=True)
class BurrDetection:
    """All burrs of one image.

    Attributes:
        nominal_mask: ``(H, W)`` bool, the filled fitted nominal contour.
        burr_mask: ``(H, W)`` bool, every kept burr.
        labels: ``(H, W)`` int32, 0 = none, ``k`` = :attr:`burrs` ``[k - 1]``.
        burrs: The burrs, largest first.
    """

    nominal_mask: NDArray[np.bool_]
    burr_mask: NDArray[np.bool_]
    labels: NDArray[np.int32]
    burrs: tuple[BurrRegion, ...]


def _root_runs(hit: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Indices of the longest circular run of True in ``hit``, in order (wrapping through 0)."""
    n = len(hit)
    if hit.all():
        return np.arange(n)
    start = int(np.argmin(hit))  # a False: unroll the circle there
    rolled = np.roll(hit, -start)
    edges = np.flatnonzero(np.diff(np.r_[0, rolled.astype(np.int8), 0]))
    runs = edges.reshape(-1, 2)
    a, b = runs[int(np.argmax(runs[:, 1] - runs[:, 0]))]
    return (np.arange(a, b) + start) % n


def identify_burrs(burred_mask: NDArray[np.bool_], contour_px: NDArray[np.float64],
                   config: BurrConfig | None = None, *, bottom_px: NDArray[np.float64] | None = None,
                   occluder: NDArray[np.bool_] | None = None) -> BurrDetection:
    """Burrs between ``burred_mask`` ``(H, W)`` bool and the fitted nominal ``contour_px`` ``(N, 2)`` [px].

    Args:
        burred_mask: The sole with burrs, un-occluded (reconstructed).
        contour_px: Fitted nominal contour in continuous pixel coordinates, in
            either orientation (:func:`~deburr_env.perception.match.fit_nominal_template`
            returns it clockwise seen from above, the direction of the cut).
        config: How to combine and clean the masks.
        bottom_px: The sole's bottom-face contour, when it peeks out of the top
            face's (perspective); the nominal silhouette is the union of both.
        occluder: What hid parts of the sole (the segmented clamps). The mask
            there was invented by the reconstruction, so a burr must reach far
            enough out where the camera saw it; hidden parts of a seen burr stay.
    """
    cfg = config or BurrConfig()
    burred = np.ascontiguousarray(burred_mask).view(np.uint8)
    if burred.ndim != 2:
        raise ConfigError(f"burred_mask must be (H, W) bool, got shape {burred.shape}")
    nominal = np.zeros_like(burred)
    fill_polygon_px(nominal, contour_px)
    if bottom_px is not None:
        fill_polygon_px(nominal, bottom_px)
    raw = cv2.bitwise_xor(burred, nominal) if cfg.combine == "xor" else cv2.bitwise_and(burred, 1 - nominal)
    seen = raw
    if occluder is not None:
        hidden = cv2.dilate(np.ascontiguousarray(occluder).view(np.uint8), np.ones((5, 5), np.uint8))
        seen = cv2.bitwise_and(raw, 1 - hidden)
    if cfg.clean == "extent":
        n, comp, stats, _ = cv2.connectedComponentsWithStats(raw, connectivity=4)
        # How far each component reaches out of the nominal mask: slivers left by a
        # sub-pixel fit reach one pixel, a burr at least two.
        reach = cv2.distanceTransform(1 - nominal, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        far = np.zeros(n, np.float32)
        np.maximum.at(far, comp[seen > 0], reach[seen > 0])
        ok = far[1:] >= cfg.min_extent_px
    else:
        kernel = np.ones((cfg.kernel_px, cfg.kernel_px), np.uint8)
        clean = cv2.erode(seen, kernel)
        if cfg.clean == "open":
            clean = cv2.bitwise_and(cv2.dilate(clean, kernel), raw)
        n, comp, stats, _ = cv2.connectedComponentsWithStats(clean, connectivity=8)
        ok = np.ones(n - 1, bool)
    areas = stats[1:, cv2.CC_STAT_AREA]
    keep = np.flatnonzero(ok & (areas >= cfg.min_area_px)) + 1
    keep = keep[np.argsort(-areas[keep - 1], kind="stable")]
    relabel = np.zeros(n, np.int32)
    relabel[keep] = np.arange(1, len(keep) + 1)
    labels = relabel[comp]
    # Probe outward from every contour point; the first burr hit owns that point.
    normals = outward_normals(contour_px) * (1.0 if polygon_area_mm2(contour_px) > 0 else -1.0)
    h, w = labels.shape
    owner = np.zeros(len(contour_px), np.int32)
    for d in cfg.probe_px:
        p = contour_px + d * normals
        c = np.clip(np.floor(p[:, 0]).astype(np.int64), 0, w - 1)
        r = np.clip(np.floor(p[:, 1]).astype(np.int64), 0, h - 1)
        owner = np.where(owner == 0, labels[r, c], owner)
    burrs = []
    for k in range(1, len(keep) + 1):
        hit = owner == k
        idx = _root_runs(hit) if hit.any() else np.zeros(0, np.int64)
        burrs.append(BurrRegion(k, int(areas[keep[k - 1] - 1]), idx, contour_px[idx]))
    return BurrDetection(nominal > 0, labels > 0, labels, tuple(burrs))

