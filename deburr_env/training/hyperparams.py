"""Hyperparameters in rl-baselines3-zoo's format: ``agents/hyperparams/<algo>.yml``, keyed by env id.

The same file trains with ``python -m rl_zoo3.train --algo sac --env SoleDeburrCell-v0
--gym-packages deburr_env --conf-file agents/hyperparams/sac.yml --num-threads 1`` and with
``deburr-train``.
rl_zoo3 evaluates strings such as ``policy_kwargs: "dict(net_arch=[256, 256])"`` as Python;
:func:`load_hyperparams` reads the same strings without running them (literal values and the
activation names of ``torch.nn`` only), so that a hyperparameter file cannot execute code here.

Handled as rl_zoo3 does: ``n_timesteps``, ``policy``, ``n_envs``, ``normalize`` (a bool, a dict,
or a ``"dict(...)"`` string of ``VecNormalize`` arguments; its ``gamma`` follows the algorithm's),
``env_kwargs``, ``policy_kwargs``, schedules ``"lin_<value>"`` for ``learning_rate``,
``clip_range`` and ``clip_range_vf``, ``train_freq`` as a list, and ``noise_type`` /
``noise_std`` (``normal`` or ``ornstein-uhlenbeck`` action noise). Keys naming Python objects
(``env_wrapper``, ``callback``, ``vec_env_wrapper``, ``replay_buffer_class``) and
``frame_stack`` are refused with a message; the rest go to the algorithm's constructor.
"""

from __future__ import annotations

import ast
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from deburr_env.exceptions import ConfigError
from deburr_env.text_file import read_yaml

__all__ = ["ALGOS", "Hyperparams", "build_algo_kwargs", "load_hyperparams", "parse_call_dict", "read_yaml"]


#: Algorithms ``deburr-train`` trains (the safe agent format stores these; ``td3bc`` is TD3 with a
#: behaviour-cloning term toward the base controller, :mod:`~deburr_env.training.td3_bc`, stored as ``td3``).
ALGOS = ("ppo", "sac", "td3", "td3bc")
_REFUSED = ("env_wrapper", "callback", "vec_env_wrapper", "replay_buffer_class", "replay_buffer_kwargs",
            "frame_stack")
_SCHEDULED = ("learning_rate", "clip_range", "clip_range_vf")
_ACTIVATIONS = ("ReLU", "Tanh", "ELU", "LeakyReLU", "SiLU", "GELU", "Sigmoid")


@dataclass(frozen=True)
class Hyperparams:
    """One entry of a hyperparameter file, split the way the trainer needs it.

    Attributes:
        algo: ``ppo``, ``sac`` or ``td3``.
        env_id: The Gymnasium id it trains on.
        n_timesteps: Training steps.
        policy: SB3 policy name (``MlpPolicy``).
        n_envs: Parallel envs.
        normalize: ``VecNormalize`` arguments, or None for no normalisation.
        env_kwargs: Extra arguments of the env.
        algo_kwargs: Arguments of the algorithm's constructor, schedules and noise as written
            (:func:`build_algo_kwargs` turns them into objects).
        entry: The file's entry as written (for the manifest).
    """

    algo: str
    env_id: str
    n_timesteps: int
    policy: str
    n_envs: int
    normalize: dict | None
    env_kwargs: dict
    algo_kwargs: dict
    entry: dict = field(default_factory=dict)


def parse_call_dict(text: str, what: str) -> dict[str, Any]:
    """``"dict(a=1, b=[2, 3], activation_fn=nn.ReLU)"`` (or a dict literal) as a dict, without evaluating it.

    Activations are kept by name (``"ReLU"``): the safe agent format stores them so.
    """
    try:
        node = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as exc:
        raise ConfigError(f"{what}: {text!r} is not a dict(...) expression: {exc.msg}") from None

    def value(v: ast.expr) -> Any:
        if isinstance(v, ast.Attribute) and v.attr in _ACTIVATIONS:
            return v.attr  # nn.ReLU, th.nn.ReLU, torch.nn.ReLU
        if isinstance(v, ast.Call) and isinstance(v.func, ast.Name) and v.func.id == "dict":
            return call(v)
        try:
            return ast.literal_eval(v)
        except ValueError:
            raise ConfigError(f"{what}: {ast.unparse(v)!r} is not a literal value or a torch.nn activation "
                              f"({', '.join(_ACTIVATIONS)}); this loader evaluates nothing") from None

    def call(n: ast.Call) -> dict[str, Any]:
        if n.args or any(k.arg is None for k in n.keywords):
            raise ConfigError(f"{what}: write dict(key=value, ...), got {ast.unparse(n)!r}")
        return {k.arg: value(k.value) for k in n.keywords}

    if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "dict":
        return call(node)
    if isinstance(node, ast.Dict):
        return {ast.literal_eval(k): value(v) for k, v in zip(node.keys, node.values)}
    raise ConfigError(f"{what}: {text!r} is not a dict(...) expression")


def _count(value: Any, where: str) -> int:
    """A positive whole number given as an int, a float (``1e6``) or such a string (``"1e6"``)."""
    try:
        n = float(value)
    except (TypeError, ValueError):
        n = float("nan")
    if isinstance(value, bool) or not (n >= 1 and n == int(n) and n < 2**53):
        raise ConfigError(f"{where} must be a positive whole number, got {value!r}")
    return int(n)


