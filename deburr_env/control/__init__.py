"""Execution on the simulated arm: mink differential IK, the servo driver, closed-form kinematics, path checks."""

from deburr_env._lazy import lazy_exports

__all__ = [
    "A0509_JOINT_ACCEL_RAD_S2",
    "A0509_JOINT_SPEED_RAD_S",
    "ArmDriver",
    "ArmKinematics",
    "FAILURES",
    "IKConfig",
    "IKController",
    "IKFailure",
    "PathCheck",
    "PathChecker",
    "check_path",
    "retime_path",
]

__getattr__, __dir__ = lazy_exports(__name__, {
    "A0509_JOINT_ACCEL_RAD_S2": "ik",
    "A0509_JOINT_SPEED_RAD_S": "ik",
    "ArmDriver": "arm_driver",
    "ArmKinematics": "kinematics",
    "FAILURES": "arm_driver",
    "IKConfig": "ik",
    "IKController": "ik",
    "IKFailure": "ik",
    "PathCheck": "path_check",
    "PathChecker": "path_check",
    "check_path": "path_check",
    "retime_path": "retime",
})
