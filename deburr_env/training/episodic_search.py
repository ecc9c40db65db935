"""Episodic policy search in a cell: CMA-ES over the weights of a plan map, fitness the episode's return.

Robot learning often searches a low-dimensional policy episode by episode instead of step by
step (PoWER, PI², CMA-ES: Kober & Peters 2009; Stulp & Sigaud 2013). Here the policy is a
:class:`~deburr_env.residual.plan_map.PlanMap` (about 20 weights: the cell's miss as a linear
map of where on the sole the plan is) on ``force-control`` in one cell; CMA-ES (``cma``,
Hansen's pycma) samples a population of weight vectors per generation, runs each on the *same*
new training sole of the cell (common random numbers: the ranking compares the policies, not
the soles) and moves its distribution toward the better returns. Only the reward is read: no
privileged input, no force model.

- Start: all weights zero, which is ``force-control`` alone (the ``start`` agent).
- Exploration, sized to the misses: the search starts with a standard deviation per weight such
  that each action component moves by ``exploration`` (in the task's units: mm, deg; the
  hyperparameter file's) at the features' typical size on the first training sole.
- Evaluation: every ``eval_every`` generations, the distribution's mean on the cell's
  validation soles (:func:`~deburr_env.sim.cells.cell_seeds`), logged to ``eval.csv``; the best
  mean so far is kept as ``best`` (the one a run ships), the last as ``agent``.
- Checkpoint: after every generation (the optimiser's state, pickled by pycma, and the run's
  counters), sealed as ``deburr-train``'s are (:mod:`~deburr_env.training.checkpoint_seal`: a run
  folder this user's runs did not write is refused before anything in it is read); running the
  same command again carries on. Only ``best``, ``agent`` and ``start`` are meant for others: safe
  format, no pickle.
"""

from __future__ import annotations

import csv
import json
import os
import platform
import time
from dataclasses import dataclass, field
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.training.callbacks import EVAL_FIELDS as SB3_EVAL_FIELDS
from deburr_env.validation import check_integer, check_number

import numpy as np

__all__ = ["SearchConfig", "episode_scores", "load_search_config", "search_plan_map"]

#: Columns of ``eval.csv``: the SB3 runs' (the learning curves read both alike), and the generation.
EVAL_FIELDS = (*SB3_EVAL_FIELDS, "generation")
#: Units of each component's exploration: the env's bound of that component, in the same unit.
_UNITS = {"tilt_tangent": "deg", "tilt_normal": "deg", "turn": "deg", "offset": "mm", "height": "mm"}


@dataclass(frozen=True)
class SearchConfig:
    """Settings of one search (an entry of ``agents/hyperparams/cmaes.yml``).

    Attributes:
        generations: Generations to run (at most).
        max_timesteps: Training env steps (decisions) after which no new generation starts.
        popsize: Policies per generation.
        soles_per_generation: New training soles of each generation; every policy of the generation runs on
            each of them and its fitness is its mean return (more soles: a ranking less swayed by one sole).
        exploration: Component -> starting spread of its action, in the task's units (mm, deg).
        eval_every: Generations between evaluations of the mean on the validation soles.
        val_soles: How many of the cell's validation soles each evaluation runs (at most its 8).
        workers: Processes that run a generation's episodes.
        env_kwargs: Extra arguments of the env (besides ``cell``).
    """

    generations: int = 80
    max_timesteps: int = 300_000
    popsize: int = 12
    soles_per_generation: int = 1
    exploration: dict = field(default_factory=lambda: {"offset": 3.0, "height": 0.5, "tilt_tangent": 0.5,
                                                       "tilt_normal": 0.5, "turn": 2.0})
    eval_every: int = 10
    val_soles: int = 8
    workers: int = 2
    env_kwargs: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        check_integer("generations", self.generations, 1)
        check_integer("max_timesteps", self.max_timesteps, 1)
        check_integer("popsize", self.popsize, 2, 1000)
        check_integer("soles_per_generation", self.soles_per_generation, 1, 100)
        check_integer("eval_every", self.eval_every, 1)
        check_integer("val_soles", self.val_soles, 1, 8)
        check_integer("workers", self.workers, 1, 64)
        if not isinstance(self.exploration, dict) or set(self.exploration) - set(_UNITS):
            raise ConfigError(f"exploration must map components {sorted(_UNITS)} to spreads, got {self.exploration!r}")
        for name, v in self.exploration.items():
            check_number(f"exploration[{name!r}]", v, 0.0, 100.0)


