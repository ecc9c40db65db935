"""The deburring cell as an MjSpec: A0509 + tool + wrist camera + table + fixture + workpiece slots.

The workpiece parts are *slots* with a fixed topology (one sole mesh, eight
burrs of eight chunk meshes each, four ring clamps), filled in place by
:class:`deburr_env.sim.scene.Scene` for each new sole. Geom names start with
``sole``, ``burr`` and ``clamp`` for those three kinds of object.

Collision bits: the robot and tool have contype 1 / conaffinity 1, the
static cell contype 2 / conaffinity 1 (it touches the robot, never itself),
the sole and burrs none (the cutting model, not contacts, handles them).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from deburr_env.geometry.burrs import BURR_CHUNKS, CHUNK_POINTS
from deburr_env.geometry.mesh import prism_mesh
from deburr_env.geometry.workpiece import MAX_BURRS, OUTLINE_POINTS
from deburr_env.paths import A0509_XML, BLADE_XML, D435I_XML, HAND_TOOL_XML
from deburr_env.provenance import load_mjcf
from deburr_env.sim.camera import CameraIntrinsics

import mujoco
import numpy as np
import trimesh

__all__ = ["BACKGROUNDS", "CellLayout", "build_cell_spec"]

#: Fixture-plate looks: name -> material (the "backgrounds" of the thesis' dataset).
BACKGROUNDS = ("aluminium", "felt")


@dataclass(frozen=True)
class CellLayout:
    """Fixed geometry of the cell, in the robot base (= world) frame [m].

    Attributes:
        T_cam_pos: Home position of the wrist camera (thesis Table 6.1) [m].
        camera_mount_pos: Colour-camera optical centre in the flange frame [m].
        plate_centre: Centre of the fixture plate's top face (x, y) [m].
        plate_half_size: Half extents of the fixture plate (x, y, z) [m].
        clamp_major_radius: Ring clamp radius to the tube centre [m].
        clamp_minor_radius: Ring clamp tube radius [m].
        clamp_outset: Ring centre outside the outline along its normal [m].
    """

    T_cam_pos: tuple[float, float, float] = (-0.017, 0.513, 0.489)
    camera_mount_pos: tuple[float, float, float] = (0.0, -0.100, -0.025)
    plate_centre: tuple[float, float] = (-0.017, 0.513)
    plate_half_size: tuple[float, float, float] = (0.27, 0.21, 0.0075)
    clamp_major_radius: float = 0.015
    clamp_minor_radius: float = 0.003
    clamp_outset: float = 0.006

    @property
    def plate_top_z(self) -> float:
        """Height of the fixture plate's top face, where soles rest [m]."""
        return 2.0 * self.plate_half_size[2]


def _attach(frame: mujoco.MjsFrame | mujoco.MjsSite, xml: Path, body: str, prefix: str) -> mujoco.MjsBody:
    """Attach ``body`` of the model in ``xml`` at ``frame``, its names prefixed."""
    child = load_mjcf(xml)
    return frame.attach_body(child.body(body), prefix, "")


def _add_robot(spec: mujoco.MjSpec, layout: CellLayout) -> None:
    _attach(spec.site("attachment_site"), BLADE_XML, "deburr_tool", "tool/")
    mount = spec.body("link_6").add_frame(pos=list(layout.camera_mount_pos))
    _attach(mount, D435I_XML, "d435i", "d435i/")
    # Public names the rest of the package (and users) rely on.
    spec.site("tool/tcp").name = "tcp"
    spec.site("tool/blade_tip").name = "blade_tip"
    spec.site("tool/blade_heel").name = "blade_heel"
    spec.body("tool/blade").name = "blade"
    spec.camera("d435i/wrist_cam").name = "wrist_cam"
    # A 6-axis F/T sensor between flange and tool: what the tool (its weight, its inertia and the
    # cutting force on the blade) exerts on the arm, in the flange frame.
    spec.site("tool/ft_sensor").name = "ft_sensor"
    spec.add_sensor(name="ft_force", type=mujoco.mjtSensor.mjSENS_FORCE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="ft_sensor")
    spec.add_sensor(name="ft_torque", type=mujoco.mjtSensor.mjSENS_TORQUE, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="ft_sensor")


