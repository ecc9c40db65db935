"""Slow a path down where the arm's joints could not follow it: time scaling under speed and acceleration limits.

A path is sampled once per control period ``dt``. Interval k (from sample k-1 to k)
asks the joints for the *speed fraction*

.. math:: s_k = \\max_j \\frac{|\\Delta q_{k,j}|}{v_{max,j} \\, dt},

where the A0509's speed limits are ``v_max``. The servos lag, and the TCP leaves the
path, where ``s_k`` exceeds a fraction ``f`` of the limits (a wrist turning fast near its
singularity) or where it jumps from one interval to the next (a cut that ends with the
wrist turning fast, then a stop). :func:`speed_profile` gives the fastest profile
``e_k ≤ min(s_k, f)`` whose change per step is at most ``α``, starting and ending at
rest. Both bounds are one cumulative minimum each:

.. math:: e_k = \\min\\Big(c_k,\\; \\alpha (k+1),\\; \\alpha k + \\min_{i \\le k} (c_i - \\alpha i),\\;
          \\alpha (K-k),\\; \\min_{i \\ge k} (c_i + \\alpha i) - \\alpha k \\Big), \\quad c = \\min(s, f).

:func:`retime_path` then runs interval k at ``e_k / s_k`` of its planned rate (it lasts
``s_k / e_k`` control steps) and samples the path anew at every control step: positions
interpolated linearly, orientations by slerp, so the tool moves along the same curve,
only slower there. Cut samples keep their segment, so a slower cut is still
scored as a cut.
"""

from __future__ import annotations

from deburr_env.control.ik import A0509_JOINT_SPEED_RAD_S
from deburr_env.exceptions import ConfigError
from deburr_env.planning.motion import resample_poses
from deburr_env.planning.toolpath import ToolPath
from deburr_env.validation import check_number

import numpy as np
from numpy.typing import NDArray

__all__ = ["retime_path", "speed_fractions", "speed_profile"]

_MARGIN = 0.97


def speed_fractions(q: NDArray[np.float64], q_start: NDArray[np.float64], dt: float) -> NDArray[np.float64]:
    """``(K,)`` speed fraction ``s_k`` of each interval into sample k (interval 0 from ``q_start``)."""
    steps = np.abs(np.diff(np.vstack([np.asarray(q_start, np.float64)[:6], q]), axis=0))
    return (steps / (np.asarray(A0509_JOINT_SPEED_RAD_S) * dt)).max(axis=1)


def speed_profile(s: NDArray[np.float64], max_fraction: float, max_change: float) -> NDArray[np.float64]:
    """The fastest speed fractions ``e ≤ min(s, max_fraction)``, changing by at most ``max_change`` a step.

    The profile starts and ends at rest; ``max_change = inf`` caps the speed only.
    """
    c = np.minimum(s, max_fraction)
    if not np.isfinite(max_change):
        return c
    k = np.arange(len(c), dtype=np.float64)
    up = np.minimum(max_change * (k + 1), max_change * k + np.minimum.accumulate(c - max_change * k))
    down = np.minimum(max_change * (len(c) - k),
                      np.minimum.accumulate((c + max_change * k)[::-1])[::-1] - max_change * k)
    return np.minimum(c, np.minimum(up, down))


def retime_path(path: ToolPath, q: NDArray[np.float64], q_start: NDArray[np.float64], max_speed_fraction: float,
                max_speed_change: float = np.inf) -> ToolPath:
    """``path`` with more samples wherever its joints ``q`` ``(K, 6)`` [rad] move too fast or change speed too fast.

    Args:
        path: The path.
        q: Its joint angles (``PathCheck.q``).
        q_start: The arm's configuration before the first sample [rad].
        max_speed_fraction: Allowed fraction of the A0509's joint speed limits.
        max_speed_change: Allowed change of the speed fraction from one control step to the next.

    Returns:
        The same path where it was within both; elsewhere the same poses with interpolated poses
        between them. The first sample is kept as it is.
    """
    q = np.asarray(q, np.float64)
    if q.shape != (len(path), 6) or not np.all(np.isfinite(q)):
        raise ConfigError(f"q must be the path's finite joint angles, ({len(path)}, 6) [rad] (PathCheck.q), "
                          f"got shape {q.shape}")
    check_number("max_speed_fraction", max_speed_fraction, 1e-6, 1.0)
    if not max_speed_change > 0:
        raise ConfigError(f"max_speed_change must be positive, got {max_speed_change!r}")
    s = speed_fractions(q, q_start, path.dt)
    if len(path) < 2 or (s.max() <= max_speed_fraction
                         and np.abs(np.diff(np.r_[0.0, s, 0.0])).max() <= max_speed_change * (1 + 1e-9)):
        return path
    # 3 % below the limits: the joints do not move exactly linearly between interpolated poses.
    e = speed_profile(s, _MARGIN * max_speed_fraction, _MARGIN * max_speed_change)
    rate = np.ones_like(s)  # samples of the old path per control step, in each interval
    moving = s > 1e-12
    rate[moving] = np.minimum(e[moving] / s[moving], 1.0)
    if np.all(rate[1:] >= 1.0 - 1e-12):
        return path
    # Interval k (sample k-1 to k) lasts 1 / rate_k steps; new samples at whole steps of that clock.
    ends = np.r_[0.0, np.cumsum(1.0 / np.maximum(rate[1:], 1e-4))]
    t = np.arange(1, int(np.ceil(ends[-1] - 1e-9)) + 1, dtype=np.float64)
    t[-1] = ends[-1]  # the last sample stays the last
    k = np.clip(np.searchsorted(ends, t, side="left"), 1, len(path) - 1)
    u = np.r_[0.0, (k - 1) + (t - ends[k - 1]) / (ends[k] - ends[k - 1])]
    seg_of = np.minimum(np.ceil(u - 1e-9).astype(np.int64), len(path) - 1)
    return ToolPath(resample_poses(path.T_base_tcp, u), resample_poses(path.T_base_burr, u),
                    path.segment[seg_of].copy(), path.stroke[seg_of].copy(), path.dt, path.speed_mm_s)
