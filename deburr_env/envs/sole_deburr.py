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
500 Hz physics; a material-removal model scores what the blade cut. When the
lap is done and burr is left under the ring clamps, the fixture clamps the sole
again elsewhere and a second pass looks, plans and cuts the rest (below).

## Action Space

``Box(-1, 1, (3,))`` for ``action_mode="orientation"``, ``(4,)`` for
``"orientation+offset"``, ``(5,)`` for ``"orientation+offset+height"``, and ``(3,)`` for
``"turn+offset+height"`` (rows 2, 3 and 4 below, in that order: the tilts left out), ``(1,)`` for
``"offset"`` (row 3 alone) and ``(2,)`` for ``"offset+height"`` (rows 3 and 4). Actions are
scaled and held for ``action_repeat`` control steps (1 by default; the reward is the sum over
them, and ``info["control_steps"]`` says how many ran). ``env.unwrapped.action_slot(name)`` gives
a component's place in the action (:data:`RESIDUAL_COMPONENTS`).

| Num | Action | Min | Max | Frame | Unit |
|-----|--------|-----|-----|-------|------|
| 0 | residual rotation about the burr tangent | -max_residual_deg | max_residual_deg | burr | deg |
| 1 | residual rotation about the burr normal | -max_residual_deg | max_residual_deg | burr | deg |
| 2 | residual rotation about z | -max_residual_deg | max_residual_deg | burr | deg |
| 3 | offset along the outward normal (with an offset only) | -max_offset_mm | max_offset_mm | burr | mm |
| 4 | offset along z, up (``"orientation+offset+height"`` only) | -max_height_mm | max_height_mm | burr | mm |

The residual the arm applies follows the action through a first-order filter,
``r ← r + (1 - exp(-dt/τ)) (a - r)`` with ``τ = residual_filter_s`` (0.25 s; 0 applies
each action as it is), and the residual rotation vector r acts as
``R_tcp = R_burr · Exp(r) · R_burr_tcp``. Why the filter: the TCP sits 166 mm from the
flange, so every change of the tool orientation moves the flange; step changes at 50 Hz
are more than the servos can follow (uniform ±3° per step: unfiltered, every episode
failed; τ = 0.1 s, 0.9 mm mean tracking error; τ = 0.25 s, 0.1 mm), and a real
controller would not pass them on either. Actions are clipped to [-1, 1]; NaN, inf or a
wrong shape raise ``ActionError`` and leave the state unchanged.

## Observation Space

