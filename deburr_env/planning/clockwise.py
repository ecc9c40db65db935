"""Clockwise deburring paths from burr roots (thesis ch. 6.2.2).

Each burr root, a stretch of the nominal contour, becomes one stroke:

1. The root is extended by ``lead_mm`` at both ends along the contour (the
   cut must start and end on plain sole, or the burr hangs on by its ends);
   strokes whose extensions overlap are merged. Over the extensions the path
   ramps out to ``lead_offset_mm`` outside the contour, so that the kerf
   crosses the outline at both ends even when the arm runs a little inside.
2. Every ``alpha``-th contour point of the stretch is a control point of a
   clamped degree-2 B-spline (a NURBS with unit weights), sampled every
   ``speed * dt`` along its length.
3. At each sample the burr frame has columns [tangent, outward normal, z]:
   the tangent is the spline's derivative, running clockwise seen from above;
   the normal is z x tangent. The TCP target is ``frame @ T_burr_tcp`` (T' of
   eq. 6.4, by default R_final).
4. The tool comes down ``safe_height_mm`` above a point ``exit_mm`` outside the
   stroke's start, moves in, cuts, moves out and lifts; transits between
   strokes run at the safe height.
5. No cut is planned inside a keep-out circle (a clamp). Where one splits a
   stroke, the burr would stay attached under the clamp, so a cross cut
   follows (or precedes) that piece: the tool turns a quarter turn,
   comes down just outside the contour and cuts straight outward across the
   burr, ``cross_mm`` long, which frees the part of the burr the root cut
   reached.

The thesis orders burrs clockwise with a rule on the box centre line and the
spread of each burr along x and y; with the contour itself clockwise the
order is simply the contour order, starting from the stroke nearest the tool.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from deburr_env.exceptions import ConfigError, OutlineError
from deburr_env.geometry.burrs import arclength_mm
from deburr_env.geometry.polygon import polygon_area_mm2
from deburr_env.planning.motion import line_poses, slerp_matrices, wind_transits
from deburr_env.planning.orientation import R_FINAL, pose_from_rotation
from deburr_env.planning.toolpath import APPROACH, CROSS, CUT, EXIT, TRANSIT, ToolPath
from deburr_env.validation import check_integer, check_ranges

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import BSpline

__all__ = ["CutTargets", "PlannerConfig", "plan_clockwise_path"]



@dataclass(frozen=True)
class CutTargets:
    """The nominal contour in the base frame and the burr roots along it.

    Attributes:
        contour_xy: ``(N, 2)`` closed nominal contour [m], clockwise seen from above.
        roots: ``(start, stop)`` contour indices of each root, inclusive, clockwise
            (``stop < start`` wraps through index 0).
        z_cut: Height of the cut, the parting line [m].
        keep_out: ``(x, y, radius)`` circles [m] the tool must not cut in (the clamps).
    """

    contour_xy: NDArray[np.float64]
    roots: tuple[tuple[int, int], ...]
    z_cut: float
    keep_out: tuple[tuple[float, float, float], ...] = ()

    def __post_init__(self) -> None:
        c = self.contour_xy
        if c.ndim != 2 or c.shape[1] != 2 or len(c) < 8 or not np.all(np.isfinite(c)):
            raise OutlineError(f"contour_xy must be a finite (N >= 8, 2) array in m, got shape {c.shape}")
        if polygon_area_mm2(c) >= 0:
            raise OutlineError("contour_xy must run clockwise seen from above (negative signed area)")
        for a, b in self.roots:
            if not (0 <= a < len(c) and 0 <= b < len(c)):
                raise OutlineError(f"root ({a}, {b}) is outside the contour's {len(c)} points")


#: Valid range of each numeric PlannerConfig field: wide enough for any real cell, narrow enough that a
#: typo (a height in µm, a speed in m/s) does not plan a path of a million steps.
_RANGES = {
    "lead_mm": (0.0, 100.0), "exit_mm": (0.0, 100.0), "safe_height_mm": (0.0, 200.0),
    "cutting_speed_mm_s": (1.0, 200.0), "approach_speed_mm_s": (1.0, 500.0), "transit_speed_mm_s": (1.0, 1000.0),
    "turn_speed_deg_s": (1.0, 720.0), "dt": (0.0, 0.1), "lead_offset_mm": (0.0, 10.0), "cross_mm": (0.0, 100.0),
    "dwell_s": (0.0, 5.0), "min_stroke_mm": (0.0, 100.0), "ramp_s": (0.0, 2.0),
}


@dataclass(frozen=True)
class PlannerConfig:
    """How strokes are built.

    Attributes:
        alpha: Every alpha-th contour point is a B-spline control point.
        lead_mm: Extension of each stroke beyond its root, both ends [mm].
        exit_mm: How far outside the contour the tool comes down and leaves [mm].
        safe_height_mm: Transit height above the cut [mm].
        cutting_speed_mm_s: Speed along the burr [mm/s] (default 20).
        approach_speed_mm_s: Speed coming down, in and out [mm/s].
        transit_speed_mm_s: Speed between strokes [mm/s].
        turn_speed_deg_s: Largest orientation rate in transits [deg/s].
        dt: Control period the path is sampled at [s].
        T_burr_tcp: 4x4 TCP pose in the burr frame (T' of eq. 6.4).
        lead_offset_mm: Outward offset at the two ends of a stroke, ramped to zero over
            ``lead_mm`` [mm]: the kerf then crosses the outline at both ends, so a
            path that runs a little inside the root still frees the burr instead
            of leaving it hanging on by a sliver of sole.
        cross_mm: Length of a cross cut, beyond the widest burr [mm].
        dwell_s: Pause at each cut's start before moving along it [s]: the arm settles
            after the approach's turn of direction instead of starting the kerf off the path.
        min_stroke_mm: Stroke pieces shorter than this, left between keep-out zones, are dropped [mm].
        ramp_s: Time over which each straight move (transit, approach, exit) speeds up from rest and
            slows down to rest [s]. Started at full speed, a 150 mm/s transit asked the elbow for 70 %
            of its speed limit in one control step, and the servos overshot by 8 mm.
        yaw_window_rad: Range the tool's yaw about z, less its azimuth about the base,
            may take along the path, relative to the start [rad]. Clockwise strokes
            turn the tool a full turn per lap, which the last wrist joint must
            absorb; a transit adds a full turn of the tool, to unwind it, when the
            next part of the path would leave the window. None: no limit.
    """

    alpha: int = 2
    lead_mm: float = 14.0
    exit_mm: float = 5.0
    safe_height_mm: float = 30.0
    cutting_speed_mm_s: float = 20.0
    approach_speed_mm_s: float = 30.0
    transit_speed_mm_s: float = 150.0
    turn_speed_deg_s: float = 90.0
    dt: float = 0.02
    T_burr_tcp: NDArray[np.float64] = field(default_factory=lambda: pose_from_rotation(R_FINAL))
    lead_offset_mm: float = 0.6
    cross_mm: float = 14.0
    dwell_s: float = 0.2
    min_stroke_mm: float = 4.0
    ramp_s: float = 0.15
    yaw_window_rad: tuple[float, float] | None = None

    def __post_init__(self) -> None:
        check_integer("PlannerConfig.alpha", self.alpha, 1, 50)
        check_ranges(self, _RANGES)
        if self.dt <= 0:
            raise ConfigError(f"PlannerConfig.dt must be positive, got {self.dt}")
        if self.yaw_window_rad is not None and not (
                len(self.yaw_window_rad) == 2 and all(np.isfinite(self.yaw_window_rad))
                and self.yaw_window_rad[0] < 0 < self.yaw_window_rad[1]):
            raise ConfigError(f"yaw_window_rad must be (lo < 0 < hi), got {self.yaw_window_rad}")
        T = np.asarray(self.T_burr_tcp)
        if T.shape != (4, 4) or not np.allclose(T[:3, :3] @ T[:3, :3].T, np.eye(3), atol=1e-6):
            raise ConfigError("T_burr_tcp must be a 4x4 pose with an orthonormal rotation")


def _strokes(targets: CutTargets, lead_m: float) -> list[tuple[float, float]]:
    """Arclength ranges [m] of the strokes along the contour (may exceed the perimeter), merged."""
    s = arclength_mm(targets.contour_xy)  # works in any unit: here m
    perimeter = float(s[-1])
    ranges = []
    for a, b in targets.roots:
        s0, s1 = float(s[a]), float(s[b])
        if s1 < s0:
            s1 += perimeter
        ranges.append((s0 - lead_m, s1 + lead_m))
    ranges.sort()
    merged: list[list[float]] = []
    for r in ranges:
        if merged and r[0] <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], r[1])
        else:
            merged.append(list(r))
    # The last may wrap onto the first.
    if len(merged) > 1 and merged[-1][1] - perimeter >= merged[0][0]:
        last = merged.pop()
        merged[0] = [last[0] - perimeter, max(merged[0][1], last[1] - perimeter)]
    return [(a, min(b, a + perimeter)) for a, b in merged]


def _stroke_frames(targets: CutTargets, s0: float, s1: float, cfg: PlannerConfig) -> NDArray[np.float64]:
    """Burr frames ``(S, 4, 4)`` sampled along the B-spline of one stroke."""
    c = targets.contour_xy
    s = arclength_mm(c)
    perimeter = float(s[-1])
    closed = np.vstack([c, c[:1]])
    # Control points: the contour points inside the stroke, every alpha-th, plus its exact ends.
    spacing = perimeter / len(c)
    inner = np.arange(math.ceil(s0 / spacing), math.floor(s1 / spacing) + 1)[:: cfg.alpha] * spacing
    # An inner point close to an end would put a kink there (the tool turning degrees in one step).
    gap = 0.5 * cfg.alpha * spacing
    s_ctrl = np.unique(np.r_[s0, inner[(inner > s0 + gap) & (inner < s1 - gap)], s1])
    sw = np.mod(s_ctrl, perimeter)
    ctrl = np.c_[np.interp(sw, s, closed[:, 0]), np.interp(sw, s, closed[:, 1])]
    if len(ctrl) < 3:
        ctrl = np.array([ctrl[0], 0.5 * (ctrl[0] + ctrl[-1]), ctrl[-1]])
    n = len(ctrl)
    knots = np.r_[np.zeros(3), np.arange(1, n - 2) / (n - 2), np.ones(3)]
    spline = BSpline(knots, ctrl, 2)
    u = np.linspace(0.0, 1.0, 20 * n)
    dense = spline(u)
    length = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))]
    step = cfg.cutting_speed_mm_s * 1e-3 * cfg.dt
    along = np.arange(0.0, length[-1] + 1e-12, step)
    u_s = np.interp(along, length, u)
    p = spline(u_s)
    t = spline.derivative()(u_s)
    t /= np.linalg.norm(t, axis=1, keepdims=True)
    normal = np.c_[-t[:, 1], t[:, 0]]  # z x t: outward for a clockwise contour
    if cfg.lead_mm > 0 and cfg.lead_offset_mm > 0:
        lead = cfg.lead_mm * 1e-3
        ramp = np.clip(1.0 - along / lead, 0.0, 1.0) + np.clip(1.0 - (along[-1] - along) / lead, 0.0, 1.0)
        p = p + (cfg.lead_offset_mm * 1e-3 * np.minimum(ramp, 1.0))[:, None] * normal
    F = np.zeros((len(p), 4, 4))
    F[:, :2, 0] = t
    F[:, :2, 1] = normal
    F[:, 2, 2] = 1.0
    F[:, :2, 3] = p
    F[:, 2, 3] = targets.z_cut
    F[:, 3, 3] = 1.0
    return F


def _split_keep_out(F: NDArray[np.float64], keep_out, min_len: int) -> list[tuple[NDArray[np.float64], bool, bool]]:
    """Pieces of a stroke ``(S, 4, 4)`` outside every keep-out circle, each at least ``min_len`` samples.

    Each piece comes with whether its start and its end were cut by a keep-out
    (rather than being the stroke's own ends).
    """
    ok = np.ones(len(F), bool)
    for x, y, r in keep_out:
        ok &= np.hypot(F[:, 0, 3] - x, F[:, 1, 3] - y) > r
    edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(np.int8), 0])).reshape(-1, 2)
    n = len(F)
    # A cut made in the lead needs a cross cut too: perception may see a root shorter than it is.
    return [(F[a:b], 0 < a, b < n) for a, b in edges if b - a >= min_len]


def _cross_frames(F_root: NDArray[np.float64], cfg: PlannerConfig) -> NDArray[np.float64]:
    """Frames of a cross cut at a root frame: tangent along the outward normal, from just outside the contour."""
    n = F_root[:3, 1]
    step = cfg.cutting_speed_mm_s * 1e-3 * cfg.dt
    along = np.arange(0.2e-3, cfg.cross_mm * 1e-3 + 1e-12, step)
    C = np.repeat(F_root[None], len(along), axis=0)
    C[:, :3, 0] = n
    C[:, :3, 1] = -F_root[:3, 0]  # [n, -t, z] stays right-handed
    C[:, :3, 3] = F_root[:3, 3] + along[:, None] * n
    return C


def plan_clockwise_path(targets: CutTargets, T_base_tcp_start: NDArray[np.float64],
                        config: PlannerConfig | None = None) -> ToolPath:
    """Plan every stroke of ``targets`` clockwise, starting from the tool pose ``T_base_tcp_start`` [m]."""
    cfg = config or PlannerConfig()
    strokes = _strokes(targets, cfg.lead_mm * 1e-3)
    min_len = max(int(cfg.min_stroke_mm / (cfg.cutting_speed_mm_s * cfg.dt)), 2)
    # (frames, segment kind) of every cut, in clockwise order; cross cuts sit next to the piece they free.
    items: list[tuple[NDArray[np.float64], int]] = []
    for a, b in strokes:
        for piece, cross_start, cross_end in _split_keep_out(_stroke_frames(targets, a, b, cfg), targets.keep_out,
                                                             min_len):
            if cross_start:
                items.append((_cross_frames(piece[0], cfg), CROSS))
            items.append((piece, CUT))
            if cross_end:
                items.append((_cross_frames(piece[-1], cfg), CROSS))
    if items:  # start with the cut nearest the tool, then go on clockwise
        d = [np.linalg.norm(F[0, :2, 3] - T_base_tcp_start[:2, 3]) for F, _ in items]
        first = int(np.argmin(d))
        items = items[first:] + items[:first]
    up = np.array([0.0, 0.0, cfg.safe_height_mm * 1e-3])
    poses, burr_frames, segs, ids = [], [], [], []

    def add(T, F, seg, k):
        poses.append(T)
        burr_frames.append(np.broadcast_to(F, T.shape) if F.ndim == 2 else F)
        segs.append(np.full(len(T), seg, np.int8))
        ids.append(np.full(len(T), k, np.int16))

    current = np.asarray(T_base_tcp_start, dtype=np.float64)
    v_app, v_tr = cfg.approach_speed_mm_s * 1e-3, cfg.transit_speed_mm_s * 1e-3

    def move(T0, T1, speed):
        return line_poses(T0, T1, speed, cfg.dt, cfg.turn_speed_deg_s, ramp_s=cfg.ramp_s)

    for k, (F, kind) in enumerate(items):
        tcp = F @ cfg.T_burr_tcp
        # Cross cuts start over the burr: straight down, straight up; root cuts come in from outside.
        out = 0.0 if kind == CROSS else cfg.exit_mm * 1e-3
        start_out, end_out = tcp[0].copy(), tcp[-1].copy()
        start_out[:3, 3] += out * F[0, :3, 1]
        end_out[:3, 3] += out * F[-1, :3, 1]
        start_up, end_up = start_out.copy(), end_out.copy()
        start_up[:3, 3] += up
        end_up[:3, 3] += up
        add(move(current, start_up, v_tr), F[0], TRANSIT, k)
        add(move(start_up, start_out, v_app), F[0], APPROACH, k)
        if out:
            add(move(start_out, tcp[0], v_app), F[0], APPROACH, k)
        dwell = int(round(cfg.dwell_s / cfg.dt))
        if dwell:
            add(np.repeat(tcp[:1], dwell, axis=0), F[0], APPROACH, k)
        add(tcp, F, kind, k)
        if out:
            add(move(tcp[-1], end_out, v_app), F[-1], EXIT, k)
        add(move(end_out, end_up, v_app), F[-1], EXIT, k)
        current = end_up
    if not poses:
        empty = np.zeros((0, 4, 4))
        return ToolPath(empty, empty, np.zeros(0, np.int8), np.zeros(0, np.int16), cfg.dt, cfg.cutting_speed_mm_s)
    if cfg.yaw_window_rad is not None:
        start = np.asarray(T_base_tcp_start, dtype=np.float64)
        for j, turned in wind_transits(poses, segs, start, cfg.yaw_window_rad, cfg.dt, cfg.turn_speed_deg_s).items():
            n = len(turned)
            poses[j] = turned
            burr_frames[j] = np.broadcast_to(burr_frames[j][0], (n, 4, 4))
            segs[j], ids[j] = np.full(n, TRANSIT, np.int8), np.full(n, ids[j][0], np.int16)
    segment = np.concatenate(segs)
    frames = _blend_transit_frames(np.concatenate(burr_frames), segment)
    return ToolPath(np.concatenate(poses), frames, segment, np.concatenate(ids), cfg.dt, cfg.cutting_speed_mm_s)


def _blend_transit_frames(F: NDArray[np.float64], segment: NDArray[np.int8]) -> NDArray[np.float64]:
    """Burr frames ``(K, 4, 4)`` that turn smoothly over each transit from the last stroke's frame to the next's.

    Residual actions act in the burr frame: a frame that jumped between strokes would turn a
    constant residual into a step of the tool orientation (with a 5° residual, a 12 mm jump of
    the TCP target's flange and a tracking failure).
    """
    F = np.array(F)  # a contiguous copy
    transit = np.r_[False, segment == TRANSIT, False].astype(np.int8)
    edges = np.flatnonzero(np.diff(transit)).reshape(-1, 2)
    for a, b in edges:
        before, after = F[max(a - 1, 0)].copy(), F[min(b, len(F) - 1)].copy()
        f = np.arange(1, b - a + 1) / (b - a + 1)
        F[a:b, :3, :3], _ = slerp_matrices(before[:3, :3], after[:3, :3], f)
        F[a:b, :3, 3] = before[:3, 3] + f[:, None] * (after[:3, 3] - before[:3, 3])
    return F


