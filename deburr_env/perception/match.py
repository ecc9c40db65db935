"""Fit the nominal template inside the mask of the sole with burrs (thesis §4.2-4.3).

Two optimisers share one initialisation and one score:

* ``"thesis"``: the adaptive direct search of §4.3. It maximises the
  percentage of overlapping area, POA = |nominal ∩ burred| / |nominal|, with
  ranges and steps set from the current POA, shrunk on each improvement,
  scale tried from large to small, stopping at ``target_poa`` or a budget.
* ``"sdf"`` (default): robust Gauss-Newton on the mask's signed distance
  field. Every template point not on a burr lies on the mask boundary, so its
  signed distance is zero; points outside the mask cost quadratically, points
  deeper inside than a shrinking cut-off are burr roots and cost nothing. It
  uses every contour point with sub-pixel interpolation, so it lands within a
  fraction of a pixel where POA is flat.

Initialisation (§4.2): the template's box is aligned with the burred mask's
minimum-area box (long sides equal, centres together, long axes parallel).
That axis has two senses, toe and heel swapped; both are fitted and the one
that lies inside the mask (POA) with its contour on the mask edge at more
points wins (for the thesis search: the one with the larger initial
intersection over union).

A sole is a prism, not a flat outline: seen from above, its silhouette is its
top face, except where the bottom face, which the perspective shrinks toward
the principal point by ``depth_ratio = z_top / z_bottom``, peeks out. The
``"sdf"`` fit models both faces when ``depth_ratio < 1``; the fitted pose is
that of the top face. Where the bottom face peeks out, the strip between the
two is the sole's side wall, which a dark or shadowed wall can hide from the
segmenter: ``side_wall="either"`` then lets the mask's edge lie on either
face's edge there, whichever is nearer, once the coarse stages have brought
the fit within :data:`FINE_CUTOFF_PX` (a missed wall otherwise pushes the
whole outline inward by the wall's width).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from time import perf_counter
from typing import Literal

from deburr_env.exceptions import ConfigError, OutlineError
from deburr_env.perception.template import SimilarityPose, Template, box_axes, fill_polygon_px

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = ["FINE_CUTOFF_PX", "MatchConfig", "MatchResult", "fit_nominal_template", "initial_poses", "overlap_poa"]

Method = Literal["sdf", "thesis"]
SideWall = Literal["seen", "either"]

FINE_CUTOFF_PX = 3.0
"""Gauss-Newton stages with a cut-off at most this [px] are the fine ones (``side_wall="either"``)."""


@dataclass(frozen=True)
class MatchConfig:
    """How the template is fitted.

    Attributes:
        method: ``"sdf"`` (default) or ``"thesis"`` (adaptive direct search on POA).
        target_poa: The thesis search stops once POA reaches this.
        max_evals: Budget of POA evaluations of the thesis search.
        depth_ratio: ``z_top / z_bottom`` of the sole seen by the camera, in (0, 1];
            1 treats the sole as flat.
        principal_point: ``(cx, cy)`` [px], the centre of that perspective shrink.
        cutoffs_px: Inside depths beyond which a point counts as a burr root, one
            Gauss-Newton stage per value, from coarse to fine [px].
        iterations: Gauss-Newton iterations per stage.
        scale_px: The template's scale [px per template unit] when it is known
            (a CAD template at a known depth: long side [mm] x fx / depth [mm]);
            the ``"sdf"`` fit then keeps it. Burrs over the toe or heel otherwise
            leave the scale loosely held. None: fitted.
        side_wall: Where the bottom face peeks out: ``"seen"``, the mask's edge is the bottom
            face's (the wall is in the mask); ``"either"``, it may be either face's, the nearer one
            (the segmenter may miss a dark wall), in the fine stages.
    """

    method: Method = "sdf"
    target_poa: float = 0.995
    max_evals: int = 1500
    depth_ratio: float = 1.0
    principal_point: tuple[float, float] = (320.0, 240.0)
    cutoffs_px: tuple[float, ...] = (12.0, 6.0, 3.0, 1.5, 1.0)
    iterations: int = 20
    scale_px: float | None = None
    side_wall: SideWall = "seen"

    def __post_init__(self) -> None:
        if self.method not in ("sdf", "thesis"):
            raise ConfigError(f"method must be 'sdf' or 'thesis', got {self.method!r}")
        if not 0.5 < self.target_poa <= 1.0:
            raise ConfigError(f"target_poa must be in (0.5, 1], got {self.target_poa}")
        if self.max_evals < 1:
            raise ConfigError(f"max_evals must be >= 1, got {self.max_evals}")
        if not 0.5 < self.depth_ratio <= 1.0:
            raise ConfigError(f"depth_ratio = z_top / z_bottom must be in (0.5, 1], got {self.depth_ratio}")
        if not self.cutoffs_px or min(self.cutoffs_px) <= 0:
            raise ConfigError(f"cutoffs_px must be positive, got {self.cutoffs_px}")
        if self.iterations < 1:
            raise ConfigError(f"iterations must be >= 1, got {self.iterations}")
        if self.scale_px is not None and not (np.isfinite(self.scale_px) and self.scale_px > 10):
            raise ConfigError(f"scale_px must be a finite scale above 10 px, or None; got {self.scale_px}")
        if self.side_wall not in ("seen", "either"):
            raise ConfigError(f"side_wall must be 'seen' or 'either', got {self.side_wall!r}")


@dataclass(frozen=True)
class MatchResult:
    """A fitted template.

    Attributes:
        pose: Fitted image pose of the template (top face).
        init_pose: The bounding-box initialisation, after the toe/heel choice.
        contour_px: ``(N, 2)`` fitted nominal contour of the top face [px], continuous
            coordinates, clockwise seen from above.
        bottom_px: ``(N, 2)`` the bottom face's contour [px] (``contour_px`` shrunk by
            ``depth_ratio`` about the principal point); the sole's silhouette is the union.
        poa_init: POA at ``init_pose``, in [0, 1].
        poa: POA at ``pose``, in [0, 1].
        method: The optimiser used.
        evals: Objective evaluations (POA rasters or Gauss-Newton steps).
        seconds: Wall time of the fit [s].
    """

    pose: SimilarityPose
    init_pose: SimilarityPose
    contour_px: NDArray[np.float64]
    bottom_px: NDArray[np.float64]
    poa_init: float
    poa: float
    method: str
    evals: int
    seconds: float


def _check_mask(mask: NDArray) -> NDArray[np.uint8]:
    m = np.asarray(mask)
    if m.ndim != 2:
        raise OutlineError(f"burred mask must be 2-D (H, W), got shape {m.shape}")
    if m.dtype != np.bool_:
        raise OutlineError(f"burred mask must be bool, got {m.dtype}; pass mask > 0")
    m8 = np.ascontiguousarray(m).view(np.uint8)
    if cv2.countNonZero(m8) < 200:
        raise OutlineError(f"burred mask has {int(m.sum())} pixels: no sole found to fit the template into")
    return m8


def initial_poses(mask: NDArray[np.uint8]) -> tuple[SimilarityPose, SimilarityPose]:
    """The two box-aligned poses (long axis in both senses) for a burred mask (§4.2)."""
    contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
    pts = np.vstack([c[:, 0, :] for c in contours]).astype(np.float64) + 0.5
    centre, axis, long_len, _ = box_axes(pts)
    theta = math.atan2(axis[1], axis[0])
    # Boundary pixel centres sit half a pixel inside the edge on both ends.
    scale = long_len + 1.0
    return (SimilarityPose(scale, theta, *centre), SimilarityPose(scale, theta + math.pi, *centre))


def _crop(mask: NDArray[np.uint8], margin: int) -> tuple[int, int, int, int]:
    """``(x0, y0, x1, y1)`` of the mask's bounding box grown by ``margin``, inside the image [px]."""
    x, y, w, h = cv2.boundingRect(mask)
    rows, cols = mask.shape
    return max(x - margin, 0), max(y - margin, 0), min(x + w + margin, cols), min(y + h + margin, rows)


