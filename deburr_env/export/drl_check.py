"""Read a DRL program against the DSR API's signatures and limits, and replay its motions on the A0509's kinematics.

:func:`read_drl` parses the program (Python syntax, as DRL is) without running it: each
statement must be a call of a known DRL function, or a name bound to one, with literal
arguments. The calls are checked as the DSR API (``DSR_ROBOT2.py``, ``DRFC.h``) checks them:

* ``posx`` and ``posj`` take six finite numbers;
* ``movej`` takes a ``posj``; ``movel`` a ``posx``; ``movesx`` / ``amovesx`` a list of 1 to
  :data:`~deburr_env.export.drl.MAX_SPLINE_POINT` ``posx`` and ``vel_opt`` 0 or 1;
* speeds and accelerations are positive, given in the call or set before (the globals start at zero);
* ``ref`` is ``DR_BASE`` or a user frame defined before by ``set_user_cart_coord``;
* a motion needs a TCP selected with ``set_tcp``, registered before by ``add_tcp``;

and any other statement, keyword or function is refused. A violation raises
:class:`DrlError` with the line. What the program does is returned as a
:class:`DrlReading`: every motion with its targets as TCP poses in the base frame, so the
program can be compared with the path it came from, and :meth:`DrlReading.replay` follows
the motions on the arm's kinematics from the first ``movej``, as the controller would (each
linear move and each spline continuous in joint space), to find the joint configuration
after each motion.
"""

from __future__ import annotations

import ast
import math
from dataclasses import dataclass, field
from pathlib import Path

from deburr_env.control.kinematics import ArmKinematics
from deburr_env.exceptions import DeburrError
from deburr_env.planning.motion import straight_poses
from deburr_env.sim.robot import urdf_flange_pose
from deburr_env.text_file import read_text

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["MAX_SPLINE_POINT", "DrlError", "DrlMotion", "DrlReading", "read_drl"]

#: Most waypoints one ``movesx`` takes (``MAX_SPLINE_POINT`` in the controller's DRFC.h): the API's
#: limit, kept here with the reader of that API; :mod:`~deburr_env.export.drl` writes within it.
MAX_SPLINE_POINT = 100

_CONSTANTS = {"DR_BASE": 0, "DR_TOOL": 1, "DR_WORLD": 2, "DR_MV_MOD_ABS": 0, "DR_MV_MOD_REL": 1,
              "DR_MVS_VEL_NONE": 0, "DR_MVS_VEL_CONST": 1, "DR_MV_RA_DUPLICATE": 0, "DR_MV_RA_OVERRIDE": 1,
              "DR_COND_NONE": -10000}
_USER_MIN, _USER_MAX = 101, 200
_MOTION_KEYS = {"movej": ("pos", "vel", "acc", "time", "radius", "mod", "ra", "v", "a", "t", "r"),
                "movel": ("pos", "vel", "acc", "time", "radius", "ref", "mod", "ra", "v", "a", "t", "r"),
                "movesx": ("pos_list", "vel", "acc", "time", "ref", "mod", "vel_opt", "v", "a", "t"),
                "amovesx": ("pos_list", "vel", "acc", "time", "ref", "mod", "vel_opt", "v", "a", "t")}


class DrlError(DeburrError, ValueError):
    """A DRL program calls a function the API lacks, with arguments it refuses, or beyond its limits."""


class _Posx(tuple):
    pass


class _Posj(tuple):
    pass


@dataclass(frozen=True)
class DrlMotion:
    """One motion command as read.

    Attributes:
        kind: ``movej``, ``movel``, ``movesx`` or ``amovesx``.
        line: Its line in the program.
        values: ``(N, 6)`` its targets as written (posx: mm and deg ZYZ in ``ref``; posj: deg).
        T_base_tcp: ``(N, 4, 4)`` the targets as TCP poses in the base frame [m] (None for ``movej``).
        q_rad: The ``movej`` target [rad] (None for the others).
    """

    kind: str
    line: int
    values: NDArray[np.float64]
    T_base_tcp: NDArray[np.float64] | None
    q_rad: NDArray[np.float64] | None


