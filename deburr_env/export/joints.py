"""Joint trajectories: what the simulated arm did, or what a path asks of it, as CSV or JSON in radians.

Each clamping (pass) is exported as a trajectory from rest to rest, as a controller that starts
from a standstill takes it: its first points hold the arm at the pass's start configuration
(the cell's home before a planned path) for one control period, its last point repeats the
last sample. These *rest points* carry ``step`` -1; every other point is the sample of one
control step.

CSV columns: ``t_s`` (time of the point from the trajectory's start, the rest points included
[s]), ``step`` (control step; -1 for a rest point), ``pass`` (the clamping: 0, or 1 after the second
clamping), then one column per joint (``joint_1`` ... ``joint_6``) [rad].
JSON: ``{"joint_names", "units", "dt_s", "points": [{"t_s", "step", "pass", "positions", "velocities",
"accelerations"}]}``.

Velocities [rad/s] and accelerations [rad/s²] are the points' own differences within each pass,
``(q[i+1] - q[i-1]) / 2 dt`` and ``(q[i+1] - 2 q[i] + q[i-1]) / dt²``, with the rest held beyond
both ends: what a controller that interpolates the points is asked for, and exactly what a check of
the joint limits reads from the positions (the same second differences as
:func:`~deburr_env.control.retime.joint_rates`, which the path check holds within the DRCF limits).
At the first and the last point of every pass both are 0.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

from deburr_env.exceptions import ConfigError

import numpy as np
from numpy.typing import NDArray

__all__ = ["A0509_JOINT_NAMES", "JointTrajectory", "TrajectoryPoints", "read_points"]

#: Joint names of the A0509, as in the simulated arm and Doosan's ROS 2 description.
A0509_JOINT_NAMES = ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6")


class TrajectoryPoints(NamedTuple):
    """The exported points of a :class:`JointTrajectory` (``N`` of them: its samples and the rest points)."""

    t_s: NDArray[np.float64]  #: ``(N,)`` time from the trajectory's start [s]
    step: NDArray[np.int64]  #: ``(N,)`` control step of the sample; -1 for a rest point
    passes: NDArray[np.int64]  #: ``(N,)`` the clamping
    q_rad: NDArray[np.float64]  #: ``(N, 6)`` joint angles [rad]
    qd_rad_s: NDArray[np.float64]  #: ``(N, 6)`` velocities [rad/s]
    qdd_rad_s2: NDArray[np.float64]  #: ``(N, 6)`` accelerations [rad/s²]


@dataclass(frozen=True)
class JointTrajectory:
    """Joint angles at equally spaced times.

    Attributes:
        q_rad: ``(K, 6)`` joint angles [rad].
        dt: Time between samples [s].
        passes: ``(K,)`` the clamping each sample belongs to (0, or 1 after the second clamping).
        joint_names: One name per column of ``q_rad``.
        t0_s: Time of the first exported point (the first rest point) [s].
        start_rad: ``(6,)`` the configuration the arm rests at before the first sample [rad] (the cell's
            home before a planned path, where sample 0 is the target of step 0); None: at the first
            sample. Later passes start at rest at their own first sample.
    """

    q_rad: NDArray[np.float64]
    dt: float
    passes: NDArray[np.int64]
    joint_names: tuple[str, ...] = A0509_JOINT_NAMES
    t0_s: float = 0.0
    start_rad: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        q = np.asarray(self.q_rad, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != len(self.joint_names) or len(q) == 0 or not np.all(np.isfinite(q)):
            raise ConfigError(f"JointTrajectory.q_rad must be finite (K, {len(self.joint_names)}) joint angles, "
                              f"K >= 1, got shape {q.shape}")
        p = np.asarray(self.passes)
        if p.shape != (len(q),):
            raise ConfigError(f"JointTrajectory.passes must hold one entry per sample ({len(q)}), got {p.shape}")
        if not (isinstance(self.dt, (int, float)) and np.isfinite(self.dt) and self.dt > 0):
            raise ConfigError(f"JointTrajectory.dt must be a positive time [s], got {self.dt!r}")
        if not (isinstance(self.t0_s, (int, float)) and np.isfinite(self.t0_s) and self.t0_s >= 0):
            raise ConfigError(f"JointTrajectory.t0_s must be a time >= 0 [s], got {self.t0_s!r}")
        if self.start_rad is not None:
            start = np.asarray(self.start_rad, dtype=np.float64)
            if start.shape != (len(self.joint_names),) or not np.all(np.isfinite(start)):
                raise ConfigError(f"JointTrajectory.start_rad must be {len(self.joint_names)} finite joint angles "
                                  f"[rad] (or None: at rest at the first sample), got shape {start.shape}")
            object.__setattr__(self, "start_rad", start)
        object.__setattr__(self, "q_rad", q)
        object.__setattr__(self, "passes", p.astype(np.int64))

    def points(self) -> TrajectoryPoints:
        """Every exported point, rest points included (module docstring), with its velocities and accelerations."""
        q, qd, qdd, steps, passes = [], [], [], [], []
        for i, (lo, hi) in enumerate(_pass_bounds(self.passes)):
            x = self.q_rad[lo:hi]
            rest = self.start_rad if i == 0 and self.start_rad is not None else x[0]
            # Held once where the rest is the first sample itself, twice where the arm starts elsewhere: the
            # first point's differences are then 0 either way.
            head = [rest] if np.array_equal(rest, x[0]) else [rest, rest]
            x = np.vstack([*head, x, x[-1]])
            d1, d2 = _differences(x, self.dt)
            q.append(x)
            qd.append(d1)
            qdd.append(d2)
            steps.append(np.r_[np.full(len(head), -1), np.arange(lo, hi), -1])
            passes.append(np.full(len(x), self.passes[lo]))
        q = np.vstack(q)
        return TrajectoryPoints(self.t0_s + np.arange(len(q)) * self.dt, np.concatenate(steps),
                                np.concatenate(passes), q, np.vstack(qd), np.vstack(qdd))

    @property
    def qd_rad_s(self) -> NDArray[np.float64]:
        """``(K, 6)`` joint velocities at the samples [rad/s] (the points' differences, module docstring)."""
        pts = self.points()
        return pts.qd_rad_s[pts.step >= 0]

    @property
    def qdd_rad_s2(self) -> NDArray[np.float64]:
        """``(K, 6)`` joint accelerations at the samples [rad/s²] (the points' second differences)."""
        pts = self.points()
        return pts.qdd_rad_s2[pts.step >= 0]

    def to_csv(self, path: str | Path) -> None:
        """Write the trajectory's points as CSV (columns in the module docstring)."""
        pts = self.points()
        lines = [",".join(("t_s", "step", "pass", *self.joint_names))]
        for t, k, p, q in zip(pts.t_s, pts.step, pts.passes, pts.q_rad):
            lines.append(f"{t:.6f},{k},{p}," + ",".join(f"{v:.9f}" for v in q))
        Path(path).write_text("\n".join(lines) + "\n")

    def to_json(self, path: str | Path) -> None:
        """Write the trajectory's points as JSON (layout in the module docstring)."""
        pts = self.points()
        points = [{"t_s": round(float(t), 6), "step": int(k), "pass": int(p),
                   "positions": [round(float(v), 9) for v in q],
                   "velocities": [round(float(v), 9) for v in qd], "accelerations": [round(float(v), 9) for v in qdd]}
                  for t, k, p, q, qd, qdd in zip(pts.t_s, pts.step, pts.passes, pts.q_rad, pts.qd_rad_s,
                                                  pts.qdd_rad_s2)]
        Path(path).write_text(json.dumps({"joint_names": list(self.joint_names),
                                          "units": {"positions": "rad", "velocities": "rad/s",
                                                    "accelerations": "rad/s2", "time": "s"},
                                          "dt_s": self.dt, "points": points}, indent=1))


def read_points(points: list[dict], dt: float, speed_limits_rad_s: NDArray[np.float64],
                accel_limits_rad_s2: NDArray[np.float64]) -> dict[str, float]:
    """What a controller reads from exported points (``points`` of the JSON, or of the ROS 2 message), against limits.

    ``points``: dicts with ``positions``, ``velocities``, ``accelerations`` and (JSON) ``pass``; ``dt`` [s]
    between them. Returns, as fractions of the limits ``(6,)`` [rad/s, rad/s²], the largest:
    ``rest`` (velocity or acceleration at the first or last point of a pass), ``velocity_vs_positions`` and
    ``acceleration_vs_positions`` (a field against the positions' own central / second differences, the
    rest held beyond both ends), and ``speed`` / ``acceleration`` (the fields themselves).
    """
    v_max, a_max = np.asarray(speed_limits_rad_s, np.float64), np.asarray(accel_limits_rad_s2, np.float64)
    q = np.array([p["positions"] for p in points], np.float64)
    qd = np.array([p["velocities"] for p in points], np.float64)
    qdd = np.array([p["accelerations"] for p in points], np.float64)
    passes = np.array([p.get("pass", 0) for p in points])
    out = dict.fromkeys(("rest", "velocity_vs_positions", "acceleration_vs_positions", "speed", "acceleration"), 0.0)
    for lo, hi in _pass_bounds(passes):
        d1, d2 = _differences(q[lo:hi], dt)
        ends = [lo, hi - 1]
        out["rest"] = max(out["rest"], float(np.abs(qd[ends] / v_max).max()), float(np.abs(qdd[ends] / a_max).max()))
        out["velocity_vs_positions"] = max(out["velocity_vs_positions"], float(np.abs((qd[lo:hi] - d1) / v_max).max()))
        out["acceleration_vs_positions"] = max(out["acceleration_vs_positions"],
                                               float(np.abs((qdd[lo:hi] - d2) / a_max).max()))
    out["speed"] = float(np.abs(qd / v_max).max())
    out["acceleration"] = float(np.abs(qdd / a_max).max())
    return out


def _pass_bounds(passes: NDArray[np.int64]) -> list[tuple[int, int]]:
    """``(start, stop)`` of each pass' run of points (a new clamping starts the arm again: no difference across)."""
    bounds = np.flatnonzero(np.diff(passes)) + 1
    return list(zip(np.r_[0, bounds].tolist(), np.r_[bounds, len(passes)].tolist()))


def _differences(x: NDArray[np.float64], dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Central and second differences of points ``x`` ``(N, 6)`` ``dt`` apart, the first and last held beyond."""
    padded = np.vstack([x[:1], x, x[-1:]])
    return (padded[2:] - padded[:-2]) / (2 * dt), (padded[2:] - 2 * padded[1:-1] + padded[:-2]) / dt**2