class _Overlap:
    """POA and IoU of template placements against one mask, on a crop around it."""

    def __init__(self, mask: NDArray[np.uint8], margin: int) -> None:
        self.x0, self.y0, x1, y1 = _crop(mask, margin)
        self.mask = np.ascontiguousarray(mask[self.y0:y1, self.x0:x1])
        self.mask_area = cv2.countNonZero(mask)
        self.buf = np.zeros_like(self.mask)
        self.evals = 0

    def counts(self, pts_px: NDArray[np.float64]) -> tuple[int, int]:
        """(nominal area, intersection) [px]; nominal area counted analytically when it leaves the crop."""
        self.evals += 1
        self.buf[:] = 0
        fill_polygon_px(self.buf, pts_px, (self.x0, self.y0))
        inter = cv2.countNonZero(cv2.bitwise_and(self.buf, self.mask))
        area = cv2.countNonZero(self.buf)
        lo, hi = pts_px.min(axis=0), pts_px.max(axis=0)
        h, w = self.mask.shape
        if lo[0] < self.x0 or lo[1] < self.y0 or hi[0] > self.x0 + w or hi[1] > self.y0 + h:
            x, y = pts_px[:, 0], pts_px[:, 1]
            area = max(area, int(round(0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))))
        return area, inter

    def poa(self, pts_px: NDArray[np.float64]) -> float:
        area, inter = self.counts(pts_px)
        return inter / area if area else 0.0

    def iou(self, pts_px: NDArray[np.float64]) -> float:
        area, inter = self.counts(pts_px)
        return inter / (area + self.mask_area - inter)


