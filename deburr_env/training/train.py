"""Train a residual agent from a hyperparameter entry; resume it after a stop; ship it in the safe format.

A run folder holds ``monitor/`` (SB3 Monitor CSVs of the training episodes), ``eval.csv``
(held-out evaluations), ``checkpoint/`` (what ``resume`` needs), ``best/`` (the policy with the
best held-out return so far), ``learning_curves.png`` and, at the end, ``agent/`` (the last
policy). Both are safetensors with a manifest (command, seeds, steps, wall time, machine,
held-out scores, sha256).
"""

from __future__ import annotations

import json
import os
import platform
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from deburr_env.exceptions import ConfigError
from deburr_env.training.checkpoint_seal import check_seal
from deburr_env.training.hyperparams import Hyperparams, build_algo_kwargs

import numpy as np

__all__ = ["TrainSettings", "effective_env_kwargs", "start_at_zero_residual", "train"]


@dataclass(frozen=True)
class TrainSettings:
    """How one training run goes.

    Attributes:
        seed: Seed of the algorithm and of the training envs.
        timesteps: Steps to train (None: the hyperparameters' ``n_timesteps``).
        eval_every: Steps between held-out evaluations (0: only at the end).
        eval_episodes: Episodes of the ``val`` suite per evaluation.
        checkpoint_every: Steps between checkpoints.
        resume: Carry on from the run folder's checkpoint when there is one.
        command: The command line, for the manifest.
        pretrain: A registered policy (``force-control``) the fresh policy imitates before RL, or None.
        pretrain_episodes: Episodes of it recorded (seeds 20 000 000 on: no suite's).
        critic_warmup: Steps at the start during which only the critic learns (the policy is held).
        cell: A fixed cell to train in (:mod:`~deburr_env.sim.cells`): the env's ``cell``, and the held-out
            evaluations on its validation soles; None: the ``val`` suite, errors drawn per episode.
    """

    seed: int = 0
    timesteps: int | None = None
    eval_every: int = 20_000
    eval_episodes: int = 10
    checkpoint_every: int = 10_000
    resume: bool = True
    command: str = ""
    pretrain: str | None = None
    pretrain_episodes: int = 20
    critic_warmup: int = 0
    cell: int | None = None


def effective_env_kwargs(env_id: str, extra: dict) -> dict:
    """The env's arguments as it runs: the registered ones of ``env_id`` with ``extra`` on top."""
    import deburr_env  # noqa: F401  (registers the ids)

    import gymnasium as gym

    try:
        spec = gym.spec(env_id)
    except gym.error.Error as exc:
        raise ConfigError(f"unknown env id {env_id!r}: {exc}") from None
    return {**dict(spec.kwargs or {}), **extra}


def start_at_zero_residual(model) -> None:
    """Zero the layer that outputs the action (mean), so that a fresh policy acts as the zero residual.

    Residual RL starts from the base controller (Johannink et al. 2019, "Residual Reinforcement
    Learning for Robot Control"): here, the planned path. SB3's default initialisation gives a
    mean action of a few tenths of the bound, which is millimetres of offset and a blade lifted
    off the slab; the exploration noise (``log_std_init``) is left as configured. rl_zoo3 does
    not do this; its agents start from SB3's initialisation.

    SAC without gSDE also starts its state-dependent log-std at ``policy_kwargs["log_std_init"]``.
    """
    import torch

    policy = model.policy
    layer = getattr(policy, "action_net", None)  # PPO
    if layer is None and hasattr(policy, "actor"):
        layer = policy.actor.mu  # SAC: the output layer; TD3: the whole network, of which the last linear layer
        if isinstance(layer, torch.nn.Sequential):
            layer = [m for m in layer if isinstance(m, torch.nn.Linear)][-1]
    with torch.no_grad():
        for p in layer.parameters():
            p.zero_()
        actor = getattr(policy, "actor", None)
        if actor is not None and not getattr(actor, "use_sde", True) and hasattr(actor, "log_std"):
            # SAC without gSDE outputs its log-std from the state; SB3 starts it near 0 (std 1, a
            # random blade). Start it at the configured ``log_std_init``, as PPO and gSDE do.
            actor.log_std.weight.zero_()
            actor.log_std.bias.fill_(actor.log_std_init)
    if getattr(policy, "actor_target", None) is not None:  # TD3
        policy.actor_target.load_state_dict(policy.actor.state_dict())


