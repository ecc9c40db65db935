"""Perception stages (thesis chs. 3-4): segmentation, occlusion reconstruction, template matching, burrs.

Each stage works on its own: an RGB home image or masks in, masks out.
"""

from deburr_env._lazy import lazy_exports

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

__getattr__, __dir__ = lazy_exports(__name__, {
    "AdaptiveThresholdSegmenter": "segment",
    "BurrConfig": "burr_regions",
    "BurrDetection": "burr_regions",
    "BurrRegion": "burr_regions",
    "GlobalThresholdSegmenter": "segment",
    "LearnedSegmenter": "segment",
    "MatchConfig": "match",
    "MatchResult": "match",
    "OtsuSegmenter": "segment",
    "PerceptionPipeline": "pipeline",
    "PerceptionResult": "pipeline",
    "Reconstructor": "reconstruct",
    "SegmentResult": "segment",
    "Segmenter": "segment",
    "SimilarityPose": "template",
    "StageMasks": "pipeline",
    "Template": "template",
    "fit_nominal_template": "match",
    "identify_burrs": "burr_regions",
    "overlap_poa": "match",
})
