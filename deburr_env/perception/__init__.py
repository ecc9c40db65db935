"""Perception stages (thesis ch. 3): segmentation and occlusion reconstruction.

Each stage works on its own: an RGB home image in, masks out.
"""

from deburr_env.perception.reconstruct import Reconstructor
from deburr_env.perception.segment import (
    AdaptiveThresholdSegmenter,
    GlobalThresholdSegmenter,
    LearnedSegmenter,
    OtsuSegmenter,
    Segmenter,
    SegmentResult,
)

__all__ = [
    "AdaptiveThresholdSegmenter",
    "GlobalThresholdSegmenter",
    "LearnedSegmenter",
    "OtsuSegmenter",
    "Reconstructor",
    "SegmentResult",
    "Segmenter",
]
