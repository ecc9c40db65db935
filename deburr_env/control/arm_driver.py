"""The arm driver: a TCP pose target in, joint servo commands and physics substeps, failures out.

One control step (``control_dt``) of the simulated A0509:

1. mink differential IK (:class:`~deburr_env.control.ik.IKController`) gives joint
   targets ``q*`` and the joint velocity ``q̇*`` that reach the target in ``control_dt``;
2. over the ``n_substeps`` physics steps the servo command ramps linearly from the
   last target to ``q*``, plus two feed-forwards: gravity, ``qfrc_bias / kp`` (the
   position servo's steady droop), and the damping lag at the IK velocity,
   ``kv / kp · q̇*``, since a MuJoCo position servo pushes ``kp (ctrl − q) − kv q̇``;
3. the state is checked: a non-finite ``qpos``, a rise of any MuJoCo warning counter
   (MuJoCo resets a diverging state to ``qpos0`` and only counts a warning), or a joint
   that moved farther in one control step than twice its speed limit allows is a
   ``"physics"`` failure; a contact of a robot or tool geom with the static cell (plate,
   table, clamps) is a ``"collision"``; a TCP farther than ``max_tracking_error_mm`` from
   its target is ``"tracking"``.

Every consumer that moves the arm (the env, the figure tools) drives it through
this class, so they share the same servo model and failure rules.
"""

from __future__ import annotations

import math

from deburr_env.control.ik import A0509_JOINT_SPEED_RAD_S, IKConfig, IKController, IKFailure
from deburr_env.exceptions import ConfigError
from deburr_env.validation import check_number

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["FAILURES", "ArmDriver", "rotation_vector"]

#: Values of :attr:`ArmDriver.failure`: none yet, the IK had no answer, the physics went wrong, the arm or
#: tool touched the cell, the TCP lost its target, the workpiece moved in its clamps (the env's check:
#: :meth:`ArmDriver.record_failure`).
FAILURES = ("", "ik", "physics", "collision", "tracking", "workpiece")
#: Collision bits of the cell model (``sim/cell.py``): robot and tool geoms, static cell geoms.
_ROBOT_CONTYPE, _CELL_CONTYPE = 1, 2


