"""SoleDeburr: simulation environment and benchmark for robotic deburring of shoe soles.

Importing the package sets ``MUJOCO_GL=egl`` when it is unset, before MuJoCo
is imported anywhere (the variable is read once, at MuJoCo's import), bounds
oneDNN's primitive cache (``ONEDNN_PRIMITIVE_CACHE_CAPACITY``, when unset: see
:data:`ONEDNN_CACHE_CAPACITY`), and registers ``SoleDeburr-v0``, ``SoleDeburr-v1`` and the residual tasks
(:data:`ENV_IDS`) with Gymnasium. The subpackages follow the data
flow and load on first use (``deburr_env.envs.SoleDeburrEnv`` works right
after ``import deburr_env``):

* ``geometry``: outlines, burrs, workpieces, meshes, rasters (no simulator);
* ``sim``: the MuJoCo cell, episode draws, ground truth, the cutting model, scores;
* ``perception``: segment, reconstruct, match, burr regions (``perception.offline``:
  datasets, training, evaluation);
* ``planning``: cut targets, the clockwise planner, tool paths and their exports;
* ``control``: mink IK and the arm driver;
* ``envs``: ``SoleDeburr-v0``;
* ``benchmark``: named planners, seed suites, ``deburr-bench``;
* ``viz``: figures; ``tools``: the other console scripts.
"""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")
#: oneDNN primitives torch may keep compiled (its default is 1 024). The segmenter's edge refiner runs on the
#: sole's box, a new input shape almost every reset, and each shape compiles ~25 primitives of ~170 KiB kept for
#: good: 500 pipeline resets grew the process by ~520 MiB (deburr-figures env --memory-resets). Compiling again
#: costs well under a millisecond a layer and gives the same kernels, so the results are the same bit for bit.
#: oneDNN reads the variable when it first builds a primitive, so this holds unless the process ran a torch
#: convolution before importing deburr_env.
ONEDNN_CACHE_CAPACITY = 128
os.environ.setdefault("ONEDNN_PRIMITIVE_CACHE_CAPACITY", str(ONEDNN_CACHE_CAPACITY))

from deburr_env.exceptions import (  # noqa: E402  (MUJOCO_GL must be set first)
    ActionError,
    ConfigError,
    DeburrError,
    InputError,
    OutlineError,
    PlacementError,
    ReachError,
    ViewError,
    WeightsError,
)

__version__ = "0.2.0"

#: The arguments that make ``SoleDeburrEnv`` the residual task ``SoleDeburrCell-v0``: typical cell errors,
#: rotation and normal/height offsets, tilts bounded to 2 deg (wider tilts run the tool's handle into the
#: clamps under exploration) and turns about z to 15 deg (what cancelling the errors needs on curves). One
#: pass (no second clamping): its agents were trained and scored so, and a v0 task does not change under them.
CELL_TASK_KWARGS = {"uncertainty": "typical", "action_mode": "orientation+offset+height", "max_offset_mm": 8.0,
                    "max_residual_deg": (2.0, 2.0, 15.0), "reclamp": False}

#: The residual task, version 1 (``SoleDeburrCellTypical-v1``, ``SoleDeburrCellSevere-v1``; the level is in the
#: id): a set-point residual on ``force-control`` (the agent's normal offset pushes the controller's own offset,
#: its height is a set-point; no turn, which no observation was found to predict), one decision every 5 control
#: steps (0.1 s), removal
#: paid when the kerf parts the burr, and an observation that remembers the episode (``history``: 4
#: decisions, and the running estimate of the cell's miss). Why each: docs/results/agents.md, "Residual RL that learns".
CELL_TASK_V1_KWARGS = {"action_mode": "offset+height", "max_offset_mm": 8.0,
                       "max_residual_deg": (2.0, 2.0, 15.0), "reclamp": False, "base_policy": "force-control",
                       "residual_on": "setpoint", "action_repeat": 5, "removal_reward": "kerf",
                       "progress_weight": 0.0, "history": 4}
#: The cell-error level of each v1 residual task id.
CELL_TASK_V1_LEVELS = {"SoleDeburrCellTypical-v1": "typical", "SoleDeburrCellSevere-v1": "severe"}


#: The bound of the normal offset of the in-cell tasks (version 3) at each level [mm]: the privileged correction's
#: normal offset over the benchmark cells' soles (:mod:`deburr_env.sim.cells`) stays within it in more than 95 %
#: of cut decisions (``deburr-figures cells``; docs/results/cells.md). Hand–eye rotation dominates: 2 deg at the
#: camera's 0.35 m is 12 mm on the plate, beyond version 1's 8 mm.
CELL_REACH_MM = {"typical": 10.0, "severe": 18.0}

