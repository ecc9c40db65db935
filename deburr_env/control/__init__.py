"""Execution on the simulated arm: mink differential IK and the servo driver."""

from deburr_env.control.arm_driver import FAILURES, ArmDriver
from deburr_env.control.ik import A0509_JOINT_SPEED_RAD_S, IKConfig, IKController, IKFailure

__all__ = ["A0509_JOINT_SPEED_RAD_S", "FAILURES", "ArmDriver", "IKConfig", "IKController", "IKFailure"]
