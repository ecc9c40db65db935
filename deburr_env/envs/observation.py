"""The state observation of ``SoleDeburr-v0``: named slices of one float32 vector, filled in place.

:data:`OBSERVATION_STRUCTURE` names each block (its rows are the table of the
env's docstring); :class:`StateObservation` fills a preallocated buffer once
per step and hands out a copy.
"""

from __future__ import annotations

from deburr_env.envs.memory import HISTORY_FIELDS, EpisodeMemory
from deburr_env.planning.toolpath import ToolPath

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

__all__ = ["LOOKAHEAD", "OBSERVATION_STRUCTURE", "PLAN_BLOCKS", "StateObservation", "path_curvature"]

#: Steps ahead on the path of the target positions in the observation.
LOOKAHEAD = (1, 5, 10, 20)

#: Block name -> slice of the state vector (``"offset"`` only with an offset in the action, ``"height"``
#: only with ``action_mode="orientation+offset+height"``).
OBSERVATION_STRUCTURE: dict[str, slice] = {
    "targets_ahead_cm": slice(0, 12),        # path targets 1, 5, 10, 20 steps ahead (x, y, z each), TCP frame
    "tracking_error_mm": slice(12, 15),      # target - TCP position, TCP frame
    "tracking_error_rad": slice(15, 18),     # rotation vector from the TCP to the target, TCP frame
    "burr_normal": slice(18, 21),            # outward burr normal at the target, TCP frame
    "curvature_per_cm": slice(21, 22),       # signed path curvature at the target (positive: convex)
    "residual": slice(22, 25),               # the residual rotation being applied (filtered action)
    "progress": slice(25, 26),               # fraction of the path done
    "cutting": slice(26, 27),                # 1 while the blade cuts
    "removed_fraction": slice(27, 28),       # scored burr removed so far
    "gouge_cm2": slice(28, 29),              # gouge so far
    "removed_step_cm2": slice(29, 30),       # burr removed this step
    "gouge_step_cm2": slice(30, 31),         # gouge this step
    "segment": slice(31, 36),                # one-hot: transit, approach, cut, exit, cross (SEGMENT_NAMES)
    "force_n": slice(36, 39),                # flange F/T sensor: external force on the tool, sensor frame
    "torque_nm": slice(39, 42),              # flange F/T sensor: external torque on the tool, sensor frame
    "offset": slice(42, 43),                 # the normal offset being applied (filtered action)
    "height": slice(43, 44),                 # the height offset being applied (filtered action)
    "estimate_mm": slice(44, 48),            # with history: the running estimate of the cell's miss (envs/memory.py)
    "history": slice(48, 48),                # with history: 5 per past decision, most recent first (envs/memory.py)
    "plan_position_dm": slice(48, 51),       # with observe_plan: the planned root point, fixture frame
    "plan_normal": slice(51, 53),            # with observe_plan: its outward normal (x, y), fixture frame
    "lap_progress": slice(53, 54),           # with observe_plan: fraction of this pass' path done
}
#: The blocks ``observe_plan`` adds, after every other: where on the sole the plan is (see :class:`StateObservation`).
PLAN_BLOCKS = ("plan_position_dm", "plan_normal", "lap_progress")


def path_curvature(path: ToolPath) -> NDArray[np.float64]:
    """Signed curvature [1/m] at each sample, positive where the clockwise path turns right (convex)."""
    kappa = np.zeros(len(path))
    if len(path) > 1:
        t = path.T_base_burr[:, :2, 0]
        turn = t[:-1, 0] * t[1:, 1] - t[:-1, 1] * t[1:, 0]
        ds = np.linalg.norm(np.diff(path.T_base_burr[:, :2, 3], axis=0), axis=1)
        kappa[:-1] = np.where(ds > 1e-6, -turn / np.maximum(ds, 1e-6), 0.0)
    return kappa


