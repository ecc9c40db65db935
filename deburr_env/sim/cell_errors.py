"""The errors of a real cell: what the calibration believes differs from what is there.

Per episode, an :class:`CellErrors` is drawn from a :class:`CellErrorConfig` (independent
Gaussians, each cut at 3 σ). The planner and the agent never see it; the simulator's
truth, used for scoring, stays exact. Each source acts where it acts in a real cell:

| source | acts on | how |
|---|---|---|
| hand–eye (camera extrinsic) | all seen in the home image | rendered by the true camera, read with the believed pose |
| focal length | everything seen in the home image | the believed focal length is off by a factor |
| plate height | the cut height, the plane images are read on | the believed fixture top is off |
| sole thickness | the cut height, the top face | the moulded sole is thicker or thinner than its CAD |
| tool calibration (TCP) | every cut | the real blade sits off the calibrated TCP, shifted and tilted |
| outline scale | the template fit (``pipeline``) | the moulded sole is larger or smaller than its CAD |

Magnitudes (``"typical"`` / ``"severe"``, σ per axis), with their sources
(``docs/cell_errors.md`` has the details):

- hand–eye 1.0 / 2.0 mm and 0.3 / 0.7°: eye-in-hand D435i calibrations report 1.1 mm / 0.66°
  (Halcon), "a few millimetres (less than 5)" (easy_handeye), suggested simulation noise
  0.5–2 mm, 0.1–0.7°;
- focal length 0.5 / 1.0 %: factory intrinsics of D435 units differ by about 1 %;
- plate height 0.2 / 0.5 mm: ISO 2768-1 class f / m over 120–400 mm (±0.2 / ±0.5 mm);
- sole thickness 0.2 / 0.5 mm: the same general tolerances (moulded-sole tolerances not sourced);
- TCP 0.3 / 0.8 mm and 0.3 / 1.0°: a 4-point TCP calibration gives 0.27 mm mean, 0.79 mm max
  on its first pass; its tilt is not measured by it (reasoned: a hand tool clamped in a printed base);
- outline scale 0.3 / 0.6 %: not sourced (reasoned: batch-to-batch shrinkage of moulded
  elastomers is a fraction of its 1–2 % mean).

A real cell has one calibration, one camera, one fixture and one tool; only the sole changes.
:func:`draw_episode_errors` with a ``cell`` number draws the *cell-level* errors
(:data:`CELL_LEVEL_FIELDS`: hand–eye, focal length, plate height, TCP position and tilt) once,
from that number's own generator, and the *sole-level* ones (:data:`SOLE_LEVEL_FIELDS`: sole
thickness, outline scale) per episode. The cell's generator draws standard normals, scaled by
the level's σ: cell ``N`` at ``"severe"`` is cell ``N`` at ``"typical"`` with larger errors.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace
from typing import TYPE_CHECKING, Callable

from deburr_env.exceptions import ConfigError
from deburr_env.validation import check_ranges

import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

if TYPE_CHECKING:  # the camera module imports MuJoCo: the benchmark's --help does not need it
    from deburr_env.sim.camera import CameraIntrinsics

__all__ = ["CELL_LEVEL_FIELDS", "SOLE_LEVEL_FIELDS", "UNCERTAINTY_LEVELS", "CellErrorConfig", "CellErrors",
           "belief_map", "believed_camera", "believed_points", "cell_error_config", "cell_errors_of",
           "check_cell", "draw_cell_errors", "draw_episode_errors"]

#: The errors a cell holds for every sole: one calibration, one camera, one fixture, one tool.
CELL_LEVEL_FIELDS = ("cam_offset_m", "cam_rotvec", "focal_scale", "plate_dz_m", "tcp_offset_m", "tcp_tilt")
#: The errors each sole brings: its moulded thickness and size against its CAD.
SOLE_LEVEL_FIELDS = ("sole_dz_m", "outline_scale")
#: The cell generator's stream tag (a cell's errors come from ``default_rng([cell, _CELL_STREAM])``).
_CELL_STREAM = 0xCE11CE11


@dataclass(frozen=True)
class CellErrorConfig:
    """Standard deviations of the errors of a cell, per axis where they have axes.

    Attributes:
        hand_eye_mm: Camera position error, each axis [mm].
        hand_eye_deg: Camera rotation error, each axis [deg].
        focal_rel: Relative focal length error [-].
        plate_height_mm: Fixture plate height error [mm].
        sole_thickness_mm: Sole thickness error against its CAD [mm].
        tcp_mm: Blade position error against the calibrated TCP, each axis of the TCP frame [mm].
        tcp_tilt_deg: Blade rotation error against the calibrated TCP, each axis [deg].
        outline_scale_rel: Relative size error of the moulded sole against its CAD [-].
    """

    hand_eye_mm: float = 0.0
    hand_eye_deg: float = 0.0
    focal_rel: float = 0.0
    plate_height_mm: float = 0.0
    sole_thickness_mm: float = 0.0
    tcp_mm: float = 0.0
    tcp_tilt_deg: float = 0.0
    outline_scale_rel: float = 0.0

    def __post_init__(self) -> None:
        bounds = {"hand_eye_mm": 20.0, "hand_eye_deg": 5.0, "focal_rel": 0.05, "plate_height_mm": 5.0,
                  "sole_thickness_mm": 3.0, "tcp_mm": 5.0, "tcp_tilt_deg": 5.0, "outline_scale_rel": 0.05}
        check_ranges(self, {f.name: (0.0, bounds[f.name]) for f in fields(self)})


#: The named levels: ``"none"`` is the thesis reproduction (no errors).
UNCERTAINTY_LEVELS: dict[str, CellErrorConfig] = {
    "none": CellErrorConfig(),
    "typical": CellErrorConfig(hand_eye_mm=1.0, hand_eye_deg=0.3, focal_rel=0.005, plate_height_mm=0.2,
                               sole_thickness_mm=0.2, tcp_mm=0.3, tcp_tilt_deg=0.3, outline_scale_rel=0.003),
    "severe": CellErrorConfig(hand_eye_mm=2.0, hand_eye_deg=0.7, focal_rel=0.01, plate_height_mm=0.5,
                              sole_thickness_mm=0.5, tcp_mm=0.8, tcp_tilt_deg=1.0, outline_scale_rel=0.006),
}


def cell_error_config(value: str | CellErrorConfig) -> CellErrorConfig:
    """A level name or a :class:`CellErrorConfig` as a config; else a ConfigError naming the levels."""
    if isinstance(value, CellErrorConfig):
        return value
    if isinstance(value, str) and value in UNCERTAINTY_LEVELS:
        return UNCERTAINTY_LEVELS[value]
    raise ConfigError(f"uncertainty must be one of {sorted(UNCERTAINTY_LEVELS)} or a CellErrorConfig, got {value!r}")


@dataclass(frozen=True)
class CellErrors:
    """One episode's errors (truth minus belief).

    Attributes:
        cam_offset_m: True camera position minus the believed one, in the believed camera frame [m].
        cam_rotvec: Rotation from the believed to the true camera frame (rotation vector) [rad].
        focal_scale: Believed over true focal length [-].
        plate_dz_m: True fixture top minus the believed one [m].
        sole_dz_m: True sole thickness minus its CAD thickness [m].
        tcp_offset_m: Real blade tip minus the calibrated TCP, in the TCP frame [m].
        tcp_tilt: Rotation of the real blade against the calibrated TCP frame (rotation vector) [rad].
        outline_scale: True sole size over its CAD size [-].
    """

    cam_offset_m: NDArray[np.float64]
    cam_rotvec: NDArray[np.float64]
    focal_scale: float
    plate_dz_m: float
    sole_dz_m: float
    tcp_offset_m: NDArray[np.float64]
    tcp_tilt: NDArray[np.float64]
    outline_scale: float

    @property
    def T_cam_believed_true(self) -> NDArray[np.float64]:
        """Pose of the true camera in the believed camera frame (4x4)."""
        T = np.eye(4)
        T[:3, :3] = Rotation.from_rotvec(self.cam_rotvec).as_matrix()
        T[:3, 3] = self.cam_offset_m
        return T


def draw_cell_errors(config: CellErrorConfig, rng: np.random.Generator) -> CellErrors:
    """Draw one episode's errors (each Gaussian with its σ, cut at 3 σ)."""
    def g(sigma: float, n: int = 3) -> NDArray[np.float64]:
        return np.clip(rng.standard_normal(n), -3.0, 3.0) * sigma

    c = config
    return CellErrors(
        cam_offset_m=g(c.hand_eye_mm * 1e-3), cam_rotvec=g(np.radians(c.hand_eye_deg)),
        focal_scale=float(1.0 + g(c.focal_rel, 1)[0]), plate_dz_m=float(g(c.plate_height_mm * 1e-3, 1)[0]),
        sole_dz_m=float(g(c.sole_thickness_mm * 1e-3, 1)[0]), tcp_offset_m=g(c.tcp_mm * 1e-3),
        tcp_tilt=g(np.radians(c.tcp_tilt_deg)), outline_scale=float(1.0 + g(c.outline_scale_rel, 1)[0]))


