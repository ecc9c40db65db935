"""Callbacks of ``deburr-train``: evaluation on held-out episodes, and checkpoints a stopped run resumes from.

Checkpoints are Stable-Baselines3 zips and pickles (model, replay buffer, ``VecNormalize``):
they are the run's own scratch files, read back only by the same run's ``--resume``; what
ships is the safe agent format (:mod:`~deburr_env.residual.safe_agent`).
"""

from __future__ import annotations

import csv
import json
import os
import time
from pathlib import Path

from deburr_env.benchmark.suites import suite
from deburr_env.training.checkpoint_seal import write_seal

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback

__all__ = ["EVAL_FIELDS", "Checkpoint", "CriticWarmUp", "HeldOutEval", "actor_parameters", "evaluate_model"]

#: Columns of ``eval.csv``.
EVAL_FIELDS = ("timesteps", "wall_s", "return", "removed_burr_fraction", "removed_clamp_free_fraction", "gouge_mm2",
               "tracking_error_mm", "failures", "episodes")


def evaluate_model(model, env, episodes, vec_normalize=None) -> dict[str, float]:
    """Mean scores of the deterministic policy of ``model`` on suite ``episodes`` of ``env`` (a single env)."""
    rows = []
    for ep in episodes:
        obs, _ = env.reset(seed=ep.seed, options=ep.options)
        total = 0.0
        while True:
            x = obs if vec_normalize is None else vec_normalize.normalize_obs(obs)
            action, _ = model.predict(x, deterministic=True)
            obs, reward, terminated, truncated, info = env.step(action)
            total += float(reward)
            if terminated or truncated:
                break
        rows.append({"return": total, **{k: float(info[k]) for k in EVAL_FIELDS[3:7]},
                     "failures": float(bool(info["failure"]))})
    out = {k: float(np.mean([r[k] for r in rows])) for k in EVAL_FIELDS[2:7]}
    out["failures"] = float(sum(r["failures"] for r in rows))
    out["episodes"] = float(len(rows))
    return out


