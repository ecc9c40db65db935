"""From a user's photo of the home view to a checked path: the env's pipeline, on a real cell's calibration.

:func:`plan_from_photo` runs what ``SoleDeburr-v0`` runs at reset with ``perception="pipeline"``
(:func:`~deburr_env.planning.planners.targets_from_image`, then
:func:`~deburr_env.planning.clockwise.plan_clockwise_path`), with the camera, fixture and tool
of a :class:`~deburr_env.photo.calibration.CellCalibration` instead of the simulated ones. Before
the template fit it refuses a photo that shows no sole in view (:func:`sole_in_view_check`); after
it, a CAD outline that does not fit the sole seen (:data:`MIN_POA`, :data:`MAX_BURR_FRACTION`,
:data:`MAX_BURR_WIDTH_MM`).
The path is then checked on the A0509's closed-form kinematics (reach, joint limits, joint speeds
and accelerations) and slowed down where the joints could not follow it
(:func:`~deburr_env.control.retime.retime_path`), as the env does.
Contacts are not checked: the photo holds no model of the user's cell.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from deburr_env.control.path_check import check_kinematics
from deburr_env.control.retime import DRCF_ACCEL_RAD_S2, DRCF_SPEED_RAD_S, retime_path
from deburr_env.exceptions import ConfigError, InputError, ViewError
from deburr_env.export.robot_cell import A0509_JOINT_LIMITS_RAD
from deburr_env.geometry.polygon import polygon_area_mm2, validate_outline
from deburr_env.photo.calibration import CellCalibration
from deburr_env.planning.clockwise import CutTargets, PlannerConfig, plan_clockwise_path
from deburr_env.planning.motion import wrist_yaw_window
from deburr_env.planning.planners import targets_from_image
from deburr_env.planning.toolpath import ToolPath
from deburr_env.sim.camera import backproject_to_plane
from deburr_env.sim.robot import urdf_flange_pose
from deburr_env.validation import check_number

import numpy as np
from numpy.typing import NDArray

__all__ = ["BurrRegion", "PhotoPlan", "SoleCad", "plan_from_photo", "sole_in_view_check"]

#: Reconstructed sole area over the CAD's expected area that passes as "a sole in view".
AREA_RATIO_RANGE = (0.8, 1.6)
#: Least POA of the fitted outline inside the sole seen (the soles' own outlines give 0.994 or more on
#: the dev suite; other soles' outlines mostly less).
MIN_POA = 0.98
#: Most burr area, as a fraction of the fitted outline's: more means the outline is not this sole's
#: (simulated soles reach 0.12; other soles' outlines up to 0.54).
MAX_BURR_FRACTION = 0.25
#: Widest sole beyond the fitted outline [mm]: flash is thin; a wider band means another outline.
MAX_BURR_WIDTH_MM = 20.0
_MAX_RETIMES = 4


@dataclass(frozen=True)
class SoleCad:
    """The sole's CAD data.

    Attributes:
        outline_mm: ``(N, 2)`` nominal outline in the sole frame [mm] (a closed simple polygon).
        thickness_mm: Sole thickness [mm].
        parting_z_mm: Parting line height above the sole's bottom, where the burrs are [mm].
    """

    outline_mm: NDArray[np.float64]
    thickness_mm: float
    parting_z_mm: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "outline_mm", validate_outline(self.outline_mm))
        t = check_number("thickness_mm", self.thickness_mm, 4.0, 60.0)
        p = check_number("parting_z_mm", self.parting_z_mm, 0.0, t)
        if not 0.0 < p < t:
            raise ConfigError(f"parting_z_mm={p} must lie strictly between the sole's bottom (0) and its top ({t})")


@dataclass(frozen=True)
class BurrRegion:
    """One burr region as found in the photo.

    Attributes:
        polygon_mm: ``(N, 2)`` its outline in the fixture frame, at the parting line [mm].
        area_mm2: Its area [mm²].
        pixels: Its pixels in the photo.
    """

    polygon_mm: NDArray[np.float64]
    area_mm2: float
    pixels: int


@dataclass(frozen=True)
class PhotoPlan:
    """What :func:`plan_from_photo` found and planned.

    Attributes:
        image: The photo as the ideal camera saw it (undistorted), ``(480, 640, 3)`` uint8.
        perception: The pipeline's :class:`~deburr_env.perception.pipeline.PerceptionResult`.
        targets: The cut targets (base frame).
        path: The checked, retimed path (TCP poses in the base frame).
        burrs: The burr regions.
        expected_area_px: Area the CAD outline covers in the image at the calibrated depth [px].
        check: The kinematic check: ``min_limit_margin_rad``, ``peak_speed_fraction``, ``retimes``.
    """

    image: NDArray[np.uint8]
    perception: object
    targets: CutTargets
    path: ToolPath
    burrs: tuple[BurrRegion, ...]
    expected_area_px: float
    check: dict = field(default_factory=dict)


def sole_in_view_check(expected_area_px: float, area_range: tuple[float, float] = AREA_RATIO_RANGE):
    """A ``sole_check`` for :meth:`~deburr_env.perception.pipeline.PerceptionPipeline.run`: the reconstructed
    sole must cover ``area_range`` times the area the CAD outline covers at the calibrated depth, and must not
    touch the image border.

    Raises (from the check):
        ViewError: No sole, another object, or a sole partly out of view.
    """
    lo, hi = area_range

    def check(segmentation, reconstructed: NDArray[np.bool_]) -> None:
        ratio = float(np.count_nonzero(reconstructed)) / expected_area_px
        if not lo <= ratio <= hi:
            raise ViewError(
                f"no sole of this outline in view: the segmented sole covers {ratio:.0%} of the "
                f"{expected_area_px:.0f} px the CAD outline covers at the calibrated depth (a sole in view covers "
                f"{lo:.0%}-{hi:.0%}). Check that the photo is the home view of a sole on the fixture, that the "
                "outline is this sole's (in mm), and the camera pose and plate height in the calibration")
        m = reconstructed
        if m[0].any() or m[-1].any() or m[:, 0].any() or m[:, -1].any():
            raise ViewError("the sole touches the image border: part of it is out of view. Place it inside the "
                            "home view (or move the home view) and take the photo again")

    return check


def _check_fit(result, mm_per_px: float) -> None:
    """Refuse an outline that does not fit the sole seen: too little of it inside, or too much sole beyond it."""
    import cv2

    hint = "Check that the outline is this sole's, in mm, of the right side (left/right), and the calibration's heights"
    if result.poa < MIN_POA:
        raise ViewError(f"the CAD outline does not fit the sole in the photo: only {result.poa:.1%} of the fitted "
                        f"outline lies inside the sole seen (need {MIN_POA:.0%}). {hint}")
    nominal = result.nominal_mask
    beyond = result.reconstructed_mask & ~nominal
    fraction = float(np.count_nonzero(result.burr_mask)) / max(np.count_nonzero(nominal), 1)
    if fraction > MAX_BURR_FRACTION:
        raise ViewError(f"the CAD outline does not fit the sole in the photo: the sole seen reaches beyond it by "
                        f"{fraction:.0%} of its area (flash rarely passes {MAX_BURR_FRACTION:.0%}). {hint}")
    if beyond.any():
        width = float(cv2.distanceTransform((~nominal).astype(np.uint8), cv2.DIST_L2, 5)[beyond].max()) * mm_per_px
        if width > MAX_BURR_WIDTH_MM:
            raise ViewError(f"the CAD outline does not fit the sole in the photo: the sole seen reaches {width:.0f} mm "
                            f"beyond it (flash is at most about {MAX_BURR_WIDTH_MM:.0f} mm wide). {hint}")


def _burr_regions(mask: NDArray[np.bool_], calibration: CellCalibration, z_top: float, z_cut: float
                  ) -> tuple[BurrRegion, ...]:
    """Outlines of the burr mask's components, cast to the top plane (the silhouette's), in the fixture frame [mm]."""
    import cv2

    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    T_fixture_base = np.linalg.inv(calibration.robot.T_base_fixture)
    out = []
    for c in contours:
        if len(c) < 3:
            continue
        px = c[:, 0, :].astype(np.float64) + 0.5  # pixel centres
        xy = backproject_to_plane(calibration.intrinsics, calibration.T_base_cam, px, z_top)[:, :2]
        p = np.c_[xy, np.full(len(xy), z_cut), np.ones(len(xy))] @ T_fixture_base.T
        poly = p[:, :2] * 1e3
        pixels = int(cv2.contourArea(c)) + len(c)
        out.append(BurrRegion(poly, abs(polygon_area_mm2(poly)), pixels))
    return tuple(sorted(out, key=lambda b: -b.area_mm2))


def _checked(path: ToolPath, calibration: CellCalibration, max_speed_fraction: float = 0.8,
             accel_limit_scale: float = 1.0, limit_margin_rad: float = 0.02) -> tuple[ToolPath, dict]:
    """Reach, joint limits, then speed and acceleration on the closed-form kinematics; retimed where needed."""
    robot = calibration.robot
    joint_range = tuple(np.asarray(A0509_JOINT_LIMITS_RAD).T)
    accel = accel_limit_scale * DRCF_ACCEL_RAD_S2
    retimes = 0
    while True:
        check = check_kinematics(robot.kinematics, path, robot.q_home_rad, joint_range, limit_margin_rad,
                                 max_speed_fraction, accel)
        if check.reason not in ("speed", "acceleration") or retimes >= _MAX_RETIMES:
            break
        slower = retime_path(path, check.q, robot.q_home_rad, robot.kinematics, max_speed_fraction * DRCF_SPEED_RAD_S,
                             accel)
        if slower is path:
            break
        path = slower
        retimes += 1
    if check.reason == "reach":
        robot.joint_path(path.T_base_tcp)  # raises ReachError naming the sample
    if check.reason == "joint-limits":
        raise ConfigError(f"path sample {check.sample} brings a joint within {check.min_limit_margin_rad:.3f} rad "
                          "of its limit: the home joints (q_home_deg) or the fixture are placed where the arm "
                          "cannot follow the path")
    return path, {"min_limit_margin_rad": check.min_limit_margin_rad,
                  "peak_speed_fraction": check.peak_speed_fraction, "retimes": retimes}


def plan_from_photo(photo: NDArray[np.uint8], cad: SoleCad, calibration: CellCalibration, *, pipeline=None,
                    planner_config: PlannerConfig | None = None) -> PhotoPlan:
    """Plan the deburring path of the sole in ``photo`` (RGB, the home view) on the calibrated cell.

    Args:
        photo: ``(480, 640, 3)`` uint8 RGB image from the wrist camera at the home view.
        cad: The sole's CAD outline, thickness and parting line.
        calibration: The cell.
        pipeline: A :class:`~deburr_env.perception.pipeline.PerceptionPipeline` (default: the shipped networks).
        planner_config: Path settings; the wrist's yaw window defaults to what J6 can follow from home.

    Raises:
        InputError: The photo is not an RGB uint8 image.
        ViewError: No sole of this outline in view, a sole partly out of view, or an outline that does not fit.
        ReachError: The path leaves the arm's reach with the calibrated TCP and fixture.
    """
    img = np.asarray(photo)
    if img.dtype != np.uint8 or img.ndim != 3 or img.shape[2] != 3:
        raise InputError(f"the photo must be an RGB image (H, W, 3) of uint8, got {img.dtype} {img.shape}")
    rgb = calibration.ideal_image(img)
    if pipeline is None:
        from deburr_env.perception.pipeline import PerceptionPipeline

        pipeline = PerceptionPipeline()
    cam, intr = calibration.T_base_cam, calibration.intrinsics
    z_top = calibration.plate_z_m + cad.thickness_mm * 1e-3
    z_cut = calibration.plate_z_m + cad.parting_z_mm * 1e-3
    expected = abs(polygon_area_mm2(cad.outline_mm)) * (intr.fx / ((cam[2, 3] - z_top) * 1e3)) ** 2
    result, targets = targets_from_image(pipeline, rgb, cad.outline_mm, cam, intr, calibration.plate_z_m, z_top,
                                         z_cut, calibration.clamp_ring_height_m,
                                         sole_check=sole_in_view_check(expected))
    _check_fit(result, (cam[2, 3] - z_top) * 1e3 / intr.fx)
    cfg = planner_config or PlannerConfig()
    if cfg.yaw_window_rad is None:
        cfg = replace(cfg, yaw_window_rad=wrist_yaw_window(float(calibration.robot.q_home_rad[5]),
                                                           A0509_JOINT_LIMITS_RAD[5]))
    robot = calibration.robot
    start = urdf_flange_pose(robot.q_home_rad) @ robot.T_flange_tcp
    path, check = _checked(plan_clockwise_path(targets, start, cfg), calibration)
    burrs = _burr_regions(result.burr_mask, calibration, z_top, z_cut)
    return PhotoPlan(rgb, result, targets, path, burrs, float(expected), check)
