"""``deburr-tune``: a Ray Tune sweep over a hyperparameter file's values, each trial a ``deburr-train`` run.

    deburr-tune --algo sac [--conf sac] [--sweep sac] --steps 20000 --out runs/tune-sac [--address auto]

``--conf`` and ``--sweep`` take a path or the name of a shipped file (``agents/hyperparams``,
``agents/sweeps``); by default the algorithm's. Needs Ray (``pip install 'sole-deburr[ray]'``).
Each trial trains in ``OUT/trials/<name>`` as ``deburr-train --out`` would (checkpoints,
``eval.csv``, ``agent``, ``best``), and every held-out evaluation is reported to Tune. Writes
``OUT/sweep.json`` and ``OUT/sweep.md`` (best held-out return first). The same command with the
same ``--out`` resumes every trial from its checkpoint.
Without ``--address`` a local Ray with ``--num-cpus`` runs the trials, one CPU each.
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from deburr_env.cli import make_parser, run

__all__ = ["main"]


def build_parser() -> argparse.ArgumentParser:
    parser = make_parser("deburr-tune", __doc__)
    parser.add_argument("--algo", required=True, choices=("ppo", "sac", "td3"), help="algorithm")
    parser.add_argument("--env", default="SoleDeburrCell-v0", help="Gymnasium id (its entry in --conf and --sweep)")
    parser.add_argument("--conf", default=None, help="rl-zoo hyperparameter YAML, or a shipped one's name "
                        "(default: the algorithm's)")
    parser.add_argument("--sweep", default=None, help="YAML of the values to try, keyed by env id, or a shipped "
                        "one's name (default: the algorithm's)")
    parser.add_argument("--out", type=Path, required=True, help="the sweep's folder (resumed when it exists)")
    parser.add_argument("--steps", type=int, default=None, help="steps per trial (default: the file's n_timesteps)")
    parser.add_argument("--eval-every", type=int, default=20_000, help="steps between held-out evaluations")
    parser.add_argument("--eval-episodes", type=int, default=10, help="val-suite episodes per evaluation")
    parser.add_argument("--checkpoint-every", type=int, default=10_000, help="steps between checkpoints")
    parser.add_argument("--address", default=None, help="a running Ray cluster (auto, HOST:6379, ray://HOST:10001)")
    parser.add_argument("--num-cpus", type=int, default=None, help="CPUs of the local Ray (default: all)")
    parser.add_argument("--cpus-per-trial", type=float, default=1.0, help="CPUs booked per trial")
    return parser


def _tune(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError
    from deburr_env.tools.train import resolve_conf, resolve_sweep
    from deburr_env.training.hyperparams import load_hyperparams
    from deburr_env.training.train import TrainSettings
    from deburr_env.training.tune import load_sweep, run_sweep

    for name in ("steps", "eval_episodes", "checkpoint_every", "num_cpus"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise ConfigError(f"--{name.replace('_', '-')} must be positive, got {v}")
    if args.eval_every < 0 or not args.cpus_per_trial > 0:
        raise ConfigError("--eval-every must be >= 0 and --cpus-per-trial > 0")
    hp = load_hyperparams(resolve_conf(args.conf, args.algo), args.env, args.algo)
    grid = load_sweep(resolve_sweep(args.sweep, args.algo), hp)
    settings = TrainSettings(timesteps=args.steps, eval_every=args.eval_every, eval_episodes=args.eval_episodes,
                             checkpoint_every=args.checkpoint_every,
                             command=shlex.join(["deburr-tune", *sys.argv[1:]]))
    run_sweep(hp, grid, args.out, settings, args.address, args.num_cpus, args.cpus_per_trial)
    print((args.out / "sweep.md").read_text())


def main(argv: list[str] | None = None) -> None:
    run(build_parser(), _tune, argv)


if __name__ == "__main__":
    main()
