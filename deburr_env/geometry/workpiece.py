"""Procedural workpieces with ground truth: a nominal sole outline and its burrs.

Coordinates are in the thesis' sole frame [mm]: origin at the centre of the
oriented bounding box of the sole *with* burrs, y along the long side toward
the toe, x along the short side, z up from the sole's bottom face.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.burrs import Burr, arclength_mm, burr_polygon, place_stretches, signed_curvature
from deburr_env.geometry.outline import FAMILIES, Side, make_outline
from deburr_env.geometry.polygon import load_outline, resample_closed
from deburr_env.validation import check_interval

import numpy as np
import shapely
from numpy.typing import ArrayLike, NDArray

__all__ = ["OUTLINE_POINTS", "Workpiece", "WorkpieceConfig", "make_workpiece"]

#: Vertices of every nominal outline (fixed, so render meshes update in place).
OUTLINE_POINTS = 512
#: Most burrs on one sole (render mesh slots).
MAX_BURRS = 8


def _check_range(name: str, lo_hi: tuple[float, float], lo: float, hi: float) -> None:
    check_interval(f"WorkpieceConfig.{name}", lo_hi, lo, hi, integer=name == "n_burrs")


@dataclass(frozen=True)
class WorkpieceConfig:
    """Distributions of the procedural workpiece; every range is (min, max), inclusive.

    Attributes:
        families: Outline families to draw from (keys of ``outline.FAMILIES``).
        sides: Sides to draw from.
        size_eu: EU size range, within [36, 46].
        n_burrs: Number of burrs, within [0, 8].
        burr_width_mm: Largest outward width of a burr [mm], within [0.5, 20].
        burr_length_mm: Root length of a burr along the outline [mm].
        burr_thickness_mm: Slab thickness at the parting line [mm].
        sole_thickness_mm: Sole thickness [mm].
        parting_fraction: Parting-line height as a fraction of the thickness.
    """

    families: tuple[str, ...] = tuple(FAMILIES)
    sides: tuple[Side, ...] = ("left", "right")
    size_eu: tuple[float, float] = (36.0, 46.0)
    n_burrs: tuple[int, int] = (2, 8)
    burr_width_mm: tuple[float, float] = (2.0, 12.0)
    burr_length_mm: tuple[float, float] = (10.0, 90.0)
    burr_thickness_mm: tuple[float, float] = (1.0, 2.0)
    sole_thickness_mm: tuple[float, float] = (10.0, 16.0)
    parting_fraction: tuple[float, float] = (0.35, 0.65)

    def __post_init__(self) -> None:
        unknown = set(self.families) - set(FAMILIES)
        if not self.families or unknown:
            raise ConfigError(f"families must be a non-empty subset of {sorted(FAMILIES)}, got {self.families}")
        if not self.sides or set(self.sides) - {"left", "right"}:
            raise ConfigError(f"sides must be a non-empty subset of ('left', 'right'), got {self.sides}")
        _check_range("size_eu", self.size_eu, 36.0, 46.0)
        _check_range("n_burrs", self.n_burrs, 0, MAX_BURRS)
        _check_range("burr_width_mm", self.burr_width_mm, 0.5, 20.0)
        _check_range("burr_length_mm", self.burr_length_mm, 5.0, 150.0)
        _check_range("burr_thickness_mm", self.burr_thickness_mm, 0.2, 5.0)
        _check_range("sole_thickness_mm", self.sole_thickness_mm, 4.0, 40.0)
        _check_range("parting_fraction", self.parting_fraction, 0.1, 0.9)
        if self.burr_thickness_mm[1] >= self.sole_thickness_mm[0] * 0.8:
            raise ConfigError("burr_thickness_mm must stay well below sole_thickness_mm")


@dataclass(frozen=True)
class Workpiece:
    """A sole with burrs and its ground truth, in the sole frame [mm].

    Attributes:
        nominal_mm: ``(OUTLINE_POINTS, 2)`` counter-clockwise nominal outline [mm].
        burrs: The burrs, sorted by their start along the outline.
        thickness_mm: Sole thickness [mm]; the bottom face is at z = 0.
        parting_z_mm: Height of the parting line, the burrs' mid-plane [mm].
        family: Outline family, or ``"user"``.
        side: ``"left"``, ``"right"`` or ``"unknown"`` (user outlines).
        size_eu: EU size (nan for user outlines).
        seed: Seed that generated it.
    """

    nominal_mm: NDArray[np.float64]
    burrs: tuple[Burr, ...]
    thickness_mm: float
    parting_z_mm: float
    family: str
    side: str
    size_eu: float
    seed: int

    @property
    def nominal_polygon(self) -> shapely.Polygon:
        """The nominal outline as a shapely polygon [mm]."""
        return shapely.Polygon(self.nominal_mm)

    @property
    def burr_polygons_mm(self) -> list[NDArray[np.float64]]:
        """Each burr's polygon, outside the nominal outline [mm]."""
        return [b.polygon_mm for b in self.burrs]

    @property
    def burr_area_mm2(self) -> float:
        """Total burr area [mm²] (burrs never overlap)."""
        return float(sum(b.area_mm2 for b in self.burrs))

    @property
    def sole_with_burrs(self) -> shapely.Geometry:
        """Union of the nominal sole and its burrs [mm]."""
        return shapely.union_all([self.nominal_polygon, *[shapely.Polygon(p) for p in self.burr_polygons_mm]])

    @property
    def perimeter_mm(self) -> float:
        """Length of the nominal outline [mm]."""
        return float(arclength_mm(self.nominal_mm)[-1])


