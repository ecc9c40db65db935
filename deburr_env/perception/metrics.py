"""Mask scores shared by the stages and their evaluations."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["iou"]


def iou(a: NDArray[np.bool_], b: NDArray[np.bool_]) -> float:
    """Intersection over union of two masks (1 when both are empty)."""
    union = np.logical_or(a, b).sum()
    return float(np.logical_and(a, b).sum() / union) if union else 1.0
