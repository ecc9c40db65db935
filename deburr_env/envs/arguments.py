"""The env's arguments: what each may be, checked before anything is built (``SoleDeburrEnv.__init__``).

Every bad value raises a :class:`~deburr_env.exceptions.ConfigError` that names the argument,
what it got and what it takes; nothing is built or drawn before the check passes.
"""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

from deburr_env.control.ik import IKConfig
from deburr_env.exceptions import ActionError, ConfigError
from deburr_env.geometry.workpiece import WorkpieceConfig
from deburr_env.planning.clockwise import PlannerConfig
from deburr_env.planning.motion import wrist_yaw_window
from deburr_env.residual.base_policies import BASE_POLICIES
from deburr_env.sim.cutting import CuttingConfig
from deburr_env.sim.cutting_force import CuttingForceConfig
from deburr_env.sim.lighting import LEVEL_GAIN, Lighting
from deburr_env.sim.look import LookConfig
from deburr_env.sim.reclamp import ReclampConfig
from deburr_env.validation import check_integer, check_number

import mujoco
import numpy as np
from numpy.typing import NDArray

__all__ = ["ACTION_COMPONENTS", "REMOVAL_REWARDS", "RESIDUAL_COMPONENTS", "RESIDUAL_ON", "SETPOINT_RATE",
           "checked_action", "checked_arguments", "checked_lighting", "checked_planner_config", "yaw_window"]

#: The residual's components, in the order the arm applies them (:meth:`SoleDeburrEnv._target_pose`).
RESIDUAL_COMPONENTS = ("tilt_tangent", "tilt_normal", "turn", "offset", "height")
#: The components each action mode's action holds, in its order (indices into :data:`RESIDUAL_COMPONENTS`).
ACTION_COMPONENTS = {"orientation": (0, 1, 2), "orientation+offset": (0, 1, 2, 3),
                     "orientation+offset+height": (0, 1, 2, 3, 4), "turn+offset+height": (2, 3, 4), "offset": (3,),
                     "offset+height": (3, 4)}
#: Ways the reward pays the removed burr (see Rewards).
REMOVAL_REWARDS = ("fall", "kerf")
#: Where the agent's normal offset acts with a base policy (see A residual on a controller).
RESIDUAL_ON = ("output", "setpoint", "feedforward")
#: The controller's offset rate that a unit of the agent's offset action adds with ``residual_on="setpoint"`` [m/s].
SETPOINT_RATE = 10e-3
#: Bounds of the control period [s]: the physics step, and a period too coarse for differential IK.
_DT_RANGE = (0.002, 0.1)