def _to_sole_frame(nominal: NDArray[np.float64], burrs: list[Burr]) -> tuple[NDArray[np.float64], list[Burr]]:
    """Re-express everything in the thesis' sole frame (see module docstring)."""
    union = shapely.union_all([shapely.Polygon(nominal), *[shapely.Polygon(b.polygon_mm) for b in burrs]])
    corners = shapely.get_coordinates(shapely.oriented_envelope(union))[:4]
    centre = corners.mean(axis=0)
    e1, e2 = corners[1] - corners[0], corners[2] - corners[1]
    long_axis = e1 if np.linalg.norm(e1) >= np.linalg.norm(e2) else e2
    long_axis = long_axis / np.linalg.norm(long_axis)
    if long_axis[1] < 0:  # design frame has the toe at +y: keep it there
        long_axis = -long_axis
    # Rotation taking long_axis to +y.
    c, s = long_axis[1], long_axis[0]
    rot = np.array([[c, -s], [s, c]])

    def tf(p: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.ascontiguousarray((p - centre) @ rot.T)

    moved = [
        Burr(tf(b.polygon_mm), b.s0_mm, b.s1_mm, b.width_max_mm, b.thickness_mm, b.profile_s_mm, b.profile_w_mm)
        for b in burrs
    ]
    return tf(nominal), moved


def make_workpiece(
    seed: int,
    config: WorkpieceConfig | None = None,
    *,
    outline: str | Path | ArrayLike | None = None,
) -> Workpiece:
    """Generate the workpiece of ``seed``: the same seed gives the same workpiece, bit for bit.

    Args:
        seed: Any non-negative integer.
        config: Distributions; defaults to :class:`WorkpieceConfig()`.
        outline: Optional user outline (CSV path of x,y in mm, or an ``(N, 2)``
            array in mm) replacing the procedural one; it is validated and
            resampled to ``OUTLINE_POINTS`` vertices along its arclength.
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ConfigError(f"seed must be a non-negative int, got {seed!r}")
    cfg = config or WorkpieceConfig()
    rng = np.random.default_rng([int(seed), 0x501E])
    if outline is None:
        family = str(rng.choice(cfg.families))
        side = str(rng.choice(cfg.sides))
        size_eu = float(np.round(rng.uniform(*cfg.size_eu) * 2.0) / 2.0)
        nominal = make_outline(family, size_eu, side, rng, n_points=OUTLINE_POINTS)  # type: ignore[arg-type]
    else:
        family, side, size_eu = "user", "unknown", float("nan")
        nominal = resample_closed(load_outline(outline), OUTLINE_POINTS)

    thickness = float(rng.uniform(*cfg.sole_thickness_mm))
    parting = float(thickness * rng.uniform(*cfg.parting_fraction))
    n_burrs = int(rng.integers(cfg.n_burrs[0], cfg.n_burrs[1] + 1))
    lengths = rng.uniform(*cfg.burr_length_mm, size=n_burrs)
    s_cum = arclength_mm(nominal)
    perimeter = float(s_cum[-1])
    # Hints: one burr on the most concave stretch (the waist), one on the toe
    # or heel, where the thesis' orientation question is hardest.
    kappa = signed_curvature(nominal)
    hints: list[float] = []
    if kappa.min() < -1e-3:
        hints.append(float(s_cum[int(np.argmin(kappa))]))
    end = int(np.argmax(nominal[:, 1])) if rng.uniform() < 0.5 else int(np.argmin(nominal[:, 1]))
    hints.append(float(s_cum[end]))
    rng.shuffle(lengths)
    stretches = place_stretches(perimeter, lengths, hints[:n_burrs], rng)
    burrs: list[Burr] = []
    for s0, s1 in stretches:
        width = float(rng.uniform(*cfg.burr_width_mm))
        thick = float(rng.uniform(*cfg.burr_thickness_mm))
        for _ in range(6):
            burr = burr_polygon(nominal, s0, s1, width, thick, rng)
            if burr is not None:
                burrs.append(burr)
                break
            width *= 0.7
    nominal, burrs = _to_sole_frame(nominal, burrs)  # rigid: arclengths and widths unchanged
    return Workpiece(
        nominal_mm=nominal,
        burrs=tuple(burrs),
        thickness_mm=thickness,
        parting_z_mm=parting,
        family=family,
        side=side,
        size_eu=size_eu,
        seed=int(seed),
    )