``Box(-inf, inf, (42,))`` (``(43,)`` with the offset, ``(44,)`` with the height too), float32, in this order (with
``image_obs`` set, this vector is the ``"state"`` entry of a Dict beside the ``"image"``).
``env.unwrapped.observation_structure`` maps each block's name to its slice
(:data:`~deburr_env.envs.observation.OBSERVATION_STRUCTURE`):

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
| 22 | applied residual rotation, tangent (filtered action) | burr | - |
| 23 | applied residual rotation, normal (filtered action) | burr | - |
| 24 | applied residual rotation, z (filtered action) | burr | - |
| 25 | progress along the path, both passes (0.5 at the second clamping when there is one) | - | fraction |
| 26 | cutting now (1) or not (0) | - | - |
| 27 | removed burr so far | - | fraction |
| 28 | gouge so far | - | cm² |
| 29 | burr removed this step | - | cm² |
| 30 | gouge this step | - | cm² |
| 31 | segment is transit (one-hot, 31-35: :data:`~deburr_env.planning.toolpath.SEGMENT_NAMES`) | - | - |
| 32 | segment is approach | - | - |
| 33 | segment is cut | - | - |
| 34 | segment is exit | - | - |
| 35 | segment is cross (a cut across a burr, outward) | - | - |
| 36 | force on the tool, x (flange F/T sensor, weight removed) | flange | N |
| 37 | force on the tool, y | flange | N |
| 38 | force on the tool, z | flange | N |
| 39 | torque on the tool, x (about the sensor's origin) | flange | N·m |
| 40 | torque on the tool, y | flange | N·m |
| 41 | torque on the tool, z | flange | N·m |
| 42 | applied normal offset (filtered action; with an offset only) | burr | - |
| 43 | applied height offset (filtered action; ``"orientation+offset+height"`` only) | burr | - |

The F/T entries are what a 6-axis sensor between flange and tool reads, averaged over the
control step, with the tool's weight removed (:mod:`~deburr_env.sim.force_torque`): the
cutting force of the last step (about ``G_c t``, 1-2 N, in flash; ``nominal_factor`` times more
per volume in the sole body: :mod:`~deburr_env.sim.cutting_force`), the tool's inertia and
sensor noise (0.05 N, 0.003 N·m).

## Rewards

``reward = reward_removed + reward_progress + reward_gouge + reward_action + reward_failure``, each in
``info`` (:meth:`SoleDeburrEnv._get_rew` returns the reward and its terms):

- ``reward_removed = reward_scale * Δremoved_mm2``: scored burr area cut off this step. The
  main term, and what the benchmark scores; it comes a whole burr at once, when the kerf
  frees it. With ``removal_reward="kerf"`` it is paid as the kerf parts the burr from the sole
  body, column by column (``reward_scale * Δseparated_mm2``, :meth:`CuttingModel.separated_mm2
  <deburr_env.sim.cutting.CuttingModel.separated_mm2>`), at the step that earns it, not when the
  piece falls hundreds of steps later;
- ``reward_settle``: with ``"kerf"``, on the episode's last step,
  ``reward_scale * (removed_mm2 - separated_mm2)``: burr parted but never fallen is taken back, so
  the episode's removal pay is exactly the score's (0 otherwise).
- ``reward_progress = reward_scale * progress_weight * Δsevered_mm``: burr length along the
  outline that the kerf reaches for the first time this step (``CutDelta.severed_mm``). It
  pays while a burr is being cut, before it falls off; at the default 1 mm² per mm it is
  about a third of what the burr's removal then pays (burrs are 1-5 mm wide), so it guides
  without replacing the removal.
- ``reward_gouge = -reward_scale * gouge_weight * Δgouge_mm2``: nominal sole cut away, at par
  with removed burr (a sole gouged by 1 mm² is as bad as 1 mm² of burr left).
- ``reward_action = -action_cost * |a_t - a_{t-1}|²`` while the blade is in a cut (segments
  ``cut`` and ``cross``), 0 elsewhere: a steady correction, what a cell's errors call for, is
  free; jitter during a cut, which shakes the kerf, is not.
- ``reward_failure = -reward_scale * remaining_mm2`` on the step the arm fails (``info["failure"]``),
  0 otherwise: the burr still on the sole is forfeit. Without it, ending the episode early by a
  collision would spare an agent every gouge still to come, and failing would pay.

## Starting State

The seed draws the sole (``workpiece_config``, or the user ``outline``), its
placement (yaw uniform over the circle, offset within 8 cm, in view and in
reach), the lighting (level and exposure; unless ``lighting`` is given) and
the plate look; with ``look="workshop"`` (or a :class:`~deburr_env.sim.look.LookConfig`) also a
workshop look: sole colour and finish, shadows, light colour and exposure, clutter and the
camera's defocus, blur, vignetting and noise. The arm starts at the ``home`` keyframe. ``reset(options=...)``
may override ``"workpiece_config"`` and ``"lighting"`` for one episode.

A planned path is checked before it runs (``PathChecker``: reach, joint limits, joint
speeds and contacts of the arm or tool with the cell, on the closed-form joint path).
Where a joint would need more than 80 % of its speed limit, or accelerate faster than its
acceleration limit (the DRCF values the A0509's controller plans with), the path is
time-parameterised within them by TOPP-RA (``retime_path``: the same curve, never faster than
planned, so cuts keep the cutting speed wherever the joints allow; up to 3 passes); when the
tool would touch a clamp the path is planned again with wider keep-out zones (2, 4, 7, then
10 mm), and when it still fails the sole is placed again, from the same generator (5
placements at most; then the last path runs and fails in the physics). ``info["path_check"]``,
``info["path_replans"]`` and ``info["path_retimes"]`` say what happened
(``info["path_planned_steps"]``: the path's steps as planned, before any retiming);
``env.unwrapped.path_check`` holds the verdict.

## Second clamping

With ``reclamp`` on (the default), the episode plans two passes when a burr touches a ring
clamp's keep-out zone at reset (``info["passes_planned"]``). When the first lap is done and
more than ``ReclampConfig.min_left_mm2`` of burr is left under the clamps, the fixture releases
the sole and clamps it again where the burr left is not (the first clamping's rule, on the
burr left: :mod:`~deburr_env.sim.reclamp`); releasing shifts the sole by a Gaussian 1 mm per
axis and 0.5° in yaw (rms). The arm is put back at home (the retreat is not simulated; nothing
cuts), the planner gets a new context (the sole's new pose, the new clamps, and for oracles
only the burr left) and, with ``perception="pipeline"``, renders a new home image of the
partly deburred sole (cut burr is gone) and runs every stage again. The step on which this
happens carries ``info["new_pass"] = True``; its observation is the second path's first. The
cutting model keeps what was cut: it lives in the sole's frame. ``reclamp=False`` keeps one
pass, bit for bit the first pass of a two-pass episode. ``env.unwrapped.perception_of_pass(i)``
and ``truth_of_pass(i)`` give each home view's masks.

## Episode End

- Termination: the path is done (every planned burr cut and the tool lifted).
  The episode's length is the planned path's, so no time limit is registered.
- Truncation: a failure of the arm (``info["failure"]``): ``"ik"`` (the IK had no
  answer), ``"physics"`` (a non-finite state, any MuJoCo warning, a joint jump),
  ``"collision"`` (the arm or tool touched the plate, the table or a clamp) or
  ``"tracking"`` (the TCP ended a step more than ``max_tracking_error_mm`` from its
  target) or ``"workpiece"`` (the sole moved from where it was clamped by more than
  :data:`WORKPIECE_TOLERANCE`, 0.5 mm or 0.5 deg: a clamp slipping); or the env's own time limit
  ``max_steps``. (Gymnasium's
  ``max_episode_steps`` wraps the env in a ``TimeLimit`` that cannot add the
  scores: use ``max_steps`` to cut episodes short.)

Every episode end, of any kind, carries in ``info`` ``removed_burr_fraction``,
``removed_burr_mm2``, ``burr_mm2``, ``gouge_mm2``, ``path_error_mm`` (mean
in-plane distance of the planned cut points to the true outline; the roots
lie on it), ``path_error_max_mm``, ``tracking_error_mm`` (mean over cut
steps), ``tracking_error_max_mm``, ``tracking_error_deg``, ``poa``, and
``clamp_free_burr_mm2`` / ``removed_clamp_free_fraction``: the same score over
the burrs no clamp's keep-out zone of the first clamping touches (the tool cannot cut under
a ring), and ``failure`` (``""`` for a clean run). The removal and gouge are the episode's,
over both passes; each pass has its own: ``passes`` (1 or 2), ``removed_pass1_mm2``,
``removed_pass2_mm2``, ``gouge_pass1_mm2``, ``gouge_pass2_mm2``, ``steps_pass1``,
``steps_pass2``, ``burr_left_under_clamps_mm2`` (after the first lap, under the first
clamps), ``burr_under_new_clamps_mm2``, ``reclamp_shift_mm``, ``reclamp_seconds`` (the second
look and plan), ``reclamp_error`` (why the second look planned nothing, when the planner
refused it with one of the package's errors; the episode then ends after one pass) and
``poa_pass2``. Observations are always finite.

## Arguments

| Parameter | Type | Default | Description |
|-----------|------|---------|-------------|
| perception | str | ``"oracle"`` | ``"oracle"`` (truth) or ``"pipeline"`` (render, segment, reconstruct, match) |
| action_mode | str | ``"orientation"`` | ``"orientation"``, ``"orientation+offset"``, ``"orientation+offset+height"`` |
| outline | path, array or None | None | a user outline (CSV of x,y in mm, or an (N, 2) array in mm) |
| lighting | Lighting, str or None | None | fixed lighting (a level name or a Lighting); None draws it per seed |
| render_mode | str or None | None | ``"rgb_array"``: :meth:`render` returns the overview camera |
| workpiece_config | WorkpieceConfig or None | None | distributions of the procedural soles |
| max_residual_deg | float or 3 floats | 15.0 | bound of each residual rotation component (tangent, normal, z) [deg] |
| max_offset_mm | float | 2.0 | bound of the normal offset [mm] |
| max_height_mm | float or None | None | bound of the height offset [mm]; None: ``max_offset_mm`` |
| reward_scale | float | 0.01 | reward per mm² |
| gouge_weight | float | 1.0 | weight of gouge against removed burr |
| action_cost | float | 0.01 | weight of the squared change of action during cuts |
| progress_weight | float | 1.0 | reward per mm of burr severed, in mm² of removed burr |
| planner_config | PlannerConfig, dict or None | None | planner settings; control period and speed (below) |
| ik_config | IKConfig or None | None | mink IK settings |
| cutting_config | CuttingConfig or None | None | material-removal model settings |
| image_obs | str or None | None | ``"wrist_cam"`` or ``"overview"``: a Dict observation, state + image |
| image_size | (int, int) | (160, 120) | (width, height) of the image observation [px], rendered so (≤ 640 x 480) |
| planner | Planner or None | None | anything with ``plan(context) -> PlanResult``; None: the ``perception`` mode's |
| max_tracking_error_mm | float | 10.0 | TCP distance from its target that ends the episode (``"tracking"``) [mm] |
| max_steps | int or None | None | truncate after this many steps, with the scores; None: the path's length |
| check_paths | bool | True | check each planned path before it runs; re-plan or re-place the sole when it fails |
| residual_filter_s | float | 0.25 | time constant of the filter between action and applied residual [s]; 0: none |
| uncertainty | str or CellErrorConfig | ``"none"`` | cell errors per episode: ``"none"``, ``"typical"``, ``"severe"`` |
| force_config | CuttingForceConfig or None | None | cutting force (``G_c``, ``κ``) and F/T sensor noise |
| base_policy | str or None | None | ``"force-control"``: the action adds to that controller's (below) |
| reclamp | bool or ReclampConfig | True | clamp again, second pass over the burr the clamps covered; False: one pass |
| look | str, LookConfig or None | None | ``"workshop"``: sole colours, shadows, clutter, sensor effects per episode |
| action_repeat | int | 1 | control steps each action is held (1-50): a decision every ``action_repeat * dt`` |
| removal_reward | str | ``"fall"`` | ``"fall"``: paid when a piece falls; ``"kerf"``: when the kerf parts it |
| history | int | 0 | past decisions the observation remembers (0-64), with the running estimate (Memory) |
| residual_on | str | ``"output"`` | with a base policy: added to its ``"output"``, or to its ``"setpoint"`` (below) |
| replan_looks_again | bool | True | a re-plan with wider keep-outs perceives a new home image (v0); False: reuses it |
| side_wall | str | ``"seen"`` | the mask's edge where the side wall shows: the bottom face (v0), ``"either"`` face |
| cell | int or None | None | a cell number: its cell-level errors hold for every sole (below); None: per episode |
| observe_plan | bool | False | end the observation with the plan's place on the sole, fixture frame (below) |
| refiner_box | str | ``"tight"`` | the pipeline's edge refiner on the band's box (v0, v1) or a ``"fixed"`` size (v2) |
| fit_rings | bool | False | the pipeline fits the ring clamps by their known shape (v2; perception/clamp_rings.py) |

``planner_config.dt`` is the control period (default 0.02 s: IK at 50 Hz; the
physics runs at 500 Hz, so it is a whole multiple of 2 ms, within 2-100 ms) and
``planner_config.cutting_speed_mm_s`` the speed along the burrs (default 20 mm/s).
A dict (e.g. ``env_kwargs`` from YAML) is passed on as ``PlannerConfig(**dict)``.
A ``yaw_window_rad`` of None becomes the window joint 6 allows (:func:`yaw_window`).

## The errors of a real cell

With ``uncertainty`` other than ``"none"``, each episode draws hand–eye, focal length,
plate height, sole thickness, tool calibration and outline scale errors
(:mod:`~deburr_env.sim.cell_errors`, magnitudes and sources in ``docs/cell_errors.md``)
from its own generator, so ``"none"`` keeps every other draw as it was. The planner gets
what the cell believes (the believed camera pose, intrinsics, heights and CAD); the home
image is rendered by the true camera and the real blade sits off the calibrated TCP, so
the path misses the roots by about a millimetre or more; the scores use the exact truth.
Neither the planner nor the observation sees the drawn errors (``env.unwrapped.cell_errors``
holds them for privileged baselines such as ``oracle-correction``). ``SoleDeburrCell-v0``
is this env with ``uncertainty="typical"``, ``action_mode="orientation+offset+height"``,
``max_offset_mm=8``, ``max_residual_deg=(2, 2, 15)`` and ``reclamp=False``
(``deburr_env.CELL_TASK_KWARGS``): the residual learning task, one pass as its agents were trained.

## A residual on a controller

With ``base_policy="force-control"`` the action is not the residual itself but a correction
added to what the ``force-control`` baseline would do on the same observation,
``clip(a_base + a, -1, 1)`` (:mod:`~deburr_env.residual.base_policies`): residual policy
learning on a working controller. A zero action then scores as ``force-control`` does.
``SoleDeburrCellForce-v0`` is ``SoleDeburrCell-v0`` with this argument.

There the controller's force loop pushes back against an offset added after it (one unit of
action moves the applied offset by 0.6 mm, and the loop undoes it). With
``residual_on="setpoint"`` the agent's normal-offset action is instead a rate,
:data:`SETPOINT_RATE` (10 mm/s) per unit, added to the controller's own offset (its
set-point: :meth:`ForceControl.nudge <deburr_env.residual.force_control.ForceControl.nudge>`),
which the loop then holds as its own (Residual Feedback Learning, Ranjbar et al. 2021); the
other components are set-points added to the controller's zero. The controller still runs
every control step, whatever ``action_repeat``.

## Memory (``history > 0``)

Two blocks join the end of the observation (:mod:`~deburr_env.envs.memory`), and the offset
and height entries are always there: ``estimate_mm`` (4: the rigid miss fitted to where the
force held the root, predicted at the target along the normal and the tangent [mm]; the mean
height of the cutting force's line of action on the tool [mm]; the fit's samples [hundreds])
and ``history`` (5 per past decision, most recent first: mean force [N], mean applied normal
and height offsets [mm], burr parted and gouge [cm²]). ``observation_structure`` has their
slices.

## The residual task, version 1

``SoleDeburrCellTypical-v1`` and ``SoleDeburrCellSevere-v1`` (``deburr_env.CELL_TASK_V1_KWARGS``,
the level in the id) are this env with ``base_policy="force-control"``, ``residual_on="setpoint"``,
``action_mode="offset+height"``, ``action_repeat=5`` (a decision every 0.1 s: about 250 a
sole), ``removal_reward="kerf"``, ``progress_weight=0``, ``history=4``, ``max_offset_mm=8``,
``max_residual_deg=(2, 2, 15)`` and one pass.

## A cell (``cell``)

A real cell has one hand–eye calibration, one camera, one fixture and one tool; only the sole
changes. With ``cell=N`` (an integer) the cell-level errors (hand–eye, focal length, plate height,
TCP position and tilt) are drawn once from the cell number's own generator, at the
``uncertainty`` level, and hold for every sole; the sole-level ones (sole thickness, outline
scale) and everything else stay per episode (:func:`~deburr_env.sim.cell_errors.draw_episode_errors`).
``None`` draws them all per episode, as before, bit for bit. The benchmark's cells, each with its
own training, validation and test soles, are in :mod:`~deburr_env.sim.cells`.

## The plan in the observation (``observe_plan``)

Every entry above is in the TCP or burr frame, so the observation does not say where on the sole
the plan is; in a fixed cell the calibration's miss is a function of exactly that. With
``observe_plan=True`` three blocks end the vector (after the memory's): ``plan_position_dm``
(3: the planned root point at the target sample, fixture frame (``robot_cell``) [dm]),
``plan_normal`` (2: its outward normal's x and y there) and ``lap_progress`` (1: the fraction of
this pass' path done).

## A feed-forward on the controller (``residual_on="feedforward"``)

With ``base_policy="force-control"`` and ``residual_on="feedforward"`` the agent's normal-offset
action, times ``max_offset_mm``, is the controller's prediction of the miss at the sample now
(:meth:`ForceControl.feed_forward <deburr_env.residual.force_control.ForceControl.feed_forward>`):
the controller's offset is that prediction plus its own loop's state, which the force and the
rigid fit then correct, so a learned correction reaches the blade as it is instead of being
pushed back by the loop (a set-point rate's limit) or fought by it (an output residual). The
other components are set-points added to the controller's, as with ``"setpoint"``. A zero action
is the controller alone, bit for bit. ``max_height_mm`` bounds the height offset apart from the
normal one (default: ``max_offset_mm``).

## The residual task in its own cell, version 3

``SoleDeburrCellTypical-v3`` and ``SoleDeburrCellSevere-v3`` (``deburr_env.CELL_TASK_V3_KWARGS``;
give ``cell=N``) are version 1 with ``action_mode="orientation+offset+height"`` (in a fixed cell the
tool's tilt is a constant and the turn a function of the plan, so they are back in the action),
``residual_on="feedforward"``, ``observe_plan=True``, ``max_height_mm=4`` and the normal reach of
the level, ``deburr_env.CELL_REACH_MM`` (typical 10 mm, severe 18 mm: the privileged correction's
normal offset over the benchmark cells exceeds 8 mm in about a third of the cut decisions at the
severe level). Without a cell they are the "any cell" track.

## Version History

- v0: first version.

This file holds the env's reference (this docstring, the Gymnasium v5 tables) and its
control step; the rest lives beside it: the arguments' checks (``envs/arguments.py``), the
episode's flow from reset to the last pass (``envs/episode_flow.py``: placement, plan and
check, re-clamping, the scores), the observation (``envs/observation.py``), the arm driver
(``control/arm_driver.py``) and the scores' maths (``sim/scoring.py``).
"""

from __future__ import annotations

import math
from pathlib import Path
from time import perf_counter

from deburr_env.control.arm_driver import ArmDriver
from deburr_env.control.ik import IKConfig
from deburr_env.control.path_check import PathChecker
from deburr_env.envs.arguments import (
    ACTION_COMPONENTS,
    REMOVAL_REWARDS,
    RESIDUAL_COMPONENTS,
    RESIDUAL_ON,
    SETPOINT_RATE,
    checked_action,
    checked_arguments,
    checked_planner_config,
    yaw_window,
)
from deburr_env.envs.episode_flow import WORKPIECE_TOLERANCE, EpisodeFlow
from deburr_env.envs.memory import EpisodeMemory
from deburr_env.envs.observation import StateObservation
from deburr_env.envs.threads import one_thread_in_workers
from deburr_env.exceptions import ConfigError
from deburr_env.geometry.workpiece import Workpiece, WorkpieceConfig
from deburr_env.perception.pipeline import StageMasks
from deburr_env.planning.clockwise import PlannerConfig
from deburr_env.planning.planners import OraclePlanner, PipelinePlanner
from deburr_env.planning.toolpath import CROSS, CUT, ToolPath
from deburr_env.residual.base_policies import make_base_policy
from deburr_env.sim.cell_errors import CellErrorConfig, CellErrors, cell_error_config, check_cell
from deburr_env.sim.cutting import CutDelta, CuttingConfig
from deburr_env.sim.cutting_force import CuttingForceConfig, cutting_force_sole
from deburr_env.sim.force_torque import ForceTorqueSensor
from deburr_env.sim.lighting import Lighting
from deburr_env.sim.look import LookConfig
from deburr_env.sim.reclamp import ReclampConfig
from deburr_env.sim.scene import Scene

import gymnasium as gym
import mujoco
import numpy as np
from numpy.typing import NDArray
from scipy.spatial.transform import Rotation

# The constants and yaw_window are the env's API; they live with the argument checks.
__all__ = ["ACTION_COMPONENTS", "REMOVAL_REWARDS", "RESIDUAL_COMPONENTS", "RESIDUAL_ON", "SETPOINT_RATE",
           "SoleDeburrEnv", "WORKPIECE_TOLERANCE", "yaw_window"]

_NO_CUT = CutDelta(0.0, 0.0, False)


class SoleDeburrEnv(EpisodeFlow, gym.Env, gym.utils.EzPickle):
    __doc__ = __doc__

    metadata = {"render_modes": ["rgb_array"], "render_fps": 25}

    def __init__(
        self,
        perception: str = "oracle",
        action_mode: str = "orientation",
        outline: str | Path | NDArray | None = None,
        lighting: Lighting | str | None = None,
        render_mode: str | None = None,
        workpiece_config: WorkpieceConfig | None = None,
        max_residual_deg: float | tuple[float, float, float] = 15.0,
        max_offset_mm: float = 2.0,
        reward_scale: float = 0.01,
        gouge_weight: float = 1.0,
        action_cost: float = 0.01,
        progress_weight: float = 1.0,
        planner_config: PlannerConfig | dict | None = None,
        ik_config: IKConfig | None = None,
        cutting_config: CuttingConfig | None = None,
        image_obs: str | None = None,
        image_size: tuple[int, int] = (160, 120),
        planner=None,
        max_tracking_error_mm: float = 10.0,
        max_steps: int | None = None,
        check_paths: bool = True,
        residual_filter_s: float = 0.25,
        uncertainty: str | CellErrorConfig = "none",
        force_config: CuttingForceConfig | None = None,
        base_policy: str | None = None,
        reclamp: bool | ReclampConfig = True,
        look: str | LookConfig | None = None,
        action_repeat: int = 1,
        removal_reward: str = "fall",
        history: int = 0,
        residual_on: str = "output",
        replan_looks_again: bool = True,
        side_wall: str = "seen",
        cell: int | None = None,
        observe_plan: bool = False,
        max_height_mm: float | None = None,
        refiner_box: str = "tight",
        fit_rings: bool = False,
    ) -> None:
        # Pickling re-creates the env from these arguments (Ray, multiprocessing).
        arguments = {k: v for k, v in locals().items() if k not in ("self", "__class__")}
        gym.utils.EzPickle.__init__(self, **arguments)
        checked = checked_arguments(arguments)
        lighting, residual_deg = checked["lighting"], checked["max_residual_deg"]
        self.max_steps, self.check_paths = checked["max_steps"], check_paths
        #: Control steps each action is held for (the agent's decision is every ``action_repeat * dt``).
        self.action_repeat = checked["action_repeat"]
        self.removal_reward = removal_reward
        #: Past decisions the observation remembers (0: no memory blocks).
        self.history = checked["history"]
        self.residual_on, self.replan_looks_again, self.side_wall = residual_on, replan_looks_again, side_wall
        self.refiner_box, self.fit_rings = refiner_box, fit_rings  # the perceiving planner's (PlanningContext)
        #: The second clamping's settings; None: one pass, the sole stays clamped where it was.
        self.reclamp = checked["reclamp"]
        #: The factors of the workshop look drawn per episode; None: the plain look.
        self.look = checked["look"]
        self.perception_mode = perception
        #: Standard deviations of the cell's errors, drawn per episode (:mod:`~deburr_env.sim.cell_errors`).
        self.uncertainty = cell_error_config(uncertainty)
        self.cell_errors: CellErrors | None = None
        #: The cell number whose calibration, fixture and tool errors hold for every sole; None: drawn per episode.
        self.cell = check_cell(cell)
        self.action_mode = action_mode
        self.render_mode = render_mode
        self.outline = outline
        self.lighting = lighting
        self.workpiece_config = workpiece_config or WorkpieceConfig()
        #: Bound of each residual rotation component (tangent, normal, z) [rad].
        self.max_residual = np.radians(residual_deg)
        self.max_offset = max_offset_mm * 1e-3
        #: Bound of the height offset [m] (``max_height_mm``; the normal offset's when None).
        self.max_height = (max_offset_mm if max_height_mm is None else max_height_mm) * 1e-3
        self.reward_scale, self.gouge_weight, self.action_cost = reward_scale, gouge_weight, action_cost
        self.progress_weight = progress_weight
        one_thread_in_workers()
        self.scene = Scene()
        self.model, self.data = self.scene.model, self.scene.data
        self.planner_config = checked_planner_config(planner_config, self.model)
        #: Control period [s] (``planner_config.dt``).
        self.dt = self.planner_config.dt
        self.cutting_config = cutting_config or CuttingConfig()
        self.driver = ArmDriver(self.model, self.data, self.dt, ik_config, max_tracking_error_mm)
        self.force_config = force_config or CuttingForceConfig()
        #: The flange F/T sensor; it also puts the cutting force on the blade.
        self.ft_sensor = ForceTorqueSensor(self.model, self.data, self.force_config)
        self._wrench = np.zeros(6)
        #: Time constant of the first-order filter between the action and the applied residual [s].
        self.residual_filter_s = float(residual_filter_s)
        self._filter_gain = 1.0 - math.exp(-self.dt / residual_filter_s) if residual_filter_s > 0 else 1.0
        #: Checks each planned path (:class:`~deburr_env.control.path_check.PathChecker`).
        self.path_checker = PathChecker(self.model)
        self.metadata = dict(self.metadata, render_fps=round(1.0 / self.dt))
        self._closed = False
        self.planner = planner or (OraclePlanner() if perception == "oracle" else PipelinePlanner())
        #: The controller the action is added to (``base_policy``), or None.
        self.base_policy = None if base_policy is None else make_base_policy(base_policy)
        self._base_state: NDArray[np.float32] | None = None  # the observation the base policy acts on
        n_act = len(ACTION_COMPONENTS[action_mode])
        self._components = np.array(ACTION_COMPONENTS[action_mode])
        self.action_space = gym.spaces.Box(-1.0, 1.0, (n_act,), np.float32)
        offsets = sum(c in ACTION_COMPONENTS[action_mode] for c in (3, 4))
        #: Whether the observation ends with the plan's place on the sole (fixture frame: PLAN_BLOCKS).
        self.observe_plan = observe_plan
        self._state_obs = StateObservation(offsets, self.history, np.linalg.inv(self.robot_cell.T_base_fixture)
                                           if observe_plan else None)
        self._memory = EpisodeMemory(self.history) if self.history else None
        self._full_action = np.zeros(len(RESIDUAL_COMPONENTS))
        self._T_tcp_now = np.eye(4)  # the TCP pose the observation reads, written in place each step
        self._offset_slot = self.action_slot("offset")
        # With a set-point or feed-forward residual, every component but the offset adds to the controller's output.
        self._setpoint_add = (np.arange(n_act) != self._offset_slot).astype(np.float64)
        self._add = np.zeros(n_act)
        #: Name -> slice of the state vector (see the Observation Space table).
        self.observation_structure = self._state_obs.structure
        self.image_obs, self.image_size = image_obs, tuple(image_size)
        self.observation_space = self._state_obs.space_with_image(image_obs, self.image_size)
        self._sole_dpos, self._sole_drot = np.zeros(3), np.zeros((3, 3))
        self._image: NDArray[np.uint8] | None = None
        self.path: ToolPath | None = None
        self.workpiece: Workpiece | None = None
        self._truth: StageMasks | None = None  # the current pass' masks from the simulator, on first access
        self._perception: StageMasks | None = None

    # -- episode set-up -------------------------------------------------------------------
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if self._closed:
            raise ConfigError("the env is closed; make a new one")
        # Until this reset succeeds, step() refuses: a failed reset must not leave the old path on a new sole.
        self.path = None
        super().reset(seed=seed)
        t0 = perf_counter()
        path, T_tcp = self._start_episode(options)
        self._action = np.zeros(self.action_space.shape, np.float64)
        #: The residual the arm applies, every component of :data:`RESIDUAL_COMPONENTS` (the filtered action).
        self._residual = np.zeros(len(RESIDUAL_COMPONENTS), np.float64)
        if self._memory is not None:
            self._memory.reset(path)
        self._target = T_tcp
        self._err_mm, self._err_deg = [], []  # tracking errors of the cut steps [mm], [deg]
        self.driver.reset()
        self.ft_sensor.reset(np.random.default_rng([self.episode_seed, 0xF7]))
        self._wrench[:] = 0.0
        self.path = path
        self.reset_seconds = perf_counter() - t0
        info = {"episode_seed": self.episode_seed, "path_steps": len(path), "reset_seconds": self.reset_seconds,
                "passes_planned": self._n_passes, "path_check": self.path_check.reason,
                "path_replans": self.path_replans, "path_retimes": self.path_retimes,
                "path_planned_steps": self.path_planned_steps}
        state = self._observation()
        if self.base_policy is not None:
            self.base_policy.on_reset(self)
            self._base_state = state
        return self._full_observation(state), info

    # -- stepping ---------------------------------------------------------------------------
    def action_slot(self, component: str) -> int | None:
        """Where a residual component (one of :data:`RESIDUAL_COMPONENTS`) sits in the action; None: not in it."""
        index = RESIDUAL_COMPONENTS.index(component)
        where = np.flatnonzero(self._components == index)
        return int(where[0]) if len(where) else None

    def _target_pose(self, k: int, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """The TCP target at path sample ``k`` under the applied residual ``r`` (every component, in [-1, 1])."""
        F = self.path.T_base_burr[k]
        rel = self._T_burr_tcp[k].copy()
        if np.any(r[:3]):
            rel[:3, :3] = Rotation.from_rotvec(r[:3] * self.max_residual).as_matrix() @ rel[:3, :3]
        rel[1, 3] += r[3] * self.max_offset  # along the burr frame's outward normal
        rel[2, 3] += r[4] * self.max_height  # along the burr frame's z, up
        return F @ rel

    def _get_rew(self, delta: CutDelta, a: NDArray[np.float64], a_prev: NDArray[np.float64],
                 segment: int, failed: bool = False) -> tuple[float, dict[str, float]]:
        """The step's reward and its terms (see Rewards); the reward is their sum."""
        change = a - a_prev
        remaining = max(self._scored_mm2 - self._removed_mm2, 0.0)
        removed = delta.separated_mm2 if self.removal_reward == "kerf" else delta.removed_mm2
        terms = {"reward_removed": self.reward_scale * removed,
                 "reward_progress": self.reward_scale * self.progress_weight * delta.severed_mm,
                 "reward_gouge": -self.reward_scale * self.gouge_weight * delta.gouge_mm2,
                 "reward_action": -self.action_cost * float(change @ change) if segment in (CUT, CROSS) else 0.0,
                 "reward_failure": -self.reward_scale * remaining if failed else 0.0}
        return sum(terms.values()), terms

    def _cut(self, k: int) -> tuple[CutDelta, int]:
        """Advance the cutting model with the blade's new pose; the delta and the path segment of ``k``."""
        segment = int(self.path.segment[k]) if len(self.path) else 0
        if segment not in (CUT, CROSS) and k > 0 and self.path.segment[k - 1] in (CUT, CROSS):
            self.cutting.lift()
        tip, heel = self.scene.blade_edge_sole()
        if min(tip[2], heel[2]) > self._slab_top:
            self.cutting.lift()  # the whole edge is above every burr slab: nothing to sweep
            return _NO_CUT, segment
        return self.cutting.step(tip, heel), segment

    def _apply_cutting_force(self, delta: CutDelta) -> float:
        """Put this step's cutting force on the blade for the next control step; its magnitude [N].

        The force comes from what the edge cut during the step just simulated, so the arm (and the
        F/T sensor) feel it one control period later, as a real cut's resistance builds up.
        """
        F_sole = cutting_force_sole(delta.engagement, self.cutting_config.kerf_width_mm, self.force_config)
        T = self._T_world_sole
        if delta.engagement is None:
            self.ft_sensor.apply(F_sole, T[:3, 3])  # zeros
            return 0.0
        self.ft_sensor.apply(T[:3, :3] @ F_sole, T[:3, :3] @ delta.engagement.point_sole_m + T[:3, 3])
        return float(np.linalg.norm(F_sole))

    def step(self, action):
        if self.path is None:
            raise ConfigError("call reset() before step(): no reset yet, or the last one failed"
                              if not self._closed else "the env is closed; make a new one")
        a = checked_action(action, self.action_space.shape, self.action_mode)
        if self.action_repeat == 1:
            return self._control_step(a, True)
        total, terms = 0.0, {}
        for i in range(self.action_repeat):
            obs, reward, terminated, truncated, info = self._control_step(a, i == self.action_repeat - 1)
            total += reward
            for name, value in info.items():
                if name.startswith("reward_"):  # the terms of _get_rew and the settlement
                    terms[name] = terms.get(name, 0.0) + value
            if terminated or truncated or info.get("new_pass"):
                break
        info.update(terms)
        info["control_steps"] = i + 1
        return obs, total, terminated, truncated, info

    def _control_step(self, a: NDArray[np.float64], last: bool):
        """One control period under the agent's action ``a`` (checked); ``last``: the decision ends here."""
        applied = a
        if self.base_policy is not None:
            add = a
            if self.residual_on != "output":  # the offset goes to the set-point's rate, or the prediction, alone
                u = float(a[self._offset_slot])
                if self.residual_on == "setpoint":
                    self.base_policy.nudge(u * SETPOINT_RATE)
                else:
                    self.base_policy.feed_forward(u * self.max_offset)
                add = np.multiply(a, self._setpoint_add, out=self._add)
            applied = np.clip(add + self.base_policy(self._base_state), -1.0, 1.0)
        k = min(self._k, len(self.path) - 1)
        full = self._full_action
        full[self._components] = applied
        self._residual += self._filter_gain * (full - self._residual)  # in place: the residual the arm applies
        target = self._target_pose(k, self._residual) if len(self.path) else self._target
        info: dict = {"failure": "", "control_steps": 1}
        message = self.driver.step(target)
        if message:
            info["failure_message"] = message
        if self._workpiece_moved():
            self.driver.record_failure("workpiece")
            info["failure_message"] = (f"the sole moved more than {WORKPIECE_TOLERANCE[0] * 1e3:.1f} mm or "
                                       f"{np.degrees(WORKPIECE_TOLERANCE[1]):.1f} deg from where it was clamped")
        self._wrench[:] = self.ft_sensor.read(self.driver.sensor_mean)
        delta, segment = self._cut(k)
        force_n = self._apply_cutting_force(delta)
        self._removed_mm2 += delta.removed_mm2
        self._gouge_mm2 += delta.gouge_mm2
        e_pos, e_rot = self.driver.tracking_error(target)
        if segment == CUT:
            self._err_mm.append(float(np.linalg.norm(e_pos)))
            self._err_deg.append(float(np.degrees(np.linalg.norm(e_rot))))
        # The action's change is the agent's own with a set-point residual; else what the arm was asked for.
        acted = applied if self.residual_on == "output" else a
        reward, terms = self._get_rew(delta, acted, self._action, segment, bool(self.driver.failure))
        self._action = acted
        self._target = target
        self._k += 1
        self._steps += 1
        if self._memory is not None:
            self._memory.record(k, segment, self._wrench, self._residual[3] * self.max_offset,
                                self._residual[4] * self.max_height, delta.separated_mm2, delta.gouge_mm2)
        failure = self.driver.failure
        terminated = self._k >= len(self.path) and not failure
        if terminated and self._pass + 1 < self._n_passes:
            terminated = not self._second_clamping()
            info["new_pass"] = not terminated
        truncated = bool(failure) or (not terminated and self.max_steps is not None and self._steps >= self.max_steps)
        terms["reward_settle"] = 0.0
        if (terminated or truncated) and self.removal_reward == "kerf":
            # What the kerf parted but never fell is taken back: the episode's removal pay is the score's.
            terms["reward_settle"] = self.reward_scale * (self._removed_mm2 - self.cutting.separated_mm2())
            reward += terms["reward_settle"]
        info.update(terms)
        info.update({"removed_mm2": delta.removed_mm2, "gouge_mm2": delta.gouge_mm2, "cutting": delta.cutting,
                     "segment": segment, "tracking_error_mm_now": float(np.linalg.norm(e_pos)),
                     "cutting_force_n": force_n})
        if terminated or truncated:
            info.update(self.episode_scores())
        if self._memory is not None and (last or terminated or truncated or info.get("new_pass")):
            self._memory.end_decision()
        state = self._observation(e_pos, e_rot, delta)
        self._base_state = state
        return self._full_observation(state), float(reward), bool(terminated), truncated, info

    # -- observation, scores, rendering -----------------------------------------------------
    def _full_observation(self, state: NDArray[np.float32]):
        """The state vector, with the camera image when ``image_obs`` is set."""
        if self.image_obs is None:
            return state
        if self.image_obs == "overview":
            mujoco.mj_camlight(self.model, self.data)
        self.scene.hide_burr_chunks(self.cutting.chunk_removed())
        w, h = self.image_size
        if self._image is None:
            self._image = np.empty((h, w, 3), np.uint8)
        img = self.scene.render_at(self.image_obs, w, h, out=self._image)  # at the agent's size, no resize
        return {"state": state, "image": img.copy()}

    def _observation(self, e_pos=None, e_rot=None, delta: CutDelta = _NO_CUT) -> NDArray[np.float32]:
        path = self.path
        k = min(self._k, len(path) - 1)
        removed = self._removed_mm2 / self._scored_mm2 if self._scored_mm2 > 0 else 1.0
        lap = self._k / len(path) if len(path) else 1.0
        progress = (self._pass + lap) / self._n_passes
        return self._state_obs.build(path, k, progress, self.driver.tcp_pose(self._T_tcp_now),
                                     float(self._curvature[k]) if len(path) else 0.0, self._residual, removed,
                                     self._gouge_mm2, e_pos, e_rot, delta.cutting, delta.removed_mm2,
                                     delta.gouge_mm2, self._wrench, self._memory, min(lap, 1.0))

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        if self._closed:
            raise ConfigError("render() after close(): make a new env")
        if self.path is None:
            raise ConfigError("render() before reset(): reset the env first")
        self.scene.hide_burr_chunks(self.cutting.chunk_removed())
        mujoco.mj_camlight(self.model, self.data)
        return self.scene.render("overview").copy()

    def close(self) -> None:
        self.scene.close()
        self._closed = True
        self.path = None