def load_search_config(path: str | Path, env_id: str, **overrides) -> SearchConfig:
    """The entry for ``env_id`` in the hyperparameter file ``path`` (keys: the fields of :class:`SearchConfig`)."""
    from dataclasses import fields

    from deburr_env.text_file import read_yaml

    table = read_yaml(Path(path), "hyperparameter file")
    if not isinstance(table, dict) or not isinstance(table.get(env_id), dict):
        names = sorted(table) if isinstance(table, dict) else []
        raise ConfigError(f"{path} has no entry for {env_id!r}; it has {names}")
    entry = dict(table[env_id])
    known = {f.name for f in fields(SearchConfig)}
    unknown = sorted(set(entry) - known)
    if unknown:
        raise ConfigError(f"{path} [{env_id}]: unknown keys {unknown}; a search entry takes {sorted(known)}")
    return SearchConfig(**{**entry, **{k: v for k, v in overrides.items() if v is not None}})


def episode_scores(env, policy, seed: int, options: dict | None = None) -> dict[str, float]:
    """Run one episode of ``env`` from reset ``seed`` (and ``options``) under ``policy`` (``obs -> action``); its
    return and scores."""
    obs, _ = env.reset(seed=int(seed), options=options)
    total, steps = 0.0, 0
    while True:
        obs, reward, terminated, truncated, info = env.step(policy(obs))
        total += float(reward)
        steps += 1
        if terminated or truncated:
            break
    return {"return": total, "steps": float(steps), "failures": float(bool(info["failure"])),
            **{k: float(info[k]) for k in ("removed_burr_fraction", "removed_clamp_free_fraction", "gouge_mm2",
                                           "tracking_error_mm")}}


# -- the workers: one env each, made once -----------------------------------------------------------------
_WORKER: dict = {}


def _worker_init(env_id: str, env_kwargs: dict) -> None:
    import deburr_env  # noqa: F401  (registers the ids)
    from deburr_env.residual.plan_map import PlanMap

    import gymnasium as gym
    import torch

    torch.set_num_threads(1)
    env = gym.make(env_id, **env_kwargs)
    env.reset(seed=0)
    _WORKER.update(env=env, zero=PlanMap.zeros(env))


def _worker_episode(task: tuple) -> dict[str, float]:
    """``(theta, seed[, options])``: one episode of the worker's env under the plan map of weights ``theta``."""
    theta, seed, *options = task
    return episode_scores(_WORKER["env"], _WORKER["zero"].with_vector(theta), seed, *options)


def _initial_stds(zero, env, exploration: dict, seed: int) -> np.ndarray:
    """Per-weight starting spread: each component's action moves by ``exploration`` at the features' rms size."""
    from deburr_env.planning.toolpath import CUT
    from deburr_env.residual.plan_map import ALL_FEATURES, FEATURES

    obs, _ = env.reset(seed=int(seed))
    core = env.unwrapped
    segment = core.observation_structure["segment"]
    rows = []
    while True:  # the features along a zero-residual lap, where it cuts
        if obs[segment][CUT] == 1:
            rows.append(zero.features(obs).copy())
        obs, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
        if terminated or truncated:
            break
    rms = np.sqrt(np.mean(np.square(rows), axis=0)) if rows else np.ones(len(ALL_FEATURES))
    bounds = {"tilt_tangent": np.degrees(core.max_residual[0]), "tilt_normal": np.degrees(core.max_residual[1]),
              "turn": np.degrees(core.max_residual[2]), "offset": core.max_offset * 1e3,
              "height": core.max_height * 1e3}
    stds = []
    for name in zero.components:
        spread = exploration.get(name, 0.0) / bounds[name]  # in action units
        idx = [ALL_FEATURES.index(t) for t in FEATURES[name]]
        stds.extend(spread / (np.maximum(rms[idx], 1e-3) * np.sqrt(len(idx))))
    return np.asarray(stds)