def checked_action(action, shape: tuple[int, ...], action_mode: str) -> NDArray[np.float64]:
    """An action as float64 clipped to [-1, 1]; an ActionError for non-numbers, a wrong shape, NaN or inf."""
    raw = np.asarray(action)
    if raw.dtype.kind not in "biuf":
        raise ActionError(f"action must be real numbers, got dtype {raw.dtype} ({action!r})")
    a = raw.astype(np.float64)
    if a.shape != shape:
        raise ActionError(f"action must have shape {shape} for action_mode={action_mode!r}, got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ActionError(f"action contains NaN or inf: {a}; MuJoCo would silently zero such controls")
    return np.clip(a, -1.0, 1.0)


def checked_lighting(name: str, value) -> Lighting | None:
    """A fixed lighting from a level name or a Lighting, None to draw one; else a ConfigError naming ``name``."""
    if value is None or isinstance(value, Lighting):
        return value
    if isinstance(value, str) and value in LEVEL_GAIN:
        return Lighting(value)  # type: ignore[arg-type]
    raise ConfigError(f"{name} must be None, a Lighting or one of {sorted(LEVEL_GAIN)}, got {value!r}")


def yaw_window(model: mujoco.MjModel, margin: float = 0.6) -> tuple[float, float]:
    """Tool yaw range [rad] from home that joint 6 can follow (:func:`~deburr_env.planning.motion.wrist_yaw_window`)."""
    j6 = model.joint("joint_6").id
    return wrist_yaw_window(float(model.key("home").qpos[model.jnt_qposadr[j6]]), tuple(model.jnt_range[j6]), margin)


def checked_planner_config(value: PlannerConfig | dict | None, model: mujoco.MjModel) -> PlannerConfig:
    """``planner_config`` as a PlannerConfig with its control period checked and its yaw window filled in."""
    if value is None:
        value = PlannerConfig()
    elif isinstance(value, dict):
        try:
            value = PlannerConfig(**value)
        except TypeError as exc:
            raise ConfigError(f"planner_config: {exc}; the fields are those of PlannerConfig") from None
    elif not isinstance(value, PlannerConfig):
        raise ConfigError(f"planner_config must be a PlannerConfig, a dict or None, got {type(value).__name__}")
    lo, hi = _DT_RANGE
    if not lo <= value.dt <= hi:
        raise ConfigError(f"planner_config.dt={value.dt} s is outside [{lo}, {hi}] s (control at 10-500 Hz)")
    if value.yaw_window_rad is None:
        value = replace(value, yaw_window_rad=yaw_window(model))
    return value


def _per_axis(name: str, value, hi: float) -> NDArray[np.float64]:
    """A number or three numbers in [0, hi] as a ``(3,)`` array (one per rotation axis); else a ConfigError."""
    values = [value] * 3 if isinstance(value, (int, float, np.integer, np.floating)) else value
    if not isinstance(values, (list, tuple, np.ndarray)) or len(values) != 3:
        raise ConfigError(f"{name} must be a number or three numbers (tangent, normal, z), got {value!r}")
    return np.array([check_number(name, v, 0.0, hi) for v in values])


def _instance(name: str, value, cls):
    """``value`` when it is a ``cls`` or None, else a ConfigError naming ``name``."""
    if value is not None and not isinstance(value, cls):
        raise ConfigError(f"{name} must be a {cls.__name__} or None, got {type(value).__name__}")
    return value


def _check_image(image_obs, image_size, render_mode) -> None:
    if image_obs not in (None, "wrist_cam", "overview"):
        raise ConfigError(f"image_obs must be None, 'wrist_cam' or 'overview', got {image_obs!r}")
    if not (isinstance(image_size, (tuple, list)) and len(image_size) == 2
            and all(isinstance(v, int) and not isinstance(v, bool) and v >= 16 for v in image_size)
            and image_size[0] <= 640 and image_size[1] <= 480):
        raise ConfigError(f"image_size must be (width, height) within 640 x 480 px and >= 16, got {image_size!r}")
    if render_mode == "human":
        raise ConfigError("render_mode 'human' is not offered: the env opens no window (it renders headless, "
                          "MUJOCO_GL=egl); use render_mode='rgb_array' and show env.render()'s frames, or wrap "
                          "that env in gymnasium.wrappers.HumanRendering (needs pygame and a display)")
    if render_mode not in (None, "rgb_array"):
        raise ConfigError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")


def _check_residual(a: dict) -> None:
    """The base policy and where the residual acts, against the action mode."""
    base_policy, action_mode = a["base_policy"], a["action_mode"]
    if base_policy is not None and base_policy not in BASE_POLICIES:
        raise ConfigError(f"base_policy must be None or one of {sorted(BASE_POLICIES)}, got {base_policy!r}")
    if base_policy is not None and 3 not in ACTION_COMPONENTS[action_mode]:
        modes = sorted(m for m, c in ACTION_COMPONENTS.items() if 3 in c)
        raise ConfigError(f"base_policy {base_policy!r} acts on the normal offset: use an action_mode with one, "
                          f"{modes}, not {action_mode!r}")


def checked_arguments(a: dict) -> dict:
    """Check ``SoleDeburrEnv``'s arguments ``a`` (name -> value); the ones normalised, under their names.

    Returned: ``lighting`` (a Lighting or None), ``max_residual_deg`` (a ``(3,)`` array), ``max_steps``,
    ``action_repeat``, ``history``, ``reclamp`` (a ReclampConfig or None) and ``look`` (a LookConfig or None).
    """
    if a["perception"] not in ("oracle", "pipeline"):
        raise ConfigError(f"perception must be 'oracle' or 'pipeline', got {a['perception']!r}")
    if a["action_mode"] not in ACTION_COMPONENTS:
        raise ConfigError(f"action_mode must be one of {sorted(ACTION_COMPONENTS)}, got {a['action_mode']!r}")
    _check_image(a["image_obs"], a["image_size"], a["render_mode"])
    out = {"lighting": checked_lighting("lighting", a["lighting"]),
           "max_residual_deg": _per_axis("max_residual_deg", a["max_residual_deg"], 90.0)}
    if a["max_height_mm"] is not None:
        check_number("max_height_mm", a["max_height_mm"], 0.0, 25.0)
    for name, lo, hi in (("max_offset_mm", 0.0, 25.0), ("reward_scale", 0.0, 1e3), ("gouge_weight", 0.0, 1e3),
                         ("action_cost", 0.0, 1e3), ("progress_weight", 0.0, 1e3),
                         ("max_tracking_error_mm", 0.1, 1e3), ("residual_filter_s", 0.0, 10.0)):
        check_number(name, a[name], lo, hi)
    planner = a["planner"]
    if planner is not None and (isinstance(planner, type) or not callable(getattr(planner, "plan", None))):
        raise ConfigError(f"planner must be an object with a plan(context) method (an instance, not a class), "
                          f"got {planner!r}")
    outline = a["outline"]
    if outline is not None and not isinstance(outline, (str, Path, np.ndarray, list, tuple)):
        raise ConfigError(f"outline must be a CSV path or an (N, 2) array in mm, got {type(outline).__name__}")
    out["max_steps"] = None if a["max_steps"] is None else check_integer("max_steps", a["max_steps"], 1)
    for name in ("check_paths", "replan_looks_again", "observe_plan", "fit_rings"):
        if not isinstance(a[name], bool):
            raise ConfigError(f"{name} must be True or False, got {a[name]!r}")
    for name, cls in (("workpiece_config", WorkpieceConfig), ("ik_config", IKConfig),
                      ("cutting_config", CuttingConfig), ("force_config", CuttingForceConfig)):
        _instance(name, a[name], cls)
    _check_residual(a)
    out["action_repeat"] = check_integer("action_repeat", a["action_repeat"], 1, 50)
    if a["removal_reward"] not in REMOVAL_REWARDS:
        raise ConfigError(f"removal_reward must be one of {REMOVAL_REWARDS}, got {a['removal_reward']!r}")
    out["history"] = check_integer("history", a["history"], 0, 64)
    if a["residual_on"] not in RESIDUAL_ON:
        raise ConfigError(f"residual_on must be one of {RESIDUAL_ON}, got {a['residual_on']!r}")
    if a["residual_on"] != "output" and a["base_policy"] is None:
        raise ConfigError(f"residual_on={a['residual_on']!r} acts on a base policy's set-point or prediction: give "
                          "base_policy too")
    from deburr_env.perception.edge_refine import REFINER_BOXES

    if a["refiner_box"] not in REFINER_BOXES:
        raise ConfigError(f"refiner_box must be one of {REFINER_BOXES} (the edge refiner's box; 'fixed' keeps the "
                          f"memory flat), got {a['refiner_box']!r}")
    if a["side_wall"] not in ("seen", "either"):
        raise ConfigError(f"side_wall must be 'seen' (v0) or 'either', got {a['side_wall']!r}")
    out["reclamp"] = _reclamp(a["reclamp"])
    out["look"] = _look(a["look"])
    return out


def _reclamp(value) -> ReclampConfig | None:
    if isinstance(value, bool):
        return ReclampConfig() if value else None
    if not isinstance(value, ReclampConfig):
        raise ConfigError(f"reclamp must be True, False or a ReclampConfig, got {value!r}")
    return value


def _look(value) -> LookConfig | None:
    if value == "workshop":
        return LookConfig()
    if value is None or value == "plain":
        return None
    if not isinstance(value, LookConfig):
        raise ConfigError(f"look must be None, 'plain', 'workshop' or a LookConfig, got {value!r}")
    return value
