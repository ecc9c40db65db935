"""Path planning (thesis ch. 6.2.2): burr roots -> clockwise TCP paths with burr frames."""

from deburr_env.planning.clockwise import CutTargets, PlannerConfig, plan_clockwise_path
from deburr_env.planning.orientation import R_FINAL, pose_from_rotation
from deburr_env.planning.planners import OraclePlanner, PipelinePlanner, Planner, PlanningContext, PlanResult
from deburr_env.planning.targets import (
    clamp_keep_out,
    keep_out_from_mask,
    targets_from_detection,
    targets_from_workpiece,
)
from deburr_env.planning.toolpath import SEGMENT_NAMES, ToolPath

__all__ = ["R_FINAL", "SEGMENT_NAMES", "CutTargets", "OraclePlanner", "PipelinePlanner", "PlanResult", "Planner",
           "PlannerConfig", "PlanningContext", "ToolPath", "clamp_keep_out", "keep_out_from_mask",
           "plan_clockwise_path", "pose_from_rotation", "targets_from_detection", "targets_from_workpiece"]
