"""Convert a Stable-Baselines3 zip (e.g. from rl_zoo3) into SoleDeburr's safe agent format.

    deburr-convert-agent --allow-pickle logs/sac/SoleDeburrCell-v0_1/SoleDeburrCell-v0.zip agents/my-sac \\
        --env SoleDeburrCell-v0 [--vec-normalize logs/sac/SoleDeburrCell-v0_1/SoleDeburrCell-v0/vecnormalize.pkl]

Loading a zip unpickles it, which runs any code the file holds: convert only
files you trust, once; the folder it writes (``policy.safetensors`` +
``agent.json``) then loads without executing anything, e.g.
``deburr-bench --planner residual:agents/my-sac``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from deburr_env.cli import make_parser, run


def _convert(args: argparse.Namespace) -> None:
    import deburr_env  # noqa: F401  (registers the env ids)
    from deburr_env.residual.safe_agent import convert_sb3_zip, load_agent

    out = convert_sb3_zip(args.zip, args.out, allow_pickle=args.allow_pickle, vec_normalize_path=args.vec_normalize,
                          env_id=args.env)
    agent = load_agent(out)
    print(f"wrote {out} ({agent.manifest['algo']}, observations {agent.observation_space.shape}, "
          f"actions {agent.action_space.shape})")


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-convert-agent", __doc__)
    parser.add_argument("zip", type=Path, help="the Stable-Baselines3 .zip to convert")
    parser.add_argument("out", type=Path, help="the agent folder to write")
    parser.add_argument("--vec-normalize", type=Path, default=None,
                        help="a VecNormalize .pkl whose observation statistics the agent needs (also unpickled)")
    parser.add_argument("--env", default="SoleDeburr-v0",
                        help="the env id it was trained on (SoleDeburrCell-v0 for the cell task)")
    parser.add_argument("--allow-pickle", action="store_true",
                        help="accept that loading the zip runs any code it holds (required)")
    run(parser, _convert, argv)


if __name__ == "__main__":
    main()
