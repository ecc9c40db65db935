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

__all__ = ["BEYOND_REACH", "error_row", "run_episode"]

#: A sole whose privileged correction is clipped by the task's bounds in more than this share of its cut
#: decisions is beyond the residual's reach (flagged in its row, counted apart in the tables).
BEYOND_REACH = 0.05


def _ceiling_clipped(core) -> float:
    """Share of the path's cut samples at which the privileged correction's normal or height offset lies
    beyond the env's bounds (``max_offset_mm``, ``max_height_mm``)."""
    from deburr_env.planning.toolpath import CUT
    from deburr_env.residual.oracle_correction import correction_offsets_m

    cut = core.path.segment == CUT
    if core.cell_errors is None or not cut.any():
        return 0.0
    offsets = correction_offsets_m(core)[cut]
    return float(np.mean((np.abs(offsets[:, 0]) >= core.max_offset) | (np.abs(offsets[:, 1]) >= core.max_height)))

#: Per process: (planner spec, uncertainty, reclamp, look, version, cell) -> (env, policy).
_ENVS: dict[tuple, tuple] = {}


def _env_for(spec: str, uncertainty: str = "none", reclamp: bool = True, look: str = "plain", version: int = 0,
             cell: int | None = None):
    key = (spec, uncertainty, reclamp, look, version, cell)
    if key not in _ENVS:
        from deburr_env import ENV_IDS
        from deburr_env.benchmark.registry import make_planner
        from deburr_env.envs.sole_deburr import SoleDeburrEnv
        from deburr_env.exceptions import ConfigError

        bench = make_planner(spec)
        if cell is not None and bench.in_cell is not None:
            bench = bench.in_cell(uncertainty)  # the same method in the in-cell task
        extra = {} if cell is None else {"cell": cell}
        env = SoleDeburrEnv(planner=bench.planner, **{**bench.env_kwargs, "uncertainty": uncertainty,
                                                      "reclamp": reclamp, "look": None if look == "plain" else look,
                                                      **ENV_IDS[f"SoleDeburr-v{version}"], **extra})
        if bench.policy is not None and getattr(bench.policy, "action_space", env.action_space).shape != \
                env.action_space.shape:
            raise ConfigError(f"planner {spec!r}: its agent acts in {bench.policy.action_space.shape}, the env in "
                              f"{env.action_space.shape}")
        _ENVS[key] = (env, bench.policy)
    return _ENVS[key]


def run_episode(spec: str, ep: Episode, uncertainty: str = "none", reclamp: bool = True, look: str = "plain",
                version: int = 0, cell: int | None = None) -> dict:
    """Run one episode of ``ep`` with planner ``spec`` in a cell with errors ``uncertainty``; its row of scores.

    ``reclamp``: the second clamping and pass (the env's default); False keeps one pass. ``look``: ``"plain"``
    or ``"workshop"`` (:mod:`~deburr_env.sim.look`). ``version`` 1 or 2: the arguments of ``SoleDeburr-v1`` or ``-v2``
    (:data:`~deburr_env.NEXT_VERSION_KWARGS`, its look among them). A policy with an
    ``on_reset(env)`` method (the privileged ``oracle-correction``) is told of each reset and each new pass.
    ``cell``: a fixed cell (:mod:`~deburr_env.sim.cells`): its errors hold for every sole, and the planners
    that have one run in the in-cell task (``BenchPlanner.in_cell``); rows then carry ``ceiling_clipped_fraction``
    (the privileged correction's cut decisions beyond the task's reach) and ``beyond_reach``.
    """
    env, policy = _env_for(spec, uncertainty, reclamp, look, version, cell)
    t0 = time.perf_counter()
    obs, _ = env.reset(seed=ep.seed, options=ep.options)
    if callable(getattr(policy, "on_reset", None)):
        policy.on_reset(env)
    core = env.unwrapped
    check = core.path_check if core.check_paths else core.path_checker.check(core.path)
    clipped = _ceiling_clipped(core) if cell is not None else None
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
    if cell is not None:
        row.update(cell=cell, ceiling_clipped_fraction=clipped, beyond_reach=clipped > BEYOND_REACH)
    row.update({k: float(info[k]) for k in SCORE_KEYS if k != "net_removed_mm2"})
    row["seconds_reclamp"] = float(info["reclamp_seconds"])
    row["net_removed_mm2"] = row["removed_burr_mm2"] - row["gouge_mm2"]
    return row


def _worker_init() -> None:
    import torch

    torch.set_num_threads(1)  # one process per core


def error_row(task: tuple, exc: BaseException) -> dict:
    """The row of a task that raised ``exc``: its episode, and ``failure`` = ``"error: ..."``."""
    spec, ep, _, suite_name, uncertainty, reclamp, look, version, *rest = task
    row = {"planner": spec, "seed": ep.seed, "family": ep.family, "side": ep.side, "lighting": ep.lighting,
           "steps": 0, "seconds": 0.0, "failure": f"error: {type(exc).__name__}: {exc}",
           "uncertainty": uncertainty, "reclamp": reclamp, "look": look, "env_version": version, "suite": suite_name}
    if rest and rest[0] is not None:
        row["cell"] = rest[0]
    return row


def _task(args: tuple) -> dict:
    """One task: ``(spec, episode, plugins, suite, uncertainty, reclamp, look, version[, cell])``."""
    spec, ep, plugins, suite_name, uncertainty, reclamp, look, version, *rest = args
    cell = rest[0] if rest else None
    try:
        for module in plugins:
            importlib.import_module(module)
        row = run_episode(spec, ep, uncertainty, reclamp, look, version, cell)
    except Exception as exc:  # noqa: BLE001  (one broken episode must not discard the others)
        _ENVS.pop((spec, uncertainty, reclamp, look, version, cell), None)  # the env may be left half reset
        return error_row(args, exc)
    row["suite"] = suite_name
    return row
