"""The simulated cell: one compiled model, workpieces swapped in place, one lazy renderer.

This file is long because the scene owns every in-place edit of its one compiled model (workpiece,
clamps, lights, materials, blade error) and the renderer that must see each edit."""

from __future__ import annotations

import itertools
import os
from dataclasses import dataclass, field

from deburr_env.exceptions import ConfigError
from deburr_env.geometry.burrs import BURR_CHUNKS, CHUNK_POINTS
from deburr_env.geometry.mesh import PrismMesh, ladder_prism_meshes, prism_mesh
from deburr_env.geometry.polygon import outward_normals
from deburr_env.geometry.workpiece import MAX_BURRS, Workpiece
from deburr_env.sim.camera import CameraIntrinsics, T_world_cam_from_data
from deburr_env.sim.cell import BACKGROUNDS, CellLayout, build_cell_spec
from deburr_env.sim.lighting import Lighting, LightingBase
from deburr_env.sim.placement import Placement

import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

__all__ = ["HIDDEN_GROUP", "Scene", "SceneConfig", "clamp_centres_mm", "place_clamps"]

# Process state, not configuration: MuJoCo's EGL renderer cannot be used in a process forked from one
# that had an EGL display (the child hangs for ever in EGL, even after the parent closed its renderer),
# so the fork is recorded and the child's first render fails at once instead. Any renderer counts, not
# only ours: mujoco.egl keeps one display per process, opened by the first GLContext of anyone.
_EGL_STATE = {"rendered_in": None, "inherited": False}


def egl_display_open() -> bool:
    """Whether this process has opened MuJoCo's EGL display (any ``mujoco.Renderer`` or ``GLContext`` under EGL)."""
    import sys

    egl = sys.modules.get("mujoco.egl")
    return _EGL_STATE["rendered_in"] is not None or getattr(egl, "EGL_DISPLAY", None) is not None


def _after_fork_in_child() -> None:
    _EGL_STATE["inherited"] = egl_display_open()


os.register_at_fork(after_in_child=_after_fork_in_child)

#: Geom group that the renderer never shows (unused burr slots, removed clamps).
HIDDEN_GROUP = 5
_VISIBLE_GROUP = 1


@dataclass(frozen=True)
class SceneConfig:
    """What the cell looks like.

    Attributes:
        layout: Fixed cell geometry.
        intrinsics: Wrist camera intrinsics.
        lighting: Initial lighting condition.
        background: Fixture plate look, one of :data:`BACKGROUNDS`.
        clamps: Whether the four ring clamps are mounted.
        demonstration: Add the expert's hand tool, hand and camera ``demo_cam`` (learning from demonstration).
    """

    layout: CellLayout = field(default_factory=CellLayout)
    intrinsics: CameraIntrinsics = field(default_factory=CameraIntrinsics)
    lighting: Lighting = field(default_factory=Lighting)
    background: str = "aluminium"
    clamps: bool = True
    demonstration: bool = False

    def __post_init__(self) -> None:
        if self.background not in BACKGROUNDS:
            raise ConfigError(f"background {self.background!r} is not one of {BACKGROUNDS}")


#: Outline length each side of a clamp point kept free of burrs, when possible [mm]: the ring's
#: outer radius, the tool's clearance and the cut's lead (see planning.targets.clamp_keep_out).
CLAMP_FREE_MM = 52.0
#: How far along the outline a clamp may move from its extreme point [mm].
CLAMP_SEARCH_MM = 170.0
#: Least distance between two clamps along the outline [mm].
CLAMP_SPACING_MM = 70.0


