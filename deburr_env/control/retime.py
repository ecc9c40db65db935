"""Time-parameterise a path within the arm's joint speed and acceleration limits (TOPP-RA, ``toppra``).

A path is sampled once per control period ``dt``: sample k is the target of control step k,
and the arm stands at ``q_start`` before. Its closed-form joints ``q_k`` define a geometric
path in joint space, parameterised by the *planned* time ``s`` (``s = 0`` at ``q_start``,
``s = (k + 1) dt`` at sample k): a cubic spline ``q(s)`` through ``q_start, q_0, ..., q_{K-1}``.
TOPP-RA (Pham & Pham 2018, the ``toppra`` package) finds the fastest ``ṡ(s)`` with

.. math:: |q'(s)\\,\\dot s| \\le v_{max}, \\qquad
          |q'(s)\\,\\ddot s + q''(s)\\,\\dot s^2| \\le a_{max}, \\qquad \\dot s \\le 1,

at rest at both ends. ``ṡ ≤ 1`` means never faster than planned: a cut is planned at the
cutting speed (``ToolPath.speed_mm_s``), so it never runs faster than that, and runs at it
wherever the joints allow. (It is a seventh path coordinate equal to ``s``, whose speed limit
is 1.)

The curve is a monotone piecewise cubic (PCHIP): it stops where the samples stop, with no
overshoot. TOPP-RA holds the limits at its grid points, and a curve through a sharp turn
bends fast between them: the grid is every sample, plus quarter samples around each sample
whose planned acceleration exceeds 0.3 of the limits, and where the result's second finite
differences still exceed the limits, a grid 4 times finer there and 10 % less acceleration, up
to three times more. The limits given to it are 0.97 (speed) and 0.9 (acceleration) of those
asked for. (On 30 oracle paths a
grid of samples alone left the finite differences at up to 2.9 times the limits.) Where
toppra's interpolation scheme reports the instance uncontrollable (a numerical failure, met on
one path of 200 at MoveIt's limits), its collocation scheme is used.

The new path samples the trajectory every ``dt``: its joints are ``q(s(t))``, its TCP poses
their forward kinematics (the joints a check solves from them are those joints), its burr
frames, segments and strokes those of the old path at ``s``. The tool passes through every
planned pose, on the same curve in joint space. Where a cut was planned to start at full speed
from a stop, the curve leaves the stop with zero slope and its first step runs at up to 1.5
times the planned rate (0.45 mm against 0.40 mm a step in the test's oracle path).

:func:`joint_rates` gives the finite differences every check reads.
"""

from __future__ import annotations

import functools
from typing import TYPE_CHECKING

from deburr_env.control.ik import A0509_JOINT_ACCEL_RAD_S2, A0509_JOINT_SPEED_RAD_S
from deburr_env.exceptions import ConfigError
from deburr_env.planning.motion import resample_poses
from deburr_env.planning.toolpath import ToolPath

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from deburr_env.control.kinematics import ArmKinematics

__all__ = ["DRCF_ACCEL_RAD_S2", "DRCF_SPEED_RAD_S", "joint_rates", "retime_path", "speed_fractions"]

#: The A0509's joint speed and acceleration limits in its controller (DRCF) [rad/s, rad/s²].
DRCF_SPEED_RAD_S = np.asarray(A0509_JOINT_SPEED_RAD_S)
DRCF_ACCEL_RAD_S2 = np.asarray(A0509_JOINT_ACCEL_RAD_S2)

_SPEED_MARGIN, _ACCEL_MARGIN = 0.97, 0.9
_REFINE_ABOVE, _REFINE = 0.3, 4  # refine where the planned acceleration exceeds 0.3 of the limit, to dt / 4
_NO_LIMIT = 1e3  # acceleration "limit" of the time coordinate [1/s]
_ATTEMPTS = 4