def check_cell(cell) -> int | None:
    """``cell`` as a cell number (a non-negative integer) or None; else a ConfigError that says what a cell is."""
    if cell is None:
        return None
    if isinstance(cell, bool) or not isinstance(cell, (int, np.integer)) or not 0 <= int(cell) < 2**31:
        raise ConfigError(f"cell must be None (errors drawn per episode) or a cell number, an integer in "
                          f"[0, 2**31), got {cell!r}; the benchmark's cells: deburr_env.sim.cells.BENCHMARK_CELLS")
    return int(cell)


def cell_errors_of(config: CellErrorConfig, cell: int) -> CellErrors:
    """The errors of cell number ``cell`` at the level ``config``: its cell-level fields hold for every sole
    (the sole-level ones are this draw's, which :func:`draw_episode_errors` replaces per episode)."""
    return draw_cell_errors(config, np.random.default_rng([check_cell(cell), _CELL_STREAM]))


def draw_episode_errors(config: CellErrorConfig, rng: np.random.Generator, cell: int | None = None) -> CellErrors:
    """One episode's errors: every field from ``rng`` when ``cell`` is None (a new cell each episode);
    else the cell-level fields of :func:`cell_errors_of` and the sole-level ones from ``rng``.

    The episode's generator draws the same numbers either way, so ``cell=None`` is
    :func:`draw_cell_errors` bit for bit.
    """
    drawn = draw_cell_errors(config, rng)
    if cell is None:
        return drawn
    return replace(cell_errors_of(config, cell), **{name: getattr(drawn, name) for name in SOLE_LEVEL_FIELDS})


