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

Only the stretches that need it are retimed. TOPP-RA runs in a window around each sample
whose finite differences pass a limit (10 samples either side, windows that overlap merged),
from and to the planned speed ``ṡ = 1`` at the window's ends (from or to rest where the
window reaches an end of the path); between windows the path keeps its planned timing. A
window too short to slow down in (TOPP-RA finds no timing from ``ṡ = 1``) is widened, twice as
wide each time, up to the whole path. (Timing whole paths cost 0.1-0.4 s a path, toppra's
reachability pass looping in Python over 3 000-4 000 grid points; the windows of a path hold
a few hundred.)

The curve is a monotone piecewise cubic (PCHIP): it stops where the samples stop, with no
overshoot. TOPP-RA holds the limits at its grid points, and a curve through a sharp turn
bends fast between them: the grid is every sample, plus quarter samples around each sample
whose planned acceleration exceeds 0.3 of the limits, and where the result's second finite
differences still exceed the limits, a grid 4 times finer there, a window around it and 10 %
less acceleration, up to three times more. The limits given to it are 0.97 (speed) and 0.9
(acceleration) of those asked for. (On 30 oracle paths a
grid of samples alone left the finite differences at up to 2.9 times the limits.) Where
toppra's interpolation scheme reports the instance uncontrollable (a numerical failure, met on
one path of 200 at MoveIt's limits), its collocation scheme is used.

