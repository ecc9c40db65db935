"""How the cell looks: the thesis reproduction's plain look, or a workshop's.

The plain look (no :class:`Look`) is a black prism on a light plate under shadowless light. It is
an easy picture: a global threshold segments it. A workshop look draws, per seed:

| factor | model | default range |
|---|---|---|
| sole colour | black, white, beige, brown or grey; brightness ±15 %, hue ±3 % | all five |
| finish | specular and shininess, matte to glossy | 0.02-0.7 |
| top face | a fine random grain (texture), in half of the soles | 0.5 |
| flash | the burr slightly lighter than the sole (thin flash lets light through) | 2-10 % toward white |
| plate | a dark rubber mat under a sole lighter than :data:`DARK_PLATE_ABOVE` (the cell contrasts with the sole) | on |
| shadows | a spot lamp that casts them (the tool, the clamps shadow the sole) | 70 % of the cells |
| light colour | a tint per channel | ±8 % |
| exposure | an extra gain on every light: brighter light washes out | 0.8-1.5 |
| clutter | a glove and a screwdriver at the image border, a printed marker, dust specks | 40 / 40 / 30 %, 0-24 specks |
| sensor | defocus, motion blur, vignetting, noise | 0-1.2 px, 0-4 px, 0-30 %, 1.5-4 grey levels |

Clutter is placed where it covers neither the sole (with its burrs) nor the clamps, so the
projected truth stays the truth. :func:`draw_look` draws from the cell's generator after
everything :func:`~deburr_env.sim.episode.draw_cell` draws, so a cell without a look is the
same cell as before. :func:`apply_look` puts a look into a scene in place (None restores the
plain look); :func:`sensor_effects` degrades a rendered image as the camera would.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.sim.camera import CameraIntrinsics
from deburr_env.sim.cell import CLUTTER_SPECKS
from deburr_env.validation import check_interval, check_ranges

import cv2
import mujoco
import numpy as np
import shapely
from numpy.typing import NDArray

__all__ = ["DARK_PLATE_ABOVE", "SOLE_COLOURS", "Look", "LookConfig", "apply_look", "draw_look", "look_config_from_yaml",
           "sensor_effects"]

#: Base colours of the soles a workshop look draws from (linear RGB).
SOLE_COLOURS = {"black": (0.07, 0.07, 0.075), "white": (0.86, 0.86, 0.84), "beige": (0.78, 0.68, 0.52),
                "brown": (0.36, 0.23, 0.13), "grey": (0.45, 0.45, 0.46)}
_CLUTTER = ("glove", "tool", "marker")
#: Radius of the footprint each clutter item keeps clear of the sole and the clamps [m].
_CLUTTER_RADIUS = {"glove": 0.10, "tool": 0.125, "marker": 0.045, "speck": 0.003}
#: Room kept beyond that footprint [m]: a tall item (the glove stands 32 mm) leans outward in the oblique view.
_CLEARANCE_M = 0.025
_HIDDEN, _VISIBLE = 5, 1
#: Sole luminance above which the cell's plate is the dark mat. A sole on the light plates is lost as
#: soon as the light washes both out: at the brighter level's largest gain (2.6 x 1.5) the cell's lights
#: saturate any surface of luminance above about 0.23 (a brown sole and the felt both read 251), so a
#: cell that makes light soles puts them on a dark mat, as a vision engineer would. Black soles
#: (0.07) keep the light plates of the thesis' cell.
DARK_PLATE_ABOVE = 0.2


@dataclass(frozen=True)
class LookConfig:
    """The factors of a workshop look (see the module table); ranges are (min, max).

    Attributes:
        colours: Sole colours to draw from (keys of :data:`SOLE_COLOURS`).
        contrast_plate: Put soles lighter than :data:`DARK_PLATE_ABOVE` on the dark mat; False keeps the
            drawn light plate (a harder set, where brighter light washes the sole and the plate out alike).
        gloss: Range of the sole's specular reflectance (shininess follows it).
        grain_probability: Chance of a grained top face.
        flash_lighten: Range of the flash's blend toward white.
        shadow_probability: Chance that the shadow-casting lamp is on.
        light_tint: Largest relative change of each light colour channel.
        exposure: Range of the extra gain on every light.
        clutter_probability: Chance of each of the glove, the screwdriver and the marker.
        specks: Range of the number of dust specks (at most ``CLUTTER_SPECKS``).
        blur_px: Range of the defocus (Gaussian sigma) [px].
        motion_px: Range of the motion blur's length [px].
        vignetting: Range of the light lost at the image corners (fraction).
        noise_std: Range of the sensor noise [grey levels].
    """

    colours: tuple[str, ...] = tuple(SOLE_COLOURS)
    contrast_plate: bool = True
    gloss: tuple[float, float] = (0.02, 0.7)
    grain_probability: float = 0.5
    flash_lighten: tuple[float, float] = (0.02, 0.1)
    shadow_probability: float = 0.7
    light_tint: float = 0.08
    exposure: tuple[float, float] = (0.8, 1.5)
    clutter_probability: float = 0.4
    specks: tuple[int, int] = (0, CLUTTER_SPECKS)
    blur_px: tuple[float, float] = (0.0, 1.2)
    motion_px: tuple[float, float] = (0.0, 4.0)
    vignetting: tuple[float, float] = (0.0, 0.3)
    noise_std: tuple[float, float] = (1.5, 4.0)

    def __post_init__(self) -> None:
        if not self.colours or any(c not in SOLE_COLOURS for c in self.colours):
            raise ConfigError(f"colours must be a non-empty tuple of {sorted(SOLE_COLOURS)}, got {self.colours!r}")
        if not isinstance(self.contrast_plate, bool):
            raise ConfigError(f"LookConfig.contrast_plate must be true or false, got {self.contrast_plate!r}")
        check_ranges(self, {"grain_probability": (0.0, 1.0), "shadow_probability": (0.0, 1.0),
                            "light_tint": (0.0, 0.5), "clutter_probability": (0.0, 1.0)})
        for name, lo, hi in (("gloss", 0.0, 1.0), ("flash_lighten", 0.0, 1.0), ("exposure", 0.1, 5.0),
                             ("specks", 0, CLUTTER_SPECKS), ("blur_px", 0.0, 10.0), ("motion_px", 0.0, 30.0),
                             ("vignetting", 0.0, 0.9), ("noise_std", 0.0, 50.0)):
            object.__setattr__(self, name, check_interval(f"LookConfig.{name}", getattr(self, name), lo, hi,
                                                          integer=name == "specks"))


@dataclass(frozen=True)
class Look:
    """One cell's drawn look (what :func:`apply_look` and :func:`sensor_effects` apply).

    Attributes:
        colour: Sole colour name; ``rgb`` its jittered value.
        specular, shininess: The sole's finish.
        grain: Whether the top face is grained.
        flash_rgb: The burr's colour.
        dark_plate: Whether the plate is the dark mat (else the cell's drawn background).
        shadows: Whether the shadow-casting lamp is on; ``lamp_pos`` its position [m, world].
        tint: ``(3,)`` gain of each light colour channel.
        exposure: Extra gain on every light.
        clutter: Name -> (x, y, yaw) [m, rad, world] of each clutter item placed (specks as ``speck_k``).
        blur_px, motion_px, motion_deg, vignetting, noise_std: The sensor's effects.
    """

    colour: str
    rgb: tuple[float, float, float]
    specular: float
    shininess: float
    grain: bool
    flash_rgb: tuple[float, float, float]
    dark_plate: bool
    shadows: bool
    lamp_pos: tuple[float, float, float]
    tint: tuple[float, float, float]
    exposure: float
    clutter: dict = field(default_factory=dict)
    blur_px: float = 0.0
    motion_px: float = 0.0
    motion_deg: float = 0.0
    vignetting: float = 0.0
    noise_std: float = 2.0


def look_config_from_yaml(path: str | Path) -> LookConfig:
    """A :class:`LookConfig` from a YAML mapping of its fields (lists for ranges); others keep their defaults.

    Raises:
        ConfigError: the file is missing or not YAML, names an unknown field, or a value is out of range.
    """
    from deburr_env.text_file import read_yaml

    path = Path(path)
    try:
        data = read_yaml(path, "look config") or {}
    except ConfigError as exc:
        raise ConfigError(f"cannot read the look config: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{path} must hold a mapping of LookConfig fields, got {type(data).__name__}")
    known = {f.name for f in fields(LookConfig)}
    unknown = set(data) - known
    if unknown:
        raise ConfigError(f"{path}: unknown LookConfig fields {sorted(unknown)}; valid: {sorted(known)}")
    return LookConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in data.items()})


def _keep_clear(sole_world_xy: shapely.Geometry, clamps_world_xy: NDArray[np.float64], xy: NDArray[np.float64],
                radius: float) -> bool:
    p = shapely.Point(float(xy[0]), float(xy[1]))
    if sole_world_xy.distance(p) < radius + _CLEARANCE_M:
        return False
    # A clamp ring reaches 18 mm from its centre.
    return bool(len(clamps_world_xy) == 0 or
                np.min(np.linalg.norm(clamps_world_xy - xy, axis=1)) > radius + _CLEARANCE_M + 0.018)


def draw_look(rng: np.random.Generator, config: LookConfig, sole_world_xy: shapely.Geometry,
              clamps_world_xy: NDArray[np.float64], T_world_cam: NDArray[np.float64], plate_z: float,
              intrinsics: CameraIntrinsics | None = None) -> Look:
    """Draw a workshop look for a cell whose sole (with burrs) covers ``sole_world_xy`` [m, world, on the plate]
    and whose clamps stand at ``clamps_world_xy`` ``(C, 2)`` [m] (empty without the fixture)."""
    cfg, intr = config, intrinsics or CameraIntrinsics()
    colour = str(rng.choice(list(cfg.colours)))
    # One brightness factor and a slight hue change: jittering each channel by 10 % turned grey soles mint green.
    rgb = np.clip(np.asarray(SOLE_COLOURS[colour]) * rng.uniform(0.85, 1.1) * rng.uniform(0.97, 1.03, 3), 0.0, 1.0)
    specular = float(rng.uniform(*cfg.gloss))
    grain = bool(rng.uniform() < cfg.grain_probability)
    flash = rgb + float(rng.uniform(*cfg.flash_lighten)) * (1.0 - rgb)
    dark_plate = cfg.contrast_plate and float(rgb @ (0.299, 0.587, 0.114)) > DARK_PLATE_ABOVE
    shadows = bool(rng.uniform() < cfg.shadow_probability)
    az = rng.uniform(0.0, 2.0 * math.pi)
    centre = T_world_cam[:3, 3]
    lamp = (float(centre[0] + 0.5 * math.cos(az)), float(centre[1] + 0.5 * math.sin(az)),
            float(plate_z + rng.uniform(0.6, 1.0)))
    tint = tuple(float(v) for v in 1.0 + rng.uniform(-cfg.light_tint, cfg.light_tint, 3))
    exposure = float(rng.uniform(*cfg.exposure))
    clutter: dict = {}
    items = [name for name in _CLUTTER if rng.uniform() < cfg.clutter_probability]
    items += [f"speck_{k}" for k in range(int(rng.integers(cfg.specks[0], cfg.specks[1] + 1)))]
    for name in items:
        radius = _CLUTTER_RADIUS["speck" if name.startswith("speck") else name]
        border = not name.startswith("speck") and name != "marker"  # a hand or a tool comes in from the edge
        for _ in range(30):
            u = rng.uniform(0.0, intr.width) if not border else rng.choice([rng.uniform(0, 60), rng.uniform(
                intr.width - 60, intr.width)])
            v = rng.uniform(0.0, intr.height)
            ray = np.linalg.inv(intr.K) @ np.array([u, v, 1.0])
            d = T_world_cam[:3, :3] @ ray
            if d[2] >= -1e-6:
                continue
            t = (plate_z - T_world_cam[2, 3]) / d[2]
            xy = T_world_cam[:2, 3] + t * d[:2]
            if _keep_clear(sole_world_xy, clamps_world_xy, xy, radius):
                clutter[name] = (float(xy[0]), float(xy[1]), float(rng.uniform(0.0, 2.0 * math.pi)))
                break
    return Look(colour, tuple(float(v) for v in rgb), specular, 0.1 + 0.8 * specular, grain,
                tuple(float(v) for v in flash), dark_plate, shadows, lamp, tint, exposure, clutter,
                float(rng.uniform(*cfg.blur_px)), float(rng.uniform(*cfg.motion_px)), float(rng.uniform(0.0, 180.0)),
                float(rng.uniform(*cfg.vignetting)), float(rng.uniform(*cfg.noise_std)))


def apply_look(scene, look: Look | None) -> None:
    """Put ``look`` into ``scene`` in place (after its lighting is set); None restores the plain look."""
    m = scene.model
    scene.look = look
    ids = scene.look_ids
    if ids is None:  # looked up once per scene: this runs at every reset
        ids = scene.look_ids = (
            *(m.material(n).id for n in ("rubber", "look_sole_skin", "look_sole_grain", "look_flash",
                                         "look_plate_dark")),
            m.geom("sole").id, m.geom("fixture_plate").id, m.light("look_lamp").id,
            np.array([g for g in range(m.ngeom) if (m.geom(g).name or "").startswith("clutter_")]))
    rubber, skin, grain, flash, dark_mat, sole_geom, plate_geom, light, clutter_geoms = ids
    m.geom_group[clutter_geoms] = _HIDDEN
    scene.set_background(scene.background)  # undo a dark mat
    if look is None:
        m.geom_matid[sole_geom] = rubber
        for mat in (skin, grain, flash):
            m.mat_rgba[mat] = m.mat_rgba[rubber]
            m.mat_specular[mat], m.mat_shininess[mat] = m.mat_specular[rubber], m.mat_shininess[rubber]
        m.light_active[light] = 0
        mujoco.mj_forward(m, scene.data)
        return
    # The plain look's rubber keeps its values; the look's own materials carry the colours.
    sole_mat = grain if look.grain else skin
    m.geom_matid[sole_geom] = sole_mat
    for mat, rgb in ((sole_mat, look.rgb), (flash, look.flash_rgb)):
        m.mat_rgba[mat] = (*rgb, 1.0)
        m.mat_specular[mat], m.mat_shininess[mat] = look.specular, look.shininess
    if look.dark_plate:
        m.geom_matid[plate_geom] = dark_mat
    m.light_active[light] = int(look.shadows)
    m.light_pos[light] = look.lamp_pos
    target = np.array([*scene.T_world_cam_home[:2, 3], scene.plate_z])
    direction = target - np.asarray(look.lamp_pos)
    m.light_dir[light] = direction / np.linalg.norm(direction)
    gain = np.asarray(look.tint) * look.exposure
    m.light_diffuse[:] *= gain
    m.light_specular[:] *= gain
    m.light_ambient[:] *= gain
    for name, (x, y, yaw) in look.clutter.items():
        body = m.body(f"clutter_{name}").id
        m.body_pos[body][:2] = (x, y)
        m.body_quat[body] = (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))
        m.geom_group[[g for g in clutter_geoms if m.geom_bodyid[g] == body]] = _VISIBLE
    mujoco.mj_forward(m, scene.data)


def sensor_effects(rgb: NDArray[np.uint8], look: Look, rng: np.random.Generator) -> NDArray[np.uint8]:
    """The image ``(H, W, 3)`` uint8 as the camera records it: defocus, motion blur, vignetting, noise."""
    img = rgb.astype(np.float32)
    if look.blur_px > 0.05:
        img = cv2.GaussianBlur(img, (0, 0), look.blur_px)
    if look.motion_px >= 1.0:
        n = int(math.ceil(look.motion_px)) | 1
        kernel = np.zeros((n, n), np.float32)
        kernel[n // 2] = 1.0
        rot = cv2.getRotationMatrix2D(((n - 1) / 2, (n - 1) / 2), look.motion_deg, 1.0)
        kernel = cv2.warpAffine(kernel, rot, (n, n))
        img = cv2.filter2D(img, -1, kernel / max(float(kernel.sum()), 1e-6))
    if look.vignetting > 0:
        h, w = img.shape[:2]
        y, x = np.ogrid[:h, :w]
        r2 = ((x - w / 2) ** 2 + (y - h / 2) ** 2) / ((w / 2) ** 2 + (h / 2) ** 2)
        img *= (1.0 - look.vignetting * r2)[..., None].astype(np.float32)
    img += rng.normal(0.0, look.noise_std, img.shape).astype(np.float32)
    return np.clip(np.round(img), 0, 255).astype(np.uint8)