def overlap_poa(mask: NDArray[np.bool_], contour_px: NDArray[np.float64]) -> float:
    """POA = |nominal ∩ burred| / |nominal| of a contour [px] against a burred mask, in [0, 1]."""
    return _Overlap(_check_mask(mask), 4).poa(contour_px)


# -- thesis: adaptive direct search ------------------------------------------------------
def _search_ranges(poa: float, scale: float) -> tuple[float, float]:
    """(rotation [rad], translation [px]) half-ranges for the current POA.

    A low POA means the template is far off: wide ranges and coarse steps; as POA
    rises they narrow toward single pixels.
    """
    gap = max(1.0 - poa, 1e-4)
    r_rot = float(np.clip(1.2 * gap, 0.002, 0.25))
    r_tr = float(np.clip(0.6 * gap * scale, 0.5, 40.0))
    return r_rot, r_tr


def _search_at_scale(ov: _Overlap, q: NDArray[np.float64], x: NDArray[np.float64], poa: float,
                     cfg: MatchConfig) -> tuple[NDArray[np.float64], float]:
    """Adaptive search of rotation and translation at the fixed scale ``x[0]``.

    Steps come from the current POA; an improving move is taken at once and the
    steps are recomputed from the new POA (never larger than before); a full
    round without improvement halves them, down to a tenth of a pixel.
    """
    r_r, r_t = _search_ranges(poa, x[0])
    while poa < cfg.target_poa and ov.evals < cfg.max_evals and r_t >= 0.1:
        improved = False
        for k, d in ((2, r_t), (2, -r_t), (3, r_t), (3, -r_t), (1, r_r), (1, -r_r)):
            cand = x.copy()
            cand[k] += d
            p = ov.poa(SimilarityPose(*cand).apply(q))
            if p > poa + 1e-9:
                x, poa, improved = cand, p, True
                break
        if improved:  # ranges follow the higher POA, never growing
            r_r, r_t = (min(a, b) for a, b in zip((r_r, r_t), _search_ranges(poa, x[0])))
        else:
            r_r, r_t = 0.5 * r_r, 0.5 * r_t
    return x, poa


def _direct_search(ov: _Overlap, q: NDArray[np.float64], pose: SimilarityPose, cfg: MatchConfig) -> SimilarityPose:
    """§4.3: scales from large to small, each searched until POA reaches the target.

    The scale range and step follow the initial POA. The first (largest)
    scale that reaches ``target_poa`` wins: trying the large ones first is what
    keeps POA, which a shrunken template also maximises, from choosing too
    small a sole. Rotation and translation carry over from scale to scale.
    """
    x = pose.as_array()
    poa = ov.poa(SimilarityPose(*x).apply(q))
    r_s = float(np.clip(0.8 * (1.0 - poa), 0.005, 0.1))
    step = max(r_s / 8.0, 0.001)
    best_x, best_poa = x, poa
    cur = x.copy()
    for f in np.arange(r_s, -r_s - 1e-12, -step):
        cur[0] = x[0] * (1.0 + f)
        cur, p = _search_at_scale(ov, q, cur, ov.poa(SimilarityPose(*cur).apply(q)), cfg)
        if p > best_poa:
            best_x, best_poa = cur.copy(), p
        if p >= cfg.target_poa or ov.evals >= cfg.max_evals:
            break
    return SimilarityPose(*best_x)


