"""Hyperparameter sweeps on Ray Tune: each trial a ``deburr-train`` run of the rl-zoo file with some values changed.

A sweep file holds, per env id, the values to try of the hyperparameter file's keys (and
``seed``); Tune runs the grid of their combinations, one trial per combination, each trial an
SB3 run (:func:`~deburr_env.training.train.train`) in its own folder ``OUT/trials/<name>``
with its checkpoints, ``eval.csv`` and safe-format agents. Every held-out evaluation is reported
to Tune (metric ``return``, higher is better), so Tune's schedulers and result tables see the
learning curves. Run the same sweep again with the same ``OUT`` and every trial resumes from its
own checkpoint (a finished one only evaluates again).

Why Tune and SB3, not RLlib: the trials are the same runs as ``deburr-train`` (same
hyperparameter files, same checkpoints, same safe agents ``deburr-bench`` loads), and Tune
schedules them on one machine or a cluster; RLlib would bring its own algorithms and model
format, which the benchmark does not read.

::

    # agents/sweeps/sac.yml
    SoleDeburrCell-v0:
      learning_rate: [0.0001, 0.0003]
      seed: [0, 1]
"""

from __future__ import annotations

import json
import re
from dataclasses import replace
from pathlib import Path

from deburr_env.exceptions import ConfigError
from deburr_env.text import markdown_name, markdown_text
from deburr_env.text_file import read_yaml
from deburr_env.training.hyperparams import Hyperparams
from deburr_env.training.train import TrainSettings

__all__ = ["load_sweep", "run_sweep", "trial_name"]

#: Keys a sweep may vary besides the hyperparameter file's own algorithm keys.
EXTRA_KEYS = ("seed",)
_SCALAR = (int, float, str, bool)


def load_sweep(path: str | Path, hp: Hyperparams) -> dict[str, list]:
    """The grid of ``hp.env_id`` in the sweep file ``path``: key -> the values to try.

    Raises:
        ConfigError: Not YAML, no entry for the env, a key the hyperparameters do not have, or a value
            list that is empty or holds something other than numbers, strings and booleans.
    """
    path = Path(path)
    table = read_yaml(path, "sweep file")
    if not isinstance(table, dict) or not isinstance(table.get(hp.env_id), dict):
        raise ConfigError(f"{path} has no entry (a mapping) for {hp.env_id!r}")
    grid = table[hp.env_id]
    valid = sorted(set(hp.algo_kwargs) | set(EXTRA_KEYS))
    for key, values in grid.items():
        if key not in valid:
            raise ConfigError(f"{path} [{hp.env_id}]: {key!r} is not a key of the hyperparameter file "
                              f"(or seed); valid: {valid}")
        if not isinstance(values, list) or not values or not all(isinstance(v, _SCALAR) for v in values):
            raise ConfigError(f"{path} [{hp.env_id}] {key}: give a non-empty list of values to try, got {values!r}")
    return {k: list(v) for k, v in grid.items()}


def trial_name(config: dict) -> str:
    """A folder name for one combination: ``key=value`` pairs in key order, safe for file systems."""
    text = "_".join(f"{k}={config[k]}" for k in sorted(config))
    return re.sub(r"[^A-Za-z0-9_.=+-]", "-", text) or "default"


def _trial(config: dict, hp: Hyperparams, out: str, settings: TrainSettings) -> None:
    """One trial (runs on a Ray worker): train with ``config`` applied, report every evaluation to Tune."""
    from deburr_env.residual.safe_agent import load_agent
    from deburr_env.training.train import train

    from ray import tune

    algo = {k: v for k, v in config.items() if k not in EXTRA_KEYS}
    trial_hp = replace(hp, algo_kwargs={**hp.algo_kwargs, **algo}, entry={**hp.entry, **algo})
    trial_settings = replace(settings, seed=int(config.get("seed", settings.seed)))
    reported = []

    def report(row: dict) -> None:
        reported.append(row)
        tune.report({k: float(v) for k, v in row.items() if isinstance(v, (int, float))})

    folder = train(trial_hp, Path(out) / "trials" / trial_name(config), trial_settings, on_eval=report)
    if not reported:  # a finished trial resumed: nothing trained, its last evaluation stands
        held = load_agent(folder).manifest["training"]
        tune.report({"timesteps": float(held["timesteps"]),
                     **{k: float(v) for k, v in held["held_out"].items() if isinstance(v, (int, float))}})


def run_sweep(hp: Hyperparams, grid: dict[str, list], out: str | Path, settings: TrainSettings,
              address: str | None = None, num_cpus: int | None = None, cpus_per_trial: float = 1.0) -> list[dict]:
    """Run every combination of ``grid`` as a Tune trial; one summary row per trial, best held-out return first.

    Args:
        hp: The hyperparameters every trial starts from.
        grid: Key -> values (:func:`load_sweep`).
        out: The sweep's folder: ``trials/<name>`` per trial, ``tune/`` (Tune's own records),
            ``sweep.json`` and ``sweep.md``.
        settings: Steps, evaluation and checkpoint settings of every trial.
        address: A running Ray cluster; None starts a local Ray with ``num_cpus``.
        cpus_per_trial: CPUs Tune books for each trial (the env and SB3 run in one thread).
    """
    from deburr_env.benchmark.ray_backend import import_ray, init_ray

    ray = import_ray()
    from ray import tune

    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    started = init_ray(address, num_cpus)
    try:
        trainable = tune.with_resources(tune.with_parameters(_trial, hp=hp, out=str(out), settings=settings),
                                        {"cpu": cpus_per_trial})
        tuner = tune.Tuner(trainable, param_space={k: tune.grid_search(v) for k, v in grid.items()},
                           tune_config=tune.TuneConfig(metric="return", mode="max"),
                           run_config=tune.RunConfig(name="tune", storage_path=str(out), verbose=0))
        results = tuner.fit()
    finally:
        if started:
            ray.shutdown()
    rows = []
    for result in results:
        m = result.metrics or {}
        rows.append({"trial": trial_name(result.config), "config": result.config,
                     "error": f"{type(result.error).__name__}: {result.error}" if result.error else "",
                     **{k: m.get(k) for k in ("timesteps", "return", "removed_burr_fraction", "gouge_mm2",
                                              "failures")}})
    rows.sort(key=lambda r: -(r["return"] if r["return"] is not None else float("-inf")))
    (out / "sweep.json").write_text(json.dumps({"env_id": hp.env_id, "algo": hp.algo, "grid": grid,
                                                "trials": rows}, indent=1))
    (out / "sweep.md").write_text(_table(rows))
    return rows


def _table(rows: list[dict]) -> str:
    lines = ["| trial | steps | held-out return | removed | gouge [mm²] | failures |", "|---|---|---|---|---|---|"]
    for r in rows:
        if r["error"]:
            lines.append(f"| {markdown_name(r['trial'])} | – | {markdown_text(r['error'])} | | | |")
            continue
        lines.append(f"| {markdown_name(r['trial'])} | {r['timesteps']:.0f} | {r['return']:.2f} | "
                     f"{100 * r['removed_burr_fraction']:.1f} % | {r['gouge_mm2']:.2f} | {r['failures']:.0f} |")
    return "\n".join(lines) + "\n"
