"""``deburr-train``: train a residual agent from an rl-zoo hyperparameter file, resumably, into the safe format.

    deburr-train --algo sac --env SoleDeburrCell-v0 --conf agents/hyperparams/sac.yml --out runs/sac-typical
    deburr-train --algo sac --out runs/sac   # the shipped sac.yml, from any directory
    deburr-train --algo cmaes --env SoleDeburrCellSevere-v3 --cell 2 --out runs/cmaes-cell2   # in one cell

Logs the training episodes (Monitor CSVs), evaluates the deterministic policy on held-out
episodes of the ``val`` suite every ``--eval-every`` steps (``eval.csv``), checkpoints every
``--checkpoint-every`` steps (run the same command again to carry on after a stop), and at
the end writes ``OUT/agent`` (safetensors + manifest: command, seed, steps, wall time,
machine, held-out scores, sha256), ``OUT/best`` (the policy with the best held-out return)
and ``OUT/learning_curves.png``. ``--ship agents/NAME`` copies the best policy and the curves
there, where ``deburr-bench --planner residual:NAME`` finds it.

``--cell N`` trains in one fixed cell (:mod:`deburr_env.sim.cells`): the cell's errors hold for
every sole, the held-out evaluations run on the cell's validation soles, and the manifest records
the cell; ``deburr-bench --planner residual:OUT --cell N`` scores the chosen policy on the cell's
test soles. ``--algo cmaes`` is episodic policy search over a plan map
(:mod:`deburr_env.training.episodic_search`, ``agents/hyperparams/cmaes.yml``); it needs a cell.
"""

from __future__ import annotations

import argparse
import os
import shlex
import shutil
import sys
from pathlib import Path

from deburr_env.cli import make_parser, run

#: The options whose value is a path: the manifest records them relative to where the command ran.
_PATH_OPTIONS = ("--out", "--conf", "--ship")


def portable_command(argv: list[str]) -> str:
    """The command line for a manifest: path options relative to the working directory, never absolute.

    An absolute ``--out /home/me/runs/x`` names the machine that trained, not the run; run from the
    same folder, the relative form reproduces it anywhere.
    """
    out, after = [], None
    for token in argv:
        if after is not None:
            token, after = os.path.relpath(token), None
        elif token in _PATH_OPTIONS:
            after = token
        elif token.split("=", 1)[0] in _PATH_OPTIONS and "=" in token:
            name, value = token.split("=", 1)
            token = f"{name}={os.path.relpath(value)}"
        out.append(token)
    return shlex.join(["deburr-train", *out])


def resolve_conf(conf: str | None, algo: str) -> Path:
    """The hyperparameter file: a path as given, else a shipped one by name (``sac``, ``sac.yml``), else ``<algo>.yml``.

    Shipped files live in the package's ``agents/hyperparams`` (:data:`deburr_env.paths.AGENTS_DIR`), so a
    name works from any directory and from an installed wheel.

    Raises:
        ConfigError: neither a file nor a shipped name, with the shipped names.
    """
    return shipped_file("--conf", algo if conf is None else str(conf), "hyperparams", "hyperparameter")


def resolve_sweep(sweep: str | None, algo: str) -> Path:
    """The sweep file: a path as given, else a shipped one (``agents/sweeps``) by name, else ``<algo>.yml``."""
    return shipped_file("--sweep", algo if sweep is None else str(sweep), "sweeps", "sweep")


def shipped_file(option: str, value: str, folder: str, what: str) -> Path:
    """``value`` as a path when it exists, else the shipped ``agents/<folder>/<value>.yml`` (a bare name)."""
    from deburr_env.exceptions import ConfigError
    from deburr_env.paths import AGENTS_DIR

    shipped = AGENTS_DIR / folder
    path = Path(value)
    if path.exists():
        return path
    if path.name == value:  # a bare name, no folder in it
        candidate = shipped / (value if value.endswith((".yml", ".yaml")) else f"{value}.yml")
        if candidate.is_file():
            return candidate
    names = sorted(p.stem for p in shipped.glob("*.yml")) if shipped.is_dir() else []
    raise ConfigError(f"{option} {value!r} is neither a file nor a shipped {what} file "
                      f"(shipped: {', '.join(names) or 'none'}): give a path to a YAML file or one of those names")


