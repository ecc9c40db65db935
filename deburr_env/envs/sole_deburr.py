"""``SoleDeburr-v0``: deburr a shoe sole along a planned path, with an optional residual on the tool.

## Description

A Doosan A0509 with a deburring blade and a wrist camera stands over a shoe
sole clamped on a fixture. On reset a new sole (outline family, size, side,
burrs) is placed at a random pose, the camera takes the home image and the
perception stages (or the simulator truth, ``perception="oracle"``) find the
nominal outline and the burrs. The planner turns the burr roots into a
clockwise TCP path (thesis ch. 6.2.2) with the demonstrated tool orientation
R_final. Each step moves the path target one control period on, applies the
agent's residual in the burr frame, solves mink differential IK and runs the
500 Hz physics; a material-removal model scores what the blade cut.

## Action Space

``Box(-1, 1, (3,))`` for ``action_mode="orientation"``, ``(4,)`` for
``"orientation+offset"``. Actions are scaled and held for one control step.

| Num | Action | Min | Max | Frame | Unit |
|-----|--------|-----|-----|-------|------|
| 0 | residual rotation about the burr tangent | -max_residual_deg | max_residual_deg | burr | deg |
| 1 | residual rotation about the burr normal | -max_residual_deg | max_residual_deg | burr | deg |
| 2 | residual rotation about z | -max_residual_deg | max_residual_deg | burr | deg |
| 3 | offset along the outward normal (``"orientation+offset"`` only) | -max_offset_mm | max_offset_mm | burr | mm |

The residual rotation vector r acts as ``R_tcp = R_burr · Exp(r) · R_burr_tcp``.

## Observation Space

``Box(-inf, inf, (29,))`` (``(30,)`` with the offset), float32, in this order (with
``image_obs`` set, this vector is the ``"state"`` entry of a Dict beside the ``"image"``):

| Num | Observation | Frame | Unit |
|-----|-------------|-------|------|
| 0 | path target 1 step ahead, x | TCP | cm |
| 1 | path target 1 step ahead, y | TCP | cm |
| 2 | path target 1 step ahead, z | TCP | cm |
| 3 | path target 5 steps ahead, x | TCP | cm |
| 4 | path target 5 steps ahead, y | TCP | cm |
| 5 | path target 5 steps ahead, z | TCP | cm |
| 6 | path target 10 steps ahead, x | TCP | cm |
| 7 | path target 10 steps ahead, y | TCP | cm |
| 8 | path target 10 steps ahead, z | TCP | cm |
| 9 | path target 20 steps ahead, x | TCP | cm |
| 10 | path target 20 steps ahead, y | TCP | cm |
| 11 | path target 20 steps ahead, z | TCP | cm |
| 12 | position tracking error, x | TCP | mm |
| 13 | position tracking error, y | TCP | mm |
| 14 | position tracking error, z | TCP | mm |
| 15 | orientation tracking error (rotation vector), x | TCP | rad |
| 16 | orientation tracking error (rotation vector), y | TCP | rad |
| 17 | orientation tracking error (rotation vector), z | TCP | rad |
| 18 | outward burr normal at the target, x | TCP | - |
| 19 | outward burr normal at the target, y | TCP | - |
| 20 | outward burr normal at the target, z | TCP | - |
| 21 | signed path curvature at the target (positive: convex) | burr | 1/cm |
| 22 | current residual rotation, tangent (scaled action) | burr | - |
| 23 | current residual rotation, normal (scaled action) | burr | - |
| 24 | current residual rotation, z (scaled action) | burr | - |
| 25 | progress along the path | - | fraction |
| 26 | cutting now (1) or not (0) | - | - |
| 27 | removed burr so far | - | fraction |
| 28 | gouge so far | - | cm² |
| 29 | current normal offset (scaled action; ``"orientation+offset"`` only) | burr | - |

## Rewards

``reward = reward_removed + reward_gouge + reward_action``, each in ``info``:

- ``reward_removed = reward_scale * Δremoved_mm2`` (scored burr area cut off this step);
- ``reward_gouge = -reward_scale * gouge_weight * Δgouge_mm2``;
- ``reward_action = -action_cost * |a|²`` (``a`` the action in [-1, 1]).

## Starting State

The seed draws the sole (``workpiece_config``, or the user ``outline``), its
placement (yaw uniform over the circle, offset within 8 cm, in view and in
reach), the lighting (level and exposure; unless ``lighting`` is given) and
the plate look. The arm starts at the ``home`` keyframe. ``reset(options=...)``
may override ``"workpiece_config"`` and ``"lighting"`` for one episode.

## Episode End

- Termination: the path is done (every planned burr cut and the tool lifted).
- Truncation: the time limit of the registration (``max_episode_steps``), an
  IK failure (``info["failure"] = "ik"``) or a physics failure (non-finite
  state or a MuJoCo instability warning: ``"physics"``).

At episode end ``info`` also holds ``removed_burr_fraction``,
``removed_burr_mm2``, ``burr_mm2``, ``gouge_mm2``, ``path_error_mm`` (mean
in-plane distance of the planned cut points to the true outline; the roots
lie on it), ``path_error_max_mm``, ``tracking_error_mm`` (mean over cut
steps), ``tracking_error_max_mm``, ``tracking_error_deg``, ``poa``, and
``clamp_free_burr_mm2`` / ``removed_clamp_free_fraction``: the same score over
the burrs no clamp's keep-out zone touches (the tool cannot cut under a ring).

## Arguments

| Parameter | Type | Default | Description |
|-----------|------|---------|-------------|
| perception | str | ``"oracle"`` | ``"oracle"`` (truth) or ``"pipeline"`` (render, segment, reconstruct, match) |
| action_mode | str | ``"orientation"`` | ``"orientation"`` or ``"orientation+offset"`` |
| outline | path, array or None | None | a user outline (CSV of x,y in mm, or an (N, 2) array in mm) |
| lighting | Lighting, str or None | None | fixed lighting (a level name or a Lighting); None draws it per seed |
| render_mode | str or None | None | ``"rgb_array"``: :meth:`render` returns the overview camera |
| workpiece_config | WorkpieceConfig or None | None | distributions of the procedural soles |
| max_residual_deg | float | 15.0 | bound of each residual rotation component [deg] |
| max_offset_mm | float | 2.0 | bound of the normal offset [mm] |
| control_hz | float | 50.0 | IK and control rate [Hz]; physics runs at 500 Hz |
| cutting_speed_mm_s | float | 20.0 | speed along the burrs [mm/s] |
| reward_scale | float | 0.01 | reward per mm² |
| gouge_weight | float | 1.0 | weight of gouge against removed burr |
| action_cost | float | 0.01 | weight of the squared action |
| planner_config | PlannerConfig or None | None | planner settings (speed and dt are set from the arguments above) |
| ik_config | IKConfig or None | None | mink IK settings |
| cutting_config | CuttingConfig or None | None | material-removal model settings |
| image_obs | str or None | None | ``"wrist_cam"`` or ``"overview"``: a Dict observation, state + image |
| image_size | (int, int) | (160, 120) | (width, height) of the image observation [px] |
| planner | Planner or None | None | anything with ``plan(context) -> PlanResult``; None: the ``perception`` mode's |

## Version History

- v0: first version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path as FilePath
from time import perf_counter

from deburr_env.control.ik import IKConfig, IKController, IKFailure
from deburr_env.exceptions import ActionError, ConfigError
from deburr_env.geometry.burrs import arclength_mm
from deburr_env.geometry.polygon import resample_closed
from deburr_env.geometry.workpiece import Workpiece, WorkpieceConfig, make_workpiece
from deburr_env.planning.path import CROSS, CUT, Path
from deburr_env.planning.planner import PlannerConfig
from deburr_env.planning.planners import OraclePlanner, PipelinePlanner, PlanningContext
from deburr_env.planning.targets import clamp_keep_out
from deburr_env.sim.cell import BACKGROUNDS
from deburr_env.sim.cutting import CutDelta, CuttingConfig, CuttingModel
from deburr_env.sim.lighting import LEVEL_GAIN, Lighting
from deburr_env.sim.placement import sample_placement
from deburr_env.sim.scene import Scene
from deburr_env.sim.truth import image_truth

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

__all__ = ["EpisodeMasks", "SoleDeburrEnv"]

LOOKAHEAD = (1, 5, 10, 20)
_NO_CUT = CutDelta(0.0, 0.0, False)
PHYSICS_HZ = 500.0


@dataclass(frozen=True)
class EpisodeMasks:
    """Image masks of one episode's home view (``(480, 640)`` bool) and the fit's POA.

    Attributes:
        sole_mask: The sole with burrs as seen (clamps hide parts).
        reconstructed_mask: The sole with burrs, occlusions filled.
        nominal_mask: The nominal sole.
        burr_mask: The burrs.
        poa: POA of the nominal inside the reconstructed mask, in [0, 1].
    """

    sole_mask: NDArray[np.bool_]
    reconstructed_mask: NDArray[np.bool_]
    nominal_mask: NDArray[np.bool_]
    burr_mask: NDArray[np.bool_]
    poa: float


def _rotvec(R: NDArray[np.float64], quat: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation vector of a 3x3 rotation [rad] (MuJoCo's C conversion: this runs every step)."""
    mujoco.mju_mat2Quat(quat, R.ravel())
    v = quat[1:]
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        return np.zeros(3)
    return (2.0 * math.atan2(n, quat[0]) / n) * v


