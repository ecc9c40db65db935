"""One benchmark task, as a worker runs it (a local process or a Ray task): its env, its episode, its row.

The local backend (:mod:`~deburr_env.benchmark.run`) and the Ray backend
(:mod:`~deburr_env.benchmark.ray_backend`) both run :func:`_task`; it lives here, below both, so
that neither imports the other back.
"""

from __future__ import annotations

import importlib
import time

from deburr_env.benchmark.report import SCORE_KEYS
from deburr_env.benchmark.suites import Episode

import numpy as np

__all__ = ["error_row", "run_episode"]

#: Per process: (planner spec, uncertainty, reclamp, look, version) -> (env, policy).
_ENVS: dict[tuple[str, str, bool, str, int], tuple] = {}


def _env_for(spec: str, uncertainty: str = "none", reclamp: bool = True, look: str = "plain", version: int = 0):
    if (spec, uncertainty, reclamp, look, version) not in _ENVS:
        from deburr_env import NEXT_VERSION_KWARGS
        from deburr_env.benchmark.registry import make_planner
        from deburr_env.envs.sole_deburr import SoleDeburrEnv
        from deburr_env.exceptions import ConfigError

        bench = make_planner(spec)
        env = SoleDeburrEnv(planner=bench.planner, **{**bench.env_kwargs, "uncertainty": uncertainty,
                                                      "reclamp": reclamp, "look": None if look == "plain" else look,
                                                      **(NEXT_VERSION_KWARGS if version == 1 else {})})
        if bench.policy is not None and getattr(bench.policy, "action_space", env.action_space).shape != \
                env.action_space.shape:
            raise ConfigError(f"planner {spec!r}: its agent acts in {bench.policy.action_space.shape}, the env in "
                              f"{env.action_space.shape}")
        _ENVS[spec, uncertainty, reclamp, look, version] = (env, bench.policy)
    return _ENVS[spec, uncertainty, reclamp, look, version]


def run_episode(spec: str, ep: Episode, uncertainty: str = "none", reclamp: bool = True, look: str = "plain",
                version: int = 0) -> dict:
    """Run one episode of ``ep`` with planner ``spec`` in a cell with errors ``uncertainty``; its row of scores.

    ``reclamp``: the second clamping and pass (the env's default); False keeps one pass. ``look``: ``"plain"``
    or ``"workshop"`` (:mod:`~deburr_env.sim.look`). ``version`` 1: the arguments of ``SoleDeburr-v1``
    (:data:`~deburr_env.NEXT_VERSION_KWARGS`, its look among them). A policy with an
    ``on_reset(env)`` method (the privileged ``oracle-correction``) is told of each reset and each new pass.
    """
    env, policy = _env_for(spec, uncertainty, reclamp, look, version)
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=ep.seed, options=ep.options)
    if callable(getattr(policy, "on_reset", None)):
        policy.on_reset(env)
    core = env.unwrapped
    check = core.path_check if core.check_paths else core.path_checker.check(core.path)
    zero = np.zeros(env.action_space.shape, np.float32)
    steps, total = 0, 0.0
    while True:
        action = zero if policy is None else policy(obs)
        obs, reward, term, trunc, info = env.step(action)
        steps += 1
        total += reward
        if term or trunc:
            break
        if info.get("new_pass") and callable(getattr(policy, "on_reset", None)):
            policy.on_reset(env)  # a new path on a sole clamped again
    row = {"planner": spec, "seed": ep.seed, "family": ep.family, "side": ep.side, "lighting": ep.lighting,
           "steps": steps, "seconds": time.perf_counter() - t0, "failure": info["failure"],
           "path_check": check.reason, "uncertainty": uncertainty, "reclamp": reclamp, "look": look,
           "env_version": version, "return": total}
    row.update({k: float(info[k]) for k in SCORE_KEYS if k != "net_removed_mm2"})
    row["seconds_reclamp"] = float(info["reclamp_seconds"])
    row["net_removed_mm2"] = row["removed_burr_mm2"] - row["gouge_mm2"]
    return row


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)  # one process per core


def error_row(task: tuple[str, Episode, tuple[str, ...], str, str, bool, str, int], exc: BaseException) -> dict:
    """The row of a task that raised ``exc``: its episode, and ``failure`` = ``"error: ..."``."""
    spec, ep, _, suite_name, uncertainty, reclamp, look, version = task
    return {"planner": spec, "seed": ep.seed, "family": ep.family, "side": ep.side, "lighting": ep.lighting,
            "steps": 0, "seconds": 0.0, "failure": f"error: {type(exc).__name__}: {exc}",
            "uncertainty": uncertainty, "reclamp": reclamp, "look": look, "env_version": version, "suite": suite_name}


def _task(args: tuple[str, Episode, tuple[str, ...], str, str, bool, str, int]) -> dict:
    spec, ep, plugins, suite_name, uncertainty, reclamp, look, version = args
    try:
        for module in plugins:
            importlib.import_module(module)
        row = run_episode(spec, ep, uncertainty, reclamp, look, version)
    except Exception as exc:  # noqa: BLE001  (one broken episode must not discard the others)
        _ENVS.pop((spec, uncertainty, reclamp, look, version), None)  # the env may be left half reset
        return error_row(args, exc)
    row["suite"] = suite_name
    return row
