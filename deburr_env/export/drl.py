"""Doosan DRL programs from a planned path, safe to run on the controller as exported.

The program, top to bottom:

1. the speed and acceleration defaults (``set_velj``, ``set_accj``, ``set_velx``, ``set_accx``: the
   DSR globals start at zero, and a motion without them is refused);
2. the tool: ``add_tcp(name, [x, y, z, A, B, C])`` with the TCP on the flange, then ``set_tcp(name)``;
3. the fixture frame: ``fixture = set_user_cart_coord(posx(...), ref=DR_BASE)`` and
   ``set_ref_coord(fixture)``. Every later pose is relative to it, so a real cell needs its own
   fixture frame, TCP and home, not the simulated layout;
4. ``movej`` to the home configuration the path was planned from;
5. per stroke: the transit (``movel``, or ``movej`` where a straight move would leave the arm in
   another configuration than the planned one: the transits that unwind the wrist by a turn),
   the approach (``movel`` at its corners), the cut (``movesx``), the exit (``movel``).

Rules the export keeps (tested by reading every file of a seed sweep against a mock of the DRL API):

* a spline holds at most :data:`MAX_SPLINE_POINT` waypoints (DRFC.h). Waypoints sit every
  ``step_mm`` along the cut, spaced wider (up to ``max_step_mm``) so that the cut fits one
  spline; a longer cut is split into consecutive splines, all but the last as ``amovesx``
  (asynchronous: the program goes on to the next spline without waiting for the arm to stop);
* poses are ``posx(x, y, z, A, B, C)`` in mm and degrees, Euler ZYZ (``R = Rz(A) Ry(B) Rz(C)``).
  A and C are unwrapped against the pose written before, so no two consecutive poses differ by
  more than 180° in either (at B = 0° or 180°, where only A ± C is defined, A is held);
* no two consecutive targets are equal, and no target is the pose the arm is already at;
* joint targets are ``posj`` in degrees, not wrapped (J1, J2 and J4-J6 turn ±360°).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from deburr_env import __version__
from deburr_env.exceptions import ConfigError
from deburr_env.export.drl_check import MAX_SPLINE_POINT, read_drl
from deburr_env.export.robot_cell import RobotCell
from deburr_env.planning.motion import straight_poses
from deburr_env.planning.toolpath import APPROACH, CROSS, CUT, EXIT, TRANSIT, ToolPath
from deburr_env.sim.robot import urdf_flange_pose
from deburr_env.text import one_line
from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray

__all__ = ["MAX_SPLINE_POINT", "DrlMove", "DrlProgram", "DrlSettings", "drl_program", "zyz_deg"]

_GIMBAL = 1e-6
_SAME_CONFIG_RAD = 1e-3

_RANGES = {"step_mm": (0.1, 50.0), "max_step_mm": (0.1, 50.0), "transit_speed_mm_s": (1.0, 1000.0),
           "approach_speed_mm_s": (1.0, 500.0), "turn_speed_deg_s": (1.0, 360.0), "accel_mm_s2": (1.0, 5000.0),
           "turn_accel_deg_s2": (1.0, 3600.0), "joint_speed_deg_s": (1.0, 180.0),
           "joint_accel_deg_s2": (1.0, 1440.0)}


@dataclass(frozen=True)
class DrlSettings:
    """How the program moves.

    Attributes:
        step_mm: Waypoint spacing along a cut [mm].
        max_step_mm: Widest waypoint spacing used to keep a cut in one spline [mm]; a cut longer
            than ``MAX_SPLINE_POINT * max_step_mm`` is split.
        transit_speed_mm_s: Speed of the moves between strokes [mm/s].
        approach_speed_mm_s: Speed of the moves down to and away from a cut [mm/s].
        turn_speed_deg_s: Orientation rate of linear moves and splines [deg/s].
        accel_mm_s2: Linear acceleration [mm/s²].
        turn_accel_deg_s2: Orientation acceleration [deg/s²].
        joint_speed_deg_s: Joint speed of ``movej`` [deg/s].
        joint_accel_deg_s2: Joint acceleration of ``movej`` [deg/s²].
    """

    step_mm: float = 2.0
    max_step_mm: float = 5.0
    transit_speed_mm_s: float = 150.0
    approach_speed_mm_s: float = 50.0
    turn_speed_deg_s: float = 30.0
    accel_mm_s2: float = 200.0
    turn_accel_deg_s2: float = 60.0
    joint_speed_deg_s: float = 30.0
    joint_accel_deg_s2: float = 60.0

    def __post_init__(self) -> None:
        check_ranges(self, _RANGES)
        if self.max_step_mm < self.step_mm:
            raise ConfigError(f"DrlSettings.max_step_mm={self.max_step_mm} must be at least step_mm={self.step_mm}")


@dataclass(frozen=True)
class DrlMove:
    """One motion command of a program.

    Attributes:
        kind: ``"movej"``, ``"movel"``, ``"movesx"`` or ``"amovesx"``.
        samples: The path samples it goes to, in order (a spline's waypoints); ``(-1,)`` for the
            ``movej`` home.
        stroke: The stroke it belongs to (-1 for home).
    """

    kind: str
    samples: tuple[int, ...]
    stroke: int


@dataclass(frozen=True)
class DrlProgram:
    """A DRL program and what it holds.

    Attributes:
        text: The program.
        moves: Its motion commands, in order.
        split_cuts: Cuts that needed more than one spline.
        unwinds: ``movej`` moves within the path (transits where a straight move would leave the arm
            in another configuration).
    """

    text: str
    moves: tuple[DrlMove, ...]
    split_cuts: int
    unwinds: int

    @property
    def spline_points(self) -> list[int]:
        """Waypoints of each ``movesx`` / ``amovesx``."""
        return [len(m.samples) for m in self.moves if m.kind.endswith("movesx")]

    def write(self, file: str | Path) -> None:
        """Write :attr:`text` to ``file``, once the DRL reader accepts it.

        Raises:
            DrlError: The program breaks the DSR API (nothing is written): a bug to report.
        """
        read_drl(self.text)
        Path(file).write_text(self.text)


def zyz_deg(R: NDArray[np.float64], previous: tuple[float, float] | None = None) -> tuple[float, float, float]:
    """Euler ZYZ angles ``(A, B, C)`` [deg] of a rotation, ``R = Rz(A) Ry(B) Rz(C)``, B in [0, 180].

    With ``previous`` = ``(A, C)`` of the pose before, A and C are the equivalents (± k·360°) nearest
    those; at B = 0° or 180° (only A + C or A - C is defined) A is held at its previous value.
    """
    sb = math.hypot(R[0, 2], R[1, 2])
    b = math.atan2(sb, R[2, 2])
    if sb > _GIMBAL:
        a, c = math.atan2(R[1, 2], R[0, 2]), math.atan2(R[2, 1], -R[2, 0])
    else:
        a = math.radians(previous[0]) if previous is not None else 0.0
        if R[2, 2] > 0:  # R = Rz(A + C)
            c = math.atan2(R[1, 0], R[0, 0]) - a
        else:  # R = Rz(A) Ry(180°) Rz(C) = Rz(A - C) diag(-1, 1, -1)
            c = a - math.atan2(-R[0, 1], R[1, 1])
    a, b, c = math.degrees(a), math.degrees(b), math.degrees(c)
    if previous is not None:
        a -= 360.0 * round((a - previous[0]) / 360.0)
        c -= 360.0 * round((c - previous[1]) / 360.0)
    return a, b, c


def _corners(path: ToolPath, idx: NDArray[np.int64], min_turn_deg: float = 5.0) -> list[int]:
    """``movel`` targets of a run of samples: where the motion turns, where the segment changes, the last."""
    if len(idx) == 0:
        return []
    p = path.T_base_tcp[idx, :3, 3]
    d = np.diff(p, axis=0)
    n = np.linalg.norm(d, axis=1)
    moving = np.flatnonzero(n > 1e-9)
    keep = [int(idx[b]) for a, b in zip(moving[:-1], moving[1:])
            if float(d[a] @ d[b]) < math.cos(math.radians(min_turn_deg)) * n[a] * n[b]]  # the new direction's start
    seg = path.segment[idx]
    keep += [int(i) for i in idx[:-1][seg[1:] != seg[:-1]]]
    keep.append(int(idx[-1]))
    return sorted(set(keep))


def _cut_waypoints(P: NDArray[np.float64], idx: NDArray[np.int64], settings: DrlSettings) -> list[NDArray[np.int64]]:
    """The cut samples ``idx`` (positions ``P`` [m]) a spline goes through, in pieces of at most MAX_SPLINE_POINT.

    Waypoints sit at equal arclength steps of about ``step_mm`` after the cut's first sample (the arm is
    there already), widened up to ``max_step_mm`` so that the cut fits one spline.
    """
    moved = np.r_[True, np.linalg.norm(np.diff(P, axis=0), axis=1) > 1e-9]
    idx, P = idx[moved], P[moved]
    if len(idx) < 2:
        return []
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))] * 1e3  # [mm]
    n = math.ceil(s[-1] / settings.step_mm - 1e-9)
    if n > MAX_SPLINE_POINT:
        n = max(MAX_SPLINE_POINT, math.ceil(s[-1] / settings.max_step_mm - 1e-9))
    at = np.rint(np.interp(np.linspace(0.0, s[-1], n + 1)[1:], s, np.arange(len(s)))).astype(np.int64)
    at[-1] = len(s) - 1
    at = np.unique(at[at > 0])
    chosen = idx[at]
    return [chosen[i:i + MAX_SPLINE_POINT] for i in range(0, len(chosen), MAX_SPLINE_POINT)]


class _Writer:
    """Formats poses and commands, keeping the angles continuous and the targets distinct."""

    def __init__(self, path: ToolPath, q: NDArray[np.float64], cell: RobotCell, settings: DrlSettings) -> None:
        self.path, self.q, self.cell, self.cfg = path, q, cell, settings
        self.T_fixture_tcp = np.linalg.inv(cell.T_base_fixture) @ path.T_base_tcp
        self.lines: list[str] = []
        self.moves: list[DrlMove] = []
        self.angles: tuple[float, float] | None = None
        self.at = ""  # the arm's pose as written (posx text), to skip targets it is already at
        self.q_now = cell.q_home_rad.copy()
        self.T_home = urdf_flange_pose(cell.q_home_rad) @ cell.T_flange_tcp

    def posx(self, i: int) -> str:
        T = self.T_fixture_tcp[i]
        a, b, c = zyz_deg(T[:3, :3], self.angles)
        self.angles = (a, c)
        x, y, z = T[:3, 3] * 1e3
        return f"posx({x:.3f}, {y:.3f}, {z:.3f}, {a:.4f}, {b:.4f}, {c:.4f})"

    @staticmethod
    def posj(q: NDArray[np.float64]) -> str:
        return "posj(" + ", ".join(f"{v:.4f}" for v in np.degrees(q)) + ")"

    def movej(self, q: NDArray[np.float64], sample: int, stroke: int, comment: str) -> None:
        c = self.cfg
        self.lines.append(f"movej({self.posj(q)}, vel={c.joint_speed_deg_s:.1f}, acc={c.joint_accel_deg_s2:.1f})"
                          f"  # {comment}")
        self.moves.append(DrlMove("movej", (sample,), stroke))
        self.angles, self.at, self.q_now = None, "", q.copy()

    def movel(self, samples: list[int], speed_mm_s: float, stroke: int) -> None:
        c = self.cfg
        for i in samples:
            target = self.posx(i)
            if target == self.at:
                continue
            self.lines.append(f"movel({target}, vel=[{speed_mm_s:.1f}, {c.turn_speed_deg_s:.1f}], "
                              f"acc=[{c.accel_mm_s2:.1f}, {c.turn_accel_deg_s2:.1f}], ref=fixture)")
            self.moves.append(DrlMove("movel", (i,), stroke))
            self.at, self.q_now = target, self.q[i]

    def spline(self, samples: NDArray[np.int64], last: bool, stroke: int) -> None:
        c, pts, kept = self.cfg, [], []
        for i in samples:
            target = self.posx(int(i))
            if target != self.at:
                pts.append(target)
                kept.append(int(i))
                self.at = target
        if not pts:
            return
        kind = "movesx" if last else "amovesx"
        body = ",\n    ".join(pts)
        self.lines.append(f"{kind}([\n    {body}],\n    vel=[{self.path.speed_mm_s:.1f}, {c.turn_speed_deg_s:.1f}], "
                          f"acc=[{c.accel_mm_s2:.1f}, {c.turn_accel_deg_s2:.1f}], ref=fixture, "
                          "vel_opt=DR_MVS_VEL_CONST)")
        self.moves.append(DrlMove(kind, tuple(kept), stroke))
        self.q_now = self.q[kept[-1]]

    def straight_ends_as_planned(self, i: int) -> bool:
        """Whether a straight move from the arm's pose now to sample ``i`` ends in the planned configuration."""
        if self.moves and self.moves[-1].samples[-1] >= 0:
            T0 = self.path.T_base_tcp[self.moves[-1].samples[-1]]
        else:
            T0 = self.T_home
        T = straight_poses(T0, self.path.T_base_tcp[i], 0.005, 2.0, min_steps=2)
        q, ok = self.cell.kinematics.joint_path(T, self.q_now)
        return bool(ok.all()) and float(np.abs(q[-1] - self.q[i]).max()) < _SAME_CONFIG_RAD