def search_plan_map(env_id: str, cell: int, out: str | Path, config: SearchConfig = SearchConfig(), seed: int = 0,
                    command: str = "", resume: bool = True, progress=None) -> Path:
    """Run (or carry on) the search in ``out``; the folder of the last mean's agent (``out/agent``).

    ``out`` gets ``eval.csv``, ``monitor/search.monitor.csv`` (every training episode), ``checkpoint/``,
    ``start``, ``best`` and ``agent`` (safe-format plan maps) and ``learning_curves.png``.
    """
    import multiprocessing as mp

    import deburr_env  # noqa: F401
    from deburr_env.benchmark.suites import suite
    from deburr_env.residual.plan_map import PlanMap
    from deburr_env.residual.safe_agent import save_plan_map
    from deburr_env.sim.cells import cell_seeds, cell_suite_name
    from deburr_env.training.checkpoint_seal import check_seal, write_seal
    from deburr_env.training.curves import plot_learning_curves
    from deburr_env.training.train import effective_env_kwargs

    import cma
    import gymnasium as gym

    out = Path(out)
    (out / "monitor").mkdir(parents=True, exist_ok=True)
    ckpt = out / "checkpoint"
    env_kwargs = {**config.env_kwargs, "cell": int(cell)}
    full_kwargs = effective_env_kwargs(env_id, env_kwargs)
    env = gym.make(env_id, **env_kwargs)
    zero = PlanMap.zeros(env)
    run_seed = check_integer("seed", seed, 0, 999)
    # Generation g's sole: the g-th of this run's share of the cell's training soles.
    train_first = run_seed * 1_000_000
    val = suite(cell_suite_name(cell, "val"))[:config.val_soles]
    if resume and (ckpt / "progress.json").is_file():
        check_seal(ckpt)  # this user's deburr-train wrote it: refused before anything in it is read
        state = json.loads((ckpt / "progress.json").read_text())
        import pickle

        es = pickle.loads((ckpt / "es.pkl").read_bytes())  # noqa: S301  (sealed: this run's own scratch file)
    else:
        stds = _initial_stds(zero, env, config.exploration, cell_seeds(cell, "train", 1, train_first)[0])
        es = cma.CMAEvolutionStrategy([0.0] * zero.size, 1.0, {"popsize": config.popsize, "CMA_stds": list(stds),
                                                                "seed": run_seed + 1, "verbose": -9})
        state = {"generation": 0, "episodes": 0, "timesteps": 0, "wall_s": 0.0, "best_return": -float("inf")}
        for name in ("eval.csv", "monitor/search.monitor.csv"):
            (out / name).unlink(missing_ok=True)
    t0, wall0 = time.perf_counter(), state["wall_s"]

    def notes(row: dict | None) -> dict:
        return {"command": command, "seed": run_seed, "cell": int(cell), "algo": "cmaes",
                "generation": state["generation"], "episodes": state["episodes"], "timesteps": state["timesteps"],
                "wall_s": round(wall0 + time.perf_counter() - t0, 1),
                "machine": f"{platform.machine()}, {os.cpu_count()} cores, {platform.processor() or platform.system()}",
                "search": {"generations": config.generations, "max_timesteps": config.max_timesteps,
                           "popsize": config.popsize, "soles_per_generation": config.soles_per_generation,
                           "exploration": config.exploration, "workers": config.workers},
                "held_out": {"suite": f"cell{int(cell)}-val", "episodes": len(val), **(row or {})}}

    def save(policy, folder: str, row: dict | None) -> Path:
        return save_plan_map(policy, out / folder, observation_space=env.observation_space,
                             action_space=env.action_space, env_id=env_id, env_kwargs=full_kwargs, training=notes(row))

    pool = mp.get_context("forkserver").Pool(config.workers, initializer=_worker_init,
                                             initargs=(env_id, env_kwargs)) if config.workers > 1 else None
    if pool is None:
        _worker_init(env_id, env_kwargs)
    run_map = pool.map if pool is not None else lambda f, xs: [f(x) for x in xs]

    def evaluate(theta: np.ndarray) -> dict:
        rows = run_map(_worker_episode, [(theta, ep.seed, ep.options) for ep in val])
        row = {k: float(np.mean([r[k] for r in rows])) for k in EVAL_FIELDS[2:8]}
        row.update(failures=float(sum(r["failures"] for r in rows)), episodes=float(len(rows)))
        return row

    def log_eval(theta: np.ndarray) -> None:
        row = evaluate(theta)
        row.update(timesteps=float(state["timesteps"]), wall_s=round(wall0 + time.perf_counter() - t0, 1),
                   generation=float(state["generation"]))
        new = not (out / "eval.csv").is_file()
        with (out / "eval.csv").open("a", newline="") as f:
            w = csv.DictWriter(f, fieldnames=EVAL_FIELDS)
            if new:
                w.writeheader()
            w.writerow({k: row[k] for k in EVAL_FIELDS})
        if row["return"] > state["best_return"]:
            state["best_return"] = row["return"]
            save(zero.with_vector(theta), "best", row)
        if progress:
            progress(row)

    try:
        if state["generation"] == 0 and not (out / "eval.csv").is_file():
            save(zero, "start", None)
            log_eval(np.zeros(zero.size))  # where the search starts: force-control alone
        while state["generation"] < config.generations and state["timesteps"] < config.max_timesteps:
            n = config.soles_per_generation
            soles = cell_seeds(cell, "train", n, train_first + state["generation"] * n)
            thetas = es.ask()
            rows = run_map(_worker_episode, [(np.asarray(x), sole) for x in thetas for sole in soles])
            es.tell(thetas, [-float(np.mean([r["return"] for r in rows[i * n:(i + 1) * n]]))
                             for i in range(len(thetas))])
            state["generation"] += 1
            state["episodes"] += len(rows)
            state["timesteps"] += int(sum(r["steps"] for r in rows))
            with (out / "monitor" / "search.monitor.csv").open("a") as f:
                clock = wall0 + time.perf_counter() - t0
                f.writelines(f"{r['return']:.6f},{int(r['steps'])},{clock:.2f}\n" for r in rows)
            last = state["generation"] == config.generations or state["timesteps"] >= config.max_timesteps
            if state["generation"] % config.eval_every == 0 or last:
                log_eval(np.asarray(es.mean))
            state["wall_s"] = wall0 + time.perf_counter() - t0
            ckpt.mkdir(exist_ok=True)
            (ckpt / "es.pkl").write_bytes(es.pickle_dumps())
            (ckpt / "progress.json").write_text(json.dumps(state))
            write_seal(ckpt)
    finally:
        if pool is not None:
            pool.close()
            pool.join()
    last = _last_row(out / "eval.csv")
    agent = save(zero.with_vector(np.asarray(es.mean)), "agent", last)
    plot_learning_curves(out, out / "learning_curves.png", f"CMA-ES plan map on {env_id}, cell {int(cell)}")
    env.close()
    return agent


def _last_row(path: Path) -> dict:
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return {k: float(v) for k, v in rows[-1].items()} if rows else {}
