"""Digest whole episodes, to show that a refactoring changed nothing: run it before and after, compare.

    python scripts/episode_digest.py --out digest.json [--actions zero|noise]
    git worktree add /tmp/before OLD
    (cd /tmp/before && PYTHONPATH=. python "$OLDPWD/scripts/episode_digest.py" --out before.json)

Each case (a registered id, its arguments and a seed) runs one episode to its end with zero actions
or seeded Gaussian ones (0.3 std), and the sha256 of every observation, reward and ``info`` (the
timings left out) is written with the episode's length, its removed burr and its failure. Two
digests agree only if every step of every episode did. When issue 33 moved the episode's flow out
of the env, the zero-action digests at 83e5f14 and after it were equal.
"""

from __future__ import annotations

import argparse
import hashlib
import json
from pathlib import Path

import deburr_env  # noqa: F401  (registers the ids)

import gymnasium as gym
import numpy as np

#: (id, arguments, seed): v0 and v1, one and two passes, the residual tasks, cell errors, the workshop look, a cell.
CASES = [("SoleDeburr-v0", {}, 3), ("SoleDeburr-v0", {"perception": "pipeline"}, 11),
         ("SoleDeburr-v0", {"perception": "pipeline", "reclamp": False}, 24),
         ("SoleDeburr-v1", {"perception": "pipeline"}, 22),
         ("SoleDeburrCell-v0", {}, 5), ("SoleDeburrCellForce-v0", {}, 23), ("SoleDeburrCellTypical-v1", {}, 7),
         ("SoleDeburr-v1", {"uncertainty": "severe", "look": "workshop"}, 13),
         ("SoleDeburr-v0", {"check_paths": False, "max_steps": 300}, 17),
         ("SoleDeburrCellSevere-v3", {"cell": 2}, 9)]


def _timing(key: str) -> bool:
    return "seconds" in key or key.endswith("_ms")


def digest(env_id: str, kwargs: dict, seed: int, actions: str) -> dict:
    """One episode's digest: sha256 over every step, the steps, the removed burr [mm²] and the failure."""
    env = gym.make(env_id, **kwargs)
    rng = np.random.default_rng(seed)
    h = hashlib.sha256()

    def eat(obs, reward, info) -> None:
        for x in obs.values() if isinstance(obs, dict) else (obs,):
            h.update(np.ascontiguousarray(x).tobytes())
        h.update(repr(reward).encode())
        h.update(repr(sorted((k, v) for k, v in info.items() if not _timing(k))).encode())

    obs, info = env.reset(seed=seed)
    eat(obs, 0, info)
    steps = 0
    while True:
        a = np.zeros(env.action_space.shape) if actions == "zero" else 0.3 * rng.standard_normal(env.action_space.shape)
        obs, reward, terminated, truncated, info = env.step(a)
        eat(obs, reward, info)
        steps += 1
        if terminated or truncated:
            break
    env.close()
    return {"sha256": h.hexdigest(), "steps": steps, "removed_burr_mm2": info.get("removed_burr_mm2"),
            "failure": info.get("failure")}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True, help="the digest file (JSON)")
    parser.add_argument("--actions", choices=["zero", "noise"], default="zero", help="zero or seeded noisy actions")
    args = parser.parse_args()
    out = {}
    for env_id, kwargs, seed in CASES:
        key = f"{env_id} {json.dumps(kwargs, sort_keys=True)} seed {seed}"
        out[key] = digest(env_id, kwargs, seed, args.actions)
        print(key, out[key], flush=True)
    args.out.write_text(json.dumps(out, indent=1) + "\n")


if __name__ == "__main__":
    main()
