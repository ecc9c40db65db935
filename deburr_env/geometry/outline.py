"""Parametric sole outlines: four families, EU sizes 36-46, left and right.

Each family is a ring of control points (x, y) in units of the sole length,
for a right sole seen from above, heel at y = -0.5, toe at y = +0.5, lateral
side at +x, and the concave waist (the arch) on the medial side at -x, deep
enough in every family that left and right soles differ clearly. A
periodic cubic spline through jittered control points gives the outline; a
left sole is the mirror image (x -> -x).
"""

from __future__ import annotations

from typing import Literal

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.polygon import resample_closed, validate_outline

import numpy as np
from numpy.typing import NDArray
from scipy.interpolate import splev, splprep

__all__ = ["FAMILIES", "Side", "make_outline", "sole_length_mm"]

Side = Literal["left", "right"]

# Counter-clockwise from the heel's back point; (x / length, y / length).
FAMILIES: dict[str, tuple[tuple[float, float], ...]] = {
    "sneaker": (
        (0.0, -0.5), (0.10, -0.485), (0.145, -0.44), (0.16, -0.36), (0.15, -0.2),
        (0.155, -0.05), (0.18, 0.1), (0.185, 0.2), (0.16, 0.32), (0.11, 0.42),
        (0.04, 0.49), (-0.03, 0.5), (-0.10, 0.47), (-0.16, 0.38), (-0.19, 0.25),
        (-0.19, 0.12), (-0.13, -0.02), (-0.11, -0.14), (-0.145, -0.3), (-0.15, -0.4),
        (-0.11, -0.475),
    ),
    "dress": (
        (0.0, -0.5), (0.08, -0.49), (0.12, -0.45), (0.13, -0.37), (0.115, -0.2),
        (0.125, -0.04), (0.16, 0.1), (0.165, 0.2), (0.135, 0.31), (0.08, 0.41),
        (0.025, 0.48), (-0.01, 0.5), (-0.06, 0.48), (-0.12, 0.39), (-0.165, 0.25),
        (-0.165, 0.12), (-0.095, -0.02), (-0.08, -0.15), (-0.115, -0.3), (-0.12, -0.41),
        (-0.08, -0.48),
    ),
    "boot": (
        (0.0, -0.5), (0.11, -0.485), (0.165, -0.43), (0.175, -0.34), (0.165, -0.18),
        (0.17, -0.04), (0.19, 0.1), (0.195, 0.21), (0.18, 0.33), (0.14, 0.43),
        (0.06, 0.495), (-0.04, 0.5), (-0.12, 0.47), (-0.18, 0.39), (-0.2, 0.26),
        (-0.2, 0.12), (-0.13, -0.02), (-0.125, -0.15), (-0.17, -0.3), (-0.17, -0.4),
        (-0.12, -0.475),
    ),
    "sandal": (
        (0.0, -0.5), (0.12, -0.48), (0.17, -0.42), (0.18, -0.3), (0.175, -0.15),
        (0.18, 0.0), (0.195, 0.13), (0.195, 0.25), (0.175, 0.36), (0.13, 0.45),
        (0.05, 0.5), (-0.05, 0.5), (-0.13, 0.46), (-0.185, 0.37), (-0.205, 0.25),
        (-0.2, 0.12), (-0.135, 0.0), (-0.13, -0.14), (-0.18, -0.3), (-0.17, -0.41),
        (-0.12, -0.48),
    ),
}


def sole_length_mm(size_eu: float) -> float:
    """Sole length [mm] for an EU size: 230 mm at size 36 to 300 mm at size 46, linear."""
    if not 36.0 <= size_eu <= 46.0:
        raise ConfigError(f"EU size {size_eu} is outside 36-46")
    return 230.0 + 7.0 * (size_eu - 36.0)


def make_outline(
    family: str,
    size_eu: float,
    side: Side,
    rng: np.random.Generator,
    *,
    n_points: int = 512,
    jitter: float = 0.006,
) -> NDArray[np.float64]:
    """Outline of one sole in its design frame [mm], ``(n_points, 2)``, counter-clockwise.

    Args:
        family: a key of :data:`FAMILIES`.
        size_eu: EU size in [36, 46]; sets the length (:func:`sole_length_mm`).
        side: ``"left"`` or ``"right"``.
        rng: source of the control-point jitter and the width scale.
        n_points: vertices, equally spaced in arclength.
        jitter: control-point jitter, standard deviation in units of the length.
    """
    if family not in FAMILIES:
        raise ConfigError(f"unknown outline family {family!r}; choose one of {sorted(FAMILIES)}")
    if side not in ("left", "right"):
        raise ConfigError(f"side must be 'left' or 'right', got {side!r}")
    length = sole_length_mm(size_eu)
    ctrl = np.array(FAMILIES[family], dtype=np.float64)
    ctrl = ctrl + rng.normal(0.0, jitter, ctrl.shape) * np.array([1.0, 0.5])
    ctrl[:, 0] *= rng.uniform(0.93, 1.07)
    ctrl *= length
    closed = np.vstack([ctrl, ctrl[:1]])
    tck, _ = splprep([closed[:, 0], closed[:, 1]], s=0.0, per=True)
    x, y = splev(np.linspace(0.0, 1.0, 4 * n_points, endpoint=False), tck)
    pts = np.c_[x, y]
    if side == "left":
        pts = pts[::-1] * np.array([-1.0, 1.0])
    return validate_outline(resample_closed(pts, n_points))