def _pretrain(model, hp: Hyperparams, venv, settings: TrainSettings) -> dict:
    """Record the baseline's episodes, fit the normaliser on them, clone its actions; a summary for the manifest."""
    from deburr_env.benchmark.registry import make_planner
    from deburr_env.training.pretrain import behaviour_clone, record_demonstrations

    import gymnasium as gym

    teacher = make_planner(settings.pretrain).policy
    if teacher is None:
        raise ConfigError(f"--pretrain {settings.pretrain!r} is a planner with no policy: nothing to imitate")
    env = gym.make(hp.env_id, **hp.env_kwargs)
    t0 = time.perf_counter()
    seeds = 20_000_000 + 1000 * settings.seed + np.arange(settings.pretrain_episodes)
    obs, actions = record_demonstrations(env, teacher, seeds)
    env.close()
    vec = model.get_vec_normalize_env()
    if vec is not None:
        vec.obs_rms.mean, vec.obs_rms.var, vec.obs_rms.count = obs.mean(0), obs.var(0), float(len(obs))
        obs = vec.normalize_obs(obs)
        # Fixed from here on: the cloned network was fitted to these statistics, and a running
        # normaliser refit on new data moved its inputs (PPO's held-out removal fell from 61 % to
        # 44 % while the actor itself was frozen).
        vec.training = False
    loss = behaviour_clone(model, obs, actions, seed=settings.seed)
    return {"policy": settings.pretrain, "episodes": settings.pretrain_episodes, "samples": len(obs),
            "mse": round(loss, 5), "seconds": round(time.perf_counter() - t0, 1)}


def _last_evaluation(path: Path) -> dict:
    """The last row of ``eval.csv`` as numbers ({} when there is none)."""
    import csv

    if not path.is_file():
        return {}
    with path.open() as f:
        rows = list(csv.DictReader(f))
    return {k: float(v) for k, v in rows[-1].items()} if rows else {}


def _best_return(folder: Path) -> float:
    """Held-out mean return of the best policy kept in ``folder`` (-inf: none yet)."""
    manifest = folder / "agent.json"
    if not manifest.is_file():
        return -float("inf")
    return float(json.loads(manifest.read_text())["training"]["held_out"]["return"])


def _algo_class(name: str):
    from deburr_env.training.td3_bc import TD3BC

    import stable_baselines3 as sb3

    return {"ppo": sb3.PPO, "sac": sb3.SAC, "td3": sb3.TD3, "td3bc": TD3BC}[name]