#: The residual task in its own cell, version 3 (``SoleDeburrCellTypical-v3``, ``SoleDeburrCellSevere-v3``; give
#: ``cell=N``): version 1's set-up, but the agent's normal offset is the force controller's feed-forward (its
#: prediction of the miss, which the loop adopts and corrects: ``residual_on="feedforward"``), the tilts and the
#: turn are back in the action (set-points: in a fixed cell the tool's tilt is a constant and the turn a function
#: of the plan), the observation ends with the plan's place on the sole in the fixture frame (``observe_plan``),
#: the normal offset reaches :data:`CELL_REACH_MM` and the height 4 mm. Why: docs/results/cells.md.
CELL_TASK_V3_KWARGS = dict(CELL_TASK_V1_KWARGS, action_mode="orientation+offset+height", residual_on="feedforward",
                           observe_plan=True, max_height_mm=4.0)
#: The cell-error level of each version-3 residual task id.
CELL_TASK_V3_LEVELS = {"SoleDeburrCellTypical-v3": "typical", "SoleDeburrCellSevere-v3": "severe"}

#: What the version-1 scene tasks and version-2 residual tasks add to their predecessors: the workshop's soles,
#: light, clutter and sensor (:mod:`deburr_env.sim.look`), drawn per episode, so that perception is scored on
#: pictures a threshold does not solve; and a re-plan with wider keep-out zones reuses the home image it planned
#: on (a cell takes no second picture of a cell that did not move); and a template fit that lets the mask's edge
#: lie on either face where the sole's side wall shows (``side_wall``: the workshop's dark walls are often missed
#: by the segmenter). The earlier versions keep theirs, bit for bit.
NEXT_VERSION_KWARGS = {"look": "workshop", "replan_looks_again": False, "side_wall": "either"}

#: Every registered id and the ``SoleDeburrEnv`` arguments it stands for (Gymnasium's convention: a change
#: that changes results is a new version; the old id keeps its arguments).
ENV_IDS: dict[str, dict] = {
    "SoleDeburr-v0": {},  # the thesis reproduction: an exact cell, the plain look
    "SoleDeburr-v1": dict(NEXT_VERSION_KWARGS),  # the same, in the workshop look
    # v1 with the pipeline's edge refiner on a few fixed sizes (its memory stays flat over resets) and the ring
    # clamps fitted by their known shape
    "SoleDeburr-v2": dict(NEXT_VERSION_KWARGS, refiner_box="fixed", fit_rings=True),
    "SoleDeburrCell-v0": dict(CELL_TASK_KWARGS),  # the residual task: a cell with typical errors
    "SoleDeburrCell-v1": dict(CELL_TASK_KWARGS, **NEXT_VERSION_KWARGS),
    # the same task, the agent's action added to force-control's
    "SoleDeburrCellForce-v0": dict(CELL_TASK_KWARGS, base_policy="force-control"),
    "SoleDeburrCellForce-v1": dict(CELL_TASK_KWARGS, base_policy="force-control", **NEXT_VERSION_KWARGS),
    **{env_id: dict(CELL_TASK_V1_KWARGS, uncertainty=level) for env_id, level in CELL_TASK_V1_LEVELS.items()},
    **{env_id.replace("-v1", "-v2"): dict(CELL_TASK_V1_KWARGS, uncertainty=level, **NEXT_VERSION_KWARGS)
       for env_id, level in CELL_TASK_V1_LEVELS.items()},
    **{env_id: dict(CELL_TASK_V3_KWARGS, uncertainty=level, max_offset_mm=CELL_REACH_MM[level])
       for env_id, level in CELL_TASK_V3_LEVELS.items()},
}


def _register() -> None:
    import warnings

    import gymnasium as gym

    # No time limit: an episode ends with its planned path (or a failure), whatever its length.
    for env_id, kwargs in ENV_IDS.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, entry_point="deburr_env.envs.factory:make_sole_deburr_env", kwargs=dict(kwargs))
    # Gymnasium calls every id with a newer version "out of date"; these are kept on purpose (v0 is the thesis
    # reproduction), so its warning, for these ids only, is not shown (it printed on every deburr-episode).
    warnings.filterwarnings("ignore", message=r".*The environment SoleDeburr\w*-v\d+ is out of date",
                            category=DeprecationWarning)


_register()

_SUBPACKAGES = ("benchmark", "control", "envs", "geometry", "lfd", "perception", "planning", "residual", "sim", "tools",
                "training", "viz")


def __getattr__(name: str):
    # Subpackages import on first use: `import deburr_env` stays light (console scripts answer
    # --help at once) and `deburr_env.envs.SoleDeburrEnv` still works without a second import.
    if name in _SUBPACKAGES:
        import importlib

        return importlib.import_module(f"deburr_env.{name}")
    raise AttributeError(f"module 'deburr_env' has no attribute {name!r}")

__all__ = [
    "CELL_REACH_MM",
    "CELL_TASK_KWARGS",
    "CELL_TASK_V3_KWARGS",
    "CELL_TASK_V3_LEVELS",
    "CELL_TASK_V1_KWARGS",
    "CELL_TASK_V1_LEVELS",
    "ActionError",
    "ConfigError",
    "DeburrError",
    "InputError",
    "OutlineError",
    "PlacementError",
    "ReachError",
    "ViewError",
    "WeightsError",
    "__version__",
]