def _pose(v) -> NDArray[np.float64]:
    T = np.eye(4)
    T[:3, :3] = Rotation.from_euler("ZYZ", v[3:], degrees=True).as_matrix()
    T[:3, 3] = np.asarray(v[:3]) * 1e-3
    return T


@dataclass
class DrlReading:
    """What a program does: its motions, its tool and its frames.

    Attributes:
        motions: The motion commands in order.
        T_flange_tcp: The selected TCP [m].
        user_frames: User frame id -> its pose in the base frame [m].
        comments: The program's comment lines.
    """

    motions: list[DrlMotion] = field(default_factory=list)
    T_flange_tcp: NDArray[np.float64] | None = None
    user_frames: dict[int, NDArray[np.float64]] = field(default_factory=dict)
    comments: list[str] = field(default_factory=list)

    def splines(self) -> list[DrlMotion]:
        """The ``movesx`` and ``amovesx`` motions."""
        return [m for m in self.motions if m.kind.endswith("movesx")]

    def angle_jumps(self) -> int:
        """Consecutive posx targets, within one motion or across motions, whose A or C differ by more than 180°."""
        jumps, prev = 0, None
        for m in self.motions:
            if m.kind == "movej":
                prev = None
                continue
            for v in m.values:
                if prev is not None and (abs(v[3] - prev[3]) > 180.0 or abs(v[5] - prev[5]) > 180.0):
                    jumps += 1
                prev = v
        return jumps

    def repeated_targets(self, tol_mm: float = 1e-3, tol_deg: float = 1e-3) -> int:
        """Targets equal to the one before (the pose the arm is at), within ``tol_mm`` and ``tol_deg``."""
        count, prev = 0, None
        for m in self.motions:
            if m.kind == "movej":
                prev = None
                continue
            for T in m.T_base_tcp:
                if prev is not None and np.linalg.norm(T[:3, 3] - prev[:3, 3]) * 1e3 < tol_mm and math.degrees(
                        Rotation.from_matrix(prev[:3, :3].T @ T[:3, :3]).magnitude()) < tol_deg:
                    count += 1
                prev = T
        return count

    def replay(self, step_m: float = 0.002, step_deg: float = 2.0) -> list[NDArray[np.float64]]:
        """Joint angles [rad] after each motion, following the motions from the first ``movej``.

        Linear moves and splines are followed in steps of at most ``step_m`` and ``step_deg`` (splines
        along the chords between their waypoints) on the closed-form kinematics with the program's TCP.

        Raises:
            DrlError: The program does not start with a ``movej``, or a target is out of reach.
        """
        if not self.motions or self.motions[0].kind != "movej":
            raise DrlError("the program must start with a movej to a known configuration")
        kin = ArmKinematics(np.eye(4), self.T_flange_tcp)
        q = self.motions[0].q_rad
        out = [q]
        T_now = urdf_flange_pose(q) @ self.T_flange_tcp
        for m in self.motions[1:]:
            if m.kind == "movej":
                q = m.q_rad
                T_now = urdf_flange_pose(q) @ self.T_flange_tcp
                out.append(q)
                continue
            poses = []
            for T in m.T_base_tcp:
                poses.append(straight_poses(T_now, T, step_m, step_deg))
                T_now = T
            qs, ok = kin.joint_path(np.concatenate(poses), q)
            if not ok.all():
                raise DrlError(f"line {m.line}: a {m.kind} target is out of the A0509's reach")
            q = qs[-1]
            out.append(q)
        return out


