"""Path planning (thesis ch. 6.2.2): burr roots -> clockwise TCP paths with burr frames."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "R_FINAL",
    "SEGMENT_NAMES",
    "CutTargets",
    "OraclePlanner",
    "PipelinePlanner",
    "PlanResult",
    "Planner",
    "PlannerConfig",
    "PlanningContext",
    "ToolPath",
    "clamp_keep_out",
    "keep_out_from_mask",
    "plan_clockwise_path",
    "pose_from_rotation",
    "targets_from_detection",
    "targets_from_workpiece",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "R_FINAL": "orientation",
    "SEGMENT_NAMES": "toolpath",
    "CutTargets": "clockwise",
    "OraclePlanner": "planners",
    "PipelinePlanner": "planners",
    "PlanResult": "planners",
    "Planner": "planners",
    "PlannerConfig": "clockwise",
    "PlanningContext": "planners",
    "ToolPath": "toolpath",
    "clamp_keep_out": "targets",
    "keep_out_from_mask": "targets",
    "plan_clockwise_path": "clockwise",
    "pose_from_rotation": "orientation",
    "targets_from_detection": "targets",
    "targets_from_workpiece": "targets",
})
