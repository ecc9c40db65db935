"""Differential IK with mink: TCP pose targets -> joint position targets for the A0509's servos.

Each control step solves one QP (daqp) for joint velocities that move the
``tcp`` site toward its target, with a low-weight posture task toward
``home``, joint limits kept ``limit_margin_rad`` away, and the A0509's joint
speed limits (180 deg/s for J1-J3, 360 deg/s for J4-J6, which mink does not
impose unless told). The configuration is re-synced to the simulated arm
before every solve, so the IK plans from where the arm really is.

The QP is the one ``mink.solve_ik`` builds, term for term, assembled into buffers made once:

.. math:: \min_{\Delta q} \tfrac12 \Delta q^T H \Delta q + c^T \Delta q, \quad
          H = W^T W + (\mu + \lambda) I, \quad c = -W^T e, \quad G \Delta q \le h,

with ``W`` and ``e`` the tasks' weighted Jacobians and errors stacked (mink's
``compute_qp_residual``), ``μ`` their Levenberg-Marquardt terms, ``λ = 10⁻¹²`` mink's
damping, and ``G = [P; -P; P; -P]`` (``P`` the limited joints' rows of the identity: a constant)
against ``h = [g (q_max ⊖ q); g (q ⊖ q_min); v_max dt; v_max dt]``, ``g`` the limit's gain.
daqp solves it as ``qpsolvers`` would hand it over (the same matrices, so the same answer bit
for bit), without the per-step stacking, ``qpsolvers.Problem`` checks and copies that were half
of a step's IK time.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.exceptions import ConfigError, DeburrError
from deburr_env.sim.robot import JOINT_NAMES

import daqp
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
        self._build_qp()

    def _build_qp(self) -> None:
        """The QP's buffers and its constant rows (module docstring)."""
        nv = self.model.nv
        position, speed = self.limits
        P, Pv = position.projection_matrix, speed.projection_matrix
        k, kv = len(P), len(Pv)
        self._G = np.vstack([P, -P, Pv, -Pv])
        self._h = np.empty(2 * k + 2 * kv)
        self._h_parts = (self._h[:k], self._h[k:2 * k], self._h[2 * k:2 * k + kv], self._h[2 * k + kv:])
        self._blower = np.full(len(self._h), -1e30)
        self._sense = np.zeros(len(self._h), dtype=np.intc)
        self._delta_max, self._delta_min = np.empty(nv), np.empty(nv)
        # The frame task's 6 rows, the posture task's nv (the stack mink builds).
        rows = [6, nv]
        self._W = np.empty((sum(rows), nv))
        self._e = np.empty(sum(rows))
        self._rows = np.cumsum([0, *rows])
        self._H = np.empty((nv, nv))
        self._c = np.empty(nv)
        #: mink.solve_ik's default damping (added to the tasks' own Levenberg-Marquardt terms).
        self._damping = 1e-12

    def _solve_qp(self, dt: float) -> NDArray[np.float64]:
        """The joint velocity [rad/s] of mink.solve_ik's QP at the configuration (buffers of :meth:`_build_qp`)."""
        cfg = self.configuration
        mu_total = 0.0
        for i, task in enumerate(self._tasks):
            w, e, mu = task.compute_qp_residual(cfg)
            self._W[self._rows[i]:self._rows[i + 1]] = w
            self._e[self._rows[i]:self._rows[i + 1]] = e
            mu_total += mu
        W = self._W
        np.matmul(W.T, W, out=self._H)
        np.matmul(self._e, W, out=self._c)
        np.negative(self._c, out=self._c)
        self._H.flat[::len(self._H) + 1] += self._damping + mu_total
        position, speed = self.limits
        q = cfg.q
        mujoco.mj_differentiatePos(self.model, self._delta_max, 1.0, q, position.upper)
        mujoco.mj_differentiatePos(self.model, self._delta_min, 1.0, position.lower, q)
        h_max, h_min, h_up, h_down = self._h_parts
        np.multiply(position.gain, self._delta_max[position.indices], out=h_max)
        np.multiply(position.gain, self._delta_min[position.indices], out=h_min)
        np.multiply(dt, speed.limit, out=h_up)
        h_down[:] = h_up
        x, _, exitflag, _ = daqp.solve(self._H, self._c, self._G, self._h, self._blower, self._sense)
        if exitflag <= 0:
            raise IKFailure(f"IK failed: the QP solver daqp found no solution (exit flag {exitflag})")
        return x / dt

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
            vel = self._solve_qp(dt)
        except IKFailure:
            raise
        except Exception as exc:  # mink's tasks and daqp raise their own errors
            raise IKFailure(f"IK failed: {exc}") from exc
        if not np.all(np.isfinite(vel)):
            raise IKFailure("IK returned a non-finite joint velocity")
        self.configuration.integrate_inplace(vel, dt)
        #: The joint velocity of the last solve [rad/s] (a feed-forward for the servos).
        self.velocity = vel
        return self.configuration.q.copy()
