"""A planned TCP path, sampled at the control rate, and its exports for people and for a real cell."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.validation import check_number

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["SEGMENT_NAMES", "ToolPath"]

#: Meaning of :attr:`ToolPath.segment` values: "cut" runs along a burr root, "cross" across a burr,
#: outward, where a clamp stops the root cut.
SEGMENT_NAMES = ("transit", "approach", "cut", "exit", "cross")
TRANSIT, APPROACH, CUT, EXIT, CROSS = range(5)


@dataclass(frozen=True)
class ToolPath:
    """TCP targets in the robot base frame (= world), one per control step.

    Attributes:
        T_base_tcp: ``(K, 4, 4)`` TCP target poses [m].
        T_base_burr: ``(K, 4, 4)`` burr frame at each sample (columns: clockwise
            tangent, outward normal, z up) [m]; outside cuts, the frame of the
            nearest cut sample. Residual actions act in it.
        segment: ``(K,)`` int8, an index into :data:`SEGMENT_NAMES`.
        stroke: ``(K,)`` int16, the stroke each sample belongs to.
        dt: Time between samples [s].
        speed_mm_s: Cutting speed [mm/s].
    """

    T_base_tcp: NDArray[np.float64]
    T_base_burr: NDArray[np.float64]
    segment: NDArray[np.int8]
    stroke: NDArray[np.int16]
    dt: float
    speed_mm_s: float

    def __post_init__(self) -> None:
        arrays = {"T_base_tcp": self.T_base_tcp, "T_base_burr": self.T_base_burr, "segment": self.segment,
                  "stroke": self.stroke}
        for name, a in arrays.items():
            if not isinstance(a, np.ndarray) or a.dtype.kind not in "biuf":
                raise ConfigError(f"ToolPath.{name} must be a numeric numpy array, got {type(a).__name__}")
        k = len(self.T_base_tcp)
        if self.T_base_tcp.shape != (k, 4, 4) or self.T_base_burr.shape != (k, 4, 4):
            raise ConfigError(f"path poses must be (K, 4, 4), got {self.T_base_tcp.shape} / {self.T_base_burr.shape}")
        if self.segment.shape != (k,) or self.stroke.shape != (k,):
            raise ConfigError("path segment and stroke arrays must have one entry per pose")
        for name in ("T_base_tcp", "T_base_burr"):
            T = arrays[name]
            if not np.all(np.isfinite(T)):
                raise ConfigError(f"ToolPath.{name} contains NaN or inf")
            R = T[:, :3, :3]
            if k and (np.abs(np.einsum("kji,kjl->kil", R, R) - np.eye(3)).max() > 1e-6
                      or np.abs(T[:, 3] - (0.0, 0.0, 0.0, 1.0)).max() > 0):
                raise ConfigError(f"ToolPath.{name} holds poses that are not rigid transforms")
        if k and (self.segment.min() < 0 or self.segment.max() >= len(SEGMENT_NAMES)):
            raise ConfigError(f"ToolPath.segment values must index {SEGMENT_NAMES}")
        if k and self.stroke.min() < 0:
            raise ConfigError("ToolPath.stroke values must be >= 0")
        for name in ("dt", "speed_mm_s"):
            if check_number(f"ToolPath.{name}", getattr(self, name), 0.0) <= 0:
                raise ConfigError(f"ToolPath.{name} must be positive, got {getattr(self, name)!r}")

    def __len__(self) -> int:
        return len(self.T_base_tcp)

    @property
    def n_strokes(self) -> int:
        """Number of cutting strokes."""
        return int(self.stroke.max()) + 1 if len(self) else 0

    @property
    def cut_points_m(self) -> NDArray[np.float64]:
        """``(C, 3)`` TCP positions of the cut samples [m]."""
        return self.T_base_tcp[self.segment == CUT, :3, 3]

    @property
    def duration_s(self) -> float:
        """Length of the path in time [s]."""
        return len(self) * self.dt

    def rows_mm(self) -> list[dict]:
        """One dict per sample: time [s], position [mm], quaternion (w, x, y, z), segment, stroke."""
        q = Rotation.from_matrix(self.T_base_tcp[:, :3, :3]).as_quat(scalar_first=True)
        p = self.T_base_tcp[:, :3, 3] * 1e3
        return [{"t_s": round(i * self.dt, 6), "x_mm": p[i, 0], "y_mm": p[i, 1], "z_mm": p[i, 2],
                 "qw": q[i, 0], "qx": q[i, 1], "qy": q[i, 2], "qz": q[i, 3],
                 "segment": SEGMENT_NAMES[self.segment[i]], "stroke": int(self.stroke[i])} for i in range(len(self))]

    def to_csv(self, path: str | Path) -> None:
        """Write :meth:`rows_mm` as CSV."""
        rows = self.rows_mm()
        keys = list(rows[0]) if rows else ["t_s"]
        lines = [",".join(keys)]
        for r in rows:
            lines.append(",".join(f"{r[k]:.6f}" if isinstance(r[k], float) else str(r[k]) for k in keys))
        Path(path).write_text("\n".join(lines) + "\n")

    def to_json(self, path: str | Path) -> None:
        """Write the path as JSON: units, dt, speed and :meth:`rows_mm`."""
        Path(path).write_text(json.dumps(
            {"frame": "robot base", "units": {"position": "mm", "orientation": "quaternion wxyz"},
             "dt_s": self.dt, "cutting_speed_mm_s": self.speed_mm_s, "samples": self.rows_mm()}, indent=1))

    def _corners(self, idx: NDArray[np.int64], min_turn_deg: float = 5.0) -> list[int]:
        """``movel`` waypoints of a run of samples: where the motion turns, where the segment changes, the last."""
        if len(idx) == 0:
            return []
        p = self.T_base_tcp[idx, :3, 3]
        d = np.diff(p, axis=0)
        n = np.linalg.norm(d, axis=1)
        moving = np.flatnonzero(n > 1e-9)
        keep = []
        for a, b in zip(moving[:-1], moving[1:]):
            cos = float(d[a] @ d[b] / (n[a] * n[b]))
            if cos < np.cos(np.radians(min_turn_deg)):
                keep.append(int(idx[b]))  # the sample where the new direction starts
        seg = self.segment[idx]
        keep += [int(i) for i in idx[:-1][seg[1:] != seg[:-1]]]
        keep.append(int(idx[-1]))
        return sorted(set(keep))

    def to_drl(self, path: str | Path, *, step_mm: float = 2.0, approach_speed_mm_s: float = 50.0) -> None:
        """Write a Doosan DRL script: ``movel`` to each stroke's start, ``movesx`` along it, ``movel`` out.

        Waypoints are ``posx(x, y, z, A, B, C)`` in mm and degrees, ZYZ Euler
        angles, in the base frame; cut waypoints are thinned to ``step_mm``.
        """
        def posx(T: NDArray[np.float64]) -> str:
            a, b, c = Rotation.from_matrix(T[:3, :3]).as_euler("ZYZ", degrees=True)
            x, y, z = T[:3, 3] * 1e3
            return f"posx({x:.3f}, {y:.3f}, {z:.3f}, {a:.3f}, {b:.3f}, {c:.3f})"

        v = self.speed_mm_s
        lines = ["# SoleDeburr path: generated, do not edit. Base frame, mm and deg (ZYZ).",
                 f"set_velx({approach_speed_mm_s:.1f}, 30.0)", "set_accx(200.0, 60.0)"]
        for k in range(self.n_strokes):
            idx = np.flatnonzero(self.stroke == k)
            cut = idx[np.isin(self.segment[idx], (CUT, CROSS))]
            if len(cut) == 0:
                continue
            before = idx[idx < cut[0]]
            after = idx[idx > cut[-1]]
            lines.append(f"# stroke {k}")
            if len(before) > 1:
                R = self.T_base_tcp[before, :3, :3]
                steps = np.einsum("kij,kij->k", R[:-1], R[1:])  # trace(R_a^T R_b) = 1 + 2 cos(angle)
                turned = float(np.sum(np.arccos(np.clip((steps - 1.0) / 2.0, -1.0, 1.0))))
                if turned > np.pi + 0.1:  # a shortest turn never exceeds a half turn
                    lines.append("# the simulated transit turns the tool a full extra turn here to unwind joint 6;"
                                 " movel takes the short way: unwind with movej on the cell")
            for i in self._corners(before):
                lines.append(f"movel({posx(self.T_base_tcp[i])}, ref=DR_BASE)")
            spacing = max(int(round(step_mm / (v * self.dt))), 1)
            keep = np.r_[cut[::spacing], cut[-1]] if cut[-1] % spacing else cut[::spacing]
            pts = ",\n    ".join(posx(self.T_base_tcp[i]) for i in keep)
            lines.append(f"movesx([\n    {pts}],\n    vel=[{v:.1f}, 30.0], acc=[200.0, 60.0], ref=DR_BASE,"
                         " vel_opt=DR_MVS_VEL_CONST)")
            for i in self._corners(after):
                lines.append(f"movel({posx(self.T_base_tcp[i])}, ref=DR_BASE)")
        Path(path).write_text("\n".join(lines) + "\n")