class _Periodic(BaseCallback):
    """Calls :meth:`fire` every ``every`` steps, counted from the run's own steps (so a resumed run keeps the beat);
    ``clock`` is the run's wall time before this process [s]."""

    def __init__(self, every: int, clock: float = 0.0) -> None:
        super().__init__()
        self.every = int(every)
        self._next = 0
        self._clock0, self._t0 = clock, time.perf_counter()

    def wall_s(self) -> float:
        """Wall time of the whole run so far [s]."""
        return self._clock0 + time.perf_counter() - self._t0

    def _init_callback(self) -> None:
        self._next = (self.model.num_timesteps // self.every + 1) * self.every

    def _on_step(self) -> bool:
        if self.num_timesteps >= self._next:
            self._next += self.every
            self.fire()
        return True

    def fire(self) -> None:
        raise NotImplementedError


class HeldOutEval(_Periodic):
    """Every ``every`` steps, score the deterministic policy on the first ``n_episodes`` of a suite; log to CSV.

    Args:
        make_env: Builds the evaluation env (the training env's id and arguments).
        every: Steps between evaluations.
        n_episodes: Episodes of the suite per evaluation.
        log_path: ``eval.csv`` (appended, so a resumed run continues it).
        suite_name: Held-out suite (``val``: not the benchmark's ``test``).
        clock: Wall time of the run before this process [s] (a resumed run).
        on_best: Called with the evaluation's row when its mean return is the best so far.
        best_return: The best mean return of the run before this process (a resumed run).
        on_eval: Called with every evaluation's row (a sweep reports them to Ray Tune).
    """

    def __init__(self, make_env, every: int, n_episodes: int, log_path: Path, suite_name: str = "val",
                 clock: float = 0.0, on_best=None, best_return: float = -float("inf"), on_eval=None) -> None:
        super().__init__(every, clock)
        self.make_env, self.log_path = make_env, Path(log_path)
        #: Called with the row of each evaluation whose mean return beats every one before (keeps the best policy).
        self.on_best, self.best_return = on_best, best_return
        self.on_eval = on_eval
        self.episodes = suite(suite_name)[:n_episodes]
        self._env = None
        self.last: dict[str, float] = {}

    def fire(self) -> None:
        self.run()

    def run(self) -> dict[str, float]:
        """Evaluate now and append the row."""
        if self._env is None:
            self._env = self.make_env()
        scores = evaluate_model(self.model, self._env, self.episodes, self.model.get_vec_normalize_env())
        row = {"timesteps": self.model.num_timesteps, "wall_s": self.wall_s(), **scores}
        new = not self.log_path.is_file()
        with self.log_path.open("a", newline="") as f:
            writer = csv.DictWriter(f, EVAL_FIELDS)
            if new:
                writer.writeheader()
            writer.writerow(row)
        self.last = row
        if self.on_best is not None and row["return"] > self.best_return:
            self.best_return = row["return"]
            self.on_best(row)
        if self.on_eval is not None:
            self.on_eval(row)
        return row


class Checkpoint(_Periodic):
    """Every ``every`` steps, save what ``--resume`` needs into ``folder`` (replacing the last checkpoint).

    Args:
        folder: Checkpoint folder: ``model.zip``, ``replay_buffer.pkl`` (off-policy), ``vecnormalize.pkl``,
            ``progress.json`` (steps and wall time so far), ``SEAL.json``
            (:mod:`~deburr_env.training.checkpoint_seal`).
        every: Steps between checkpoints.
        clock: Wall time of the run before this process [s].
    """

    def __init__(self, folder: Path, every: int, clock: float = 0.0) -> None:
        super().__init__(every, clock)
        self.folder = Path(folder)

    def _init_callback(self) -> None:
        self.folder.mkdir(parents=True, exist_ok=True)
        super()._init_callback()

    def fire(self) -> None:
        self.save()

    def save(self) -> None:
        """Write the checkpoint; files are replaced whole, so a stop mid-save keeps the last one usable."""
        def atomic(name: str, write) -> None:
            tmp = self.folder / (name + ".tmp")
            write(tmp)
            os.replace(tmp, self.folder / name)

        atomic("model.zip", lambda p: self.model.save(p))  # "model.zip.tmp" has a suffix: SB3 keeps the name
        if hasattr(self.model, "replay_buffer") and self.model.replay_buffer is not None:
            atomic("replay_buffer.pkl", lambda p: self.model.save_replay_buffer(p))
        vec = self.model.get_vec_normalize_env()
        if vec is not None:
            atomic("vecnormalize.pkl", lambda p: vec.save(p))
        atomic("progress.json", lambda p: p.write_text(json.dumps(
            {"timesteps": int(self.num_timesteps), "wall_s": self.wall_s()})))
        write_seal(self.folder)  # what a resume checks before it unpickles anything


def actor_parameters(model) -> list:
    """The parameters that shape the actions: the actor of SAC / TD3, PPO's policy branch and ``log_std``."""
    policy = model.policy
    if hasattr(policy, "actor"):
        return list(policy.actor.parameters())
    return [p for n, p in policy.named_parameters() if not n.startswith(("value_net", "mlp_extractor.value"))]


class CriticWarmUp(BaseCallback):
    """Hold the policy still for the first ``steps`` steps, while the critic learns its values.

    A policy cloned from a baseline (``--pretrain``) starts next to a critic that knows
    nothing; the first policy updates then follow noise and undo the cloning (measured: PPO
    from 68 % to 5 % held-out removal in 100 000 steps, SAC from 76 % to 0 in 25 000). With the
    actor's parameters frozen (no gradient reaches them), only the critic trains until ``steps``.
    """

    def __init__(self, steps: int) -> None:
        super().__init__()
        self.steps = int(steps)
        self._frozen: list = []

    def _on_training_start(self) -> None:
        if self.model.num_timesteps < self.steps:
            self._frozen = [p for p in actor_parameters(self.model) if p.requires_grad]
            for p in self._frozen:
                p.requires_grad_(False)

    def _on_step(self) -> bool:
        if self._frozen and self.num_timesteps >= self.steps:
            self.release()
        return True

    def release(self) -> None:
        """Let the policy train again."""
        for p in self._frozen:
            p.requires_grad_(True)
        self._frozen = []

    def _on_training_end(self) -> None:
        self.release()