def _add_materials(spec: mujoco.MjSpec) -> None:
    spec.add_texture(
        name="felt", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT,
        rgb1=[0.80, 0.78, 0.72], rgb2=[0.80, 0.78, 0.72], mark=mujoco.mjtMark.mjMARK_RANDOM,
        markrgb=[0.62, 0.60, 0.55], random=0.08, width=512, height=512,
    )
    spec.add_material(name="aluminium", rgba=[0.80, 0.81, 0.82, 1.0], specular=0.15, shininess=0.2)
    felt = spec.add_material(name="felt", specular=0.0, texrepeat=[3.0, 3.0], texuniform=True)
    felt.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "felt"
    spec.add_material(name="table", rgba=[0.86, 0.86, 0.84, 1.0], specular=0.05)
    spec.add_material(name="rubber", rgba=[0.07, 0.07, 0.075, 1.0], specular=0.05, shininess=0.1)
    # The workshop look (sim/look.py): a grained sole and flash, clutter, a dark mat for light soles.
    # Unused by the plain look.
    spec.add_texture(name="look_mat", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT,
                     rgb1=[0.11, 0.11, 0.12], rgb2=[0.11, 0.11, 0.12], mark=mujoco.mjtMark.mjMARK_RANDOM,
                     markrgb=[0.2, 0.2, 0.21], random=0.06, width=512, height=512)
    mat = spec.add_material(name="look_plate_dark", specular=0.1, shininess=0.2, texrepeat=[3.0, 3.0], texuniform=True)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "look_mat"
    spec.add_texture(name="look_grain", type=mujoco.mjtTexture.mjTEXTURE_2D, builtin=mujoco.mjtBuiltin.mjBUILTIN_FLAT,
                     rgb1=[1.0, 1.0, 1.0], rgb2=[1.0, 1.0, 1.0], mark=mujoco.mjtMark.mjMARK_RANDOM,
                     markrgb=[0.72, 0.72, 0.72], random=0.25, width=256, height=256)
    grain = spec.add_material(name="look_sole_grain", rgba=[0.07, 0.07, 0.075, 1.0], specular=0.05, shininess=0.1,
                              texrepeat=[40.0, 40.0], texuniform=True)
    grain.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "look_grain"
    spec.add_material(name="look_sole_skin", rgba=[0.07, 0.07, 0.075, 1.0], specular=0.05, shininess=0.1)
    spec.add_material(name="look_flash", rgba=[0.07, 0.07, 0.075, 1.0], specular=0.05, shininess=0.1)
    spec.add_texture(name="look_marker", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, rgb1=[0.05, 0.05, 0.05], rgb2=[0.95, 0.95, 0.95],
                     width=6, height=6)
    marker = spec.add_material(name="look_marker", texrepeat=[1.0, 1.0])
    marker.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "look_marker"
    spec.add_material(name="look_glove", rgba=[0.2, 0.35, 0.75, 1.0], specular=0.2, shininess=0.3)
    spec.add_material(name="look_tool_handle", rgba=[0.8, 0.15, 0.1, 1.0], specular=0.3, shininess=0.5)
    spec.add_material(name="look_tool_steel", rgba=[0.6, 0.6, 0.62, 1.0], specular=0.8, shininess=0.8)
    spec.add_material(name="look_speck", rgba=[0.2, 0.2, 0.2, 1.0], specular=0.0)
    # Polished steel under the cell's ring light: bright even where the tube turns
    # away from the lights, as in the thesis' photos (a dark rim would read as sole).
    spec.add_material(name="clamp_steel", rgba=[0.78, 0.79, 0.82, 1.0], specular=0.6, shininess=0.8,
                      emission=0.8)


def _add_cell(spec: mujoco.MjSpec, layout: CellLayout, intr: CameraIntrinsics) -> None:
    world = spec.worldbody
    static = dict(contype=2, conaffinity=1)
    world.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.7, 0.55, 0.02],
                   pos=[0.0, 0.35, -0.02], material="table", **static)
    px, py = layout.plate_centre
    hx, hy, hz = layout.plate_half_size
    world.add_geom(name="fixture_plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
                   pos=[px, py, hz], material="aluminium", **static)
    world.add_light(name="top_light", pos=[px, py, 1.5], dir=[0, 0, -1], castshadow=0,
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                    diffuse=[0.55, 0.55, 0.55], specular=[0.15, 0.15, 0.15], ambient=[0.25, 0.25, 0.25])
    world.add_light(name="side_light", pos=[px + 0.8, py - 0.6, 1.2], dir=[-0.6, 0.45, -0.66], castshadow=0,
                    type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                    diffuse=[0.2, 0.2, 0.2], specular=[0.05, 0.05, 0.05], ambient=[0.0, 0.0, 0.0])
    # A lamp that casts shadows, off in the plain look (sim/look.py turns it on).
    world.add_light(name="look_lamp", pos=[px + 0.3, py - 0.2, 0.9], dir=[-0.3, 0.2, -0.93], castshadow=1,
                    type=mujoco.mjtLightType.mjLIGHT_SPOT, cutoff=60.0, exponent=2.0, active=0,
                    diffuse=[0.5, 0.5, 0.5], specular=[0.3, 0.3, 0.3], ambient=[0.0, 0.0, 0.0])
    _add_clutter(spec, layout)
    world.add_camera(name="overview", pos=[0.95, -0.45, 0.95], xyaxes=[0.53, 0.85, 0, -0.45, 0.28, 0.85],
                     fovy=45.0)
    spec.visual.headlight.ambient = [0.1, 0.1, 0.1]
    spec.visual.headlight.diffuse = [0.15, 0.15, 0.15]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    # 16 samples per pixel: edge pixels take 17 grey levels, so a mid-grey
    # threshold recovers the pixel-centre silhouette to a fraction of a pixel.
    spec.visual.quality.offsamples = 16
    # The workshop lamp's shadow map (the only light that casts one; plain renders are the same at any size).
    # On Mesa's software renderer 2048 px renders a frame in two thirds of the time of the default 4096, and
    # 1024 px in 0.79 of the time of 2048 (74 against 94 ms, 12 workshop frames, 2-core CPU); 1024 differs from
    # 2048 only along shadow edges (0.035 grey levels on average, 0.14 % of the pixels by more than 8).
    spec.visual.quality.shadowsize = 1024
    spec.visual.global_.offwidth = max(intr.width, 1280)
    spec.visual.global_.offheight = max(intr.height, 960)


