"""Material-removal model: a straight blade edge cuts burr slabs; separated burr falls off (docs/design.md §4).

Material lives in *outline coordinates*. Column c is the normal line of the
nominal outline at arclength s_c (spacing ``res_mm``); a point on it is
``X(d) = P(s_c) + d N(s_c)``, d [mm] positive outward. In each column the
material left is a union of d-intervals: initially ``[-D, w(s_c)]`` where a
burr of width w sits and ``[-D, 0]`` elsewhere (D = ``depth_inside_mm``, the
modelled strip of sole; deeper material is the sole body).

Each step the part of the edge inside the burr slab, projected on the sole
plane, is swept from the last pose to this one; the sweep dilated by half the
kerf width is a convex region K, and each column loses the interval
``{d : X(d) in K}``, computed exactly by clipping the line against K's
half-planes. It cuts only if the edge moves toward its sharp side (tip ->
heel, projected) within ``direction_tolerance_deg``.

Separation: intervals of adjacent columns that overlap in d are connected
(4-connectivity); an interval is attached when it is connected to one that
reaches d = -D (the sole body). Unattached intervals fall off. Scores use the
exact area of an interval in a column strip,
``A([a, b]) = w0 (b - a) + w1 (b^2 - a^2) / 2``, with the strip width
``w0 + w1 d`` at offset d (w1 is the curvature term).

Deeper than D the sole is solid but not modelled column by column: a kerf swept there (its
midpoint more than D inside the nearest column's foot) is gouge of area ``kerf width ×
advance``, and cuts nothing else.

Tolerance band b on both sides of the outline: nominal material removed at
depth > b is gouge; burr material within b of the outline counts as removed
whatever happens to it. So the *scored* burr is the burr beyond the band,
removed = scored burr - burr left beyond the band, and an uncut sole scores
0 removed.

This file is long because the model is one state (the columns and their intervals) that
every method updates in place; its inner loops live in ``cutting_kernels.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from deburr_env.exceptions import ConfigError, InputError
from deburr_env.geometry.burrs import BURR_CHUNKS, arclength_mm, points_on_outline
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.sim import cutting_kernels as kern
from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray

__all__ = ["CutDelta", "CuttingConfig", "CuttingModel", "CuttingScores", "Engagement"]

_EPS = 1e-9
#: Fixed directions that close the kerf region around its ends (rounded caps).
_CAP_DIRECTIONS = np.stack(
    [np.cos(np.arange(16) * np.pi / 8), np.sin(np.arange(16) * np.pi / 8)], axis=1
)


@dataclass(frozen=True)
class CuttingConfig:
    """Parameters of the material-removal model.

    Attributes:
        res_mm: Column spacing along the outline [mm] (<= 0.25 for scores
            independent of it); across the outline the model is exact.
        kerf_width_mm: Width of the cut the blade leaves [mm].
        band_mm: Tolerance band on both sides of the nominal outline [mm].
        direction_tolerance_deg: Largest angle between the edge's motion and
            its cutting direction (tip -> heel, projected) that still cuts [deg].
        depth_inside_mm: Depth of the modelled strip inside the outline [mm].
        default_slab_mm: Slab thickness used away from burrs (for gouge) [mm].
        max_intervals: Material pieces one column can hold.
    """

    res_mm: float = 0.25
    kerf_width_mm: float = 0.3
    band_mm: float = 0.5
    direction_tolerance_deg: float = 30.0
    depth_inside_mm: float = 6.0
    default_slab_mm: float = 1.5
    max_intervals: int = 8

    def __post_init__(self) -> None:
        check_ranges(self, {"res_mm": (0.01, 1.0), "kerf_width_mm": (0.01, 5.0), "band_mm": (0.0, 5.0),
                            "direction_tolerance_deg": (0.0, 90.0), "depth_inside_mm": (1.0, 50.0),
                            "default_slab_mm": (0.1, 10.0)})
        if self.band_mm >= self.depth_inside_mm:
            raise ConfigError("band_mm must be smaller than depth_inside_mm")
        if not (isinstance(self.max_intervals, int) and 2 <= self.max_intervals <= 64):
            raise ConfigError(f"max_intervals={self.max_intervals!r} must be an int in [2, 64]")


@dataclass(frozen=True)
class Engagement:
    """What the edge went through in one step, for the cutting force (:mod:`~deburr_env.sim.cutting_force`).

    Attributes:
        burr_mm3: Volume of burr (outside the nominal outline) the kerf cut [mm³]: kerf area × slab thickness.
        nominal_mm3: Volume of nominal sole (inside the outline) the kerf cut [mm³].
        advance_mm: How far the engaged part of the edge moved [mm] (its midpoint, in the sole plane).
        direction_sole: ``(3,)`` unit direction of that motion, sole frame (z = 0).
        point_sole_m: ``(3,)`` midpoint of the engaged part of the edge, sole frame [m]: where the force acts.
        slab_mm: Thickness of the slab the edge cut in [mm].
    """

    burr_mm3: float
    nominal_mm3: float
    advance_mm: float
    direction_sole: NDArray[np.float64]
    point_sole_m: NDArray[np.float64]
    slab_mm: float


@dataclass(frozen=True)
class CutDelta:
    """What one step changed.

    Attributes:
        removed_mm2: Increase of the removed burr area [mm²].
        gouge_mm2: Increase of the gouge area [mm²].
        cutting: Whether the edge cut material this step.
        severed_mm: Length of burr, along the outline, that the kerf reached this step for the first time [mm]:
            progress before the burr falls off.
        engagement: What the kerf cut, where and moving which way (None when it cut nothing).
        separated_mm2: Scored burr the kerf parted from the body this step, within each column [mm²]: what
            falls once the kerf has run the burr's length (:meth:`CuttingModel.separated_mm2`).
    """

    removed_mm2: float
    gouge_mm2: float
    cutting: bool
    severed_mm: float = 0.0
    engagement: Engagement | None = None
    separated_mm2: float = 0.0


@dataclass(frozen=True)
class CuttingScores:
    """Scores so far.

    Attributes:
        burr_mm2: Whole burr area of the workpiece in the model [mm²].
        scored_burr_mm2: Burr area beyond the tolerance band, what must go [mm²].
        removed_mm2: Scored burr area removed [mm²].
        remaining_mm2: Burr area left beyond the band [mm²].
        gouge_mm2: Nominal area removed deeper than the band [mm²].
        per_burr_removed_mm2: ``(n_burrs,)`` removed scored area per burr [mm²].
        per_burr_mm2: ``(n_burrs,)`` scored area per burr [mm²].
    """

    burr_mm2: float
    scored_burr_mm2: float
    removed_mm2: float
    remaining_mm2: float
    gouge_mm2: float
    per_burr_removed_mm2: NDArray[np.float64]
    per_burr_mm2: NDArray[np.float64]

    @property
    def removed_fraction(self) -> float:
        """Removed over scored burr area (1 when there is nothing to remove)."""
        return self.removed_mm2 / self.scored_burr_mm2 if self.scored_burr_mm2 > 0 else 1.0


class CuttingModel:
    """Material-removal model of one workpiece (see the module docstring).

    Args:
        workpiece: The sole and its burrs (sole frame, mm).
        config: Model parameters.
    """

    def __init__(self, workpiece: Workpiece, config: CuttingConfig | None = None) -> None:
        self.config = cfg = config or CuttingConfig()
        self.workpiece = workpiece
        outline = workpiece.nominal_mm
        perimeter = float(arclength_mm(outline)[-1])
        self.n_columns = n = max(int(round(perimeter / cfg.res_mm)), 8)
        ds = perimeter / n
        self._ds = ds
        s = (np.arange(n) + 0.5) * ds
        self.s_mm = s
        self.P, self.N = points_on_outline(outline, s)
        p_lo, n_lo = points_on_outline(outline, s - ds / 2)
        p_hi, n_hi = points_on_outline(outline, s + ds / 2)
        chord = p_hi - p_lo
        self._w0 = np.linalg.norm(chord, axis=1)
        tangent = chord / self._w0[:, None]
        self._w1 = np.sum((n_hi - n_lo) * tangent, axis=1)

        # Which burr each column belongs to, its width there, its slab.
        self.burr_of = np.full(n, -1, np.int64)
        self.width = np.zeros(n)
        for k, b in enumerate(workpiece.burrs):
            rel = np.mod(s - b.s0_mm, perimeter)
            inside = rel <= (b.s1_mm - b.s0_mm)
            self.burr_of[inside] = k
            self.width[inside] = np.interp(b.s0_mm + rel[inside], b.profile_s_mm, b.profile_w_mm)
        half_default = cfg.default_slab_mm / 2
        self._slabs = [(workpiece.parting_z_mm - half_default, workpiece.parting_z_mm + half_default)]
        self._slabs += [(workpiece.parting_z_mm - b.thickness_mm / 2, workpiece.parting_z_mm + b.thickness_mm / 2)
                        for b in workpiece.burrs]
        self.slab_of = self.burr_of + 1
        # (first column, number of columns) of each burr, going counter-clockwise.
        self._burr_span = []
        for k in range(len(workpiece.burrs)):
            cols = np.nonzero(self.burr_of == k)[0]
            if len(cols) == 0:  # shorter than one column: nothing of it is modelled
                self._burr_span.append((0, 0))
                continue
            gaps = np.diff(np.r_[cols, cols[0] + n])
            first = int(cols[(np.argmax(gaps) + 1) % len(cols)])
            self._burr_span.append((first, len(cols)))
        self._chunk_of = np.full(n, -1, np.int64)
        for k, b in enumerate(workpiece.burrs):
            cols = np.nonzero(self.burr_of == k)[0]
            rel = np.mod(s[cols] - b.s0_mm, perimeter) / max(b.s1_mm - b.s0_mm, _EPS)
            self._chunk_of[cols] = k * BURR_CHUNKS + np.minimum((rel * BURR_CHUNKS).astype(int), BURR_CHUNKS - 1)

        self._lo = np.empty((n, cfg.max_intervals))
        self._hi = np.empty((n, cfg.max_intervals))
        # Work buffers of the kernels, allocated once.
        self._burr_out, self._burr_any, self._deep = np.zeros(n), np.zeros(n), np.zeros(n)
        self._rooted = np.zeros(n)
        self._changed = np.empty(n, np.int64)
        self._severed = np.zeros(n, np.bool_)
        self._attached = np.empty(n * cfg.max_intervals, np.bool_)
        self._stack = np.empty(n * cfg.max_intervals, np.int64)
        planes = 4 * 3 + len(_CAP_DIRECTIONS)  # every ordered pair of sweep points, plus the caps
        self._normals = np.empty((planes, 2))
        self._offsets = np.empty(planes)
        self._nearest = np.empty(4, np.int64)
        self._hint = 0
        self._sweep = np.empty((4, 2))
        self._before, self._after, self._volume = np.zeros(2), np.zeros(2), np.zeros(2)
        self._widths = np.where(self.burr_of >= 0, self.width, 0.0)
        self._burr_full = self._area(np.zeros(n), self._widths)
        self._burr_total = self._area(np.full(n, cfg.band_mm), self._widths)
        self._nominal_deep_total = self._area(np.full(n, -cfg.depth_inside_mm), np.full(n, -cfg.band_mm))
        n_burrs = len(workpiece.burrs)
        self._per_burr_total = np.bincount(self.burr_of[self.burr_of >= 0],
                                           self._burr_total[self.burr_of >= 0], minlength=n_burrs)
        chunk_ok = self._chunk_of >= 0
        self._chunk_total = np.bincount(self._chunk_of[chunk_ok], self._burr_full[chunk_ok],
                                        minlength=n_burrs * BURR_CHUNKS)
        self.reset()

    # -- geometry ------------------------------------------------------------
    def _area(self, a: NDArray, b: NDArray) -> NDArray:
        """Area [mm²] of the interval [a, b] (0 where b <= a) in each column's strip."""
        keep = b > a
        a, b = np.where(keep, a, 0.0), np.where(keep, b, 0.0)
        return self._w0 * (b - a) + self._w1 * (b * b - a * a) / 2.0

    def _update_scores(self, cols: NDArray[np.int64]) -> None:
        kern.column_scores(self._lo, self._hi, cols, self._w0, self._w1, self._widths, self.config.band_mm,
                           self.config.depth_inside_mm, self._burr_out, self._burr_any, self._deep, self._rooted)

    # -- state ---------------------------------------------------------------
    def reset(self) -> None:
        """Restore every column to its uncut material."""
        cfg = self.config
        self._lo[:] = np.inf
        self._hi[:] = -np.inf
        self._lo[:, 0] = -cfg.depth_inside_mm
        self._hi[:, 0] = np.where(self.burr_of >= 0, self.width, 0.0)
        self._update_scores(np.arange(self.n_columns))
        self._prev_edge: NDArray[np.float64] | None = None
        self._severed[:] = False
        self._removed = self._gouge = 0.0
        self._body_gouge = 0.0

    def lift(self) -> None:
        """Forget the last blade pose: the next :meth:`step` starts a new stroke and sweeps nothing."""
        self._prev_edge = None

    def scores(self) -> CuttingScores:
        """Scores so far (cheap: sums of cached per-column values)."""
        remaining = float(self._burr_out.sum())
        burr = float(self._burr_total.sum())
        ok = self.burr_of >= 0
        per_left = np.bincount(self.burr_of[ok], self._burr_out[ok], minlength=len(self._per_burr_total))
        return CuttingScores(
            burr_mm2=float(self._burr_full.sum()),
            scored_burr_mm2=burr,
            removed_mm2=burr - remaining,
            remaining_mm2=remaining,
            gouge_mm2=float(self._nominal_deep_total.sum() - self._deep.sum()) + self._body_gouge,
            per_burr_removed_mm2=self._per_burr_total - per_left,
            per_burr_mm2=self._per_burr_total.copy(),
        )

    def separated_mm2(self) -> float:
        """Scored burr no longer joined to the sole body within its own column [mm²]: removed, or parted by the
        kerf and held only by uncut neighbours (it falls when the kerf reaches them).

        Column by column, the first interval joins the body when it reaches ``-depth_inside_mm``; the scored
        burr beyond the band outside it is parted. Always at least :attr:`CuttingScores.removed_mm2`.
        """
        return float(self._burr_total.sum() - self._rooted.sum())

    def burr_left_mm2(self) -> NDArray[np.float64]:
        """``(n_columns,)`` scored burr still on the sole in each column [mm²] (columns at ``s_mm``)."""
        return self._burr_out.copy()

    def chunk_removed(self, threshold: float = 0.25) -> NDArray[np.bool_]:
        """``(n_burrs, BURR_CHUNKS)``: chunks whose burr material left is at most ``threshold`` of it."""
        ok = self._chunk_of >= 0
        left = np.bincount(self._chunk_of[ok], self._burr_any[ok], minlength=len(self._chunk_total))
        removed = left <= threshold * np.maximum(self._chunk_total, _EPS)
        return removed.reshape(-1, BURR_CHUNKS)

    # -- cutting -------------------------------------------------------------
    def step(self, tip_sole: NDArray[np.float64], heel_sole: NDArray[np.float64]) -> CutDelta:
        """Advance the blade to a new pose and cut.

        Args:
            tip_sole: Blade tip (the TCP) in the sole frame, ``(3,)`` [m].
            heel_sole: Heel end of the cutting edge in the sole frame, ``(3,)`` [m].

        Returns:
            The change of removed burr area and gouge since the last step.
        """
        edge = np.array([tip_sole, heel_sole], dtype=np.float64) * 1e3
        if edge.shape != (2, 3) or not np.all(np.isfinite(edge)):
            raise InputError(f"blade tip and heel must be finite 3-vectors in metres, got {edge.tolist()}")
        prev, self._prev_edge = self._prev_edge, edge
        if prev is None:
            return CutDelta(0.0, 0.0, False)
        cut_dir = edge[1, :2] - edge[0, :2]
        norm = np.linalg.norm(cut_dir)
        if norm < 1e-6:
            return CutDelta(0.0, 0.0, False)
        cut_dir /= norm
        cos_tol = math.cos(math.radians(self.config.direction_tolerance_deg))
        window = self._window(prev, edge)
        n_changed = 0
        slabs_here = self.slab_of[window]
        slabs = (slabs_here[0],) if (slabs_here == slabs_here[0]).all() else np.unique(slabs_here)
        volume = self._volume  # burr, nominal [mm³]
        volume[:] = 0.0
        advance, engaged, moving = 0.0, None, None
        for slab in slabs:
            z_lo, z_hi = self._slabs[slab]
            seg0, seg1 = self._clip(prev, z_lo, z_hi), self._clip(edge, z_lo, z_hi)
            if seg0 is None or seg1 is None:
                continue
            motion = (seg1[0] + seg1[1] - seg0[0] - seg0[1]) / 2.0
            dist = math.hypot(motion[0], motion[1])
            if dist < 1e-9 or motion @ cut_dir < cos_tol * dist:
                continue
            moving = (motion / dist, seg1, z_lo, z_hi, dist)
            self._sweep[:2], self._sweep[2:] = seg0, seg1
            n_planes = kern.kerf_half_planes(self._sweep, self.config.kerf_width_mm / 2, _CAP_DIRECTIONS,
                                             self._normals, self._offsets)
            cols = window if len(slabs) == 1 else window[slabs_here == slab]
            kern.material_area(self._lo, self._hi, cols, self._w0, self._w1, self._before)
            cut = kern.subtract_kerf(self._lo, self._hi, cols, self.P, self.N, self._normals,
                                     self._offsets, n_planes, self._changed[n_changed:])
            if cut:
                kern.material_area(self._lo, self._hi, cols, self._w0, self._w1, self._after)
                volume += (self._before - self._after) * (z_hi - z_lo)
                if dist > advance:
                    advance, engaged = dist, (motion / dist, seg1, z_lo, z_hi)
            n_changed += cut
        body = self._body_area(moving)
        if body > 0.0:
            self._body_gouge += body
            direction, seg, z_lo, z_hi, dist = moving
            volume[1] += body * (z_hi - z_lo)
            if engaged is None:
                advance, engaged = dist, (direction, seg, z_lo, z_hi)
        if engaged is None:
            return CutDelta(0.0, 0.0, n_changed > 0)
        direction, seg, z_lo, z_hi = engaged
        engagement = Engagement(float(volume[0]), float(volume[1]), advance,
                                np.array([direction[0], direction[1], 0.0]),
                                np.array([*(0.5 * (seg[0] + seg[1])), 0.5 * (z_lo + z_hi)]) * 1e-3, z_hi - z_lo)
        if n_changed == 0:  # the kerf ran in the sole body only
            return CutDelta(0.0, body, True, 0.0, engagement)
        cols = self._changed[:n_changed].copy()
        fresh = cols[(self.burr_of[cols] >= 0) & ~self._severed[cols]]
        self._severed[fresh] = True
        region = self._grow_to_plain_ends(self._region(cols))
        closed = len(region) == self.n_columns
        if kern.drop_detached(self._lo, self._hi, region, self.config.depth_inside_mm, closed,
                              self._attached, self._stack):
            cols = region
        before = (self._burr_out[cols].sum(), self._deep[cols].sum(), self._rooted[cols].sum())
        self._update_scores(cols)
        removed = float(before[0] - self._burr_out[cols].sum())
        gouge = float(before[1] - self._deep[cols].sum()) + body
        separated = float(before[2] - self._rooted[cols].sum())
        return CutDelta(removed, gouge, True, len(fresh) * self._ds, engagement, separated)

    def _body_area(self, moving: tuple | None) -> float:
        """Area [mm²] the kerf swept in the sole body beyond the modelled strip (deeper than ``depth_inside_mm``).

        The strip holds no material there, but the sole does: the part of the kerf beyond the strip's
        bottom, ``kerf_width × advance`` when all of it, is gouge and resists like sole.
        """
        if moving is None:
            return 0.0
        direction, seg, z_lo, z_hi, dist = moving
        mid = 0.5 * (seg[0] + seg[1])
        kern.nearest_columns(self.P, mid[None, :], self._nearest[:1], self._hint, 200, 4.0)
        c = int(self._nearest[0])
        depth = float((mid - self.P[c]) @ self.N[c])
        w = self.config.kerf_width_mm
        beyond = min(max(-self.config.depth_inside_mm - (depth - 0.5 * w), 0.0), w)
        return beyond * dist

    @staticmethod
    def _clip(edge: NDArray[np.float64], z_lo: float, z_hi: float) -> NDArray[np.float64] | None:
        """Part of the 3-D segment between heights z_lo and z_hi, projected on the plane, ``(2, 2)``."""
        a, b = edge
        dz = b[2] - a[2]
        if abs(dz) < _EPS:
            if not z_lo <= a[2] <= z_hi:
                return None
            t0, t1 = 0.0, 1.0
        else:
            t0, t1 = sorted(((z_lo - a[2]) / dz, (z_hi - a[2]) / dz))
            t0, t1 = max(t0, 0.0), min(t1, 1.0)
            if t1 < t0:
                return None
        return np.array([a[:2] + t0 * (b[:2] - a[:2]), a[:2] + t1 * (b[:2] - a[:2])])

    def _window(self, prev: NDArray[np.float64], edge: NDArray[np.float64]) -> NDArray[np.int64]:
        """Columns whose lines can meet the sweep of the edge from ``prev`` to ``edge`` (wrapping)."""
        pts = np.vstack([prev[:, :2], edge[:, :2]])
        kern.nearest_columns(self.P, pts, self._nearest, self._hint, 200, 4.0)
        n = self.n_columns
        ref = self._hint = int(self._nearest[0])
        rel = (self._nearest - ref + n // 2) % n - n // 2
        extent = float(np.ptp(pts, axis=0).max()) + self.config.kerf_width_mm + 1.0
        pad = int(math.ceil(extent / self._ds)) + 1
        return (ref + np.arange(int(rel.min()) - pad, int(rel.max()) + pad + 1)) % n

    def _region(self, cols: NDArray[np.int64]) -> NDArray[np.int64]:
        """Columns whose connectivity a cut in ``cols`` can change: whole burrs touched, plus 4 columns."""
        n = self.n_columns
        ref = int(cols[0])
        rel = (cols - ref + n // 2) % n - n // 2
        lo, hi = int(rel.min()), int(rel.max())
        for k in set(self.burr_of[cols].tolist()) - {-1}:
            start, length = self._burr_span[k]
            b_lo = (start - ref + n // 2) % n - n // 2
            lo, hi = min(lo, b_lo), max(hi, b_lo + length - 1)
        return (ref + np.arange(lo - 4, hi + 5)) % n

    def _plain(self, col: int) -> bool:
        """Whether a column holds one piece reaching the body (so it joins its neighbours to the body)."""
        valid = self._hi[col] > self._lo[col]
        return bool(valid.sum() == 1 and self._lo[col, 0] <= -self.config.depth_inside_mm + _EPS)

    def _grow_to_plain_ends(self, region: NDArray[np.int64]) -> NDArray[np.int64]:
        """Extend a circular run of columns until both end columns are plain, or it covers all."""
        n = self.n_columns
        start, length = int(region[0]), len(region)
        while length < n and not self._plain(start):
            start, length = (start - 8) % n, length + 8
        while length < n and not self._plain((start + length - 1) % n):
            length += 8
        if length >= n:
            return np.arange(n)
        return (start + np.arange(length)) % n

