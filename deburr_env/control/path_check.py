"""Check a planned path before the arm runs it: reachable, within the joint limits and speeds, free of the cell.

:class:`PathChecker` solves the whole path in closed form
(:class:`~deburr_env.control.kinematics.ArmKinematics`: the configuration a
differential IK started at ``home`` tracks) and asks, in this order:

* is every pose within the arm's reach (``"reach"``)?
* are all joints more than ``limit_margin_rad`` from their limits (``"joint-limits"``)?
* does any joint need more than ``max_speed_fraction`` of its speed limit between two
  samples (``"speed"``)? The servos then lag and the TCP leaves the path: a wrist turning
  fast near its singularity (q5 near zero) is the usual case;
* does any joint accelerate faster than ``accel_limit_scale`` times the A0509's acceleration
  limits (1: the DRCF values its controller plans with), read from the samples' second finite
  differences with the arm at rest before and after (``"acceleration"``)? A path over them is
  one the real controller refuses or runs slower than the sim; on the simulated servos, a cut
  that ended with the wrist turning fast, then a stop, overshot by 13 mm;
* does any robot or tool geom touch the plate, the table or a clamp (``"collision"``:
  MuJoCo's collision detection on every ``stride``-th configuration and at every change of
  segment, with ``clamp_clearance_mm`` of room around the clamps)?

It uses its own ``MjData``: the scene's state is not touched, so any planner, the
user's own included, can be checked. A path failing ``"speed"`` or ``"acceleration"``
is time-parameterised within the limits (:func:`~deburr_env.control.retime.retime_path`, TOPP-RA):
same curve, slower where it must be.
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.control.arm_driver import _CELL_CONTYPE, _ROBOT_CONTYPE
from deburr_env.control.kinematics import ArmKinematics
from deburr_env.control.retime import DRCF_ACCEL_RAD_S2, DRCF_SPEED_RAD_S, joint_rates, speed_fractions
from deburr_env.exceptions import ConfigError
from deburr_env.planning.toolpath import ToolPath
from deburr_env.validation import check_integer, check_number

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["REASONS", "PathCheck", "PathChecker", "check_kinematics", "check_path"]

#: Values of :attr:`PathCheck.reason`, in the order they are checked.
REASONS = ("", "reach", "joint-limits", "speed", "acceleration", "collision")


@dataclass(frozen=True)
class PathCheck:
    """The verdict on one path.

    Attributes:
        ok: No sample failed.
        reason: One of :data:`REASONS` (``""`` when ok; else the first check that failed).
        sample: Index of the first failing sample of that check (-1 when ok).
        contacts: ``(geom, geom)`` names in contact at that sample (collisions only).
        peak_speed_fraction: Largest joint speed the path needs, as a fraction of that joint's limit.
        min_limit_margin_rad: Smallest distance of a joint to its limit along the path [rad].
        checked: Number of configurations checked for contacts.
        q: ``(K, 6)`` joint angles along the path [rad] (None when a pose is out of reach).
    """

    ok: bool
    reason: str
    sample: int
    contacts: tuple[tuple[str, str], ...]
    peak_speed_fraction: float
    min_limit_margin_rad: float
    checked: int
    q: NDArray[np.float64] | None = None


def _samples(path: ToolPath, stride: int) -> NDArray[np.int64]:
    n = len(path)
    idx = np.arange(0, n, stride)
    changes = np.flatnonzero(np.diff(path.segment)) + 1
    return np.unique(np.r_[idx, changes, changes - 1, n - 1]) if n else idx


class PathChecker:
    """Checks paths on one cell model; holds the model's kinematics and a scratch ``MjData``.

    Args:
        model: The cell model (``scene.model``). Its clamps and sole are read at each check, so one
            checker serves every episode of an env.
        stride: Check contacts at every ``stride``-th sample (and wherever the segment changes).
        limit_margin_rad: Least distance to a joint limit [rad].
        max_speed_fraction: Largest joint speed allowed, as a fraction of the A0509's limits.
        accel_limit_scale: Joint acceleration allowed, as a multiple of the A0509's acceleration limits
            (DRCF: 360 deg/s² J1-J3, 720 deg/s² J4-J6, what its controller plans with; 1 by default).
            Measured on the simulated servos: at 4 times those the TCP stayed within 0.2 mm in cuts; at
            8 times, a cut whose wrist spun up to 0.78 of its speed limit in 6 steps left the path by
            9 mm, and a stop at 20 times them overshot by 13 mm.
        clamp_clearance_mm: Least distance of the arm and tool from a clamp [mm]: the physics arm
            runs a fraction of a millimetre off the path, and contacts are checked every few
            millimetres, so a path that only grazes a clamp here would touch it in the physics.
    """

    def __init__(self, model: mujoco.MjModel, *, stride: int = 5, limit_margin_rad: float = 0.02,
                 max_speed_fraction: float = 0.8, accel_limit_scale: float = 1.0,
                 clamp_clearance_mm: float = 2.0) -> None:
        self.stride = check_integer("stride", stride, 1)
        self.limit_margin = check_number("limit_margin_rad", limit_margin_rad, 0.0, 1.0)
        self.max_speed_fraction = check_number("max_speed_fraction", max_speed_fraction, 0.0, 1.0)
        self.clamp_clearance = check_number("clamp_clearance_mm", clamp_clearance_mm, 0.0, 50.0) * 1e-3
        if self.max_speed_fraction <= 0:
            raise ConfigError("max_speed_fraction must be in (0, 1]: no path moves at zero joint speed")
        self.accel_limit_scale = check_number("accel_limit_scale", accel_limit_scale, 0.1, 100.0)
        #: Joint speeds and accelerations a path may ask for [rad/s, rad/s²].
        self.speed_limits_rad_s = self.max_speed_fraction * DRCF_SPEED_RAD_S
        self.accel_limits_rad_s2 = self.accel_limit_scale * DRCF_ACCEL_RAD_S2
        self.model = model
        self.kinematics = ArmKinematics.from_model(model)
        self._data = mujoco.MjData(model)
        self._home = model.key("home").qpos.copy()
        self._lo, self._hi = model.jnt_range[:6, 0].copy(), model.jnt_range[:6, 1].copy()
        self._robot = model.geom_contype == _ROBOT_CONTYPE
        self._cell = model.geom_contype == _CELL_CONTYPE
        self._clamp = np.array([self._cell[g] and model.geom(g).name.startswith("clamp")
                                for g in range(model.ngeom)])

    def check(self, path: ToolPath, q_start: NDArray[np.float64] | None = None) -> PathCheck:
        """Check ``path`` for an arm starting at ``q_start`` (default: the ``home`` keyframe) [rad]."""
        q_start = self._home[:6] if q_start is None else np.asarray(q_start, np.float64)[:6]
        check = check_kinematics(self.kinematics, path, q_start, (self._lo, self._hi), self.limit_margin,
                                 self.max_speed_fraction, self.accel_limits_rad_s2)
        if not check.ok or len(path) == 0:
            return check
        return self._contacts(path, check.q, check.peak_speed_fraction, check.min_limit_margin_rad)

    def _contacts(self, path: ToolPath, q: NDArray[np.float64], peak: float, least: float) -> PathCheck:
        m, d = self.model, self._data
        samples = _samples(path, self.stride)
        saved = m.geom_margin[self._clamp].copy()
        m.geom_margin[self._clamp] = self.clamp_clearance
        try:
            for count, i in enumerate(samples, 1):
                d.qpos[:6] = q[i]
                mujoco.mj_kinematics(m, d)
                mujoco.mj_collision(m, d)
                if not d.ncon:
                    continue
                g1, g2 = d.contact.geom1, d.contact.geom2
                hit = (self._robot[g1] & self._cell[g2]) | (self._cell[g1] & self._robot[g2])
                if hit.any():
                    names = tuple((m.geom(int(a)).name or str(a), m.geom(int(b)).name or str(b))
                                  for a, b in zip(g1[hit], g2[hit]))
                    return PathCheck(False, "collision", int(i), names, peak, least, count, q)
        finally:
            m.geom_margin[self._clamp] = saved
        return PathCheck(True, "", -1, (), peak, least, len(samples), q)


def check_kinematics(kinematics: ArmKinematics, path: ToolPath, q_start: NDArray[np.float64],
                     joint_range: tuple[NDArray[np.float64], NDArray[np.float64]], limit_margin_rad: float,
                     max_speed_fraction: float, accel_limits_rad_s2: NDArray[np.float64]) -> PathCheck:
    """The checks that need no cell model, in order: reach, joint limits, speed, acceleration.

    ``joint_range`` is ``(lo, hi)`` per joint [rad]; ``max_speed_fraction`` of the DRCF speed limits and
    ``accel_limits_rad_s2`` ``(6,)`` bound the samples' finite differences
    (:func:`~deburr_env.control.retime.joint_rates`).
    An ok answer has checked no contacts (``checked`` 0).
    """
    if len(path) == 0:
        return PathCheck(True, "", -1, (), 0.0, float("inf"), 0, np.zeros((0, 6)))
    q, reachable = kinematics.joint_path(path.T_base_tcp, q_start)
    if not reachable.all():
        return PathCheck(False, "reach", int(np.argmin(reachable)), (), float("nan"), float("nan"), 0)
    lo, hi = joint_range
    margin = np.minimum(q - lo, hi - q).min(axis=1)
    speed = speed_fractions(q, q_start, path.dt)
    peak, least = float(speed.max()), float(margin.min())
    if least < limit_margin_rad:
        return PathCheck(False, "joint-limits", int(np.argmax(margin < limit_margin_rad)), (), peak, least, 0, q)
    if peak > max_speed_fraction:
        return PathCheck(False, "speed", int(np.argmax(speed > max_speed_fraction)), (), peak, least, 0, q)
    _, qdd = joint_rates(q, q_start, path.dt)  # from rest, to rest
    too_fast = (np.abs(qdd) > np.asarray(accel_limits_rad_s2) * (1 + 1e-9)).any(axis=1)
    if too_fast.any():
        return PathCheck(False, "acceleration", min(max(int(np.argmax(too_fast)) - 1, 0), len(path) - 1), (), peak,
                         least, 0, q)
    return PathCheck(True, "", -1, (), peak, least, 0, q)


def check_path(model: mujoco.MjModel, path: ToolPath, **settings) -> PathCheck:
    """Check ``path`` on ``model`` once (:class:`PathChecker`'s settings as keywords); an arm starting at home.

    For many paths on one model, make one :class:`PathChecker` and call its ``check``.
    """
    return PathChecker(model, **settings).check(path)
