"""Execution on the simulated arm: mink differential IK and the servo driver."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "A0509_JOINT_SPEED_RAD_S",
    "FAILURES",
    "ArmDriver",
    "IKConfig",
    "IKController",
    "IKFailure",
    "PathCheck",
    "check_path",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "A0509_JOINT_SPEED_RAD_S": "ik",
    "FAILURES": "arm_driver",
    "ArmDriver": "arm_driver",
    "IKConfig": "ik",
    "IKController": "ik",
    "IKFailure": "ik",
    "PathCheck": "path_check",
    "check_path": "path_check",
})
