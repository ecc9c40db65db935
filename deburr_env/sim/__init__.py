"""The simulated cell: robot, tool, camera, fixture, workpiece, lighting, ground truth."""

from deburr_env.sim.camera import CameraIntrinsics, T_world_cam_from_data, project_points
from deburr_env.sim.cell import BACKGROUNDS, CellLayout, build_cell_spec
from deburr_env.sim.episode import CellDraw, cell_truth, draw_cell, show_cell
from deburr_env.sim.lighting import Lighting
from deburr_env.sim.placement import Placement, ReachModel, check_placement, sample_placement
from deburr_env.sim.robot import JOINT_NAMES, urdf_flange_pose
from deburr_env.sim.scene import Scene, SceneConfig, clamp_centres_mm
from deburr_env.sim.scoring import clamp_free_burrs, episode_scores, path_errors_mm
from deburr_env.sim.truth import ImageTruth, image_truth

__all__ = [
    "BACKGROUNDS",
    "CameraIntrinsics",
    "CellDraw",
    "CellLayout",
    "ImageTruth",
    "JOINT_NAMES",
    "Lighting",
    "Placement",
    "ReachModel",
    "Scene",
    "SceneConfig",
    "T_world_cam_from_data",
    "build_cell_spec",
    "cell_truth",
    "clamp_free_burrs",
    "check_placement",
    "clamp_centres_mm",
    "draw_cell",
    "episode_scores",
    "image_truth",
    "path_errors_mm",
    "project_points",
    "sample_placement",
    "show_cell",
    "urdf_flange_pose",
]