class _Reader:
    def __init__(self) -> None:
        self.out = DrlReading()
        self.names: dict[str, object] = {}
        self.tcps: dict[str, NDArray[np.float64]] = {}
        self.tcp: str | None = None
        self.velj = self.accj = 0.0
        self.velx = self.accx = 0.0
        self.ref = 0
        self.line = 0

    def fail(self, msg: str) -> None:
        raise DrlError(f"line {self.line}: {msg}")

    def value(self, node: ast.AST):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float, str)) and not isinstance(
                node.value, bool):
            return node.value
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            v = self.value(node.operand)
            if not isinstance(v, (int, float)):
                self.fail("a sign before something that is not a number")
            return -v if isinstance(node.op, ast.USub) else v
        if isinstance(node, ast.List):
            return [self.value(e) for e in node.elts]
        if isinstance(node, ast.Name):
            if node.id in _CONSTANTS:
                return _CONSTANTS[node.id]
            if node.id in self.names:
                return self.names[node.id]
            self.fail(f"unknown name {node.id!r}")
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id in ("posx", "posj"):
            if node.keywords or len(node.args) != 6:
                self.fail(f"{node.func.id} takes six numbers")
            v = [self.value(a) for a in node.args]
            if not all(isinstance(x, (int, float)) and math.isfinite(x) for x in v):
                self.fail(f"{node.func.id} takes six finite numbers, got {v}")
            return (_Posx if node.func.id == "posx" else _Posj)(float(x) for x in v)
        self.fail(f"{ast.unparse(node)!r} is not a literal DRL argument")

    def call(self, node: ast.Call):
        if not isinstance(node.func, ast.Name):
            self.fail("only DRL functions may be called")
        name = node.func.id
        args = [self.value(a) for a in node.args]
        kwargs = {k.arg: self.value(k.value) for k in node.keywords}
        handler = getattr(self, f"do_{name}", None)
        if handler is None:
            self.fail(f"{name}() is not a DRL function this reader knows")
        return handler(name, args, kwargs)

    @staticmethod
    def positive(v) -> bool:
        return isinstance(v, (int, float)) and math.isfinite(v) and v > 0

    def bind(self, name: str, args: list, kwargs: dict, keys: tuple[str, ...]) -> dict:
        if len(args) > len(keys):
            self.fail(f"{name}() takes at most {len(keys)} positional arguments")
        bound = dict(zip(keys, args))
        for k, v in kwargs.items():
            if k not in keys:
                self.fail(f"{name}() has no argument {k!r}")
            if k in bound:
                self.fail(f"{name}() got {k!r} twice")
            bound[k] = v
        return bound

    def do_set_velj(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, ("vel",))
        if not self.positive(b.get("vel")):
            self.fail(f"set_velj needs a positive joint speed [deg/s], got {b.get('vel')!r}")
        self.velj = b["vel"]

    def do_set_accj(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, ("acc",))
        if not self.positive(b.get("acc")):
            self.fail(f"set_accj needs a positive joint acceleration [deg/s²], got {b.get('acc')!r}")
        self.accj = b["acc"]

    def _pair(self, name, args, kwargs, keys):
        b = self.bind(name, args, kwargs, keys)
        first, second = b.get(keys[0]), b.get(keys[1], _CONSTANTS["DR_COND_NONE"])
        if not self.positive(first) or not (self.positive(second) or second == _CONSTANTS["DR_COND_NONE"]):
            self.fail(f"{name} needs positive values, got {first!r}, {second!r}")
        return first

    def do_set_velx(self, name, args, kwargs):
        self.velx = self._pair(name, args, kwargs, ("vel1", "vel2"))

    def do_set_accx(self, name, args, kwargs):
        self.accx = self._pair(name, args, kwargs, ("acc1", "acc2"))

    def do_add_tcp(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, ("name", "pos"))
        pos = b.get("pos")
        if not isinstance(b.get("name"), str) or not isinstance(pos, list) or len(pos) != 6 or not all(
                isinstance(x, (int, float)) and math.isfinite(x) for x in pos):
            self.fail("add_tcp(name, pos) takes a name and six finite numbers [mm, deg]")
        self.tcps[b["name"]] = _pose(pos)
        return 0

    def do_set_tcp(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, ("name",))
        if b.get("name") not in self.tcps:
            self.fail(f"set_tcp({b.get('name')!r}): no TCP of that name was registered (add_tcp) before")
        self.tcp = b["name"]
        self.out.T_flange_tcp = self.tcps[self.tcp]
        return 0

    def do_set_user_cart_coord(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, ("pos", "ref"))
        if not isinstance(b.get("pos"), _Posx) or b.get("ref", 0) not in (0, 2):
            self.fail("set_user_cart_coord(pos, ref) takes a posx and ref=DR_BASE or DR_WORLD")
        frame = _USER_MIN + len(self.out.user_frames)
        if frame > 120:
            self.fail("set_user_cart_coord(pos, ref) defines at most 20 user frames (ids 101-120)")
        self.out.user_frames[frame] = _pose(b["pos"])
        return frame

    def do_set_ref_coord(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, ("coord",))
        self.ref = self.check_ref(b.get("coord"))
        return 0

    def check_ref(self, ref) -> int:
        if not isinstance(ref, int) or not (ref in (0, 1, 2) or _USER_MIN <= ref <= _USER_MAX):
            self.fail(f"ref={ref!r} must be DR_BASE, DR_TOOL, DR_WORLD or a user frame id 101-200")
        if ref == 1:
            self.fail("ref=DR_TOOL: poses relative to the moving tool are not what a path export writes")
        if ref >= _USER_MIN and ref not in self.out.user_frames:
            self.fail(f"ref={ref}: no user frame of that id was defined (set_user_cart_coord) before")
        return ref

    def motion(self, name, args, kwargs):
        b = self.bind(name, args, kwargs, _MOTION_KEYS[name])
        if self.tcp is None:
            self.fail(f"{name} before set_tcp: the controller would move whatever TCP it last had")
        joint = name == "movej"
        vel = b.get("vel", b.get("v"))
        acc = b.get("acc", b.get("a"))
        for what, v, default in (("vel", vel, self.velj if joint else self.velx),
                                 ("acc", acc, self.accj if joint else self.accx)):
            values = v if isinstance(v, list) else [v] if v is not None else [default]
            if not values or not all(self.positive(x) for x in values) or (isinstance(v, list) and len(v) != 2):
                self.fail(f"{name}: {what} must be positive ({'one number' if joint else 'one or two numbers'}), "
                          f"given or set before; got {v!r} with the global at {default!r}")
        if b.get("mod", 0) != 0:
            self.fail(f"{name}: relative moves (mod=DR_MV_MOD_REL) are not what a path export writes")
        if joint:
            if not isinstance(b.get("pos"), _Posj):
                self.fail("movej takes a posj")
            return DrlMotion(name, self.line, np.array([b["pos"]]), None, np.radians(b["pos"]))
        ref = self.check_ref(b.get("ref", self.ref))
        if name == "movel":
            targets = [b.get("pos")]
            if not isinstance(targets[0], _Posx):
                self.fail("movel takes a posx")
        else:
            targets = b.get("pos_list")
            if not isinstance(targets, list) or not targets or not all(isinstance(p, _Posx) for p in targets):
                self.fail(f"{name} takes a non-empty list of posx")
            if len(targets) > MAX_SPLINE_POINT:
                self.fail(f"{name} holds {len(targets)} waypoints; the controller takes at most {MAX_SPLINE_POINT}")
            if b.get("vel_opt", 0) not in (0, 1):
                self.fail(f"{name}: vel_opt must be DR_MVS_VEL_NONE or DR_MVS_VEL_CONST")
        T_base_ref = self.out.user_frames.get(ref, np.eye(4))
        T = np.stack([T_base_ref @ _pose(p) for p in targets])
        return DrlMotion(name, self.line, np.array(targets), T, None)

    def do_movej(self, name, args, kwargs):
        self.out.motions.append(self.motion(name, args, kwargs))

    do_movel = do_movesx = do_amovesx = do_movej


def read_drl(source: str | Path) -> DrlReading:
    """Read a DRL program (a file path, or the program text) against the DSR API.

    Raises:
        DrlError: The program is not valid Python, calls what the reader does not know, or breaks a limit.
    """
    text = read_text(source, "DRL program") if isinstance(source, Path) else source
    try:
        tree = ast.parse(text)
    except SyntaxError as exc:
        raise DrlError(f"line {exc.lineno}: not valid DRL (Python) syntax: {exc.msg}") from None
    r = _Reader()
    r.out.comments = [ln.strip() for ln in text.splitlines() if ln.strip().startswith("#")]
    for stmt in tree.body:
        r.line = stmt.lineno
        if isinstance(stmt, ast.Expr) and isinstance(stmt.value, ast.Call):
            r.call(stmt.value)
        elif (isinstance(stmt, ast.Assign) and len(stmt.targets) == 1 and isinstance(stmt.targets[0], ast.Name)
              and isinstance(stmt.value, ast.Call)):
            r.names[stmt.targets[0].id] = r.call(stmt.value)
        else:
            r.fail(f"{type(stmt).__name__} statements are not part of a path program")
    return r.out
