"""One seed's cell: where the sole lies, how it is lit, what the plate looks like, whether it is clamped.

Every consumer of a random cell (the env, the perception dataset, the
trainers, the tools, the tests) draws it here, so they all see soles from the
same distribution::

    wp = make_workpiece(seed)
    draw = draw_cell(wp, rng, T_world_cam=scene.T_world_cam_home)
    show_cell(scene, draw)                                   # the scene, in place
    truth = cell_truth(draw, scene.T_world_cam_home)         # the image masks, no rendering

The draws come from ``rng`` in a fixed order: placement (yaw, offset, as many
tries as it takes), lighting level and exposure (unless ``lighting`` is
given), plate look, and the fixture only when ``clamp_probability`` is
strictly between 0 and 1 (a fixed fixture draws nothing, so the stream after
it is the same as without the option).
"""

from __future__ import annotations

from dataclasses import dataclass

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.workpiece import Workpiece
from deburr_env.sim.camera import CameraIntrinsics
from deburr_env.sim.cell import BACKGROUNDS, CellLayout
from deburr_env.sim.lighting import LEVEL_GAIN, Lighting
from deburr_env.sim.look import Look, LookConfig, apply_look, draw_look
from deburr_env.sim.placement import Placement, sample_placement
from deburr_env.sim.scene import Scene, clamp_centres_mm
from deburr_env.sim.truth import ImageTruth, image_truth
from deburr_env.validation import check_number

import numpy as np
import shapely
import shapely.affinity
from numpy.typing import NDArray

__all__ = ["EXPOSURE_RANGE", "CellDraw", "cell_truth", "draw_cell", "show_cell"]

#: Range of the per-episode exposure gain drawn with a lighting level.
EXPOSURE_RANGE = (0.85, 1.2)


@dataclass(frozen=True)
class CellDraw:
    """The random parts of one cell.

    Attributes:
        workpiece: The sole, in its sole frame.
        placement: Pose of the sole on the fixture plate.
        lighting: Lighting level and exposure.
        background: Fixture-plate look, one of :data:`~deburr_env.sim.cell.BACKGROUNDS`.
        clamps: Whether the four ring clamps are mounted.
        clamp_centres_mm: ``(4, 2)`` ring-clamp centres in the sole frame [mm] (where they
            would sit; used only when ``clamps``).
        layout: The cell's fixed geometry.
        look: The workshop look (:mod:`~deburr_env.sim.look`), or None for the plain look.
    """

    workpiece: Workpiece
    placement: Placement
    lighting: Lighting
    background: str
    clamps: bool
    clamp_centres_mm: NDArray[np.float64]
    layout: CellLayout
    look: Look | None = None

    @property
    def T_world_sole(self) -> NDArray[np.float64]:
        """4x4 pose of the sole frame, its bottom face on the plate [m]."""
        return self.placement.T_world_sole(self.layout.plate_top_z)


def draw_cell(workpiece: Workpiece, rng: np.random.Generator, *, T_world_cam: NDArray[np.float64],
              layout: CellLayout | None = None, intrinsics: CameraIntrinsics | None = None,
              lighting: Lighting | None = None, clamp_probability: float = 1.0,
              look: LookConfig | None = None) -> CellDraw:
    """Draw the cell of one episode around ``workpiece`` (see the module docstring for the order).

    Args:
        workpiece: The sole (drawn by its own seed, :func:`~deburr_env.geometry.make_workpiece`).
        rng: The episode's generator; advanced by the draws.
        T_world_cam: OpenCV pose of the camera at home [m] (the sole must be in its view).
        layout: Cell geometry (default :class:`CellLayout`).
        intrinsics: Camera intrinsics (default :class:`CameraIntrinsics`).
        lighting: A fixed lighting; None draws a level uniformly and an exposure in :data:`EXPOSURE_RANGE`.
        clamp_probability: Chance that the fixture's clamps are mounted, in [0, 1].
        look: Draw a workshop look with these factors (last, so the other draws do not change); None:
            the plain look.

    Raises:
        ConfigError: ``clamp_probability`` outside [0, 1].
        ViewError, ReachError: no placement keeps the sole in view and in reach.
    """
    check_number("clamp_probability", clamp_probability, 0.0, 1.0)
    layout = layout or CellLayout()
    intrinsics = intrinsics or CameraIntrinsics()
    placement = sample_placement(workpiece, rng, centre=layout.plate_centre, plate_z=layout.plate_top_z,
                                 intrinsics=intrinsics, T_world_cam=T_world_cam)
    if lighting is None:
        lighting = Lighting(str(rng.choice(list(LEVEL_GAIN))), float(rng.uniform(*EXPOSURE_RANGE)))  # type: ignore[arg-type]
    background = str(rng.choice(BACKGROUNDS))
    clamps = bool(rng.uniform() < clamp_probability) if 0.0 < clamp_probability < 1.0 else clamp_probability == 1.0
    centres = clamp_centres_mm(workpiece, layout.clamp_outset * 1e3)
    drawn = None
    if look is not None:
        T = placement.T_world_sole(layout.plate_top_z)
        sole = shapely.affinity.affine_transform(workpiece.sole_with_burrs, [T[0, 0] * 1e-3, T[0, 1] * 1e-3,
                                                                             T[1, 0] * 1e-3, T[1, 1] * 1e-3,
                                                                             T[0, 3], T[1, 3]])
        clamps_xy = (centres * 1e-3 @ T[:2, :2].T + T[:2, 3]) if clamps else np.zeros((0, 2))
        drawn = draw_look(rng, look, sole, clamps_xy, T_world_cam, layout.plate_top_z, intrinsics)
    return CellDraw(workpiece, placement, lighting, background, clamps, centres, layout, drawn)


def show_cell(scene: Scene, draw: CellDraw) -> None:
    """Put ``draw`` into ``scene`` in place: looks, fixture, sole and burr meshes, pose."""
    if scene.config.layout != draw.layout:
        raise ConfigError("the draw was made for another cell layout than the scene's")
    scene.set_lighting(draw.lighting)
    scene.set_background(draw.background)
    scene.set_clamps_visible(draw.clamps)
    scene.set_workpiece(draw.workpiece, draw.placement, clamp_centres=draw.clamp_centres_mm)
    apply_look(scene, draw.look)


def cell_truth(draw: CellDraw, T_world_cam: NDArray[np.float64],
               intrinsics: CameraIntrinsics | None = None) -> ImageTruth:
    """The true image masks of ``draw`` seen from ``T_world_cam`` (projected geometry, no rendering)."""
    return image_truth(draw.workpiece, draw.T_world_sole, T_world_cam, intrinsics or CameraIntrinsics(),
                       clamp_centres_mm=draw.clamp_centres_mm if draw.clamps else None, layout=draw.layout)
