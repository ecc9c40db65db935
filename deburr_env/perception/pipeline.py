"""The perception chain of one home image: segment, reconstruct, match the template, identify burrs."""

from __future__ import annotations

from dataclasses import dataclass, replace
from time import perf_counter
from typing import Callable

from deburr_env.perception.burr_regions import BurrConfig, BurrDetection, identify_burrs
from deburr_env.perception.clamp_rings import RingView, with_fitted_rings
from deburr_env.perception.match import MatchConfig, MatchResult, SideWall, fit_nominal_template
from deburr_env.perception.reconstruct import Reconstructor
from deburr_env.perception.segment import LearnedSegmenter, Segmenter, SegmentResult
from deburr_env.perception.template import Template

import numpy as np
from numpy.typing import NDArray

__all__ = ["PerceptionPipeline", "PerceptionResult", "StageMasks"]


@dataclass(frozen=True)
class StageMasks:
    """The masks of one home view, stage by stage (all ``(H, W)`` bool), and the fit's POA.

    The same type holds what perception produced and what the simulator knows
    (``SoleDeburrEnv.perception`` and ``SoleDeburrEnv.truth``).

    Attributes:
        sole_mask: The sole with burrs as seen (clamps hide parts).
        clamps_mask: The clamps.
        reconstructed_mask: The sole with burrs, occlusions filled.
        nominal_mask: The nominal (fitted, or true) silhouette.
        burr_mask: The burrs.
        poa: POA of the nominal inside the reconstructed mask, in [0, 1] (1 for the truth).
    """

    sole_mask: NDArray[np.bool_]
    clamps_mask: NDArray[np.bool_]
    reconstructed_mask: NDArray[np.bool_]
    nominal_mask: NDArray[np.bool_]
    burr_mask: NDArray[np.bool_]
    poa: float


@dataclass(frozen=True)
class PerceptionResult(StageMasks):
    """What each stage produced: the :class:`StageMasks` and the stages' own results.

    Attributes:
        side: Sole side from the classifier.
        match: The fitted template.
        detection: The identified burrs.
        seconds: Wall time per stage [s].
    """

    side: str = ""
    match: MatchResult | None = None
    detection: BurrDetection | None = None
    seconds: dict | None = None


class PerceptionPipeline:
    """Perception I and II in a row; every stage is swappable.

    Args:
        segmenter: Defaults to the shipped :class:`LearnedSegmenter`.
        reconstructor: Defaults to the occlusion-aware :class:`Reconstructor`.
        match_config: Template fit settings (depth ratio and scale are set per call).
        burr_config: Burr identification settings.
    """

    def __init__(self, segmenter: Segmenter | None = None, reconstructor: Reconstructor | None = None,
                 match_config: MatchConfig | None = None, burr_config: BurrConfig | None = None) -> None:
        self.segmenter = segmenter or LearnedSegmenter()
        self.reconstructor = reconstructor or Reconstructor("aware")
        self.match_config = match_config or MatchConfig()
        self.burr_config = burr_config or BurrConfig()

    def run(self, rgb: NDArray[np.uint8], template: Template, *, depth_ratio: float = 1.0,
            scale_px: float | None = None, principal_point: tuple[float, float] = (320.0, 240.0),
            side_wall: SideWall | None = None,
            sole_check: Callable[[SegmentResult, NDArray[np.bool_]], None] | None = None,
            ring_view: RingView | None = None) -> PerceptionResult:
        """Run every stage on a home image; ``depth_ratio``, ``scale_px`` and ``side_wall`` as in
        :class:`MatchConfig` (``side_wall`` None: the pipeline's ``match_config``'s).

        ``sole_check(segmentation, reconstructed_mask)``, when given, runs before the template fit and
        may raise to refuse an image that shows no sole (or one out of view). With ``ring_view`` the
        clamps the segmenter saw are fitted by their known shape (:mod:`~deburr_env.perception.clamp_rings`):
        their drawn rings leave the sole's mask and stand for those clamps.
        """
        t = [perf_counter()]
        seg = self.segmenter.segment(rgb)
        if ring_view is not None:
            seg = with_fitted_rings(seg, rgb, ring_view)
        t.append(perf_counter())
        if self.reconstructor.variant == "aware":
            full = self.reconstructor.reconstruct(seg.mask, seg.clamps)
        else:
            full = self.reconstructor.reconstruct(seg.mask)
        if sole_check is not None:
            sole_check(seg, full)
        t.append(perf_counter())
        cfg = self.match_config
        if cfg.method == "sdf":
            cfg = replace(cfg, depth_ratio=depth_ratio, scale_px=scale_px, principal_point=principal_point,
                          side_wall=cfg.side_wall if side_wall is None else side_wall)
        match = fit_nominal_template(full, template, cfg)
        t.append(perf_counter())
        det = identify_burrs(full, match.contour_px, self.burr_config,
                             bottom_px=match.bottom_px if cfg.method == "sdf" else None, occluder=seg.clamps)
        t.append(perf_counter())
        names = ("segment", "reconstruct", "match", "burrs")
        return PerceptionResult(seg.mask, seg.clamps, full, det.nominal_mask, det.burr_mask, match.poa, seg.side,
                                match, det, {n: t[i + 1] - t[i] for i, n in enumerate(names)})