def load_hyperparams(path: str | Path, env_id: str, algo: str) -> Hyperparams:
    """The entry for ``env_id`` in the rl-zoo hyperparameter file ``path`` of algorithm ``algo``.

    Raises:
        ConfigError: no such file, not YAML, no entry for the env, an unknown algorithm, or a key
            this trainer does not take (see the module docstring).
    """
    if algo not in ALGOS:
        raise ConfigError(f"algorithm {algo!r} is not one of {ALGOS}")
    path = Path(path)
    table = read_yaml(path, "hyperparameter file")
    if not isinstance(table, dict) or env_id not in table:
        names = sorted(table) if isinstance(table, dict) else []
        raise ConfigError(f"{path} has no entry for {env_id!r}; it has {names}")
    if not isinstance(table[env_id], dict):
        raise ConfigError(f"{path} [{env_id}]: an entry is a mapping of hyperparameters, got "
                          f"{table[env_id]!r}")
    entry = dict(table[env_id])
    refused = sorted(set(entry) & set(_REFUSED))
    if refused:
        raise ConfigError(f"{path} [{env_id}]: {refused} name Python objects or wrappers, which deburr-train does "
                          "not take; rl_zoo3.train does")
    kw = dict(entry)
    n_timesteps = _count(kw.pop("n_timesteps", 1e6), f"{path} [{env_id}] n_timesteps")
    policy = kw.pop("policy", "MlpPolicy")
    if policy != "MlpPolicy":
        raise ConfigError(f"{path} [{env_id}]: policy {policy!r}; the safe agent format stores MlpPolicy only")
    n_envs = _count(kw.pop("n_envs", 1), f"{path} [{env_id}] n_envs")
    normalize = kw.pop("normalize", False)
    if isinstance(normalize, str):
        normalize = parse_call_dict(normalize, f"{path} [{env_id}] normalize")
    elif normalize is True:
        normalize = {}
    elif normalize is False or normalize is None:
        normalize = None
    elif not isinstance(normalize, dict):
        raise ConfigError(f"{path} [{env_id}]: normalize must be a bool, a dict or 'dict(...)', got {normalize!r}")
    if normalize is not None and "gamma" in kw:
        normalize = {**normalize, "gamma": kw["gamma"]}
    env_kwargs = kw.pop("env_kwargs", {}) or {}
    if isinstance(env_kwargs, str):
        env_kwargs = parse_call_dict(env_kwargs, f"{path} [{env_id}] env_kwargs")
    if isinstance(kw.get("policy_kwargs"), str):
        kw["policy_kwargs"] = parse_call_dict(kw["policy_kwargs"], f"{path} [{env_id}] policy_kwargs")
    if isinstance(kw.get("train_freq"), list):
        kw["train_freq"] = tuple(kw["train_freq"])
    return Hyperparams(algo, env_id, n_timesteps, policy, n_envs, normalize, dict(env_kwargs), kw, entry)


def build_algo_kwargs(hp: Hyperparams, n_actions: int) -> dict[str, Any]:
    """The algorithm's constructor arguments as objects: schedules, action noise, activation classes."""
    import numpy as np
    import torch
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kw = dict(hp.algo_kwargs)
    for key in _SCHEDULED:
        v = kw.get(key)
        if isinstance(v, str):
            kind, _, start = v.partition("_")
            if kind != "lin":
                raise ConfigError(f"{key}: schedule {v!r}; only lin_<value> is known")
            kw[key] = _linear(float(start))
    noise_type, noise_std = kw.pop("noise_type", None), kw.pop("noise_std", 0.0)
    if noise_type is not None:
        # One std for every component (rl-zoo), or one per component (a list of n_actions numbers).
        try:
            sigma = np.asarray(noise_std, np.float64) * np.ones(n_actions) if np.ndim(noise_std) == 0 else \
                np.asarray(noise_std, np.float64)
        except (TypeError, ValueError):
            sigma = np.full(0, np.nan)
        if sigma.shape != (n_actions,) or not np.all(np.isfinite(sigma)) or np.any(sigma < 0):
            raise ConfigError(f"noise_std must be a non-negative number or {n_actions} of them, got {noise_std!r}")
        mean = np.zeros(n_actions)
        if noise_type == "normal":
            kw["action_noise"] = NormalActionNoise(mean, sigma)
        elif noise_type == "ornstein-uhlenbeck":
            kw["action_noise"] = OrnsteinUhlenbeckActionNoise(mean, sigma)
        else:
            raise ConfigError(f"noise_type {noise_type!r}: 'normal' or 'ornstein-uhlenbeck'")
    pk = dict(kw.get("policy_kwargs", {}))
    if isinstance(pk.get("activation_fn"), str):
        pk["activation_fn"] = getattr(torch.nn, pk["activation_fn"])
    if pk:
        kw["policy_kwargs"] = pk
    return kw


class _linear:
    """``progress_remaining -> start * progress_remaining`` (rl_zoo3's ``lin_`` schedule), picklable."""

    def __init__(self, start: float) -> None:
        self.start = start

    def __call__(self, progress_remaining: float) -> float:
        return self.start * progress_remaining