def _train(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError
    from deburr_env.residual.safe_agent import load_agent

    for name in ("steps", "eval_every", "eval_episodes", "checkpoint_every", "pretrain_episodes", "critic_warmup"):
        v = getattr(args, name)
        if v is not None and v < (0 if name in ("eval_every", "critic_warmup") else 1):
            raise ConfigError(f"--{name.replace('_', '-')} must be positive, got {v}")
    if args.cell is not None:
        from deburr_env.sim.cell_errors import check_cell

        check_cell(args.cell)
    args.conf = resolve_conf(args.conf, args.algo)
    if args.fresh and args.out.exists():
        shutil.rmtree(args.out)
    folder = _search(args) if args.algo == "cmaes" else _train_sb3(args)
    agent = load_agent(folder)
    held = agent.manifest["training"]["held_out"]
    print(f"wrote {folder}: {agent.manifest['training']['timesteps']} steps, held-out removed "
          f"{100 * held['removed_burr_fraction']:.1f} %, gouge {held['gouge_mm2']:.1f} mm², "
          f"{int(held['failures'])} failures")
    if args.ship is not None:
        chosen = folder if args.ship_last or not (args.out / "best").is_dir() else args.out / "best"
        held = load_agent(chosen).manifest["training"]
        print(f"shipping {chosen.name}: the policy at {held['timesteps']} steps, held-out return "
              f"{held['held_out']['return']:.2f}")
        args.ship.mkdir(parents=True, exist_ok=True)
        for f in chosen.iterdir():
            shutil.copy2(f, args.ship / f.name)
        shutil.copy2(args.out / "learning_curves.png", args.ship / "learning_curves.png")
        shutil.copy2(args.out / "eval.csv", args.ship / "eval.csv")
        if args.algo == "cmaes":
            from deburr_env.training.search_readme import search_agent_readme

            (args.ship / "README.md").write_text(search_agent_readme(args.ship.name, args.out, chosen.name))
        print(f"shipped to {args.ship}")


def _train_sb3(args: argparse.Namespace) -> Path:
    from deburr_env.training.hyperparams import load_hyperparams
    from deburr_env.training.train import TrainSettings, train

    hp = load_hyperparams(args.conf, args.env, args.algo)
    settings = TrainSettings(seed=args.seed, timesteps=args.steps, eval_every=args.eval_every,
                             eval_episodes=args.eval_episodes, checkpoint_every=args.checkpoint_every,
                             resume=not args.fresh, command=portable_command(sys.argv[1:]),
                             pretrain=args.pretrain, pretrain_episodes=args.pretrain_episodes,
                             critic_warmup=args.critic_warmup, cell=args.cell)
    return train(hp, args.out, settings)


def _search(args: argparse.Namespace) -> Path:
    from deburr_env.exceptions import ConfigError
    from deburr_env.training.episodic_search import load_search_config, search_plan_map

    if args.cell is None:
        raise ConfigError("--algo cmaes learns a map of the cell's miss: give the cell to train in, --cell N "
                          "(the benchmark's cells: deburr_env.sim.cells.BENCHMARK_CELLS)")
    if args.pretrain is not None or args.critic_warmup:
        raise ConfigError("--pretrain and --critic-warmup are for the step-based algorithms; --algo cmaes starts "
                          "from force-control itself (all weights zero)")
    config = load_search_config(args.conf, args.env, max_timesteps=args.steps)

    def report(row: dict) -> None:
        print(f"generation {int(row['generation'])}: {int(row['timesteps'])} steps, {row['wall_s']:.0f} s, "
              f"held-out return {row['return']:.2f}, removed {100 * row['removed_burr_fraction']:.1f} %, "
              f"gouge {row['gouge_mm2']:.1f} mm²", flush=True)

    return search_plan_map(args.env, args.cell, args.out, config, seed=args.seed,
                           command=portable_command(sys.argv[1:]), resume=not args.fresh, progress=report)


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-train", __doc__)
    parser.add_argument("--algo", required=True, choices=("ppo", "sac", "td3", "td3bc", "cmaes"),
                        help="algorithm (td3bc: TD3 held near the base controller, deburr_env.training.td3_bc; "
                             "cmaes: episodic search over a plan map, deburr_env.training.episodic_search, "
                             "needs --cell)")
    parser.add_argument("--cell", type=int, default=None, metavar="N",
                        help="train in this fixed cell (deburr_env.sim.cells): its errors hold for every sole, "
                             "held-out evaluations on its validation soles")
    parser.add_argument("--env", default="SoleDeburrCell-v0", help="Gymnasium id (its entry in --conf)")
    parser.add_argument("--conf", default=None,
                        help="rl-zoo hyperparameter YAML: a path, or the name of a shipped one (sac, ppo, td3bc: "
                             "agents/hyperparams, inside the package when installed); default: the --algo's own")
    parser.add_argument("--out", type=Path, required=True,
                        help="run folder, resumed when it holds a checkpoint; resuming unpickles the checkpoint "
                             "(SB3 zip, replay buffer, VecNormalize), so resume only run folders you wrote")
    parser.add_argument("--seed", type=int, default=0, help="seed of the algorithm and the training envs")
    parser.add_argument("--steps", type=int, default=None,
                        help="steps to train (default: the file's n_timesteps; cmaes: its max_timesteps)")
    parser.add_argument("--eval-every", type=int, default=20_000, help="steps between held-out evaluations (0: end)")
    parser.add_argument("--eval-episodes", type=int, default=10, help="val-suite episodes per evaluation")
    parser.add_argument("--checkpoint-every", type=int, default=10_000, help="steps between checkpoints")
    parser.add_argument("--pretrain", default=None, metavar="POLICY",
                        help="a registered planner with a policy (force-control) whose actions a fresh policy "
                             "imitates before RL")
    parser.add_argument("--pretrain-episodes", type=int, default=20, help="episodes of it to imitate")
    parser.add_argument("--critic-warmup", type=int, default=0,
                        help="steps at the start during which only the critic learns (after --pretrain)")
    parser.add_argument("--fresh", action="store_true", help="delete --out and start over instead of resuming")
    parser.add_argument("--ship", type=Path, default=None,
                        help="copy the policy with the best held-out return here at the end (agents/NAME)")
    parser.add_argument("--ship-last", action="store_true", help="ship the last policy instead of the best")
    run(parser, _train, argv)


if __name__ == "__main__":
    main()
