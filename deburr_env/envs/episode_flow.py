"""The episode's flow: draw the sole, place and clamp it, plan and check the path, and the passes.

This is the task side of :class:`~deburr_env.envs.sole_deburr.SoleDeburrEnv` (as dm_control keeps
its Task apart from the Physics): what happens between one reset and the next, above the control
step. The env mixes it in; it reads the env's scene, driver, planner, path checker and settings,
and keeps the episode's state on it, under the names the env's step and scores read:

- ``workpiece``, ``episode_seed``, ``cell_errors``, ``placement``, ``home_image``;
- ``_T_world_sole`` (the sole's clamped pose), ``_true_keep_out`` (the clamps' keep-out circles
  [m, world]), ``_z_top``, ``_z_cut`` and ``_believed_z_cut`` [m, world];
- ``path_check``, ``path_replans``, ``path_retimes``, ``path_planned_steps``;
- the passes: ``_pass``, ``_n_passes``, ``_passes`` (what each finished pass removed),
  ``_pass_poses`` (pose, keep-out and path of each) and ``_views`` (each home view's perception,
  workpiece, pose and clamp centres).

The order of the draws is the episode's contract (one seed, one episode, bit for bit): the sole,
then the cell's errors from their own stream, then each placement from the episode's generator.
"""

from __future__ import annotations

from dataclasses import replace
from time import perf_counter

from deburr_env.control.path_check import PathCheck
from deburr_env.control.retime import retime_path
from deburr_env.envs.arguments import checked_lighting
from deburr_env.envs.observation import path_curvature
from deburr_env.exceptions import ConfigError, DeburrError
from deburr_env.geometry.workpiece import Workpiece, WorkpieceConfig, make_workpiece
from deburr_env.perception.pipeline import StageMasks
from deburr_env.planning.planners import PlanningContext, PlanResult
from deburr_env.planning.targets import clamp_keep_out
from deburr_env.planning.toolpath import ToolPath
from deburr_env.sim.cell_errors import UNCERTAINTY_LEVELS, belief_map, believed_camera, draw_episode_errors
from deburr_env.sim.cutting import CuttingModel
from deburr_env.sim.episode import draw_cell, show_cell
from deburr_env.sim.lighting import Lighting
from deburr_env.sim.reclamp import burr_under_clamps_mm2, reclamp_centres_mm, remaining_burrs, shifted_placement
from deburr_env.sim.scoring import clamp_free_burrs, episode_scores, path_errors_mm
from deburr_env.sim.truth import image_truth

import numpy as np
from numpy.typing import NDArray

__all__ = ["WORKPIECE_TOLERANCE", "EpisodeFlow"]

#: Extra keep-out room tried, in turn, when the tool of a planned path touches a clamp [m].
_KEEP_OUT_STEPS_M = (0.0, 0.002, 0.004, 0.007, 0.010)
#: New placements tried when no keep-out step gives a path that passes the check.
_MAX_REDRAWS = 4
#: Times a path that needs too fast a joint is slowed down (each pass slows where the last one still was too fast).
_MAX_RETIMES = 3
_UNCHECKED = PathCheck(True, "", -1, (), 0.0, float("inf"), 0)
#: How far the sole may move from where it was clamped before the run ends with ``failure="workpiece"``
#: ([m], [rad]): nothing in the cell moves a clamped sole, so any motion is a clamp slipping (or a
#: script moving the body), and the path planned on the old pose no longer fits.
WORKPIECE_TOLERANCE = (0.5e-3, np.radians(0.5))


