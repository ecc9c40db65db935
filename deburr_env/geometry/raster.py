"""Raster masks of polygons in the sole frame, at any resolution."""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.exceptions import ConfigError

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["SoleRaster", "rasterize_polygons"]


@dataclass(frozen=True)
class SoleRaster:
    """A grid in the sole frame: cell (row i, col j) is centred at (x0 + (j + 0.5) res, y0 + (i + 0.5) res).

    Attributes:
        x0_mm: Left edge of column 0 [mm].
        y0_mm: Bottom edge of row 0 [mm] (row index grows with y).
        res_mm: Cell size [mm].
        shape: (rows, cols).
    """

    x0_mm: float
    y0_mm: float
    res_mm: float
    shape: tuple[int, int]

    @classmethod
    def around(cls, pts_mm: NDArray[np.float64], res_mm: float, pad_mm: float = 2.0) -> "SoleRaster":
        """The smallest grid of cell size ``res_mm`` covering ``pts_mm`` plus ``pad_mm``."""
        if not (np.isfinite(res_mm) and 0.01 <= res_mm <= 10.0):
            raise ConfigError(f"res_mm={res_mm} must be in [0.01, 10] mm")
        lo = pts_mm.min(axis=0) - pad_mm
        hi = pts_mm.max(axis=0) + pad_mm
        cols, rows = np.ceil((hi - lo) / res_mm).astype(int)
        return cls(float(lo[0]), float(lo[1]), float(res_mm), (int(rows), int(cols)))

    @property
    def cell_area_mm2(self) -> float:
        """Area of one cell [mm²]."""
        return self.res_mm**2


def rasterize_polygons(raster: SoleRaster, polygons_mm: list[NDArray[np.float64]]) -> NDArray[np.bool_]:
    """Boolean mask of the cells whose centres lie inside any of the polygons (sole frame, mm).

    Filled at 5x and sampled at cell centres (see ``sim.truth`` for why).
    """
    sup = 5
    rows, cols = raster.shape
    fine = np.zeros((rows * sup, cols * sup), np.uint8)
    for poly in polygons_mm:
        pts = ((poly - [raster.x0_mm, raster.y0_mm]) / raster.res_mm) * sup - 0.5
        cv2.fillPoly(fine, [np.round(pts * 16).astype(np.int32)], 1, lineType=cv2.LINE_8, shift=4)
    return fine[sup // 2 :: sup, sup // 2 :: sup].astype(bool)