def _refined(s: NDArray[np.float64], around: NDArray[np.int64], parts: int) -> NDArray[np.float64]:
    """Grid points: every ``s``, and ``parts`` per interval within 3 intervals of the samples ``around``."""
    dt = s[1] - s[0]
    near = np.unique(np.clip((np.asarray(around)[:, None] + np.arange(-3, 3)).ravel(), 0, len(s) - 2))
    return np.unique(np.r_[s, (s[near, None] + dt * np.arange(1, parts) / parts).ravel()])


def speed_fractions(q: NDArray[np.float64], q_start: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """``(K,)`` speed fraction ``s_k = max_j |Δq_kj| / (v_max,j dt)`` of each interval into sample k (interval 0
    from ``q_start``), against the DRCF speed limits."""
    steps = np.abs(np.diff(np.vstack([np.asarray(q_start, np.float64)[:6], q]), axis=0))
    return (steps / (DRCF_SPEED_RAD_S * dt)).max(axis=1)


def joint_rates(q: NDArray[np.float64], q_start: NDArray[np.float64], dt: float
                ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Finite differences of joint samples ``q`` ``(K, 6)`` [rad], the arm at rest at ``q_start`` before and after.

    Returns:
        ``(qd, qdd)``: ``(K + 1, 6)`` velocities of the intervals from ``q_start`` to sample 0, ...,
        sample K-1 and a last one (zero: the arm stops) [rad/s]; ``(K + 1, 6)`` accelerations at
        ``q_start`` and at each sample, ``(q_{k+1} - 2 q_k + q_{k-1}) / dt²`` [rad/s²].
    """
    q_start = np.asarray(q_start, np.float64)[:6]
    qq = np.vstack([q_start, q_start, q, q[-1:] if len(q) else q_start[None]])
    qd = np.diff(qq, axis=0) / dt
    return qd[1:], np.diff(qd, axis=0) / dt


def _within(q, q_start, dt, v_max, a_max) -> bool:
    qd, qdd = joint_rates(q, q_start, dt)
    return bool((np.abs(qd) <= v_max * (1 + 1e-9)).all() and (np.abs(qdd) <= a_max * (1 + 1e-9)).all())


def retime_path(path: ToolPath, q: NDArray[np.float64], q_start: NDArray[np.float64], kinematics: ArmKinematics,
                speed_limits_rad_s: NDArray[np.float64], accel_limits_rad_s2: NDArray[np.float64]) -> ToolPath:
    """``path`` run as fast as its joints ``q`` ``(K, 6)`` [rad] may within the limits, never faster than planned.

    Args:
        path: The path (TCP poses in the world = base frame).
        q: Its joint angles (``PathCheck.q``).
        q_start: The arm's configuration before the first sample [rad].
        kinematics: The arm's kinematics (poses of the new samples).
        speed_limits_rad_s: ``(6,)`` joint speed limits [rad/s].
        accel_limits_rad_s2: ``(6,)`` joint acceleration limits [rad/s²].

    Returns:
        ``path`` itself when its samples are within both limits already (finite differences, from and to
        rest); else the retimed path (module docstring), or ``path`` when TOPP-RA finds no
        parameterisation (the caller's check then fails as before).
    """
    import toppra.algorithm
    import toppra.constraint as tc

    q = np.asarray(q, np.float64)
    if q.shape != (len(path), 6) or not np.all(np.isfinite(q)):
        raise ConfigError(f"q must be the path's finite joint angles, ({len(path)}, 6) [rad] (PathCheck.q), "
                          f"got shape {q.shape}")
    v_max = _limits("speed_limits_rad_s", speed_limits_rad_s)
    a_max = _limits("accel_limits_rad_s2", accel_limits_rad_s2)
    dt = path.dt
    q_start = np.asarray(q_start, np.float64)[:6]
    if len(path) < 2 or _within(q, q_start, dt, v_max, a_max):
        return path
    qq = np.vstack([q_start, q])
    s = np.arange(len(qq)) * dt
    planned = np.r_[0.0, (np.abs(np.diff(qq, 2, axis=0)) / dt**2 / a_max).max(axis=1), 0.0]
    grid = _refined(s, np.flatnonzero(planned > _REFINE_ABOVE), _REFINE)
    curve = _shape_preserving_class()(s, np.c_[qq, s])
    v = np.r_[_SPEED_MARGIN * v_max, 1.0]
    for attempt in range(_ATTEMPTS):
        a = np.r_[_ACCEL_MARGIN ** (attempt + 1) * a_max, _NO_LIMIT]
        # The first-order interpolation scheme is the tighter one; where its LPs report the instance
        # uncontrollable (a numerical failure: rest is always feasible), collocation.
        for scheme in (tc.DiscretizationType.Interpolation, tc.DiscretizationType.Collocation):
            constraints = [tc.JointVelocityConstraint(np.c_[-v, v]),
                           tc.JointAccelerationConstraint(np.c_[-a, a], discretization_scheme=scheme)]
            trajectory = toppra.algorithm.TOPPRA(constraints, curve, gridpoints=grid,
                                                 parametrizer="ParametrizeConstAccel").compute_trajectory(0.0, 0.0)
            if trajectory is not None:
                break
        if trajectory is None:
            return path
        t = np.arange(1, int(np.ceil(trajectory.duration / dt - 1e-9)) + 1) * dt
        t[-1] = trajectory.duration  # the last sample stays the last
        y = trajectory(t)
        y[-1] = np.r_[q[-1], s[-1]]
        _, qdd = joint_rates(y[:, :6], q_start, dt)
        over = (np.abs(qdd) > a_max).any(axis=1)
        if not over.any():
            break
        # Where a sharp turn still curves too fast between grid points: a finer grid around it and
        # a 10 % lower acceleration, again.
        near = np.unique(np.round(y[np.clip(np.flatnonzero(over) - 1, 0, len(y) - 1), 6] / dt).astype(np.int64))
        grid = np.union1d(grid, _refined(s, near, _REFINE * 4 ** (attempt + 1)))
    u = np.clip(y[:, 6] / dt - 1.0, 0.0, len(path) - 1)  # fractional index into the old samples
    seg_of = np.minimum(np.ceil(u - 1e-9).astype(np.int64), len(path) - 1)
    T_tcp = kinematics.tcp_poses(y[:, :6])
    return ToolPath(T_tcp, resample_poses(path.T_base_burr, u), path.segment[seg_of].copy(),
                    path.stroke[seg_of].copy(), dt, path.speed_mm_s)


@functools.cache
def _shape_preserving_class() -> type:
    # toppra imports matplotlib.pyplot (0.7 s): only a path that needs retiming pays for it.
    from scipy.interpolate import PchipInterpolator
    from toppra.interpolator import AbstractGeometricPath

    class ShapePreservingPath(AbstractGeometricPath):
        """A monotone piecewise cubic (PCHIP) through the samples, for TOPP-RA: where the samples stop or turn,
        it stops or turns there, without the overshoot of a cubic spline (which turned a tool 5 mrad past a
        planned stop, and back)."""

        def __init__(self, s: NDArray[np.float64], y: NDArray[np.float64]) -> None:
            self._f = (f := PchipInterpolator(s, y, axis=0)), f.derivative(), f.derivative(2)
            self._interval = np.array([s[0], s[-1]])
            self._dof = y.shape[1]

        def __call__(self, path_positions, order: int = 0) -> NDArray[np.float64]:
            return self._f[order](path_positions)

        @property
        def dof(self) -> int:
            return self._dof

        @property
        def path_interval(self) -> NDArray[np.float64]:
            return self._interval

    return ShapePreservingPath


def _limits(name: str, value) -> NDArray[np.float64]:
    v = np.asarray(value, np.float64)
    if v.shape != (6,) or not np.all(np.isfinite(v)) or not (v > 0).all():
        raise ConfigError(f"{name} must be 6 positive finite limits, one per joint, got {value!r}")
    return v