class SoleDeburrEnv(gym.Env):
    __doc__ = __doc__

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        perception: str = "oracle",
        action_mode: str = "orientation",
        outline: str | FilePath | NDArray | None = None,
        lighting: Lighting | str | None = None,
        render_mode: str | None = None,
        workpiece_config: WorkpieceConfig | None = None,
        max_residual_deg: float = 15.0,
        max_offset_mm: float = 2.0,
        control_hz: float = 50.0,
        cutting_speed_mm_s: float = 20.0,
        reward_scale: float = 0.01,
        gouge_weight: float = 1.0,
        action_cost: float = 0.01,
        planner_config: PlannerConfig | None = None,
        ik_config: IKConfig | None = None,
        cutting_config: CuttingConfig | None = None,
        image_obs: str | None = None,
        image_size: tuple[int, int] = (160, 120),
        planner=None,
    ) -> None:
        if perception not in ("oracle", "pipeline"):
            raise ConfigError(f"perception must be 'oracle' or 'pipeline', got {perception!r}")
        if action_mode not in ("orientation", "orientation+offset"):
            raise ConfigError(f"action_mode must be 'orientation' or 'orientation+offset', got {action_mode!r}")
        if image_obs not in (None, "wrist_cam", "overview"):
            raise ConfigError(f"image_obs must be None, 'wrist_cam' or 'overview', got {image_obs!r}")
        if not (len(image_size) == 2 and all(isinstance(v, int) and 16 <= v <= 640 for v in image_size)):
            raise ConfigError(f"image_size must be (width, height) in [16, 640] px, got {image_size!r}")
        if render_mode not in (None, "rgb_array"):
            raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if isinstance(lighting, str):
            if lighting not in LEVEL_GAIN:
                raise ConfigError(f"lighting {lighting!r} is not one of {sorted(LEVEL_GAIN)}")
            lighting = Lighting(lighting)  # type: ignore[arg-type]
        for name, v, lo, hi in (("max_residual_deg", max_residual_deg, 0.0, 90.0),
                                ("max_offset_mm", max_offset_mm, 0.0, 10.0),
                                ("control_hz", control_hz, 10.0, PHYSICS_HZ),
                                ("cutting_speed_mm_s", cutting_speed_mm_s, 1.0, 200.0),
                                ("reward_scale", reward_scale, 0.0, 1e3), ("gouge_weight", gouge_weight, 0.0, 1e3),
                                ("action_cost", action_cost, 0.0, 1e3)):
            if not (isinstance(v, (int, float)) and math.isfinite(v) and lo <= v <= hi):
                raise ConfigError(f"{name}={v!r} must be a finite number in [{lo}, {hi}]")
        n_sub = PHYSICS_HZ / control_hz
        if abs(n_sub - round(n_sub)) > 1e-9:
            raise ConfigError(f"control_hz={control_hz} must divide the {PHYSICS_HZ:.0f} Hz physics rate")
        self.perception_mode = perception
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.outline = outline
        self.lighting = lighting
        self.workpiece_config = workpiece_config or WorkpieceConfig()
        self.max_residual = math.radians(max_residual_deg)
        self.max_offset = max_offset_mm * 1e-3
        self.dt = 1.0 / control_hz
        self.n_substeps = int(round(n_sub))
        self.reward_scale, self.gouge_weight, self.action_cost = reward_scale, gouge_weight, action_cost
        base = planner_config or PlannerConfig()
        self.scene = Scene()
        self.model, self.data = self.scene.model, self.scene.data
        self.planner_config = replace(base, dt=self.dt, cutting_speed_mm_s=cutting_speed_mm_s,
                                      yaw_window_rad=base.yaw_window_rad or self._yaw_window())
        self.cutting_config = cutting_config or CuttingConfig()
        if abs(self.model.opt.timestep - 1.0 / PHYSICS_HZ) > 1e-12:
            raise ConfigError(f"the cell model's timestep is {self.model.opt.timestep}, expected {1 / PHYSICS_HZ}")
        self.ik = IKController(self.model, ik_config)
        self._kp = self.model.actuator_gainprm[:, 0].copy()
        self._kv = -self.model.actuator_biasprm[:, 2].copy()
        self._tcp_site = self.model.site("tcp").id
        if planner is None:
            planner = OraclePlanner() if perception == "oracle" else PipelinePlanner()
        elif not callable(getattr(planner, "plan", None)):
            raise ConfigError(f"planner must have a plan(context) method, got {type(planner).__name__}")
        self.planner = planner

        n_act = 3 if action_mode == "orientation" else 4
        self.action_space = gym.spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        state = gym.spaces.Box(-np.inf, np.inf, (26 + n_act,), np.float32)
        self.image_obs, self.image_size = image_obs, tuple(image_size)
        if image_obs is None:
            self.observation_space = state
        else:
            w, h = self.image_size
            self.observation_space = gym.spaces.Dict(
                {"state": state, "image": gym.spaces.Box(0, 255, (h, w, 3), np.uint8)})
        self._obs = np.zeros(26 + n_act, np.float32)
        self._quat = np.zeros(4)
        self.path: Path | None = None
        self.workpiece: Workpiece | None = None

    # -- episode set-up -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        t0 = perf_counter()
        episode_seed = int(self.np_random.integers(0, 2**31 - 1))
        rng = np.random.default_rng([episode_seed, 0x5E7])
        sc = self.scene
        options = dict(options or {})
        unknown = set(options) - {"workpiece_config", "lighting"}
        if unknown:
            raise ConfigError(f"unknown reset options {sorted(unknown)}; valid: 'workpiece_config', 'lighting'")
        wcfg = options.get("workpiece_config", self.workpiece_config)
        if not isinstance(wcfg, WorkpieceConfig):
            raise ConfigError(f"options['workpiece_config'] must be a WorkpieceConfig, got {type(wcfg).__name__}")
        fixed_light = options.get("lighting", self.lighting)
        if isinstance(fixed_light, str):
            fixed_light = Lighting(fixed_light)  # type: ignore[arg-type]
        wp = make_workpiece(episode_seed, wcfg, outline=self.outline)
        layout = sc.config.layout
        placement = sample_placement(wp, rng, centre=layout.plate_centre, plate_z=sc.plate_z,
                                     intrinsics=sc.config.intrinsics, T_world_cam=sc.T_world_cam_home)
        lighting = fixed_light or Lighting(str(rng.choice(list(LEVEL_GAIN))), float(rng.uniform(0.85, 1.2)))
        sc.set_lighting(lighting)
        sc.set_background(str(rng.choice(BACKGROUNDS)))
        sc.set_workpiece(wp, placement)
        sc.reset_robot()
        self.workpiece, self.placement, self.episode_seed = wp, placement, episode_seed
        self._T_world_sole = sc.T_world_sole
        for name in ("truth", "perception"):
            self.__dict__.pop(name, None)

        self._z_top = sc.plate_z + wp.thickness_mm * 1e-3
        self._z_cut = sc.plate_z + wp.parting_z_mm * 1e-3
        ring_outer = layout.clamp_major_radius + layout.clamp_minor_radius
        centres = sc.clamp_centres_mm * 1e-3
        T = self._T_world_sole
        self._true_keep_out = clamp_keep_out((np.c_[centres, np.zeros(4)] @ T[:3, :3].T + T[:3, 3])[:, :2],
                                             ring_outer)
        T_tcp = self._tcp_pose()
        context = PlanningContext(sc, wp, T, self._true_keep_out, self._z_top, self._z_cut, T_tcp,
                                  self.planner_config, rng)
        result = self.planner.plan(context)
        self.path = path = result.path
        if result.perception is not None:
            self.__dict__["perception"] = result.perception
        self.home_image = result.home_image
        # Residuals act in the burr frame: keep each target relative to its frame.
        F_inv = np.linalg.inv(path.T_base_burr)
        self._T_burr_tcp = F_inv @ path.T_base_tcp
        self._curvature = self._path_curvature(path)
        self.cutting = CuttingModel(wp, self.cutting_config)
        self._slab_top = (wp.parting_z_mm + 0.5 * max((b.thickness_mm for b in wp.burrs), default=0.0) + 1.0) * 1e-3
        start = self.cutting.scores()
        self._scored_mm2 = start.scored_burr_mm2
        self._removed_mm2, self._gouge_mm2 = start.removed_mm2, start.gouge_mm2
        self._k = 0
        self._q_prev = self.data.qpos[:6].copy()
        self._action = np.zeros(self.action_space.shape, np.float64)
        self._target = T_tcp
        self._err_mm: list[float] = []
        self._err_deg: list[float] = []
        self._failure = ""
        self._warnings0 = int(self.data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number)
        self.reset_seconds = perf_counter() - t0
        info = {"episode_seed": episode_seed, "path_steps": len(path), "reset_seconds": self.reset_seconds}
        return self._full_observation(self._observation()), info

    @cached_property
    def truth(self) -> EpisodeMasks:
        """The home view's masks from the simulator (computed on first access)."""
        sc, wp = self.scene, self.workpiece
        centres = sc.clamp_centres_mm if sc.clamps_visible else None
        t = image_truth(wp, self._T_world_sole, sc.T_world_cam_home, sc.config.intrinsics,
                        clamp_centres_mm=centres, layout=sc.config.layout)
        return EpisodeMasks(t.visible_sole, t.sole, t.nominal, t.burrs, 1.0)

    @cached_property
    def perception(self) -> EpisodeMasks:
        """What the perception stages produced; in ``"oracle"`` mode, the truth."""
        return self.truth

    @staticmethod
    def _path_curvature(path: Path) -> NDArray[np.float64]:
        """Signed curvature [1/m] at each sample, positive where the clockwise path turns right (convex)."""
        kappa = np.zeros(len(path))
        if len(path) > 1:
            t = path.T_base_burr[:, :2, 0]
            turn = t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]
            ds = np.linalg.norm(np.diff(path.T_base_burr[:, :2, 3], axis=0), axis=1)
            kappa[:-1] = np.where(ds > 1e-6, -turn / np.maximum(ds, 1e-6), 0.0)
        return kappa

    def _yaw_window(self, margin: float = 0.6) -> tuple[float, float]:
        """Tool yaw range [rad] from home that joint 6 can follow: with the tool pointing down, J6 turns
        against the tool's yaw, so its limits and home angle bound the yaw (``margin`` for the other joints)."""
        m = self.model
        j6 = m.joint("joint_6").id
        lo, hi = m.jnt_range[j6]
        home = m.key("home").qpos[m.jnt_qposadr[j6]]
        return float(home - hi + margin), float(home - lo - margin)

    def _tcp_pose(self) -> NDArray[np.float64]:
        T = np.eye(4)
        T[:3, :3] = self.data.site_xmat[self._tcp_site].reshape(3, 3)
        T[:3, 3] = self.data.site_xpos[self._tcp_site]
        return T

    # -- stepping ---------------------------------------------------------------------------
    def _check_action(self, action) -> NDArray[np.float64]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ActionError(f"action must have shape {self.action_space.shape} for action_mode="
                              f"{self.action_mode!r}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ActionError(f"action contains NaN or inf: {a}; MuJoCo would silently zero such controls")
        return np.clip(a, -1.0, 1.0)

    def _target_pose(self, k: int, a: NDArray[np.float64]) -> NDArray[np.float64]:
        F = self.path.T_base_burr[k]
        rel = self._T_burr_tcp[k].copy()
        if np.any(a[:3]):
            rel[:3, :3] = Rotation.from_rotvec(a[:3] * self.max_residual).as_matrix() @ rel[:3, :3]
        if len(a) == 4:
            rel[1, 3] += a[3] * self.max_offset  # along the burr frame's outward normal
        return F @ rel

    def step(self, action):
        if self.path is None:
            raise ConfigError("call reset() before step()")
        a = self._check_action(action)
        k = min(self._k, len(self.path) - 1)
        target = self._target_pose(k, a) if len(self.path) else self._target
        info: dict = {"failure": ""}
        m, d = self.model, self.data
        try:
            q_target = self.ik.solve(d.qpos, target, self.dt)[:6]
        except IKFailure as exc:
            self._failure = "ik"
            info["failure_message"] = str(exc)
            q_target = self._q_prev
            self.ik.velocity[:] = 0.0
        # Feed-forwards: gravity (the servo's steady droop) and the damping term's lag at the IK velocity,
        # since a position servo pushes kp (ctrl - q) - kv qdot.
        bias = d.qfrc_bias[:6] / self._kp + self._kv / self._kp * self.ik.velocity[:6]
        for i in range(self.n_substeps):
            d.ctrl[:6] = self._q_prev + (i + 1) / self.n_substeps * (q_target - self._q_prev) + bias
            mujoco.mj_step(m, d)
        self._q_prev = q_target
        if not np.all(np.isfinite(d.qpos)) or d.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > self._warnings0:
            self._failure = self._failure or "physics"
        segment = int(self.path.segment[k]) if len(self.path) else 0
        cutting_now = segment in (CUT, CROSS)
        if not cutting_now and k > 0 and self.path.segment[k - 1] in (CUT, CROSS):
            self.cutting.lift()
        tip, heel = self.scene.blade_edge_sole()
        if min(tip[2], heel[2]) > self._slab_top:
            self.cutting.lift()  # the whole edge is above every burr slab: nothing to sweep
            delta = _NO_CUT
        else:
            delta = self.cutting.step(tip, heel)
        self._removed_mm2 += delta.removed_mm2
        self._gouge_mm2 += delta.gouge_mm2
        T_now = self._tcp_pose()
        e_pos = (target[:3, 3] - T_now[:3, 3]) * 1e3
        e_rot = _rotvec(T_now[:3, :3].T @ target[:3, :3], self._quat)
        if segment == CUT:
            self._err_mm.append(float(np.linalg.norm(e_pos)))
            self._err_deg.append(float(np.degrees(np.linalg.norm(e_rot))))
        self._action = a
        self._target = target
        self._k += 1
        r_removed = self.reward_scale * delta.removed_mm2
        r_gouge = -self.reward_scale * self.gouge_weight * delta.gouge_mm2
        r_action = -self.action_cost * float(a @ a)
        reward = r_removed + r_gouge + r_action
        info.update({"reward_removed": r_removed, "reward_gouge": r_gouge, "reward_action": r_action,
                     "removed_mm2": delta.removed_mm2, "gouge_mm2": delta.gouge_mm2, "cutting": delta.cutting,
                     "segment": segment, "tracking_error_mm_now": float(np.linalg.norm(e_pos))})
        terminated = self._k >= len(self.path) and not self._failure
        truncated = bool(self._failure)
        if terminated or truncated:
            info.update(self.episode_scores())
        obs = self._full_observation(self._observation(e_pos, e_rot, delta.cutting))
        return obs, float(reward), bool(terminated), truncated, info

    # -- observation, scores, rendering -----------------------------------------------------
    def _full_observation(self, state: NDArray[np.float32]):
        """The state vector, with the camera image when ``image_obs`` is set."""
        if self.image_obs is None:
            return state
        import cv2

        if self.image_obs == "overview":
            mujoco.mj_camlight(self.model, self.data)
        self.scene.hide_burr_chunks(self.cutting.chunk_removed())
        img = cv2.resize(self.scene.render(self.image_obs), self.image_size, interpolation=cv2.INTER_AREA)
        return {"state": state, "image": img}

    def _observation(self, e_pos=None, e_rot=None, cutting: bool = False) -> NDArray[np.float32]:
        o = self._obs
        o[:] = 0.0
        path = self.path
        if len(path) == 0:
            o[25] = 1.0
            return o.copy()
        T_now = self._tcp_pose()
        R_T = T_now[:3, :3].T
        k = min(self._k, len(path) - 1)
        idx = np.minimum(k + np.array(LOOKAHEAD) - 1, len(path) - 1)
        rel = (path.T_base_tcp[idx, :3, 3] - T_now[:3, 3]) @ R_T.T
        o[0:12] = (rel * 100.0).ravel()
        if e_pos is not None:
            o[12:15] = R_T @ e_pos
            o[15:18] = e_rot
        o[18:21] = R_T @ path.T_base_burr[k, :3, 1]
        o[21] = self._curvature[k] * 0.01
        o[22:25] = self._action[:3]
        o[25] = self._k / len(path)
        o[26] = float(cutting)
        o[27] = self._removed_mm2 / self._scored_mm2 if self._scored_mm2 > 0 else 1.0
        o[28] = self._gouge_mm2 * 0.01
        if len(self._action) == 4:
            o[29] = self._action[3]
        return o.copy()

    def path_errors_mm(self) -> NDArray[np.float64]:
        """In-plane distance [mm] to the true outline of each planned cut point that lies along a true burr root."""
        pts = self.path.cut_points_m
        if len(pts) == 0 or not self.workpiece.burrs:
            return np.zeros(0)
        T = self._T_world_sole
        sole_mm = ((pts - T[:3, 3]) @ T[:3, :3])[:, :2] * 1e3
        dense = resample_closed(self.workpiece.nominal_mm, 20_000)
        d, i = cKDTree(dense).query(sole_mm)
        perimeter = float(arclength_mm(self.workpiece.nominal_mm)[-1])
        s = i * perimeter / len(dense)
        on_root = np.zeros(len(s), bool)
        for b in self.workpiece.burrs:
            on_root |= np.mod(s - b.s0_mm, perimeter) <= b.s1_mm - b.s0_mm
        return d[on_root]

    def clamp_free_burrs(self) -> NDArray[np.bool_]:
        """``(n_burrs,)``: burrs whose whole root lies outside every clamp's keep-out circle (truth)."""
        from deburr_env.geometry.burrs import points_on_outline

        wp, T = self.workpiece, self._T_world_sole
        free = np.ones(len(wp.burrs), bool)
        for k, b in enumerate(wp.burrs):
            p, _ = points_on_outline(wp.nominal_mm, np.linspace(b.s0_mm, b.s1_mm, 50))
            xy = (np.c_[p * 1e-3, np.zeros(len(p))] @ T[:3, :3].T + T[:3, 3])[:, :2]
            for x, y, r in self._true_keep_out:
                free[k] &= bool(np.all(np.hypot(xy[:, 0] - x, xy[:, 1] - y) > r))
        return free

    def episode_scores(self) -> dict:
        """End-of-episode scores (see the class docstring)."""
        sc = self.cutting.scores()
        pe = self.path_errors_mm()
        free = self.clamp_free_burrs()
        free_mm2 = float(sc.per_burr_mm2[free].sum())
        return {
            "removed_burr_fraction": sc.removed_fraction, "removed_burr_mm2": sc.removed_mm2,
            "burr_mm2": sc.scored_burr_mm2, "gouge_mm2": sc.gouge_mm2,
            "clamp_free_burr_mm2": free_mm2,
            "removed_clamp_free_fraction": float(sc.per_burr_removed_mm2[free].sum() / free_mm2) if free_mm2 else 1.0,
            "path_error_mm": float(pe.mean()) if len(pe) else 0.0,
            "path_error_max_mm": float(pe.max()) if len(pe) else 0.0,
            "tracking_error_mm": float(np.mean(self._err_mm)) if self._err_mm else 0.0,
            "tracking_error_max_mm": float(np.max(self._err_mm)) if self._err_mm else 0.0,
            "tracking_error_deg": float(np.mean(self._err_deg)) if self._err_deg else 0.0,
            "poa": self.perception.poa, "failure": self._failure, "episode_seed": self.episode_seed,
        }

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        self.scene.hide_burr_chunks(self.cutting.chunk_removed())
        mujoco.mj_camlight(self.model, self.data)
        return self.scene.render("overview").copy()

    def close(self) -> None:
        self.scene.close()