def train(hp: Hyperparams, run_dir: str | Path, settings: TrainSettings = TrainSettings(),
          on_eval: Callable[[dict], None] | None = None) -> Path:
    """Train (or resume) ``hp`` in ``run_dir``; the shipped agent folder (``run_dir/agent``).

    ``on_eval`` is called with the row of every held-out evaluation (timesteps, wall time, scores).
    """
    from deburr_env.residual.safe_agent import save_agent
    from deburr_env.training.callbacks import Checkpoint, CriticWarmUp, HeldOutEval
    from deburr_env.training.curves import plot_learning_curves

    import gymnasium as gym
    import torch
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    run = Path(run_dir)
    run.mkdir(parents=True, exist_ok=True)
    ckpt = run / "checkpoint"
    held_out_suite = "val"
    if settings.cell is not None:
        from dataclasses import replace

        from deburr_env.sim.cells import cell_suite_name

        hp = replace(hp, env_kwargs={**hp.env_kwargs, "cell": int(settings.cell)})
        held_out_suite = cell_suite_name(settings.cell, "val")
    env_kwargs = effective_env_kwargs(hp.env_id, hp.env_kwargs)
    total = int(settings.timesteps or hp.n_timesteps)
    if total <= 0:
        raise ConfigError(f"timesteps must be positive, got {total}")
    # One thread: for 256-wide networks on a batch of 256 it is as fast as two, and it does not spin
    # against the env (or a second run) for the other core (measured: 0.5 s an SAC update when
    # two threads met a busy core, against a few ms).
    torch.set_num_threads(1)
    resuming = settings.resume and ckpt.exists() and any(ckpt.iterdir())
    if resuming:
        check_seal(ckpt)  # before anything in it is read
    progress = json.loads((ckpt / "progress.json").read_text()) if resuming else {"timesteps": 0, "wall_s": 0.0}

    env_seed = settings.seed
    if settings.cell is not None:  # the training soles come from the cell's train split
        from deburr_env.sim.cells import cell_seeds

        env_seed = cell_seeds(settings.cell, "train", 1, settings.seed * 1_000_000 + 500_000)[0]
    venv = make_vec_env(hp.env_id, n_envs=hp.n_envs, seed=env_seed + progress["timesteps"],
                        monitor_dir=str(run / "monitor"), env_kwargs=hp.env_kwargs,
                        vec_env_cls=DummyVecEnv if hp.n_envs == 1 else SubprocVecEnv,
                        monitor_kwargs={"override_existing": not resuming})  # a resumed run appends
    algo = _algo_class(hp.algo)
    if resuming:
        if hp.normalize is not None:
            venv = VecNormalize.load(str(ckpt / "vecnormalize.pkl"), venv)
            venv.training = not (run / "pretrain.json").is_file()  # a cloned policy keeps its normaliser
        model = algo.load(ckpt / "model.zip", env=venv, device="cpu")
        if (ckpt / "replay_buffer.pkl").is_file():
            model.load_replay_buffer(ckpt / "replay_buffer.pkl")
    else:
        if hp.normalize is not None:
            venv = VecNormalize(venv, **{"norm_reward": False, **hp.normalize})
        kwargs = build_algo_kwargs(hp, venv.action_space.shape[0])
        model = algo(hp.policy, venv, seed=settings.seed, device="cpu", verbose=0, **kwargs)
        start_at_zero_residual(model)
        if settings.pretrain:
            summary = _pretrain(model, hp, venv, settings)
            (run / "pretrain.json").write_text(json.dumps(summary))
            progress["wall_s"] += summary["seconds"]

    def make_eval_env():
        return gym.make(hp.env_id, **hp.env_kwargs)

    def record(held_out: dict) -> dict:
        pretrain = json.loads((run / "pretrain.json").read_text()) if (run / "pretrain.json").is_file() else None
        return {"command": settings.command, "seed": settings.seed, "timesteps": int(model.num_timesteps),
                "pretrain": pretrain, "critic_warmup": settings.critic_warmup,
                "wall_s": round(checkpoint.wall_s(), 1), "this_process_s": round(time.perf_counter() - t0, 1),
                "machine": f"{platform.machine()}, {os.cpu_count()} cores, "
                           f"{platform.processor() or platform.system()}",
                "torch_threads": torch.get_num_threads(), "hyperparams": hp.entry,
                "cell": settings.cell,
                "held_out": {"suite": held_out_suite, "episodes": settings.eval_episodes, **held_out}}

    def keep_best(row: dict) -> None:
        # The policy with the best held-out return so far, as rl-zoo keeps best_model.zip: RL can also make
        # a policy worse, and the shipped agent should be the best one the run saw.
        save_agent(model, run / "best", env_id=hp.env_id, env_kwargs=env_kwargs,
                   vec_normalize=model.get_vec_normalize_env(), training=record(row))

    best = _best_return(run / "best")
    evaluator = HeldOutEval(make_eval_env, settings.eval_every or 10**12, settings.eval_episodes, run / "eval.csv",
                            suite_name=held_out_suite, clock=progress["wall_s"], on_best=keep_best, best_return=best,
                            on_eval=on_eval)
    checkpoint = Checkpoint(ckpt, settings.checkpoint_every, clock=progress["wall_s"])
    t0 = time.perf_counter()
    if not resuming:
        evaluator.init_callback(model)
        evaluator.run()  # where RL starts from: the zero residual, or the imitated baseline
    remaining = total - model.num_timesteps
    if remaining > 0:
        callbacks = [checkpoint, evaluator, CriticWarmUp(settings.critic_warmup)]
        model.learn(remaining, callback=callbacks, reset_num_timesteps=False, progress_bar=False)
        checkpoint.save()
    if getattr(evaluator, "model", None) is None:  # a resumed run with nothing left to train
        evaluator.init_callback(model)
        evaluator.last = _last_evaluation(run / "eval.csv")
    final = evaluator.run() if not evaluator.last or evaluator.last["timesteps"] != model.num_timesteps \
        else evaluator.last
    agent = save_agent(model, run / "agent", env_id=hp.env_id, env_kwargs=env_kwargs,
                       vec_normalize=model.get_vec_normalize_env(), training=record(final))
    plot_learning_curves(run, run / "learning_curves.png", f"{hp.algo.upper()} on {hp.env_id}")
    venv.close()
    return agent
