"""Path planning (thesis ch. 6.2.2): burr roots -> clockwise TCP paths with burr frames."""

from deburr_env.planning.path import SEGMENT_NAMES, Path
from deburr_env.planning.planner import CutTargets, PlannerConfig, plan_clockwise_path
from deburr_env.planning.planners import OraclePlanner, PipelinePlanner, Planner, PlanningContext, PlanResult
from deburr_env.planning.targets import (
    clamp_keep_out,
    keep_out_from_mask,
    targets_from_detection,
    targets_from_workpiece,
)

__all__ = ["SEGMENT_NAMES", "CutTargets", "OraclePlanner", "Path", "PipelinePlanner", "PlanResult", "Planner",
           "PlannerConfig", "PlanningContext", "plan_clockwise_path",
           "clamp_keep_out", "keep_out_from_mask",
           "targets_from_detection", "targets_from_workpiece"]