#: Specks of dust the workshop look may scatter on the plate.
CLUTTER_SPECKS = 24


def _add_clutter(spec: mujoco.MjSpec, layout: CellLayout) -> None:
    """Bodies the workshop look may place on the plate (a glove, a screwdriver, a printed marker, specks);
    hidden (group 5) and without contacts until then."""
    world = spec.worldbody
    hidden = dict(contype=0, conaffinity=0, group=5, density=0.0)
    z = layout.plate_top_z
    glove = world.add_body(name="clutter_glove", pos=[0.0, 0.0, z])
    glove.add_geom(name="clutter_glove_palm", type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=[0.045, 0.035, 0.016],
                   pos=[0, 0, 0.016], material="look_glove", **hidden)
    for k, dy in enumerate((-0.024, -0.008, 0.008, 0.024)):
        glove.add_geom(name=f"clutter_glove_finger_{k}", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.008, 0.022],
                       pos=[0.065, dy, 0.01], euler=[0, 1.5708, 0], material="look_glove", **hidden)
    tool = world.add_body(name="clutter_tool", pos=[0.0, 0.0, z])
    tool.add_geom(name="clutter_tool_handle", type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.012, 0.045],
                  pos=[-0.05, 0, 0.012], euler=[0, 1.5708, 0], material="look_tool_handle", **hidden)
    tool.add_geom(name="clutter_tool_shaft", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.003, 0.06],
                  pos=[0.06, 0, 0.012], euler=[0, 1.5708, 0], material="look_tool_steel", **hidden)
    marker = world.add_body(name="clutter_marker", pos=[0.0, 0.0, z])
    marker.add_geom(name="clutter_marker_plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.03, 0.03, 0.0003],
                    pos=[0, 0, 0.0003], material="look_marker", **hidden)
    for k in range(CLUTTER_SPECKS):
        speck = world.add_body(name=f"clutter_speck_{k}", pos=[0.0, 0.0, z])
        speck.add_geom(name=f"clutter_speck_{k}", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.001, 0.0002],
                       pos=[0, 0, 0.0002], material="look_speck", **hidden)


def _add_mesh(spec: mujoco.MjSpec, name: str, ring_mm: np.ndarray, z0: float, z1: float) -> None:
    pm = prism_mesh(ring_mm, z0, z1)
    mesh = spec.add_mesh(name=name)
    mesh.uservert = pm.vertices.ravel().tolist()
    mesh.userface = pm.faces.ravel().tolist()
    mesh.usernormal = pm.normals.ravel().tolist()
    mesh.userfacenormal = pm.face_normals.ravel().tolist()


