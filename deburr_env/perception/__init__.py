"""Perception stages (thesis chs. 3-4): segmentation, occlusion reconstruction, template matching, burrs.

Each stage works on its own: an RGB home image or masks in, masks out.
"""

from deburr_env.perception.burr_regions import BurrConfig, BurrDetection, BurrRegion, identify_burrs
from deburr_env.perception.match import MatchConfig, MatchResult, fit_nominal_template, overlap_poa
from deburr_env.perception.pipeline import PerceptionPipeline, PerceptionResult, StageMasks
from deburr_env.perception.reconstruct import Reconstructor
from deburr_env.perception.segment import (
    AdaptiveThresholdSegmenter,
    GlobalThresholdSegmenter,
    LearnedSegmenter,
    OtsuSegmenter,
    Segmenter,
    SegmentResult,
)
from deburr_env.perception.template import SimilarityPose, Template

__all__ = [
    "AdaptiveThresholdSegmenter",
    "BurrConfig",
    "BurrDetection",
    "BurrRegion",
    "GlobalThresholdSegmenter",
    "LearnedSegmenter",
    "MatchConfig",
    "MatchResult",
    "OtsuSegmenter",
    "PerceptionPipeline",
    "PerceptionResult",
    "Reconstructor",
    "SegmentResult",
    "Segmenter",
    "SimilarityPose",
    "StageMasks",
    "Template",
    "fit_nominal_template",
    "identify_burrs",
    "overlap_poa",
]
