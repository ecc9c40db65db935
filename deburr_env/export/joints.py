"""Joint trajectories: what the simulated arm did, or what a path asks of it, as CSV or JSON in radians.

CSV columns: ``t_s`` (time from the start [s]), ``step`` (control step), ``pass`` (the clamping:
0, or 1 after the second clamping), then one column per joint (``joint_1`` ... ``joint_6``) [rad].
JSON: ``{"joint_names", "units", "dt_s", "points": [{"t_s", "step", "pass", "positions", "velocities",
"accelerations"}]}``.

Velocities [rad/s] and accelerations [rad/s²] are the samples' own finite differences
(second-order central inside, one-sided at the ends, ``numpy.gradient``), within each clamping:
what a controller that interpolates these samples is asked for, and what a check of the
joint limits reads from them.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError

import numpy as np
from numpy.typing import NDArray

__all__ = ["A0509_JOINT_NAMES", "JointTrajectory"]

#: Joint names of the A0509, as in the simulated arm and Doosan's ROS 2 description.
A0509_JOINT_NAMES = ("joint_1", "joint_2", "joint_3", "joint_4", "joint_5", "joint_6")


@dataclass(frozen=True)
class JointTrajectory:
    """Joint angles at equally spaced times.

    Attributes:
        q_rad: ``(K, 6)`` joint angles [rad].
        dt: Time between samples [s].
        passes: ``(K,)`` the clamping each sample belongs to (0, or 1 after the second clamping).
        joint_names: One name per column of ``q_rad``.
        t0_s: Time of the first sample [s]: 0 for a planned path (sample k is the target of step k),
            ``dt`` for what the arm did (sample k is its state after step k).
    """

    q_rad: NDArray[np.float64]
    dt: float
    passes: NDArray[np.int64]
    joint_names: tuple[str, ...] = A0509_JOINT_NAMES
    t0_s: float = 0.0

    def __post_init__(self) -> None:
        q = np.asarray(self.q_rad, dtype=np.float64)
        if q.ndim != 2 or q.shape[1] != len(self.joint_names) or not np.all(np.isfinite(q)):
            raise ConfigError(f"JointTrajectory.q_rad must be finite (K, {len(self.joint_names)}) joint angles, "
                              f"got shape {q.shape}")
        p = np.asarray(self.passes)
        if p.shape != (len(q),):
            raise ConfigError(f"JointTrajectory.passes must hold one entry per sample ({len(q)}), got {p.shape}")
        if not (isinstance(self.dt, (int, float)) and np.isfinite(self.dt) and self.dt > 0):
            raise ConfigError(f"JointTrajectory.dt must be a positive time [s], got {self.dt!r}")
        if not (isinstance(self.t0_s, (int, float)) and np.isfinite(self.t0_s) and self.t0_s >= 0):
            raise ConfigError(f"JointTrajectory.t0_s must be a time >= 0 [s], got {self.t0_s!r}")
        object.__setattr__(self, "q_rad", q)
        object.__setattr__(self, "passes", p.astype(np.int64))

    @property
    def qd_rad_s(self) -> NDArray[np.float64]:
        """``(K, 6)`` joint velocities [rad/s]: finite differences of ``q_rad`` within each pass."""
        return self._derivative(self.q_rad)

    @property
    def qdd_rad_s2(self) -> NDArray[np.float64]:
        """``(K, 6)`` joint accelerations [rad/s²]: finite differences of :attr:`qd_rad_s` within each pass."""
        return self._derivative(self.qd_rad_s)

    def _derivative(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        out = np.zeros_like(x)
        # A new clamping starts the arm again: no difference across it.
        bounds = np.flatnonzero(np.diff(self.passes)) + 1
        for lo, hi in zip(np.r_[0, bounds], np.r_[bounds, len(x)]):
            if hi - lo >= 2:
                out[lo:hi] = np.gradient(x[lo:hi], self.dt, axis=0, edge_order=2 if hi - lo >= 3 else 1)
        return out

    @property
    def t_s(self) -> NDArray[np.float64]:
        """Time of each sample from the start [s]."""
        return self.t0_s + np.arange(len(self.q_rad)) * self.dt

    def to_csv(self, path: str | Path) -> None:
        """Write the trajectory as CSV (columns in the module docstring)."""
        lines = [",".join(("t_s", "step", "pass", *self.joint_names))]
        for k, (t, p, q) in enumerate(zip(self.t_s, self.passes, self.q_rad)):
            lines.append(f"{t:.6f},{k},{p}," + ",".join(f"{v:.9f}" for v in q))
        Path(path).write_text("\n".join(lines) + "\n")

    def to_json(self, path: str | Path) -> None:
        """Write the trajectory as JSON (layout in the module docstring)."""
        qd, qdd = self.qd_rad_s, self.qdd_rad_s2
        points = [{"t_s": round(float(t), 6), "step": k, "pass": int(p), "positions": [round(float(v), 9) for v in q],
                   "velocities": [round(float(v), 9) for v in qd[k]],
                   "accelerations": [round(float(v), 9) for v in qdd[k]]}
                  for k, (t, p, q) in enumerate(zip(self.t_s, self.passes, self.q_rad))]
        Path(path).write_text(json.dumps({"joint_names": list(self.joint_names),
                                          "units": {"positions": "rad", "velocities": "rad/s",
                                                    "accelerations": "rad/s2", "time": "s"},
                                          "dt_s": self.dt, "points": points}, indent=1))