def drl_program(path: ToolPath, cell: RobotCell, settings: DrlSettings | None = None,
                title: str = "") -> DrlProgram:
    """The DRL program of ``path`` (TCP poses in the robot base frame) on ``cell``.

    Args:
        path: The planned path.
        cell: The fixture frame, the TCP and the home configuration the path starts from.
        settings: Speeds and waypoint spacing.
        title: A first comment line (what the path is of); written through
            :func:`~deburr_env.text.one_line`, so it stays one comment whatever it holds.

    Raises:
        ReachError: A pose of the path is out of reach with the cell's TCP.
    """
    cfg = settings or DrlSettings()
    q = cell.joint_path(path.T_base_tcp) if len(path) else np.zeros((0, 6))
    w = _Writer(path, q, cell, cfg)
    T_bf = cell.T_base_fixture
    a, b, c = zyz_deg(T_bf[:3, :3])
    x, y, z = T_bf[:3, 3] * 1e3
    ta, tb, tc = zyz_deg(cell.T_flange_tcp[:3, :3])
    tx, ty, tz = cell.T_flange_tcp[:3, 3] * 1e3
    head = [f"# {one_line(title)}" if title else "# SoleDeburr path",
            f"# Generated by sole-deburr {__version__}: do not edit. Poses posx(x, y, z, A, B, C) in mm and degrees",
            "# (Euler ZYZ) relative to the fixture frame below; joints posj in degrees.",
            f"set_velj({cfg.joint_speed_deg_s:.1f})",
            f"set_accj({cfg.joint_accel_deg_s2:.1f})",
            f"set_velx({cfg.approach_speed_mm_s:.1f}, {cfg.turn_speed_deg_s:.1f})",
            f"set_accx({cfg.accel_mm_s2:.1f}, {cfg.turn_accel_deg_s2:.1f})",
            "# The tool: its TCP on the flange [mm, deg ZYZ].",
            f'add_tcp("{cell.tcp_name}", [{tx:.3f}, {ty:.3f}, {tz:.3f}, {ta:.4f}, {tb:.4f}, {tc:.4f}])',
            f'set_tcp("{cell.tcp_name}")',
            "# The fixture frame in the robot base [mm, deg ZYZ]: teach or measure it on your cell.",
            f"fixture = set_user_cart_coord(posx({x:.3f}, {y:.3f}, {z:.3f}, {a:.4f}, {b:.4f}, {c:.4f}), ref=DR_BASE)",
            "set_ref_coord(fixture)"]
    w.lines.extend(head)
    w.movej(cell.q_home_rad, -1, -1, "home: where the path was planned from")
    split = unwinds = 0
    for k in range(path.n_strokes):
        idx = np.flatnonzero(path.stroke == k)
        seg = path.segment[idx]
        cut = idx[np.isin(seg, (CUT, CROSS))]
        if len(cut) == 0:
            continue
        w.lines.append(f"# stroke {k}")
        transit = idx[(seg == TRANSIT) & (idx < cut[0])]
        if len(transit):
            end = int(transit[-1])
            if w.straight_ends_as_planned(end):
                w.movel(_corners(path, transit), cfg.transit_speed_mm_s, k)
            else:
                w.movej(q[end], end, k, "the planned transit turns the wrist a full turn: joint move")
                unwinds += 1
        approach = idx[(seg == APPROACH) & (idx < cut[0])]
        w.movel(_corners(path, approach), cfg.approach_speed_mm_s, k)
        pieces = _cut_waypoints(path.T_base_tcp[cut, :3, 3], cut, cfg)
        split += len(pieces) > 1
        for j, piece in enumerate(pieces):
            w.spline(piece, j == len(pieces) - 1, k)
        w.movel(_corners(path, idx[(idx > cut[-1]) & np.isin(seg, (EXIT, TRANSIT))]), cfg.approach_speed_mm_s, k)
    return DrlProgram("\n".join(w.lines) + "\n", tuple(w.moves), split, unwinds)