class StateObservation:
    """Builds the state vector of one env.

    Args:
        offsets: How many offsets the action has after its rotation: 0, 1 (normal) or 2 (normal, height);
            one more entry each.
        history: Past decisions remembered (:class:`~deburr_env.envs.memory.EpisodeMemory`); 0: no memory
            blocks. With memory the observation always has both offset entries.
        T_fixture_world: With it (4x4), the plan blocks (:data:`PLAN_BLOCKS`) end the vector: the planned
            root point at the target sample in the fixture frame [dm], its outward normal's x and y there, and
            the fraction of this pass' path done. Every other entry is in the TCP or burr frame, so only these
            say where on the sole the plan is: in a fixed cell the miss of the calibration is a function of it.
    """

    def __init__(self, offsets: int, history: int = 0, T_fixture_world: NDArray[np.float64] | None = None) -> None:
        skip = {0: ("offset", "height"), 1: ("height",), 2: ()}[int(offsets)]
        if history:
            skip = ()
        else:
            skip = (*skip, "estimate_mm", "history")
        structure = {k: s for k, s in OBSERVATION_STRUCTURE.items() if k not in skip and k not in PLAN_BLOCKS}
        if history:
            start = structure["estimate_mm"].stop
            structure["history"] = slice(start, start + HISTORY_FIELDS * int(history))
        self._T_fixture_world = None if T_fixture_world is None else np.array(T_fixture_world, np.float64)
        if self._T_fixture_world is not None:
            start = max(s.stop for s in structure.values())
            for name in PLAN_BLOCKS:
                width = OBSERVATION_STRUCTURE[name].stop - OBSERVATION_STRUCTURE[name].start
                structure[name] = slice(start, start + width)
                start += width
        self.structure = structure
        self.size = max(s.stop for s in self.structure.values())
        self.space = gym.spaces.Box(-np.inf, np.inf, (self.size,), np.float32)
        self._o = np.zeros(self.size, np.float32)
        self._lookahead = np.array(LOOKAHEAD) - 1

    def space_with_image(self, image_obs: str | None, image_size: tuple[int, int]) -> gym.Space:
        """The env's observation space: the state vector, or a Dict of it and an ``(h, w, 3)`` uint8 image."""
        if image_obs is None:
            return self.space
        w, h = image_size
        return gym.spaces.Dict({"state": self.space, "image": gym.spaces.Box(0, 255, (h, w, 3), np.uint8)})

    def build(self, path: ToolPath, k: int, progress: float, T_world_tcp: NDArray[np.float64],
              curvature: float, action: NDArray[np.float64], removed_fraction: float, gouge_mm2: float,
              e_pos_mm: NDArray[np.float64] | None = None, e_rot: NDArray[np.float64] | None = None,
              cutting: bool = False, removed_step_mm2: float = 0.0, gouge_step_mm2: float = 0.0,
              wrench: NDArray[np.float64] | None = None, memory: EpisodeMemory | None = None,
              lap_progress: float = 0.0) -> NDArray[np.float32]:
        """The observation at path sample ``k`` (a copy; the buffer is reused).

        Args:
            path: The episode's path.
            k: Index of the current target sample.
            progress: Fraction of the path done.
            T_world_tcp: Current 4x4 TCP pose [m].
            curvature: Signed path curvature at ``k`` [1/m].
            action: The residual being applied (the filtered action), in [-1, 1].
            removed_fraction: Scored burr removed so far.
            gouge_mm2: Gouge so far [mm²].
            e_pos_mm: Target minus TCP position, world frame [mm] (None before the first step).
            e_rot: Rotation vector from the TCP to the target, TCP frame [rad].
            cutting: Whether the blade cut this step.
            removed_step_mm2: Burr removed this step [mm²].
            gouge_step_mm2: Gouge this step [mm²].
            wrench: The F/T sensor's reading, ``(6,)`` force [N] and torque [N·m], sensor frame.
            memory: The episode's memory, for the ``estimate_mm`` and ``history`` blocks (with ``history``).
            lap_progress: Fraction of this pass' path done (the ``lap_progress`` entry, with the plan blocks).
        """
        o, s = self._o, self.structure
        o[:] = 0.0
        if len(path) == 0:
            o[s["progress"]] = 1.0
            return o.copy()
        R_T = T_world_tcp[:3, :3].T
        idx = np.minimum(k + self._lookahead, len(path) - 1)
        rel = (path.T_base_tcp[idx, :3, 3] - T_world_tcp[:3, 3]) @ R_T.T
        o[s["targets_ahead_cm"]] = (rel * 100.0).ravel()
        if e_pos_mm is not None:
            o[s["tracking_error_mm"]] = R_T @ e_pos_mm
            o[s["tracking_error_rad"]] = e_rot
        o[s["burr_normal"]] = R_T @ path.T_base_burr[k, :3, 1]
        o[s["curvature_per_cm"]] = curvature * 0.01
        o[s["residual"]] = action[:3]
        o[s["progress"]] = progress
        o[s["cutting"]] = float(cutting)
        o[s["removed_fraction"]] = removed_fraction
        o[s["gouge_cm2"]] = gouge_mm2 * 0.01
        o[s["removed_step_cm2"]] = removed_step_mm2 * 0.01
        o[s["gouge_step_cm2"]] = gouge_step_mm2 * 0.01
        o[s["segment"].start + int(path.segment[k])] = 1.0
        if wrench is not None:
            o[s["force_n"]] = wrench[:3]
            o[s["torque_nm"]] = wrench[3:]
        if "offset" in s:
            o[s["offset"]] = action[3]
        if "height" in s:
            o[s["height"]] = action[4]
        if memory is not None and "history" in s:
            memory.fill(o[s["estimate_mm"]], o[s["history"]], k)
        if self._T_fixture_world is not None:
            T = self._T_fixture_world
            o[s["plan_position_dm"]] = (T[:3, :3] @ path.T_base_burr[k, :3, 3] + T[:3, 3]) * 10.0
            o[s["plan_normal"]] = (T[:3, :3] @ path.T_base_burr[k, :3, 1])[:2]
            o[s["lap_progress"]] = lap_progress
        # A diverged state ends the episode as a failure; its last observation stays finite all the same (the
        # check first: nan_to_num itself costs more than the rest of the observation).
        if not np.isfinite(o).all():
            np.nan_to_num(o, copy=False, nan=0.0, posinf=0.0, neginf=0.0)
        return o.copy()