def _add_workpiece_slots(spec: mujoco.MjSpec, layout: CellLayout) -> None:
    t = np.linspace(0.0, 2.0 * np.pi, OUTLINE_POINTS, endpoint=False)
    _add_mesh(spec, "sole", np.c_[50 * np.cos(t), 130 * np.sin(t)], 0.0, 12.0)
    u = np.linspace(0.0, 2.0 * np.pi, 2 * CHUNK_POINTS, endpoint=False)
    chunk_ring = np.c_[2.0 * np.cos(u), 1.0 * np.sin(u)]  # placeholder until a workpiece is set
    for k in range(MAX_BURRS):
        for j in range(BURR_CHUNKS):
            _add_mesh(spec, f"burr_{k}_{j}", chunk_ring, 5.0, 6.5)
    torus = trimesh.creation.torus(layout.clamp_major_radius, layout.clamp_minor_radius,
                                   major_sections=48, minor_sections=16)
    ring = spec.add_mesh(name="clamp_ring")
    ring.uservert = torus.vertices.ravel().tolist()
    ring.userface = torus.faces.ravel().tolist()

    body = spec.worldbody.add_body(name="workpiece", pos=[*layout.plate_centre, layout.plate_top_z])
    body.add_site(name="sole_frame", group=5)
    visual = dict(contype=0, conaffinity=0, group=1, density=0.0)
    body.add_geom(name="sole", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="sole", material="rubber", **visual)
    for k in range(MAX_BURRS):
        for j in range(BURR_CHUNKS):
            body.add_geom(name=f"burr_{k}_{j}", type=mujoco.mjtGeom.mjGEOM_MESH, meshname=f"burr_{k}_{j}",
                          material="look_flash", **visual)
    r = layout.clamp_minor_radius
    for k in range(4):
        clamp = body.add_body(name=f"clamp_{k}")
        static = dict(contype=2, conaffinity=1, group=1, density=0.0, material="clamp_steel")
        clamp.add_geom(name=f"clamp_{k}_ring", type=mujoco.mjtGeom.mjGEOM_MESH, meshname="clamp_ring",
                       pos=[0, 0, r], **static)
        clamp.add_geom(name=f"clamp_{k}_screw", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.003, 0.012],
                       pos=[0, 0, -0.004], **static)
        clamp.add_geom(name=f"clamp_{k}_head", type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=[0.005, 0.002],
                       pos=[0, 0, 2 * r + 0.002], **static)


def _camera_xyaxes(pos, target) -> list[float]:
    """MuJoCo ``xyaxes`` of a camera at ``pos`` looking at ``target`` with the image's up toward world +z."""
    forward = np.subtract(target, pos, dtype=float)
    forward /= np.linalg.norm(forward)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, forward)  # MuJoCo cameras look along -z: y = z x x with z = -forward
    return [*x, *y]


def _add_demonstration(spec: mujoco.MjSpec, layout: CellLayout, intr: CameraIntrinsics) -> None:
    """The expert's hand tool and hand (mocap bodies, parked under the table) and the camera that films them.

    The demonstration camera is a second D435i on a stand beside the fixture, looking at the
    plate's centre from 30 deg above the plate, 0.42 m away: from there the tool is seen side
    on. From the home camera (straight down) a tool held nearly upright is seen end on and its
    depth along the handle is hardly observable.
    """
    frame = spec.worldbody.add_frame()
    child = load_mjcf(HAND_TOOL_XML)
    for name in ("hand_tool", "hand"):
        frame.attach_body(child.body(name), "demo/", "")
        spec.body(f"demo/{name}").name = name
    spec.site("demo/hand_tool_tcp").name = "hand_tool_tcp"
    px, py = layout.plate_centre
    target = np.array([px, py, layout.plate_top_z + 0.02])
    elevation, azimuth = np.radians(30.0), np.radians(-20.0)
    pos = target + 0.42 * np.array([np.cos(elevation) * np.cos(azimuth), np.cos(elevation) * np.sin(azimuth),
                                    np.sin(elevation)])
    spec.worldbody.add_camera(name="demo_cam", pos=list(pos), xyaxes=_camera_xyaxes(pos, target), fovy=intr.fovy_deg,
                              resolution=[intr.width, intr.height])


def build_cell_spec(layout: CellLayout | None = None, intrinsics: CameraIntrinsics | None = None,
                    demonstration: bool = False) -> mujoco.MjSpec:
    """Assemble the full cell as an :class:`mujoco.MjSpec` (not compiled).

    The robot's ``home`` keyframe (from ``a0509.xml``) is kept: attaching bodies
    without joints leaves ``nq`` and ``nu`` unchanged. ``demonstration`` adds the expert's
    hand tool, hand and the demonstration camera ``demo_cam`` (:func:`_add_demonstration`).
    """
    layout = layout or CellLayout()
    intr = intrinsics or CameraIntrinsics()
    spec = load_mjcf(A0509_XML)
    spec.modelname = "sole_deburr_cell"
    _add_robot(spec, layout)
    spec.camera("wrist_cam").fovy = intr.fovy_deg
    spec.camera("wrist_cam").resolution = [intr.width, intr.height]
    _add_materials(spec)
    _add_cell(spec, layout, intr)
    _add_workpiece_slots(spec, layout)
    if demonstration:
        _add_demonstration(spec, layout, intr)
    return spec
