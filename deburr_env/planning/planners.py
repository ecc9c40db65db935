"""Planners: from what the cell knows at reset to a :class:`~deburr_env.planning.toolpath.ToolPath`.

A planner gets a :class:`PlanningContext` (the scene and its calibration, the
sole's CAD data, the tool's start pose, the planner settings) and returns a
:class:`PlanResult`: the path and what its perception produced. The built-in
planners are the two perception modes of ``SoleDeburr-v0``:

* :class:`OraclePlanner` reads the simulator's truth (true outline, roots, clamps);
* :class:`PipelinePlanner` renders the home image and runs every stage
  (segment, reconstruct, match, identify), each swappable.

Anything with a ``plan(context) -> PlanResult`` method is a planner.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Any, Callable, Protocol

from deburr_env.geometry.workpiece import Workpiece
from deburr_env.planning.clockwise import CutTargets, PlannerConfig, plan_clockwise_path
from deburr_env.planning.targets import (
    CLAMP_CLEARANCE_M,
    keep_out_from_mask,
    targets_as_seen,
    targets_from_detection,
    targets_from_workpiece,
)
from deburr_env.planning.toolpath import ToolPath
from deburr_env.sim.camera import CameraIntrinsics, depth_ratio
from deburr_env.sim.cell import CellLayout
from deburr_env.sim.scene import Scene

import numpy as np
from numpy.typing import NDArray

__all__ = ["OraclePlanner", "PipelinePlanner", "PlanResult", "Planner", "PlanningContext", "targets_from_image"]


@dataclass(frozen=True)
class PlanningContext:
    """What a planner may use at reset.

    Attributes:
        scene: The cell, with the sole in place and the arm at home (render with it).
        workpiece: The sole. Its ``nominal_mm`` is the CAD outline any planner may use;
            its burrs are simulator truth, for oracles only.
        T_world_sole: True pose of the sole [m] (truth: oracles only).
        keep_out_truth: True clamp keep-out circles ``(x, y, r)`` [m] (truth: oracles only).
        z_top: Height of the sole's top face [m] (fixture + CAD thickness).
        z_cut: Height of the parting line [m] (fixture + CAD).
        T_base_tcp_start: Tool pose at home [m].
        config: Planner settings (speed, control period, wrist window).
        rng: Random generator of this episode (sensor noise).
        keep_out_margin_m: Extra room the tool must keep from every clamp, beyond the planner's
            own clearance [m]; the env widens it when the path check finds the tool touching a clamp.
        T_world_cam: The home camera pose the cell believes (its hand-eye calibration) [m]; None: the
            scene's (no calibration error). Read images with it.
        intrinsics: The camera intrinsics the cell believes; None: the scene's.
        plate_z: The fixture top the cell believes [m]; None: the scene's.
        cad_mm: The sole's CAD outline [mm]; None: ``workpiece.nominal_mm`` (the moulded sole is its CAD).
        seen: For oracles under calibration errors: ``seen(points, z)`` maps true points ``(N, 3)`` [m] to
            where a perfect reading of the home image puts them on the plane ``z``; None: no errors.
        same_view: The cell and the camera are as they were at this planner's previous plan (a re-plan
            with wider keep-out zones): a planner may reuse what it saw then instead of looking again.
        side_wall: How a perceiving planner reads the mask's edge where the sole's side wall shows
            (:attr:`~deburr_env.perception.match.MatchConfig.side_wall`); None: its own setting.
        refiner_box: The box the shipped segmenter's edge refiner runs on, ``"tight"`` or ``"fixed"``
            (:class:`~deburr_env.perception.segment.LearnedSegmenter`); None: the planner's own setting.
        fit_rings: Whether a perceiving planner fits the ring clamps by their known shape
            (:mod:`~deburr_env.perception.clamp_rings`); None: its own setting.
    """

    scene: Scene
    workpiece: Workpiece
    T_world_sole: NDArray[np.float64]
    keep_out_truth: tuple[tuple[float, float, float], ...]
    z_top: float
    z_cut: float
    T_base_tcp_start: NDArray[np.float64]
    config: PlannerConfig
    rng: np.random.Generator
    keep_out_margin_m: float = 0.0
    T_world_cam: NDArray[np.float64] | None = None
    intrinsics: CameraIntrinsics | None = None
    plate_z: float | None = None
    cad_mm: NDArray[np.float64] | None = None
    seen: Callable[[NDArray[np.float64], float], NDArray[np.float64]] | None = None
    same_view: bool = False
    side_wall: str | None = None
    refiner_box: str | None = None
    fit_rings: bool | None = None

    def camera(self) -> tuple[NDArray[np.float64], CameraIntrinsics, float]:
        """The calibration the cell believes: home camera pose [m], intrinsics, fixture top [m]."""
        sc = self.scene
        return (sc.T_world_cam_home if self.T_world_cam is None else self.T_world_cam,
                sc.config.intrinsics if self.intrinsics is None else self.intrinsics,
                sc.plate_z if self.plate_z is None else self.plate_z)


@dataclass(frozen=True)
class PlanResult:
    """A planner's answer.

    Attributes:
        path: The TCP path.
        perception: What its perception produced (a
            :class:`~deburr_env.perception.pipeline.PerceptionResult`), or None when it
            used the truth (the env then reports the true masks).
        home_image: The home image it looked at, if any.
    """

    path: ToolPath
    perception: Any = None
    home_image: NDArray[np.uint8] | None = None


class Planner(Protocol):
    """Anything that turns a :class:`PlanningContext` into a :class:`PlanResult`."""

    def plan(self, context: PlanningContext) -> PlanResult: ...


@dataclass
class OraclePlanner:
    """The true outline, roots and clamps.

    Attributes:
        T_burr_tcp: TCP pose in the burr frame; None keeps the context's (R_final).
    """

    T_burr_tcp: NDArray[np.float64] | None = None

    def plan(self, context: PlanningContext) -> PlanResult:
        margin = context.keep_out_margin_m
        keep_out = tuple((x, y, r + margin) for x, y, r in context.keep_out_truth)
        targets = targets_from_workpiece(context.workpiece, context.T_world_sole, keep_out)
        if context.seen is not None:
            targets = targets_as_seen(targets, context.seen, targets.z_cut, context.z_cut)
        cfg = context.config if self.T_burr_tcp is None else replace(context.config, T_burr_tcp=self.T_burr_tcp)
        return PlanResult(plan_clockwise_path(targets, context.T_base_tcp_start, cfg))


def targets_from_image(pipeline, rgb: NDArray[np.uint8], cad_mm: NDArray[np.float64], T_world_cam: NDArray[np.float64],
                       intrinsics: CameraIntrinsics, plate_z: float, z_top: float, z_cut: float,
                       clamp_ring_height_m: float, keep_out_margin_m: float = 0.0,
                       sole_check: Callable | None = None, side_wall: str | None = None,
                       ring_layout: CellLayout | None = None) -> tuple[Any, CutTargets]:
    """Run the perception stages on a home image and turn what they found into cut targets.

    Args:
        pipeline: A :class:`~deburr_env.perception.pipeline.PerceptionPipeline`.
        rgb: The home image, as the ideal camera ``intrinsics`` at ``T_world_cam`` saw it.
        cad_mm: The sole's CAD outline [mm].
        T_world_cam: The camera at the home view [m].
        intrinsics: The camera.
        plate_z: Fixture top [m].
        z_top: Sole top face [m] (fixture + CAD thickness).
        z_cut: Parting line [m] (fixture + CAD).
        clamp_ring_height_m: Clamp tops above the sole's top face [m]; the clamps' mask is cast there.
        keep_out_margin_m: Extra room around the clamps [m].
        sole_check: Called as ``sole_check(segmentation, reconstructed_mask)`` before the template fit
            (see :meth:`~deburr_env.perception.pipeline.PerceptionPipeline.run`).
        side_wall: The template fit's ``side_wall`` (:class:`~deburr_env.perception.match.MatchConfig`);
            None: the pipeline's.
        ring_layout: The cell whose ring clamps are fitted by their known shape, lying on ``z_top``
            (:mod:`~deburr_env.perception.clamp_rings`); None: the segmenter's clamps as they are.

    Returns:
        The :class:`~deburr_env.perception.pipeline.PerceptionResult` and the :class:`CutTargets`.
    """
    from deburr_env.perception.clamp_rings import RingView
    from deburr_env.perception.template import Template

    template = Template.from_outline(cad_mm)
    rings = None if ring_layout is None else RingView(intrinsics, T_world_cam, z_top, ring_layout)
    result = pipeline.run(rgb, template, depth_ratio=depth_ratio(T_world_cam, z_top, plate_z),
                          scale_px=template.scale_px_at(intrinsics.fx, T_world_cam[2, 3] - z_top),
                          principal_point=(intrinsics.cx, intrinsics.cy), side_wall=side_wall,
                          sole_check=sole_check, ring_view=rings)
    return result, targets_from_perception(result, T_world_cam, intrinsics, z_top, z_cut, clamp_ring_height_m,
                                           keep_out_margin_m)


def targets_from_perception(result, T_world_cam: NDArray[np.float64], intrinsics: CameraIntrinsics, z_top: float,
                            z_cut: float, clamp_ring_height_m: float, keep_out_margin_m: float = 0.0) -> CutTargets:
    """The cut targets of what the perception stages found (``result``), as :func:`targets_from_image` makes them."""
    keep_out = keep_out_from_mask(result.clamps_mask, intrinsics, T_world_cam, z_top + clamp_ring_height_m,
                                  clearance=CLAMP_CLEARANCE_M + keep_out_margin_m)
    return targets_from_detection(result.match.contour_px, result.detection, intrinsics, T_world_cam, z_top,
                                  z_cut, keep_out)


class PipelinePlanner:
    """Render the home image and run the perception stages (thesis chs. 3-4), then plan.

    Args:
        segmenter: Defaults to the shipped learned segmenter.
        reconstructor: Defaults to the occlusion-aware reconstructor.
        match_config: Template fit settings (depth ratio and scale are set per sole).
        burr_config: Burr identification settings.
        T_burr_tcp: TCP pose in the burr frame; None keeps the context's (R_final).
        noise_std: Sensor noise added to the render (grey levels), as in the training data; a scene with a
            workshop look applies that look's sensor model instead.
        refiner_box: With the shipped segmenter (``segmenter`` None), the box its edge refiner runs on
            (:class:`~deburr_env.perception.segment.LearnedSegmenter`); None: the context's (the env's
            ``refiner_box``), ``"tight"`` without one.
        fit_rings: Fit the cell's ring clamps by their known shape and take them out of the sole's mask
            (:mod:`~deburr_env.perception.clamp_rings`); None: the context's (the env's ``fit_rings``).
    """

    def __init__(self, segmenter=None, reconstructor=None, match_config=None, burr_config=None,
                 T_burr_tcp: NDArray[np.float64] | None = None, noise_std: float = 2.0,
                 refiner_box: str | None = None, fit_rings: bool | None = None) -> None:
        self._args = (segmenter, reconstructor, match_config, burr_config)
        self.refiner_box, self.fit_rings = refiner_box, fit_rings
        self._pipeline = None  # the networks load on first use (not in forked parents)
        self.T_burr_tcp = T_burr_tcp
        self.noise_std = noise_std
        self._last_view = None  # (home image, perception result) of the last plan, for a re-plan of the same view

    @property
    def pipeline(self):
        """The :class:`~deburr_env.perception.pipeline.PerceptionPipeline` (built on first use)."""
        if self._pipeline is None:
            from deburr_env.perception.pipeline import PerceptionPipeline
            from deburr_env.perception.segment import LearnedSegmenter

            segmenter, *rest = self._args
            self._pipeline = PerceptionPipeline(segmenter or LearnedSegmenter(refiner_box=self.refiner_box or "tight"),
                                                *rest)
        return self._pipeline

    def plan(self, context: PlanningContext) -> PlanResult:
        sc = context.scene
        cam, intr, plate_z = context.camera()
        box = self.refiner_box or context.refiner_box
        if box is not None and self._args[0] is None:  # the shipped segmenter: the box asked for
            self.pipeline.segmenter.refiner_box = box
        fit_rings = bool(self.fit_rings if self.fit_rings is not None else context.fit_rings)
        ring_m = 2 * sc.config.layout.clamp_minor_radius
        if context.same_view and self._last_view is not None:  # a re-plan of the same view: no new picture
            rgb, result = self._last_view
            targets = targets_from_perception(result, cam, intr, context.z_top, context.z_cut, ring_m,
                                              context.keep_out_margin_m)
        else:
            if sc.look is not None:  # a workshop look brings its own sensor model
                from deburr_env.sim.look import sensor_effects

                rgb = sensor_effects(sc.render(), sc.look, context.rng)
            else:
                rgb = sc.render().astype(np.float32)
                rgb += context.rng.normal(0.0, self.noise_std, rgb.shape).astype(np.float32)
                rgb = np.clip(np.round(rgb), 0, 255).astype(np.uint8)
            cad = context.workpiece.nominal_mm if context.cad_mm is None else context.cad_mm
            result, targets = targets_from_image(self.pipeline, rgb, cad, cam, intr, plate_z, context.z_top,
                                                 context.z_cut, ring_m, context.keep_out_margin_m,
                                                 side_wall=context.side_wall,
                                                 ring_layout=sc.config.layout if fit_rings else None)
            self._last_view = rgb, result
        cfg = context.config if self.T_burr_tcp is None else replace(context.config, T_burr_tcp=self.T_burr_tcp)
        return PlanResult(plan_clockwise_path(targets, context.T_base_tcp_start, cfg), result, rgb)