def clamp_centres_mm(workpiece: Workpiece, outset_mm: float) -> NDArray[np.float64]:
    """Ring-clamp centres ``(4, 2)`` in the sole frame [mm]: near the toe, the heel and both sides.

    Each starts at the outline point of largest y, smallest y, largest x and
    smallest x. The tool cannot cut under a ring, so, as an operator would,
    each clamp slides along the outline (up to :data:`CLAMP_SEARCH_MM`, and
    :data:`CLAMP_SPACING_MM` away from the clamps already placed) to where the
    least burr area lies within :data:`CLAMP_FREE_MM` on either side, and
    among those to the point nearest its extreme. The centre sits ``outset_mm``
    outside the outline along its outward normal.
    """
    from deburr_env.geometry.burrs import arclength_mm

    pts = workpiece.nominal_mm
    s_all = arclength_mm(pts)
    s, perimeter = s_all[:-1], float(s_all[-1])
    grid = np.arange(0.0, perimeter, 1.0)  # 1 mm bins along the outline
    covered = np.zeros(len(grid))  # burr width at each bin [mm]: a clamp would rather hide a thin burr
    for b in workpiece.burrs:
        rel = np.mod(grid - b.s0_mm, perimeter)
        on = rel <= b.s1_mm - b.s0_mm
        covered[on] = np.maximum(covered[on], 0.1 + np.interp(b.s0_mm + rel[on], b.profile_s_mm, b.profile_w_mm))
    half = int(CLAMP_FREE_MM)
    window = np.convolve(np.r_[covered[-half:], covered, covered[:half]], np.ones(2 * half + 1), "valid")
    burr_near = window[np.minimum((s / perimeter * len(grid)).astype(int), len(grid) - 1)]  # [mm²] per vertex
    idx = place_clamps(pts, burr_near, CLAMP_SEARCH_MM)
    return pts[idx] + outset_mm * outward_normals(pts)[idx]


def place_clamps(outline_mm: NDArray[np.float64], cost: NDArray[np.float64], search_mm: float) -> list[int]:
    """Outline vertices of the four clamps: each from its extreme point (largest y, smallest y, largest x,
    smallest x) to the vertex of least ``cost`` (per vertex) within ``search_mm`` along the outline and
    :data:`CLAMP_SPACING_MM` from the clamps already placed, the nearest to its extreme among equals.

    Greedy in every order of the four clamps; the order of least total cost wins.
    """
    from deburr_env.geometry.burrs import arclength_mm

    pts = outline_mm
    s_all = arclength_mm(pts)
    s, perimeter = s_all[:-1], float(s_all[-1])
    rows: dict[int, NDArray[np.float64]] = {}

    def gap(i: int) -> NDArray[np.float64]:
        """Distance along the outline from vertex i to every vertex [mm] (cached: few rows are needed)."""
        if i not in rows:
            rows[i] = np.abs(np.mod(s - s[i] + 0.5 * perimeter, perimeter) - 0.5 * perimeter)
        return rows[i]

    extremes = (int(np.argmax(pts[:, 1])), int(np.argmin(pts[:, 1])), int(np.argmax(pts[:, 0])),
                int(np.argmin(pts[:, 0])))

    def place(order):
        chosen: dict[int, int] = {}
        for e in order:
            i = extremes[e]
            ok = gap(i) <= search_mm
            for j in chosen.values():
                ok &= gap(j) >= CLAMP_SPACING_MM
            chosen[e] = int(np.argmin(np.where(ok, cost * 1e3 + gap(i), np.inf))) if ok.any() else i
        return [chosen[e] for e in range(4)], float(sum(cost[j] for j in chosen.values()))

    return min((place(order) for order in itertools.permutations(range(4))), key=lambda r: r[1])[0]