def believed_camera(errors: CellErrors, T_world_cam_true: NDArray[np.float64], intrinsics: CameraIntrinsics
                    ) -> tuple[NDArray[np.float64], CameraIntrinsics]:
    """The camera pose and intrinsics the cell believes it has, from the true ones."""
    T_bel = T_world_cam_true @ np.linalg.inv(errors.T_cam_believed_true)
    f = intrinsics.fx * errors.focal_scale
    return T_bel, replace(intrinsics, fx=f, fy=f)


def believed_points(p_world: NDArray[np.float64], T_cam_true: NDArray[np.float64], intr_true: CameraIntrinsics,
                    T_cam_believed: NDArray[np.float64], intr_believed: CameraIntrinsics,
                    z_believed: float) -> NDArray[np.float64]:
    """Where the cell believes true points ``(N, 3)`` [m] are: seen by the true camera, read with the believed
    calibration on the believed plane ``z = z_believed`` (what a perfect segmentation of the image gives)."""
    from deburr_env.sim.camera import backproject_to_plane, project_points

    uv = project_points(intr_true, T_cam_true, p_world)
    return backproject_to_plane(intr_believed, T_cam_believed, uv, z_believed)


def belief_map(errors: CellErrors, T_cam_true: NDArray[np.float64], intr_true: CameraIntrinsics
               ) -> Callable[[NDArray[np.float64], float], NDArray[np.float64]]:
    """``f(points, z_believed)``: :func:`believed_points` with this episode's calibration."""
    T_bel, intr_bel = believed_camera(errors, T_cam_true, intr_true)
    return lambda p, z: believed_points(p, T_cam_true, intr_true, T_bel, intr_bel, z)
