"""Exports for a real cell: Doosan DRL programs, joint trajectories, ROS 2 messages, and the cell they assume."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "MAX_SPLINE_POINT",
    "DrlError",
    "DrlProgram",
    "DrlSettings",
    "JointLimitProfile",
    "JointTrajectory",
    "PROFILES",
    "RobotCell",
    "check_joint_limits",
    "drl_program",
    "fit_to_profile",
    "read_drl",
    "ros_messages",
    "write_path_exports",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "MAX_SPLINE_POINT": "drl",
    "DrlError": "drl_check",
    "DrlProgram": "drl",
    "DrlSettings": "drl",
    "JointLimitProfile": "limits",
    "JointTrajectory": "joints",
    "PROFILES": "limits",
    "RobotCell": "robot_cell",
    "check_joint_limits": "limits",
    "drl_program": "drl",
    "fit_to_profile": "limits",
    "read_drl": "drl_check",
    "ros_messages": "ros",
    "write_path_exports": "files",
})
