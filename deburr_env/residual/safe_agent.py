"""Residual agents on disk without pickle: policy weights as safetensors, everything else as JSON.

A Stable-Baselines3 ``.zip`` (and a ``VecNormalize`` file) unpickles Python
objects on load, so opening one runs whatever code it holds. An agent folder
holds instead:

* ``policy.safetensors``: the SB3 policy's tensors (actor and critics), nothing else;
* ``agent.json``: the manifest, with ``format`` (``"sole-deburr-agent"``), ``format_version``,
  ``algo`` (``ppo``, ``sac`` or ``td3``), ``policy_kwargs`` (network sizes, the activation by
  name), ``observation_space`` and ``action_space`` (Box shapes and bounds), ``env_id`` and
  ``env_kwargs`` (what the agent was trained on), ``normalization`` (the observation mean,
  variance, clip and epsilon of a ``VecNormalize``, or null), the ``sha256`` of the weights,
  and free ``training`` notes (command, seeds, steps, wall time, machine, scores).

Loading rebuilds the policy network from the manifest and reads the tensors;
nothing from the files is executed. A plan map (:class:`~deburr_env.residual.plan_map.PlanMap`,
``algo`` ``"plan-map"``: what episodic search trains) is stored the same way: one tensor of
weights per action component, the observation blocks it reads in ``plan_slices``.
:func:`convert_sb3_zip` turns a zip into this format once, behind an explicit ``allow_pickle=True``.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from deburr_env.exceptions import ConfigError, WeightsError
from deburr_env.provenance import provenance

import numpy as np
from numpy.typing import NDArray

__all__ = ["AGENT_FORMAT", "MANIFEST_NAME", "WEIGHTS_NAME", "SafeAgent", "convert_sb3_zip", "load_agent",
           "save_agent", "save_plan_map"]

AGENT_FORMAT = "sole-deburr-agent"
FORMAT_VERSION = 1
MANIFEST_NAME = "agent.json"
WEIGHTS_NAME = "policy.safetensors"
#: Activations a manifest may name (the only classes it can bring in).
_ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid")
#: policy_kwargs a manifest may hold (JSON values only; classes by name above).
_POLICY_KWARGS = ("net_arch", "activation_fn", "log_std_init", "use_sde", "use_expln", "clip_mean", "full_std",
                  "squash_output", "ortho_init", "n_critics", "share_features_extractor", "normalize_images")


def _algo(name: str):
    import stable_baselines3 as sb3

    algos = {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3}
    if name not in algos:
        raise ConfigError(f"agent algorithm {name!r} is not one of {sorted(algos)}")
    return algos[name]


def _box_to_json(space) -> dict[str, Any]:
    import gymnasium as gym

    if not isinstance(space, gym.spaces.Box):
        raise ConfigError(f"only Box spaces can be stored in an agent file, got {type(space).__name__}")

    def num(v: float) -> float | str:
        return v if math.isfinite(v) else ("inf" if v > 0 else "-inf")

    return {"type": "Box", "shape": list(space.shape), "dtype": str(space.dtype),
            "low": [num(float(v)) for v in np.ravel(space.low)], "high": [num(float(v)) for v in np.ravel(space.high)]}


def _box_from_json(d: Any):
    import gymnasium as gym

    try:
        if d["type"] != "Box":
            raise ValueError(f"space type {d['type']!r}")
        shape = tuple(int(v) for v in d["shape"])
        dtype = np.dtype(d["dtype"])
        low = np.array([float(v) for v in d["low"]], dtype).reshape(shape)
        high = np.array([float(v) for v in d["high"]], dtype).reshape(shape)
        return gym.spaces.Box(low, high, shape, dtype)
    except (KeyError, TypeError, ValueError) as exc:
        raise WeightsError(f"agent manifest has an invalid space ({exc}); expected a Box with shape, low, high, "
                           "dtype") from None


def _kwargs_to_json(policy_kwargs: dict[str, Any]) -> dict[str, Any]:
    out = {}
    for k, v in (policy_kwargs or {}).items():
        if k not in _POLICY_KWARGS:
            raise ConfigError(f"policy_kwargs[{k!r}] cannot be stored without pickle; allowed: {_POLICY_KWARGS}")
        if k == "activation_fn":
            if v.__name__ not in _ACTIVATIONS:
                raise ConfigError(f"activation {v.__name__} cannot be stored; allowed: {_ACTIVATIONS}")
            v = v.__name__
        out[k] = v
    json.dumps(out)  # raises TypeError for anything that is not plain data
    return out


def _kwargs_from_json(d: dict[str, Any]) -> dict[str, Any]:
    from torch import nn

    if not isinstance(d, dict) or set(d) - set(_POLICY_KWARGS):
        raise WeightsError(f"agent manifest has invalid policy_kwargs {d!r}; allowed keys: {_POLICY_KWARGS}")
    out = dict(d)
    if "activation_fn" in out:
        if out["activation_fn"] not in _ACTIVATIONS:
            raise WeightsError(f"agent manifest names activation {out['activation_fn']!r}; allowed: {_ACTIVATIONS}")
        out["activation_fn"] = getattr(nn, out["activation_fn"])
    return out


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


@dataclass
class SafeAgent:
    """A residual policy loaded from an agent folder: ``agent(obs) -> action``.

    Attributes:
        policy: The SB3 policy network (torch module, evaluation mode).
        manifest: The folder's ``agent.json``.
        observation_space: The observation space it was trained on.
        action_space: Its action space.
    """

    policy: Any
    manifest: dict[str, Any]
    observation_space: Any
    action_space: Any

    def __call__(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """The deterministic action for one observation (normalised as in training)."""
        x = np.asarray(obs, dtype=np.float32)
        if x.shape != self.observation_space.shape:
            raise ConfigError(f"observation of shape {x.shape} for an agent trained on {self.observation_space.shape}")
        norm = self.manifest.get("normalization")
        if norm:
            x = np.clip((x - self._mean) / np.sqrt(self._var + norm["epsilon"]), -norm["clip_obs"], norm["clip_obs"])
            x = x.astype(np.float32)
        action, _ = self.policy.predict(x, deterministic=True)
        return np.asarray(action, dtype=np.float32)

    def __post_init__(self) -> None:
        norm = self.manifest.get("normalization")
        if norm:
            self._mean = np.asarray(norm["obs_mean"], np.float64)
            self._var = np.asarray(norm["obs_var"], np.float64)


def save_agent(model, folder: str | Path, *, env_id: str = "SoleDeburr-v0", env_kwargs: dict | None = None,
               vec_normalize=None, training: dict | None = None) -> Path:
    """Write ``model`` (an SB3 PPO, SAC or TD3) into ``folder`` in the safe format; returns the folder.

    Args:
        model: The trained algorithm.
        folder: Output folder (created).
        env_id: The env it was trained on.
        env_kwargs: The env's arguments (JSON values).
        vec_normalize: A ``VecNormalize`` whose observation statistics the agent needs, or None.
        training: Free notes for the manifest (command, seeds, steps, wall time, machine, scores).
    """
    from safetensors.torch import save_model

    # A subclass (TD3BC) stores as the SB3 algorithm whose policy it trains.
    name = next((c.__name__.lower() for c in type(model).__mro__ if c.__name__.lower() in ("ppo", "sac", "td3")),
                type(model).__name__.lower())
    _algo(name)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    norm = None
    if vec_normalize is not None and vec_normalize.norm_obs:
        rms = vec_normalize.obs_rms
        norm = {"obs_mean": np.asarray(rms.mean).tolist(), "obs_var": np.asarray(rms.var).tolist(),
                "clip_obs": float(vec_normalize.clip_obs), "epsilon": float(vec_normalize.epsilon)}
    weights = folder / WEIGHTS_NAME
    save_model(model.policy, str(weights))
    policy_kwargs = dict(model.policy_kwargs)
    if getattr(model, "use_sde", False):
        policy_kwargs["use_sde"] = True  # on-policy algorithms pass it to the policy, not in policy_kwargs
    manifest = {"format": AGENT_FORMAT, "format_version": FORMAT_VERSION, "algo": name,
                "policy_kwargs": _kwargs_to_json(policy_kwargs),
                "observation_space": _box_to_json(model.observation_space),
                "action_space": _box_to_json(model.action_space), "env_id": env_id, "env_kwargs": env_kwargs or {},
                "normalization": norm, "weights": WEIGHTS_NAME, "sha256": _sha256(weights),
                "training": training or {}, "provenance": provenance()}
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return folder


def save_plan_map(plan_map, folder: str | Path, *, observation_space, action_space, env_id: str,
                  env_kwargs: dict | None = None, training: dict | None = None) -> Path:
    """Write a :class:`~deburr_env.residual.plan_map.PlanMap` into ``folder`` in the safe format; returns the folder."""
    from safetensors.numpy import save_file

    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    weights = folder / WEIGHTS_NAME
    save_file({name: np.ascontiguousarray(plan_map.weights[name]) for name in plan_map.components}, str(weights))
    manifest = {"format": AGENT_FORMAT, "format_version": FORMAT_VERSION, "algo": "plan-map", "policy_kwargs": {},
                "components": list(plan_map.components),
                "plan_slices": {k: list(v) for k, v in plan_map.slices.items()},
                "observation_space": _box_to_json(observation_space), "action_space": _box_to_json(action_space),
                "env_id": env_id, "env_kwargs": env_kwargs or {}, "normalization": None, "weights": WEIGHTS_NAME,
                "sha256": _sha256(weights), "training": training or {}, "provenance": provenance()}
    (folder / MANIFEST_NAME).write_text(json.dumps(manifest, indent=1, sort_keys=True) + "\n")
    return folder


def _load_plan_map(manifest: dict[str, Any], weights: Path, obs_space, act_space):
    from deburr_env.residual.plan_map import FEATURES, PlanMap

    from safetensors import SafetensorError
    from safetensors.numpy import load_file

    components, slices = manifest.get("components"), manifest.get("plan_slices")
    if not isinstance(components, list) or any(c not in FEATURES for c in components) or \
            len(components) != int(np.prod(act_space.shape)):
        raise WeightsError(f"{MANIFEST_NAME}: 'components' must list the action's {int(np.prod(act_space.shape))} "
                           f"residual components, each one of {sorted(FEATURES)}; got {components!r}")
    try:
        located = {str(k): (int(v[0]), int(v[1])) for k, v in slices.items()}
    except (AttributeError, TypeError, ValueError, IndexError):
        raise WeightsError(f"{MANIFEST_NAME}: 'plan_slices' must map block names to [start, stop]") from None
    n = int(np.prod(obs_space.shape))
    if any(not 0 <= a < b <= n for a, b in located.values()):
        raise WeightsError(f"{MANIFEST_NAME}: a plan slice lies outside the {n}-long observation")
    try:
        tensors = load_file(str(weights))
    except (SafetensorError, OSError, ValueError) as exc:
        raise WeightsError(f"{weights} is not a safetensors file: {exc}") from None
    return PlanMap(tuple(components), {c: tensors.get(c, np.zeros(0)) for c in components}, located, n)


def _read_manifest(folder: Path) -> dict[str, Any]:
    path = folder / MANIFEST_NAME
    if not path.is_file():
        raise WeightsError(f"{folder} holds no {MANIFEST_NAME}: not an agent folder (save one with save_agent, or "
                           "convert a Stable-Baselines3 zip with deburr-convert-agent)")
    try:
        manifest = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise WeightsError(f"{path} is not valid JSON: {exc}") from None
    if not isinstance(manifest, dict) or manifest.get("format") != AGENT_FORMAT:
        raise WeightsError(f"{path} is not a {AGENT_FORMAT} manifest (its 'format' field is missing or wrong)")
    if manifest.get("format_version") != FORMAT_VERSION:
        raise WeightsError(f"{path} has format_version {manifest.get('format_version')!r}; this package reads "
                           f"{FORMAT_VERSION}")
    for key in ("algo", "policy_kwargs", "observation_space", "action_space", "sha256"):
        if key not in manifest:
            raise WeightsError(f"{path} lacks the field {key!r}")
    return manifest


def _check_normalization(norm: Any, obs_space, where: Path) -> None:
    """A manifest's ``normalization``: None, or finite means, non-negative variances of the observation's size."""
    if norm is None:
        return
    fix = "save the agent again with save_agent"
    if not isinstance(norm, dict):
        raise WeightsError(f"{where}: 'normalization' must be an object or null, got {type(norm).__name__}; {fix}")
    n = int(np.prod(obs_space.shape))
    for key in ("obs_mean", "obs_var"):
        try:
            v = np.asarray(norm.get(key), dtype=np.float64)
        except (TypeError, ValueError):
            v = np.zeros(0)
        if v.shape != (n,) or not np.isfinite(v).all():
            raise WeightsError(f"{where}: normalization.{key} must be {n} finite numbers; {fix}")
        if key == "obs_var" and (v < 0).any():
            raise WeightsError(f"{where}: normalization.obs_var holds negative variances; {fix}")
    for key in ("clip_obs", "epsilon"):
        value = norm.get(key)
        if not isinstance(value, (int, float)) or isinstance(value, bool) or not math.isfinite(value) or value <= 0:
            raise WeightsError(f"{where}: normalization.{key} must be a positive number, got {value!r}; {fix}")


def load_agent(path: str | Path) -> SafeAgent:
    """Load an agent folder (or its ``agent.json``) without executing anything from it.

    Raises:
        WeightsError: not an agent folder, a corrupt or replaced weights file (sha256), an invalid
            manifest, or tensors that do not fit the network it describes.
        ConfigError: ``path`` is a pickled Stable-Baselines3 zip.
    """
    path = Path(path)
    if path.suffix == ".zip":
        raise ConfigError(f"{path} is a Stable-Baselines3 zip: loading it unpickles, which can run any code it "
                          "holds. Convert it once, if you trust it: deburr-convert-agent --allow-pickle "
                          f"{path} OUT_DIR; then load OUT_DIR")
    folder = path.parent if path.name == MANIFEST_NAME else path
    if not folder.is_dir():
        raise WeightsError(f"agent folder {folder} does not exist")
    manifest = _read_manifest(folder)
    weights = folder / str(manifest.get("weights", WEIGHTS_NAME))
    if not weights.is_file():
        raise WeightsError(f"{weights} missing beside {MANIFEST_NAME}")
    if _sha256(weights) != manifest["sha256"]:
        raise WeightsError(f"{weights} does not match the sha256 in {MANIFEST_NAME}: corrupt or replaced")
    obs_space = _box_from_json(manifest["observation_space"])
    act_space = _box_from_json(manifest["action_space"])
    if manifest["algo"] == "plan-map":
        return SafeAgent(_load_plan_map(manifest, weights, obs_space, act_space), manifest, obs_space, act_space)
    algo = _algo(str(manifest["algo"]))
    policy_cls = algo.policy_aliases["MlpPolicy"]
    _check_normalization(manifest.get("normalization"), obs_space, folder / MANIFEST_NAME)
    try:
        policy = policy_cls(obs_space, act_space, lambda _: 0.0, **_kwargs_from_json(manifest["policy_kwargs"]))
    except (TypeError, ValueError, RuntimeError) as exc:  # torch refuses negative or zero layer widths
        raise WeightsError(f"{MANIFEST_NAME} describes no valid {manifest['algo']} policy: {exc}") from None
    from safetensors.torch import load_model

    try:
        load_model(policy, str(weights))
    except Exception as exc:  # wrong sizes or names
        raise WeightsError(f"{weights} does not fit the policy its manifest describes: {exc}") from None
    policy.set_training_mode(False)
    return SafeAgent(policy, manifest, obs_space, act_space)


def convert_sb3_zip(zip_path: str | Path, folder: str | Path, *, allow_pickle: bool = False,
                    vec_normalize_path: str | Path | None = None, env_kwargs: dict | None = None,
                    env_id: str = "SoleDeburr-v0") -> Path:
    """Load a Stable-Baselines3 zip (unpickling: ``allow_pickle`` must be True) and write it in the safe format.

    ``env_id`` and ``env_kwargs`` say what it was trained on (an rl_zoo3 run's ``--env`` and
    ``env_kwargs``); the registered arguments of ``env_id`` are added, so that the benchmark
    rebuilds the same task.
    """
    if not allow_pickle:
        raise ConfigError(f"converting {zip_path} unpickles it, which runs any code it holds; pass allow_pickle=True "
                          "(--allow-pickle) only for a file you trust")
    import stable_baselines3 as sb3

    zip_path = Path(zip_path)
    if zip_path.is_dir():
        found = sorted(str(p) for p in zip_path.rglob("*.zip"))
        listing = f"it holds {', '.join(found[:6])}{' ...' if len(found) > 6 else ''}" if found else "it holds no .zip"
        raise ConfigError(f"{zip_path} is a folder, not a Stable-Baselines3 .zip: give the model file ({listing}; "
                          "an rl_zoo3 run folder keeps ENV_ID.zip, and its VecNormalize in ENV_ID/vecnormalize.pkl)")
    if not zip_path.is_file():
        raise ConfigError(f"{zip_path} not found: give the path of a Stable-Baselines3 .zip")
    model = None
    for algo in (sb3.PPO, sb3.SAC, sb3.TD3):
        try:
            model = algo.load(zip_path, device="cpu")
            break
        except Exception:  # noqa: BLE001  (try the next algorithm)
            continue
    if model is None:
        raise ConfigError(f"{zip_path} is not a PPO, SAC or TD3 model saved by Stable-Baselines3")
    vec = None
    if vec_normalize_path is not None:
        from stable_baselines3.common.vec_env import VecNormalize

        with open(vec_normalize_path, "rb") as f:
            import pickle

            vec = pickle.load(f)  # noqa: S301  (the user opted in with allow_pickle)
        if not isinstance(vec, VecNormalize):
            raise ConfigError(f"{vec_normalize_path} holds no VecNormalize")
    import gymnasium as gym

    try:
        registered = dict(gym.spec(env_id).kwargs or {})
    except gym.error.Error as exc:
        raise ConfigError(f"unknown env id {env_id!r}: {exc}") from None
    return save_agent(model, folder, env_id=env_id, env_kwargs={**registered, **(env_kwargs or {})},
                      vec_normalize=vec, training={"converted_from": str(zip_path)})