The new path samples the trajectory every ``dt``: its joints are ``q(s(t))``, its TCP poses
their forward kinematics (the joints a check solves from them are those joints), its burr
frames, segments and strokes those of the old path at ``s``. The tool passes through every
planned pose, on the same curve in joint space; after a slowed-down window the samples fall
between the planned ones (a window's duration is no whole number of steps), each planned pose
within half a step of one. Where a cut was planned to start at full speed
from a stop, the curve leaves the stop with zero slope and its first step runs at up to 1.5
times the planned rate (0.45 mm against 0.40 mm a step in the test's oracle path).

:func:`joint_rates` gives the finite differences every check reads.
"""

from __future__ import annotations

import copy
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
_WINDOW = 10  # half-width of a first window around a sample over a limit [samples]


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
    curve = _shape_preserving_class()(s, np.c_[qq, s])
    planned = np.r_[0.0, (np.abs(np.diff(qq, 2, axis=0)) / dt**2 / a_max).max(axis=1), 0.0]
    refine = {int(i): _REFINE for i in np.flatnonzero(planned > _REFINE_ABOVE)}
    centres = _over(q, q_start, dt, v_max, a_max)
    half = np.full(len(centres), _WINDOW)
    y = None
    solved: dict[tuple[int, int], tuple[NDArray[np.float64], NDArray[np.float64]]] = {}
    v = np.r_[_SPEED_MARGIN * v_max, 1.0]
    for attempt in range(_ATTEMPTS):
        a = np.r_[_ACCEL_MARGIN ** (attempt + 1) * a_max, _NO_LIMIT]
        timing = _time_windows(curve, s, centres, half, refine, _constraints(v, a), solved)
        if timing is None:
            return path
        grid, sd = timing
        t_grid = _grid_times(grid, sd)
        t = np.arange(1, int(np.ceil(t_grid[-1] / dt - 1e-9)) + 1) * dt
        t[-1] = t_grid[-1]  # the last sample stays the last
        y = curve(_positions_at(grid, sd, t_grid, t))
        y[-1] = np.r_[q[-1], s[-1]]
        _, qdd = joint_rates(y[:, :6], q_start, dt)
        over = (np.abs(qdd) > a_max).any(axis=1)
        if not over.any():
            break
        # Where a sharp turn still curves too fast between grid points: a finer grid around it, a window
        # there, and a 10 % lower acceleration, again.
        near = np.unique(np.round(y[np.clip(np.flatnonzero(over) - 1, 0, len(y) - 1), 6] / dt).astype(np.int64))
        for i in near:
            for j in range(max(0, i - 3), min(len(s) - 1, i + 3)):
                refine[j] = max(refine.get(j, 1), _REFINE * 4 ** (attempt + 1))
        # The windows that held are kept as timed; those around the samples still over are timed again.
        solved = {(lo, hi): t for (lo, hi), t in solved.items() if not ((near >= lo - 3) & (near <= hi + 3)).any()}
        centres, half = np.r_[centres, near], np.r_[half, np.full(len(near), 2 * _WINDOW)]
    u = np.clip(y[:, 6] / dt - 1.0, 0.0, len(path) - 1)  # fractional index into the old samples
    seg_of = np.minimum(np.ceil(u - 1e-9).astype(np.int64), len(path) - 1)
    T_tcp = kinematics.tcp_poses(y[:, :6])
    return ToolPath(T_tcp, resample_poses(path.T_base_burr, u), path.segment[seg_of].copy(),
                    path.stroke[seg_of].copy(), dt, path.speed_mm_s)


def _over(q, q_start, dt, v_max, a_max) -> NDArray[np.int64]:
    """Indices into ``[q_start, q_0, ...]`` of the samples whose interval in or acceleration passes a limit."""
    qd, qdd = joint_rates(q, q_start, dt)
    fast = np.flatnonzero((np.abs(qd[:-1]) > v_max).any(axis=1))  # interval k: q_{k-1} -> q_k
    return np.unique(np.r_[fast, fast + 1, np.flatnonzero((np.abs(qdd) > a_max).any(axis=1))]).astype(np.int64)


def _windows(centres, half, n) -> list[tuple[int, int]]:
    """Merged index ranges ``[lo, hi]`` of ``centres ± half`` within ``[0, n - 1]``."""
    order = np.argsort(centres)
    out: list[list[int]] = []
    for c, h in zip(centres[order], half[order]):
        lo, hi = max(0, int(c - h)), min(n - 1, int(c + h))
        if out and lo <= out[-1][1]:
            out[-1][1] = max(out[-1][1], hi)
        else:
            out.append([lo, hi])
    return [(lo, hi) for lo, hi in out]


def _time_windows(curve, s, centres, half, refine, constraints, solved):
    """TOPP-RA in windows around ``centres``, the planned timing (``ṡ = 1``) between them.

    A window starts and ends at the planned speed, or at rest where it reaches an end of the path;
    one that TOPP-RA cannot time from and to the planned speed (too short to slow down in) is
    widened, twice as wide, until it can or covers the path. ``solved`` holds the windows timed
    already, ``(lo, hi)``: ``(grid, ṡ)``; the new ones are added to it.

    Returns:
        ``(grid, sd)``: the path positions [s] and speeds ``ṡ`` of the whole path, or None.
    """
    half = half.copy()
    n = len(s)
    while True:
        windows = _windows(centres, half, n)
        failed = False
        for lo, hi in windows:
            if (lo, hi) in solved:
                continue
            timed = _topp_window(curve, s, lo, hi, refine, constraints)
            if timed is None:
                if lo == 0 and hi == n - 1:
                    return None
                inside = (centres >= lo) & (centres <= hi)
                half[inside] = np.maximum(2 * half[inside], 1)
                failed = True
                break
            solved[lo, hi] = timed
        if not failed:
            break
    grid, sd, last = [], [], 0
    for lo, hi in windows:
        grid += [s[last:lo]]
        sd += [np.ones(lo - last)]
        g, x = solved[lo, hi]
        grid += [g]
        sd += [x]
        last = hi + 1
    grid += [s[last:]]
    sd += [np.ones(n - last)]
    return np.concatenate(grid), np.concatenate(sd)


def _topp_window(curve, s, lo, hi, refine, constraints):
    """``(grid, ṡ)`` on ``s[lo..hi]`` by TOPP-RA, from and to ``ṡ = 1`` (0 at the path's ends), or None."""
    import toppra.algorithm

    dt = s[1] - s[0]
    extra = [s[i] + dt * np.arange(1, parts) / parts for i, parts in refine.items() if lo <= i < hi]
    grid = np.unique(np.r_[s[lo:hi + 1], *extra]) if extra else s[lo:hi + 1]
    sub = curve.window(s[lo], s[hi])
    sd_start, sd_end = (0.0 if lo == 0 else 1.0), (0.0 if hi == len(s) - 1 else 1.0)
    # The first-order interpolation scheme is the tighter one; where its LPs report the instance
    # uncontrollable (a numerical failure: rest is always feasible), collocation.
    for pair in constraints:
        algorithm = toppra.algorithm.TOPPRA(pair, sub, gridpoints=grid, solver_wrapper="seidel")
        algorithm.compute_parameterization(sd_start, sd_end)
        data = algorithm.problem_data
        if data.return_code == toppra.algorithm.ParameterizationReturnCode.Ok:
            return grid, np.asarray(data.sd_vec, np.float64)
    return None


def _constraints(v, a) -> tuple[list, list]:
    """Speed and acceleration constraints for TOPP-RA, with the interpolation scheme, and with collocation."""
    return _constraints_of(tuple(v), tuple(a))


@functools.lru_cache(maxsize=16)
def _constraints_of(v: tuple[float, ...], a: tuple[float, ...]) -> tuple[list, list]:
    # Built once per limit: each constraint formats its limits for a log line as it is built.
    import toppra.constraint as tc

    v, a = np.asarray(v), np.asarray(a)

    return tuple([tc.JointVelocityConstraint(np.c_[-v, v]),
                  tc.JointAccelerationConstraint(np.c_[-a, a], discretization_scheme=scheme)]
                 for scheme in (tc.DiscretizationType.Interpolation, tc.DiscretizationType.Collocation))


def _grid_times(grid, sd) -> NDArray[np.float64]:
    """The time [s] at each grid point of the timing ``ṡ`` at ``grid`` (constant acceleration between them)."""
    return np.r_[0.0, np.cumsum(2.0 * np.diff(grid) / (sd[:-1] + sd[1:]))]


def _positions_at(grid, sd, t_grid, t) -> NDArray[np.float64]:
    """Path positions ``s(t)`` of the timing ``ṡ`` at ``grid`` (reached at ``t_grid``), constant acceleration between
    grid points.

    What ``toppra.parametrizer.ParametrizeConstAccel`` computes, vectorised (its loops over the grid points
    cost more than the TOPP-RA windows).
    """
    ds = np.diff(grid)
    accel = 0.5 * np.diff(sd**2) / ds
    i = np.clip(np.searchsorted(t_grid, t, side="right") - 1, 0, len(ds) - 1)
    tau = t - t_grid[i]
    return np.minimum(grid[i] + sd[i] * tau + 0.5 * accel[i] * tau**2, grid[-1])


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

        def window(self, s_lo: float, s_hi: float) -> ShapePreservingPath:
            """The same curve, its interval ``[s_lo, s_hi]`` (TOPP-RA times a path over its whole interval)."""
            out = copy.copy(self)
            out._interval = np.array([s_lo, s_hi])
            return out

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