# -- ours: robust Gauss-Newton on the signed distance field ------------------------------
class _SignedDistance:
    """Signed distance to the mask edge [px], positive outside, with its gradient; bilinear lookups."""

    def __init__(self, mask: NDArray[np.uint8], margin: int) -> None:
        self.x0, self.y0, x1, y1 = _crop(mask, margin)
        m = mask[self.y0:y1, self.x0:x1]
        d_in = cv2.distanceTransform(m, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        d_out = cv2.distanceTransform(1 - m, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        # Pixel-centre distances; the edge lies half a pixel beyond the last inside centre.
        self.sdf = np.where(m > 0, 0.5 - d_in, d_out - 0.5).astype(np.float32)
        self.gx = cv2.Sobel(self.sdf, cv2.CV_32F, 1, 0, ksize=3, scale=1.0 / 8.0)
        self.gy = cv2.Sobel(self.sdf, cv2.CV_32F, 0, 1, ksize=3, scale=1.0 / 8.0)
        self.far = float(max(m.shape))

    def lookup(self, pts_px: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Signed distance ``(N,)`` and gradient ``(N, 2)`` at continuous points."""
        mx = (pts_px[:, 0] - self.x0 - 0.5).astype(np.float32)[None, :]
        my = (pts_px[:, 1] - self.y0 - 0.5).astype(np.float32)[None, :]
        args = (mx, my, cv2.INTER_LINEAR, None, cv2.BORDER_CONSTANT)
        d = cv2.remap(self.sdf, *args, self.far)[0].astype(np.float64)
        g = np.stack([cv2.remap(self.gx, *args, 0.0)[0], cv2.remap(self.gy, *args, 0.0)[0]], axis=1)
        return d, g


def _gauss_newton(sd: _SignedDistance, q: NDArray[np.float64], pose: SimilarityPose,
                  cfg: MatchConfig) -> tuple[SimilarityPose, float, int]:
    """Robust fit from ``pose``; returns the pose, the final on-edge fraction and the iteration count."""
    x = pose.as_array()
    rho = cfg.depth_ratio
    c = np.asarray(cfg.principal_point, dtype=np.float64)
    n_iter = 0
    for cut in cfg.cutoffs_px:
        either = cfg.side_wall == "either" and cut <= FINE_CUTOFF_PX
        for _ in range(cfg.iterations):
            n_iter += 1
            s, th, tx, ty = x
            cs, sn = math.cos(th), math.sin(th)
            Rq = q @ np.array([[cs, sn], [-sn, cs]])
            dRq = q @ np.array([[-sn, cs], [-cs, -sn]])
            p = s * Rq + (tx, ty)
            d, g = sd.lookup(p)
            if rho < 1.0:
                d_b, g_b = sd.lookup(c + rho * (p - c))
                use_b = d_b > d
                if either:  # the mask's edge at the face nearer to it: the wall may be missed
                    use_b &= np.abs(d_b) < np.abs(d)
                d = np.where(use_b, d_b, d)
                g = np.where(use_b[:, None], rho * g_b, g)
            w = (d > -cut).astype(np.float64)
            J = np.stack([np.einsum("ij,ij->i", g, Rq), s * np.einsum("ij,ij->i", g, dRq), g[:, 0], g[:, 1]], axis=1)
            if cfg.scale_px is not None:
                J[:, 0] = 0.0  # the damping below then pins the scale step to zero
            Jw = J * w[:, None]
            H = Jw.T @ J + 1e-6 * np.diag([s * s, s * s, 1.0, 1.0])
            try:
                step = -np.linalg.solve(H, Jw.T @ d)
            except np.linalg.LinAlgError:
                break
            # Bound each step: translation to the cut-off, rotation and scale to a few percent.
            step[2:] = np.clip(step[2:], -cut, cut)
            step[1] = float(np.clip(step[1], -0.1, 0.1))
            step[0] = float(np.clip(step[0], -0.05 * s, 0.05 * s))
            x = x + step
            if np.abs(step[2:]).max() < 1e-3 and abs(step[1]) * s < 1e-3 and abs(step[0]) < 1e-3:
                break
    p = SimilarityPose(*x).apply(q)
    d, _ = sd.lookup(p)
    return SimilarityPose(*x), float(np.mean(np.abs(d) < 1.0)), n_iter


def fit_nominal_template(mask: NDArray[np.bool_], template: Template,
                         config: MatchConfig | None = None) -> MatchResult:
    """Place ``template`` inside the burred ``mask`` ``(H, W)`` bool (§4.2-4.3); see the module docstring."""
    cfg = config or MatchConfig()
    t0 = perf_counter()
    m = _check_mask(mask)
    q = template.pts
    inits = initial_poses(m)
    ov = _Overlap(m, margin=int(0.1 * inits[0].scale) + 8)
    if cfg.method == "thesis":
        ious = [ov.iou(p.apply(q)) for p in inits]
        init = inits[int(np.argmax(ious))]
        pose = _direct_search(ov, q, init, cfg)
        evals = ov.evals
    else:
        sd = _SignedDistance(m, margin=int(0.1 * inits[0].scale) + 8)
        if cfg.scale_px is not None:
            inits = tuple(SimilarityPose(cfg.scale_px, p.theta, p.tx, p.ty) for p in inits)
        fits = [_gauss_newton(sd, q, p, cfg) for p in inits]
        # Toe or heel: the right sense lies inside the mask (POA) with its contour on the edge.
        best = int(np.argmax([ov.poa(f[0].apply(q)) + 0.5 * f[1] for f in fits]))
        init, pose = inits[best], fits[best][0]
        evals = fits[0][2] + fits[1][2]
    contour = pose.apply(q)
    c = np.asarray(cfg.principal_point, dtype=np.float64)
    bottom = c + cfg.depth_ratio * (contour - c)
    poa_init = ov.poa(init.apply(q))
    poa = ov.poa(contour)
    return MatchResult(pose, init, contour, bottom, poa_init, poa, cfg.method, evals, perf_counter() - t0)