class EpisodeFlow:
    """Set-up and passes of one episode, mixed into ``SoleDeburrEnv`` (see the module docstring)."""

    def _start_episode(self, options: dict | None) -> tuple[ToolPath, NDArray[np.float64]]:
        """Draw this episode's sole and cell, place and plan it; the first path and the TCP's start pose."""
        episode_seed = int(self.np_random.integers(0, 2**31 - 1))
        rng = np.random.default_rng([episode_seed, 0x5E7])
        if options is not None and not isinstance(options, dict):
            raise ConfigError(f"options must be a dict or None, got {type(options).__name__}")
        options = dict(options or {})
        unknown = set(options) - {"workpiece_config", "lighting"}
        if unknown:
            raise ConfigError(f"unknown reset options {sorted(unknown)}; valid: 'workpiece_config', 'lighting'")
        wcfg = options.get("workpiece_config", self.workpiece_config)
        if not isinstance(wcfg, WorkpieceConfig):
            raise ConfigError(f"options['workpiece_config'] must be a WorkpieceConfig, got {type(wcfg).__name__}")
        fixed_light = checked_lighting("options['lighting']", options.get("lighting", self.lighting))
        wp = make_workpiece(episode_seed, wcfg, outline=self.outline)
        self.workpiece, self.episode_seed = wp, episode_seed
        # The cell's errors come from their own stream: "none" leaves every other draw as it was. In a fixed
        # cell (``cell``), its calibration, fixture and tool errors hold for every sole; the sole's own vary.
        self.cell_errors = draw_episode_errors(self.uncertainty, np.random.default_rng([episode_seed, 0xCE11]),
                                               self.cell)
        self.scene.set_blade_error(self.cell_errors.tcp_offset_m, self.cell_errors.tcp_tilt)
        self._truth = self._perception = None
        result, T_tcp = self._place_and_plan(wp, rng, fixed_light)
        path = result.path
        self._perception = result.perception
        self.home_image = result.home_image
        self._follow(path)
        self.cutting = CuttingModel(wp, self.cutting_config)
        self._slab_top = (wp.parting_z_mm + 0.5 * max((b.thickness_mm for b in wp.burrs), default=0.0) + 1.0) * 1e-3
        start = self.cutting.scores()
        self._scored_mm2 = start.scored_burr_mm2
        self._removed_mm2, self._gouge_mm2 = start.removed_mm2, start.gouge_mm2
        self._k = self._steps = 0
        self._rng = rng
        # Pass bookkeeping: the sole's pose, keep-out and plan of each pass, what each removed.
        self._pass = 0
        self._n_passes = 2 if self.reclamp is not None and self.scene.clamps_visible and not \
            clamp_free_burrs(wp, self._T_world_sole, self._true_keep_out).all() else 1
        self._passes: list[dict] = []
        self._pass_poses = [(self._T_world_sole, self._true_keep_out, path)]
        self._views = [(self._perception, wp, self._T_world_sole, self.scene.clamp_centres_mm.copy())]
        return path, T_tcp

    def _follow(self, path: ToolPath) -> None:
        """Take ``path`` as the one the arm tracks: residuals act in the burr frame, so keep each target
        relative to its frame."""
        self._T_burr_tcp = np.linalg.inv(path.T_base_burr) @ path.T_base_tcp
        self._curvature = path_curvature(path)

    def _place_and_plan(self, wp: Workpiece, rng: np.random.Generator, lighting: Lighting | None):
        """Draw the cell, plan, and check the path (:func:`~deburr_env.control.path_check.check_path`).

        A path whose tool touches a clamp is planned again with the keep-out zones widened by
        :data:`_KEEP_OUT_STEPS_M`; a path that still fails (or fails for reach or joint limits)
        gets a new placement, drawn from the episode's generator (so the episode stays
        deterministic), up to :data:`_MAX_REDRAWS` times; when none passes, the last path runs
        (the physics then reports its failure). ``self.path_replans`` counts the plans made beyond
        the first.
        """
        sc = self.scene
        plans = 0
        self.path_retimes = 0
        self.path_planned_steps = 0
        for _ in range(_MAX_REDRAWS + 1):
            draw = draw_cell(wp, rng, T_world_cam=sc.T_world_cam_home, layout=sc.config.layout, look=self.look,
                             intrinsics=sc.config.intrinsics, lighting=lighting)
            show_cell(sc, draw)
            sc.reset_robot()
            self.placement = draw.placement
            self._T_world_sole = sc.T_world_sole
            self._z_top = sc.plate_z + wp.thickness_mm * 1e-3
            self._z_cut = sc.plate_z + wp.parting_z_mm * 1e-3
            self._true_keep_out = self._clamps_keep_out()
            T_tcp = self.driver.tcp_pose()
            result, done, plans = self._plan_checked(wp, rng, T_tcp, plans)
            if done:
                return result, T_tcp
        # No retry helped (a planner that keeps out of nothing, say): the last path runs, and the physics
        # reports what the check foresaw; info["path_check"] names it.
        return result, T_tcp

    def _clamps_keep_out(self) -> tuple[tuple[float, float, float], ...]:
        """The true keep-out circles ``(x, y, r)`` [m, world] of the scene's clamps at the sole's current pose."""
        sc, T = self.scene, self._T_world_sole
        layout = sc.config.layout
        xy = (np.c_[sc.clamp_centres_mm * 1e-3, np.zeros(4)] @ T[:3, :3].T + T[:3, 3])[:, :2]
        return clamp_keep_out(xy, layout.clamp_major_radius + layout.clamp_minor_radius)

    def _plan_checked(self, wp: Workpiece, rng: np.random.Generator, T_tcp: NDArray[np.float64], plans: int
                      ) -> tuple[PlanResult, bool, int]:
        """Plan at the sole's current pose, widening the keep-out zones while the tool touches a clamp.

        Returns the last plan, whether it passed the check (or needs none), and the plans made so far.
        """
        sc = self.scene
        belief = self._belief(wp)
        self._believed_z_cut = belief["z_cut"]
        for i, margin in enumerate(_KEEP_OUT_STEPS_M):
            context = PlanningContext(sc, wp, self._T_world_sole, self._true_keep_out, T_base_tcp_start=T_tcp,
                                      config=self.planner_config, rng=rng, keep_out_margin_m=margin,
                                      same_view=i > 0 and not self.replan_looks_again, side_wall=self.side_wall,
                                      refiner_box=self.refiner_box, fit_rings=self.fit_rings,
                                      **belief)
            result = self.planner.plan(context)
            plans += 1
            if not isinstance(result, PlanResult) or not isinstance(result.path, ToolPath):
                raise ConfigError(f"planner {type(self.planner).__name__}.plan() must return a PlanResult "
                                  f"holding a ToolPath, got {type(result).__name__}")
            if abs(result.path.dt - self.dt) > 1e-12:
                raise ConfigError(f"the planner's path is sampled every {result.path.dt} s, the env steps "
                                  f"every {self.dt} s")
            self.path_replans = plans - 1
            if not self.check_paths:
                self.path_check = _UNCHECKED
                self.path_planned_steps = len(result.path)
                return result, True, plans
            result = self._retimed(result)
            if self.path_check.ok:
                return result, True, plans
            if self.path_check.reason != "collision":
                break  # wider keep-out zones do not bring a target into reach
        return result, False, plans

    def _retimed(self, result: PlanResult) -> PlanResult:
        """Check the planned path; where its joints would move or speed up too fast, slow it down there, check again."""
        path = result.path
        self.path_check = check = self.path_checker.check(path)
        self.path_retimes = 0
        self.path_planned_steps = len(path)
        checker = self.path_checker
        for _ in range(_MAX_RETIMES):
            if check.reason not in ("speed", "acceleration"):
                break
            slower = retime_path(path, check.q, self.model.key("home").qpos, checker.kinematics,
                                 checker.speed_limits_rad_s, checker.accel_limits_rad_s2)
            if slower is path:
                break  # no parameterisation within the limits: the check's verdict stands
            path = slower
            self.path_check = check = self.path_checker.check(path)
            self.path_retimes += 1
        return result if path is result.path else replace(result, path=path)

    def _pass_record(self) -> dict:
        """What the pass running now removed and gouged so far [mm²], and its steps."""
        done = self._passes
        return {"removed_mm2": self._removed_mm2 - sum(p["removed_mm2"] for p in done),
                "gouge_mm2": self._gouge_mm2 - sum(p["gouge_mm2"] for p in done),
                "steps": self._steps - sum(p["steps"] for p in done)}

    def _second_clamping(self) -> bool:
        """Release the sole, clamp it where no burr is left, look again, plan the rest (:mod:`~deburr_env.sim.reclamp`).

        Returns False (the episode ends) when less than ``reclamp.min_left_mm2`` is left under the clamps, or
        when the planner refuses the second look with one of the package's errors (``info["reclamp_error"]``).
        """
        t0 = perf_counter()
        wp, sc, cfg = self.workpiece, self.scene, self.reclamp
        record = self._pass_record()
        self._passes.append(record)
        record["burr_left_under_clamps_mm2"] = burr_under_clamps_mm2(wp, self.cutting, self._T_world_sole,
                                                                     self._true_keep_out)
        if record["burr_left_under_clamps_mm2"] < cfg.min_left_mm2:
            return False
        left = replace(wp, burrs=remaining_burrs(wp, self.cutting))
        centres = reclamp_centres_mm(wp, self.cutting, sc.config.layout)
        placement = shifted_placement(self.placement, np.random.default_rng([self.episode_seed, 0x2EC1]), cfg)
        sc.move_workpiece(placement, centres)
        sc.hide_burr_chunks(self.cutting.chunk_removed())
        sc.reset_robot()  # the arm's retreat home is not simulated: nothing cuts on the way
        self.driver.reset()
        self.cutting.lift()
        self.placement = placement
        self._T_world_sole = T = sc.T_world_sole
        self._true_keep_out = self._clamps_keep_out()
        T_tcp = self.driver.tcp_pose()
        try:
            result, _, _ = self._plan_checked(left, self._rng, T_tcp, 0)
        except DeburrError as exc:  # the second look found nothing to plan on: the episode ends after one pass
            record["reclamp_error"] = f"{type(exc).__name__}: {exc}"
            return False
        self._pass += 1
        self.path = path = result.path
        self._perception, self._truth = result.perception, None
        self.home_image = result.home_image
        self._views.append((result.perception, left, T, centres.copy()))
        self._pass_poses.append((T, self._true_keep_out, path))
        self._follow(path)
        self._k = 0
        self._target = T_tcp
        if self._memory is not None:
            self._memory.reset(path)
        record["burr_under_new_clamps_mm2"] = burr_under_clamps_mm2(wp, self.cutting, T, self._true_keep_out)
        record["shift_mm"] = float(1e3 * np.linalg.norm(T[:2, 3] - self._pass_poses[0][0][:2, 3]))
        record["reclamp_seconds"] = perf_counter() - t0
        if self.base_policy is not None:
            self.base_policy.on_reset(self)  # a new path
        return True

    def _belief(self, wp: Workpiece) -> dict:
        """What the cell believes at this placement (:class:`PlanningContext` fields): heights, calibration, CAD.

        With no errors, the truth (and ``seen`` None, so the planners take their exact paths).
        """
        e, sc = self.cell_errors, self.scene
        if e is None or self.uncertainty == UNCERTAINTY_LEVELS["none"]:
            return {"z_top": self._z_top, "z_cut": self._z_cut}
        plate = sc.plate_z - e.plate_dz_m
        thickness_cad = wp.thickness_mm * 1e-3 - e.sole_dz_m
        parting_cad = wp.parting_z_mm * 1e-3 * thickness_cad / (wp.thickness_mm * 1e-3)
        T_cam, intr = believed_camera(e, sc.T_world_cam_home, sc.config.intrinsics)
        return {"z_top": plate + thickness_cad, "z_cut": plate + parting_cad, "T_world_cam": T_cam,
                "intrinsics": intr, "plate_z": plate, "cad_mm": wp.nominal_mm / e.outline_scale,
                "seen": belief_map(e, sc.T_world_cam_home, sc.config.intrinsics)}

    @property
    def robot_cell(self):
        """The simulated cell as a robot program declares it (:class:`~deburr_env.export.robot_cell.RobotCell`):
        the fixture frame at the plate's top centre, the calibrated TCP, the home configuration."""
        from deburr_env.export.robot_cell import RobotCell

        return RobotCell.from_model(self.model)

    @property
    def truth(self) -> StageMasks:
        """The current pass' home view's masks from the simulator (computed on first access in each pass)."""
        if self._truth is None:
            self._truth = self.truth_of_pass(self._pass)
        return self._truth

    @property
    def pass_index(self) -> int:
        """The pass running now: 0, then 1 after a second clamping."""
        return self._pass

    def perception_of_pass(self, i: int) -> StageMasks:
        """What the planner's perception produced at pass ``i``'s home view (the truth for oracles)."""
        view = self._views[i][0]
        return self.truth_of_pass(i) if view is None else view

    def truth_of_pass(self, i: int) -> StageMasks:
        """The simulator's masks of pass ``i``'s home view: at pass 1, the burr left and the clamps' new places."""
        _, wp, T_world_sole, centres = self._views[i]
        sc = self.scene
        t = image_truth(wp, T_world_sole, sc.T_world_cam_home, sc.config.intrinsics,
                        clamp_centres_mm=centres if sc.clamps_visible else None, layout=sc.config.layout)
        return StageMasks(t.visible_sole, t.clamps, t.sole, t.nominal, t.burrs, 1.0)

    @property
    def perception(self) -> StageMasks:
        """What the planner's perception produced; the truth when it used the truth (``"oracle"``)."""
        return self.truth if self._perception is None else self._perception

    def episode_scores(self) -> dict:
        """End-of-episode scores (:func:`~deburr_env.sim.scoring.episode_scores`) over every pass, each pass'
        removal and gouge, the POA and the failure.

        ``removed_clamp_free_fraction`` keeps the first clamping's keep-out zones (a diagnostic of planning
        without the fixture's loss).
        """
        errors = np.concatenate([path_errors_mm(path.cut_points_m, self.workpiece, T)
                                 for T, _, path in self._pass_poses])
        T0, keep_out0, _ = self._pass_poses[0]
        scores = episode_scores(self.cutting.scores(), self.workpiece, T0, keep_out0, np.zeros((0, 3)),
                                self._err_mm, self._err_deg, path_errors=errors)
        passes = self._passes + ([self._pass_record()] if len(self._passes) == self._pass else [])
        first, second = passes[0], passes[1] if len(passes) > 1 else {}
        left = first.get("burr_left_under_clamps_mm2")
        if left is None:
            left = burr_under_clamps_mm2(self.workpiece, self.cutting, T0, keep_out0)
        scores.update({"poa": self.perception_of_pass(0).poa, "failure": self.driver.failure,
                       "episode_seed": self.episode_seed, "passes": self._pass + 1,
                       "removed_pass1_mm2": first["removed_mm2"], "gouge_pass1_mm2": first["gouge_mm2"],
                       "removed_pass2_mm2": second.get("removed_mm2", 0.0),
                       "gouge_pass2_mm2": second.get("gouge_mm2", 0.0),
                       "steps_pass1": first["steps"], "steps_pass2": second.get("steps", 0),
                       "burr_left_under_clamps_mm2": left,
                       "burr_under_new_clamps_mm2": first.get("burr_under_new_clamps_mm2", 0.0),
                       "reclamp_shift_mm": first.get("shift_mm", 0.0),
                       "reclamp_seconds": first.get("reclamp_seconds", 0.0),
                       "reclamp_error": first.get("reclamp_error", ""),
                       "poa_pass2": self.perception_of_pass(1).poa if self._pass >= 1 else float("nan")})
        return scores

    def _workpiece_moved(self) -> bool:
        """Whether the sole left its clamped pose ``self._T_world_sole`` by more than :data:`WORKPIECE_TOLERANCE`."""
        d, b, T = self.scene.data, self.scene.workpiece_body, self._T_world_sole
        np.subtract(d.xpos[b], T[:3, 3], out=self._sole_dpos)
        np.subtract(d.xmat[b].reshape(3, 3), T[:3, :3], out=self._sole_drot)  # |dR|_max ~ the angle, small angles
        return bool(np.abs(self._sole_dpos).max() > WORKPIECE_TOLERANCE[0]
                    or np.abs(self._sole_drot).max() > WORKPIECE_TOLERANCE[1])
