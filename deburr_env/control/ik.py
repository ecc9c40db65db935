"""Differential IK with mink: TCP pose targets -> joint position targets for the A0509's servos.

Each control step solves one QP (daqp) for joint velocities that move the
``tcp`` site toward its target, with a low-weight posture task toward
``home``, joint limits kept ``limit_margin_rad`` away, and the A0509's joint
speed limits (180 deg/s for J1-J3, 360 deg/s for J4-J6, which mink does not
impose unless told). The configuration is re-synced to the simulated arm
before every solve, so the IK plans from where the arm really is.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.exceptions import ConfigError, DeburrError
from deburr_env.sim.robot import JOINT_NAMES

import mink
import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["A0509_JOINT_ACCEL_RAD_S2", "A0509_JOINT_SPEED_RAD_S", "IKConfig", "IKController", "IKFailure"]

#: Joint speed limits of the A0509 [rad/s] (DRCF limits; see assets/doosan_a0509/README.md).
A0509_JOINT_SPEED_RAD_S = (np.pi, np.pi, np.pi, 2 * np.pi, 2 * np.pi, 2 * np.pi)
#: Joint acceleration limits of the A0509 [rad/s²] (DRCF: 360 deg/s² J1-J3, 720 deg/s² J4-J6).
A0509_JOINT_ACCEL_RAD_S2 = (2 * np.pi, 2 * np.pi, 2 * np.pi, 4 * np.pi, 4 * np.pi, 4 * np.pi)


class IKFailure(DeburrError):
    """The IK QP had no solution or returned a non-finite velocity."""


@dataclass(frozen=True)
class IKConfig:
    """Differential IK settings.

    Attributes:
        position_cost: FrameTask position weight [1/m].
        orientation_cost: FrameTask orientation weight [1/rad].
        posture_cost: PostureTask weight toward ``home`` (small: it only settles the redundancy-free
            arm's elbow and wrist choices near singularities).
        lm_damping: Levenberg-Marquardt damping of the frame task.
        limit_margin_rad: Distance kept from the joint limits [rad].
        speed_scale: Fraction of the A0509's joint speed limits allowed.
    """

    position_cost: float = 1.0
    orientation_cost: float = 1.0
    posture_cost: float = 1e-3
    lm_damping: float = 1e-6
    limit_margin_rad: float = 0.02
    speed_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("position_cost", "orientation_cost", "posture_cost", "lm_damping", "limit_margin_rad"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ConfigError(f"{name} must be finite and >= 0, got {v}")
        if not 0 < self.speed_scale <= 1:
            raise ConfigError(f"speed_scale must be in (0, 1], got {self.speed_scale}")


class IKController:
    """mink differential IK on a model's ``tcp`` site.

    Args:
        model: The cell model (its ``home`` keyframe is the posture target).
        config: IK settings.
    """

    def __init__(self, model: mujoco.MjModel, config: IKConfig | None = None) -> None:
        self.config = cfg = config or IKConfig()
        self.model = model
        self.configuration = mink.Configuration(model)
        self.tcp_task = mink.FrameTask("tcp", "site", position_cost=cfg.position_cost,
                                       orientation_cost=cfg.orientation_cost, lm_damping=cfg.lm_damping)
        self.posture_task = mink.PostureTask(model, cost=cfg.posture_cost)
        self.configuration.update_from_keyframe("home")
        self.posture_task.set_target_from_configuration(self.configuration)
        vmax = {name: cfg.speed_scale * v for name, v in zip(JOINT_NAMES, A0509_JOINT_SPEED_RAD_S)}
        self.limits = [mink.ConfigurationLimit(model, min_distance_from_limits=cfg.limit_margin_rad),
                       mink.VelocityLimit(model, vmax)]
        self._tasks = [self.tcp_task, self.posture_task]
        self._wxyz_xyz = np.zeros(7)
        self.velocity = np.zeros(model.nv)

    def solve(self, qpos: NDArray[np.float64], T_world_tcp: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
        """Joint targets ``(nq,)`` [rad] that move the TCP from ``qpos`` toward ``T_world_tcp`` in ``dt`` [s].

        Raises:
            IKFailure: the QP is infeasible or its answer is not finite.
        """
        self.configuration.update(qpos)
        # mink.SE3.from_matrix checks the rotation with numpy on every call; MuJoCo's C conversion is cheaper.
        mujoco.mju_mat2Quat(self._wxyz_xyz[:4], np.ascontiguousarray(T_world_tcp[:3, :3]).ravel())
        self._wxyz_xyz[4:] = T_world_tcp[:3, 3]
        self.tcp_task.set_target(mink.SE3(self._wxyz_xyz.copy()))
        try:
            vel = mink.solve_ik(configuration=self.configuration, tasks=self._tasks, dt=dt, solver="daqp",
                                limits=self.limits)
        except Exception as exc:  # mink raises its own and the solver's errors
            raise IKFailure(f"IK failed: {exc}") from exc
        if not np.all(np.isfinite(vel)):
            raise IKFailure("IK returned a non-finite joint velocity")
        self.configuration.integrate_inplace(vel, dt)
        #: The joint velocity of the last solve [rad/s] (a feed-forward for the servos).
        self.velocity = vel
        return self.configuration.q.copy()