class Scene:
    """The compiled cell with the current workpiece.

    The model is compiled once. :meth:`set_workpiece` rewrites the sole and
    burr meshes, the clamp poses and the workpiece pose in ``model`` and
    re-uploads the changed meshes to the renderer, which is created on the
    first :meth:`render` (never in ``__init__``: a forked worker would hang on
    EGL) and kept until :meth:`close`.
    """

    def __init__(self, config: SceneConfig | None = None) -> None:
        self.config = config or SceneConfig()
        self.spec = build_cell_spec(self.config.layout, self.config.intrinsics, self.config.demonstration)
        self.model = self.spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._home = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
        self._body = m.body("workpiece").id
        self._sole_geom = m.geom("sole").id
        #: geom ids, (MAX_BURRS, BURR_CHUNKS): chunk j of burr k.
        self.burr_chunk_geoms = np.array(
            [[m.geom(f"burr_{k}_{j}").id for j in range(BURR_CHUNKS)] for k in range(MAX_BURRS)])
        self._clamp_bodies = [m.body(f"clamp_{k}").id for k in range(4)]
        self._clamp_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] in self._clamp_bodies]
        self._plate_geom = m.geom("fixture_plate").id
        self._tip, self._heel = m.site("blade_tip").id, m.site("blade_heel").id
        self._blade = m.body("blade").id
        self._blade_pose0 = (m.body_pos[self._blade].copy(), m.body_quat[self._blade].copy())
        self._materials = {name: m.material(name).id for name in BACKGROUNDS}
        self._lighting_base = LightingBase(m)
        self._renderer: mujoco.Renderer | None = None
        self._dirty_meshes: set[int] = set()
        self.workpiece: Workpiece | None = None
        self.placement: Placement | None = None
        #: The workshop look in place (:mod:`~deburr_env.sim.look`), None for the plain look.
        self.look = None
        #: Ids of the geoms, materials and light a look changes (:func:`~deburr_env.sim.look.apply_look` fills it).
        self.look_ids: tuple | None = None
        self.set_lighting(self.config.lighting)
        self.set_background(self.config.background)
        self.set_clamps_visible(self.config.clamps)
        self.reset_robot()
        self._T_world_cam_home = T_world_cam_from_data(m, self.data, "wrist_cam")

    # -- state -------------------------------------------------------------
    def reset_robot(self) -> None:
        """Put the arm at the ``home`` keyframe (qpos and ctrl) and recompute kinematics."""
        mujoco.mj_resetDataKeyframe(self.model, self.data, self._home)
        mujoco.mj_forward(self.model, self.data)

    @property
    def plate_z(self) -> float:
        """Height of the fixture plate top, where the sole's bottom rests [m]."""
        return self.config.layout.plate_top_z

    @property
    def T_world_cam_home(self) -> NDArray[np.float64]:
        """OpenCV pose of the wrist camera at ``home`` (from the keyframe, not the current state), 4x4 [m]."""
        return self._T_world_cam_home.copy()

    # -- workpiece ---------------------------------------------------------
    def _write_mesh(self, mesh_id: int, geom_id: int, pm: PrismMesh) -> None:
        m = self.model
        nv, nf, nn = m.mesh_vertnum[mesh_id], m.mesh_facenum[mesh_id], m.mesh_normalnum[mesh_id]
        if (len(pm.vertices), len(pm.faces), len(pm.normals)) != (nv, nf, nn):
            raise ConfigError(
                f"mesh {mesh_id} has {nv} vertices / {nf} faces / {nn} normals, new data "
                f"{len(pm.vertices)} / {len(pm.faces)} / {len(pm.normals)}: rings must keep their size"
            )
        va, fa, na = m.mesh_vertadr[mesh_id], m.mesh_faceadr[mesh_id], m.mesh_normaladr[mesh_id]
        m.mesh_vert[va:va + nv] = pm.vertices
        m.mesh_face[fa:fa + nf] = pm.faces
        m.mesh_normal[na:na + nn] = pm.normals
        m.mesh_facenormal[fa:fa + nf] = pm.face_normals
        # Vertices are written in the body frame, so the geom sits at the body origin.
        m.geom_pos[geom_id] = 0.0
        m.geom_quat[geom_id] = (1.0, 0.0, 0.0, 0.0)
        self._dirty_meshes.add(int(mesh_id))

    def set_workpiece(self, workpiece: Workpiece, placement: Placement,
                      clamp_centres: NDArray[np.float64] | None = None) -> None:
        """Bring a new sole into the scene at ``placement`` (in place; the renderer is kept).

        ``clamp_centres`` ``(4, 2)`` [mm, sole frame] places the ring clamps; None places them
        with :func:`clamp_centres_mm`.
        """
        m = self.model
        self._write_mesh(m.geom_dataid[self._sole_geom], self._sole_geom,
                         prism_mesh(workpiece.nominal_mm, 0.0, workpiece.thickness_mm))
        for k, geoms in enumerate(self.burr_chunk_geoms):
            if k >= len(workpiece.burrs):
                m.geom_group[geoms] = HIDDEN_GROUP
                continue
            b = workpiece.burrs[k]
            half = 0.5 * b.thickness_mm
            rings = b.chunk_rings_mm(workpiece.nominal_mm, BURR_CHUNKS, CHUNK_POINTS)
            meshes = ladder_prism_meshes(rings, workpiece.parting_z_mm - half, workpiece.parting_z_mm + half)
            for g, pm in zip(geoms, meshes):
                self._write_mesh(m.geom_dataid[g], g, pm)
            m.geom_group[geoms] = _VISIBLE_GROUP
        #: ``(4, 2)`` clamp centres of the current workpiece in its sole frame [mm].
        if clamp_centres is None:
            clamp_centres = clamp_centres_mm(workpiece, self.config.layout.clamp_outset * 1e3)
        self.clamp_centres_mm = np.asarray(clamp_centres, dtype=np.float64).reshape(4, 2)
        centres = self.clamp_centres_mm * 1e-3
        for body, c in zip(self._clamp_bodies, centres):
            m.body_pos[body] = (c[0], c[1], workpiece.thickness_mm * 1e-3)
        m.body_pos[self._body] = (placement.x, placement.y, self.plate_z)
        m.body_quat[self._body] = placement.quat
        self.workpiece, self.placement = workpiece, placement
        self._upload()
        mujoco.mj_forward(m, self.data)

    def move_workpiece(self, placement: Placement, clamp_centres: NDArray[np.float64]) -> None:
        """Move the current sole to ``placement`` and its clamps to ``clamp_centres`` ``(4, 2)`` [mm, sole frame].

        In place, meshes untouched (the cut chunks stay hidden): a re-clamping, not a new sole.
        """
        m = self.model
        self.clamp_centres_mm = np.asarray(clamp_centres, dtype=np.float64).reshape(4, 2)
        for body, c in zip(self._clamp_bodies, self.clamp_centres_mm * 1e-3):
            m.body_pos[body] = (c[0], c[1], self.workpiece.thickness_mm * 1e-3)
        m.body_pos[self._body] = (placement.x, placement.y, self.plate_z)
        m.body_quat[self._body] = placement.quat
        self.placement = placement
        mujoco.mj_forward(m, self.data)

    @property
    def workpiece_body(self) -> int:
        """Id of the workpiece body (the sole frame)."""
        return self._body

    @property
    def T_world_sole(self) -> NDArray[np.float64]:
        """Current 4x4 pose of the sole frame (the workpiece body) in the world [m]."""
        T = np.eye(4)
        T[:3, :3] = self.data.xmat[self._body].reshape(3, 3)
        T[:3, 3] = self.data.xpos[self._body]
        return T

    def blade_edge_sole(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Blade tip (site ``blade_tip``) and edge heel (site ``blade_heel``) in the sole frame [m].

        Reads the current kinematics (call after ``mj_step`` or ``mj_kinematics``).
        """
        R, t = self.data.xmat[self._body].reshape(3, 3), self.data.xpos[self._body]
        tip = (self.data.site_xpos[self._tip] - t) @ R
        heel = (self.data.site_xpos[self._heel] - t) @ R
        return tip, heel

    def set_blade_error(self, offset_tcp_m: NDArray[np.float64], tilt_tcp_rad: NDArray[np.float64]) -> None:
        """Put the real blade off its calibrated TCP: ``offset`` [m], ``tilt`` (rotation vector) [rad], TCP frame.

        The controller keeps steering the calibrated ``tcp`` site; the blade's geoms and its
        ``blade_tip`` / ``blade_heel`` sites (what cuts) move with the error. Zeros restore the tool.
        """
        pos0, quat0 = self._blade_pose0
        R0 = Rotation.from_quat(quat0, scalar_first=True)
        self.model.body_pos[self._blade] = pos0 + R0.apply(np.asarray(offset_tcp_m, np.float64))
        self.model.body_quat[self._blade] = (R0 * Rotation.from_rotvec(tilt_tcp_rad)).as_quat(scalar_first=True)

    def hide_burr_chunks(self, removed: NDArray[np.bool_]) -> None:
        """Hide the burr chunks that have fallen off, ``removed`` ``(n_burrs, BURR_CHUNKS)`` bool."""
        n = len(removed)
        groups = np.where(removed, HIDDEN_GROUP, _VISIBLE_GROUP)
        self.model.geom_group[self.burr_chunk_geoms[:n]] = groups

    # -- looks -------------------------------------------------------------
    def set_lighting(self, lighting: Lighting) -> None:
        """Apply a lighting condition in place."""
        self._lighting_base.apply(self.model, lighting)
        self.lighting = lighting

    def set_background(self, name: str) -> None:
        """Switch the fixture plate's material (``"aluminium"`` or ``"felt"``)."""
        if name not in self._materials:
            raise ConfigError(f"background {name!r} is not one of {BACKGROUNDS}")
        self.model.geom_matid[self._plate_geom] = self._materials[name]
        self.background = name

    def set_clamps_visible(self, visible: bool) -> None:
        """Mount or remove the four ring clamps (hidden clamps neither render nor collide)."""
        for g in self._clamp_geoms:
            self.model.geom_group[g] = _VISIBLE_GROUP if visible else HIDDEN_GROUP
            self.model.geom_contype[g] = 2 if visible else 0
            self.model.geom_conaffinity[g] = 1 if visible else 0
        self.clamps_visible = bool(visible)

    # -- rendering ---------------------------------------------------------
    @property
    def renderer(self) -> mujoco.Renderer:
        """The one renderer of this scene, created on first use."""
        if self._renderer is None:
            if _EGL_STATE["inherited"]:
                raise ConfigError(
                    "this process was forked from one that had already rendered (an EGL display was open), and "
                    "MuJoCo's EGL renderer "
                    "hangs after such a fork; start worker processes with the 'forkserver' or 'spawn' method "
                    "(gymnasium AsyncVectorEnv(..., context='forkserver'), SB3 SubprocVecEnv(..., "
                    "start_method='forkserver')), or render in the parent only after the workers started")
            _EGL_STATE["rendered_in"] = os.getpid()
            intr = self.config.intrinsics
            # Creating the context uploads every mesh as the model holds it now.
            self._renderer = mujoco.Renderer(self.model, intr.height, intr.width)
            self._dirty_meshes.clear()
        return self._renderer

    def _upload(self) -> None:
        if self._renderer is None:
            return  # the first render uploads everything
        # mujoco.Renderer keeps its GL and MjrContext private; mjr_uploadMesh
        # needs both, and this context current (another renderer in the same
        # process may have made its own current since).
        gl = self._renderer._gl_context
        if gl is not None:
            gl.make_current()
        ctx = self._renderer._mjr_context
        for mesh_id in sorted(self._dirty_meshes):
            mujoco.mjr_uploadMesh(self.model, ctx, mesh_id)
        self._dirty_meshes.clear()

    def render(self, camera: str = "wrist_cam", out: NDArray[np.uint8] | None = None) -> NDArray[np.uint8]:
        """Render ``camera`` as a ``(H, W, 3)`` uint8 image of the current state."""
        r = self.renderer
        r.update_scene(self.data, camera)
        return r.render(out=out)

    def render_depth(self, camera: str = "wrist_cam", out: NDArray[np.float32] | None = None) -> NDArray[np.float32]:
        """Render ``camera``'s true depth, ``(H, W)`` float32: each pixel's distance along the optical axis [m]."""
        r = self.renderer
        r.update_scene(self.data, camera)
        r.enable_depth_rendering()
        try:
            return r.render(out=out)
        finally:
            r.disable_depth_rendering()

    def render_at(self, camera: str, width: int, height: int, out: NDArray[np.uint8] | None = None
                  ) -> NDArray[np.uint8]:
        """Render ``camera`` at ``width`` x ``height`` px (at most the scene's 640x480), ``(H, W, 3)`` uint8.

        The same renderer and GL context draw into a smaller viewport: an agent's image costs its
        own pixels, not a full frame and a resize. The view is the camera's (same vertical field of
        view; the aspect ratio is the viewport's).
        """
        intr = self.config.intrinsics
        if not (0 < width <= intr.width and 0 < height <= intr.height):
            raise ConfigError(f"render size {width}x{height} must be within the renderer's {intr.width}x{intr.height}")
        r = self.renderer
        r.update_scene(self.data, camera)
        if r._gl_context is not None:
            r._gl_context.make_current()
        rect = mujoco.MjrRect(0, 0, width, height)
        mujoco.mjr_render(rect, r._scene, r._mjr_context)
        buf = np.empty((height, width, 3), np.uint8) if out is None else out
        mujoco.mjr_readPixels(buf, None, rect, r._mjr_context)
        buf[:] = buf[::-1]  # OpenGL's rows run bottom-up
        return buf

    def close(self) -> None:
        """Free the renderer's GL resources (safe to call twice)."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
