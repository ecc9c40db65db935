"""Execution on the simulated arm: mink differential IK."""

from deburr_env.control.ik import A0509_JOINT_SPEED_RAD_S, IKConfig, IKController, IKFailure

__all__ = ["A0509_JOINT_SPEED_RAD_S", "IKConfig", "IKController", "IKFailure"]