class ArmDriver:
    """Drive the cell's six arm joints to TCP pose targets.

    Args:
        model: The cell model (actuators 0-5 are the arm's position servos).
        data: Its data, stepped in place.
        control_dt: Control period [s]; a whole multiple of the model's timestep.
        ik_config: mink IK settings.
        max_tracking_error_mm: TCP distance from its target beyond which a step fails
            (``"tracking"``) [mm]; normal cutting stays below 2 mm.

    Raises:
        ConfigError: ``control_dt`` is not a positive whole multiple of the physics timestep, or the
            tracking bound is not a positive number.
    """

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, control_dt: float,
                 ik_config: IKConfig | None = None, max_tracking_error_mm: float = 10.0) -> None:
        if isinstance(control_dt, bool) or not isinstance(control_dt, (int, float)):
            raise ConfigError(f"control period must be a number of seconds, got {control_dt!r}")
        if check_number("max_tracking_error_mm", max_tracking_error_mm, 0.0) <= 0:
            raise ConfigError(f"max_tracking_error_mm must be positive, got {max_tracking_error_mm!r}")
        n_sub = control_dt / model.opt.timestep if control_dt > 0 else 0.0
        if not (np.isfinite(n_sub) and n_sub >= 1 and abs(n_sub - round(n_sub)) < 1e-9):
            raise ConfigError(f"control period {control_dt} s must be a whole multiple of the "
                              f"{model.opt.timestep} s physics step")
        self.model, self.data = model, data
        self._quat = np.zeros(4)
        self.control_dt = float(control_dt)
        #: Physics steps per control step.
        self.n_substeps = int(round(n_sub))
        # Substep i's share of the step's target change, (i + 1) / n, and the servo commands of a step.
        self._ramp = np.array([[(i + 1) / self.n_substeps] for i in range(self.n_substeps)])
        self._ctrl = np.zeros((self.n_substeps, 6))
        self.ik = IKController(model, ik_config)
        self._kp = model.actuator_gainprm[:6, 0].copy()
        self._kv = -model.actuator_biasprm[:6, 2].copy()
        self._bias = np.zeros(6)
        self._q_before = np.zeros(6)
        self._step_q = np.zeros(6)
        #: Mean of ``data.sensordata`` over the physics steps of the last control step (what a sensor
        #: that filters at the control rate reads).
        self.sensor_mean = np.zeros(model.nsensordata)
        #: Largest plausible joint travel in one control step [rad] (twice the speed limits).
        self._max_travel = 2.0 * np.asarray(A0509_JOINT_SPEED_RAD_S) * self.control_dt
        self._tcp = model.site("tcp").id
        self._max_err = max_tracking_error_mm * 1e-3
        self._robot_geom = model.geom_contype == _ROBOT_CONTYPE
        self._cell_geom = model.geom_contype == _CELL_CONTYPE
        self.reset()

    def reset(self) -> None:
        """Start a new run from the arm's current state (call after putting it at home)."""
        self._q_prev = self.data.qpos[:6].copy()
        self._warnings0 = self._warnings()
        #: ``""`` until a step fails, then the first failure's kind (one of :data:`FAILURES`).
        self.failure = ""

    def step(self, T_world_tcp: NDArray[np.float64]) -> str:
        """Run one control step toward the TCP target ``T_world_tcp`` (4x4, world frame [m]).

        Returns:
            The IK's error message when it failed this step (the arm then holds its last
            target), else ``""``. :attr:`failure` keeps the first failure of the run.
        """
        m, d = self.model, self.data
        message = ""
        try:
            q_target = self.ik.solve(d.qpos, T_world_tcp, self.control_dt)[:6]
        except IKFailure as exc:
            self.failure = self.failure or "ik"
            message = str(exc)
            q_target = self._q_prev
            self.ik.velocity[:] = 0.0
        np.divide(d.qfrc_bias[:6], self._kp, out=self._bias)
        self._bias += self._kv / self._kp * self.ik.velocity[:6]
        q_before = self._q_before
        q_before[:] = d.qpos[:6]
        n = self.n_substeps
        acc = self.sensor_mean
        acc[:] = 0.0
        # The servo commands of every substep at once: q_prev + (i + 1) / n (q* - q_prev) + bias.
        ctrl = self._ctrl
        np.subtract(q_target, self._q_prev, out=self._step_q)
        np.multiply(self._ramp, self._step_q, out=ctrl)
        ctrl += self._q_prev
        ctrl += self._bias
        for i in range(n):
            d.ctrl[:6] = ctrl[i]
            mujoco.mj_step(m, d)
            acc += d.sensordata
        acc /= n
        self._q_prev = q_target
        if (not np.all(np.isfinite(d.qpos)) or self._warnings() > self._warnings0
                or np.any(np.abs(d.qpos[:6] - q_before) > self._max_travel)):
            self.failure = self.failure or "physics"
        elif d.ncon and self._touches_cell():
            self.failure = self.failure or "collision"
        elif np.linalg.norm(d.site_xpos[self._tcp] - T_world_tcp[:3, 3]) > self._max_err:
            self.failure = self.failure or "tracking"
        return message

    def record_failure(self, kind: str) -> None:
        """Record a failure the cell found around the arm (one of :data:`FAILURES`); the first one stays."""
        if kind not in FAILURES[1:]:
            raise ValueError(f"failure {kind!r} is not one of {FAILURES[1:]}")
        self.failure = self.failure or kind

    def _touches_cell(self) -> bool:
        """Whether a robot or tool geom is in contact with the plate, the table or a clamp."""
        g1, g2 = self.data.contact.geom1, self.data.contact.geom2
        return bool(np.any((self._robot_geom[g1] & self._cell_geom[g2]) | (self._cell_geom[g1] & self._robot_geom[g2])))

    def _warnings(self) -> int:
        """Sum of MuJoCo's warning counters."""
        return int(self.data.warning.number.sum())

    def tcp_pose(self, out: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Current 4x4 pose of the ``tcp`` site in the world [m] (written into ``out`` when given)."""
        T = np.eye(4) if out is None else out
        T[:3, :3] = self.data.site_xmat[self._tcp].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self._tcp]
        return T

    def tracking_error(self, T_world_target: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The TCP's miss of ``T_world_target`` (``target - now``): position [mm, world axes] and rotation
        vector [rad, TCP frame]."""
        R_now = self.data.site_xmat[self._tcp].reshape(3, 3)
        e_pos = (T_world_target[:3, 3] - self.data.site_xpos[self._tcp]) * 1e3
        return e_pos, rotation_vector(R_now.T @ T_world_target[:3, :3], self._quat)


def rotation_vector(R: NDArray[np.float64], quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vector of a 3x3 rotation [rad], ``quat`` a (4,) scratch buffer (MuJoCo's C conversion: this
    runs every step)."""
    mujoco.mju_mat2Quat(quat, R.ravel())
    v = quat[1:]
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return np.zeros(3)
    return (2.0 * math.atan2(n, quat[0]) / n) * v
