"""Measure SoleDeburr-v0 with zero residual: removal, gouge, path and tracking errors, reset time, throughput.

    deburr-figures env [--seeds 50] [--modes oracle pipeline] [--throughput-steps 20000] [--image-steps 2000]
                     [--single-pass] [--memory-resets 500]

Each mode runs ``--seeds`` episodes (reset seeds 0..n-1) to the end with a
zero action. Throughput is measured in ``oracle`` mode without rendering in
one process, next to Gymnasium's ``Pusher-v5`` in the same run. ``--memory-resets N``
resets one ``pipeline`` env N times (seeds 0..N-1) and reports its resident memory
after the first 20 resets and at the end (a long training run lives through
thousands), once with each box of the edge refiner (``refiner_box``: ``"tight"``, v0 and v1;
``"fixed"``, v2), each in a new process. Prints Markdown tables; ``--out`` stores the rows with the
command, machine and date for ``docs/results/`` (``deburr-figures pages``).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

from deburr_env.cli import make_parser, run
from deburr_env.results.record import command_line, provenance_fields
from deburr_env.results.tables import env_table, memory_table

import gymnasium as gym
import numpy as np


def run_episodes(mode: str, seeds: int, reclamp: bool = True) -> list[dict]:
    """Run ``seeds`` zero-residual episodes; one row of end-of-episode scores each (``reclamp`` False: one pass)."""
    from tqdm import tqdm

    env = gym.make("SoleDeburr-v0", perception=mode, reclamp=reclamp)
    rows = []
    for seed in tqdm(range(seeds), desc=mode):
        _, info = env.reset(seed=seed)
        reset_s = info["reset_seconds"]
        zero = np.zeros(env.action_space.shape, np.float32)
        while True:
            _, _, term, trunc, info = env.step(zero)
            if term or trunc:
                break
        rows.append({**{k: info[k] for k in ("removed_burr_fraction", "removed_burr_mm2", "burr_mm2", "gouge_mm2",
                                              "path_error_mm", "path_error_max_mm", "tracking_error_mm",
                                              "tracking_error_max_mm", "tracking_error_deg", "poa", "failure",
                                              "clamp_free_burr_mm2", "removed_clamp_free_fraction")},
                     "seed": seed, "reset_ms": reset_s * 1e3, "truncated": bool(trunc)})
    env.close()
    return rows


def throughput(env_id: str, steps: int, **kwargs) -> float:
    """Steps per second of ``env_id`` with random actions, resets included (no rendering)."""
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() * 0.0 if env_id.startswith("SoleDeburr") else env.action_space.sample()
               for _ in range(min(steps, 1000))]
    t0 = time.perf_counter()
    for i in range(steps):
        _, _, term, trunc, _ = env.step(actions[i % len(actions)])
        if term or trunc:
            env.reset()
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def physics_bound(steps: int) -> float:
    """Control steps per second of the physics alone: ``SoleDeburr-v0``'s model and its substeps a control step,
    the servo commands set, nothing else (no IK, cutting, sensor or observation): the bound a step can approach."""
    import mujoco

    env = gym.make("SoleDeburr-v0", perception="oracle")
    env.reset(seed=0)
    u = env.unwrapped
    m, d, n = u.model, u.data, u.driver.n_substeps
    q = d.qpos[:6].copy()
    t0 = time.perf_counter()
    for _ in range(steps):
        for _ in range(n):
            d.ctrl[:6] = q
            mujoco.mj_step(m, d)
    rate = steps / (time.perf_counter() - t0)
    env.close()
    return rate


def resident_mib() -> float:
    """This process' resident memory [MiB] (Linux: ``/proc/self/statm``)."""
    import os

    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE") / 2**20


def memory_over_resets(resets: int, warm_up: int = 20, refiner_box: str = "tight") -> dict:
    """Resident memory over ``resets`` resets of one ``perception="pipeline"`` env of ``SoleDeburr-v0``'s arguments,
    its edge refiner on the box ``refiner_box`` (``"fixed"``: ``SoleDeburr-v2``'s).

    Returns ``rss_mib`` every ``warm_up`` resets, and the growth from reset ``warm_up`` to the last [MiB]
    (the first resets load the networks and fill the allocators' pools).
    """
    from tqdm import tqdm

    env = gym.make("SoleDeburr-v0", perception="pipeline", refiner_box=refiner_box)
    series = {}
    for i in tqdm(range(resets), desc=f"memory, {refiner_box} box"):
        env.reset(seed=i)
        if (i + 1) % warm_up == 0 or i + 1 == resets:
            series[i + 1] = round(resident_mib(), 1)
    env.close()
    first = series.get(warm_up, series[min(series)])
    return {"resets": resets, "warm_up": warm_up, "refiner_box": refiner_box, "rss_mib": series,
            "growth_after_warm_up_mib": round(series[resets] - first, 1)}


def memory_of_each_box(resets: int) -> list[dict]:
    """:func:`memory_over_resets` for each of the refiner's boxes, each in a new process (so that neither inherits
    the other's pools)."""
    import multiprocessing as mp

    from deburr_env.perception.edge_refine import REFINER_BOXES

    with mp.get_context("spawn").Pool(1, maxtasksperchild=1) as pool:
        return [pool.apply(memory_over_resets, (resets, 20, box)) for box in REFINER_BOXES]


def _bench(args: argparse.Namespace) -> None:
    from deburr_env.exceptions import ConfigError

    if args.seeds < 1 or args.throughput_steps < 0 or args.image_steps < 0 or args.memory_resets < 0:
        raise ConfigError(f"--seeds must be >= 1 and --throughput-steps, --image-steps, --memory-resets >= 0, got "
                          f"{args.seeds}, {args.throughput_steps}, {args.image_steps}, {args.memory_resets}")
    print(f"machine: {platform.processor() or platform.machine()}, {platform.python_version()}")
    command = command_line("deburr-figures env", args.argv)
    if args.memory_resets:
        record = {"runs": memory_of_each_box(args.memory_resets), **provenance_fields(command)}
        print(memory_table(record))
        if args.out:
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(record, indent=1))
        return
    record: dict = {**provenance_fields(command), "modes": {mode: run_episodes(mode, args.seeds, not args.single_pass)
                                                            for mode in args.modes}}
    if args.throughput_steps:
        ours = throughput("SoleDeburr-v0", args.throughput_steps, perception="oracle", reclamp=not args.single_pass)
        record["throughput_steps_s"] = {"SoleDeburr-v0": ours, "Pusher-v5": throughput("Pusher-v5",
                                                                                       args.throughput_steps),
                                        "physics_only": physics_bound(args.throughput_steps)}
        # The residual task's step: force-control underneath, each decision 5 control steps (action_repeat).
        decisions = throughput("SoleDeburrCellSevere-v3", max(args.throughput_steps // 5, 1), cell=0)
        record["throughput_steps_s"]["SoleDeburrCellSevere-v3 control steps"] = 5 * decisions
    print(env_table(record))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(record, indent=1))
    if args.image_steps:
        image = throughput("SoleDeburr-v0", args.image_steps, perception="oracle", image_obs="wrist_cam",
                           image_size=(160, 120))
        print(f"image throughput (oracle, wrist_cam 160x120 observation, 1 process): {image:.0f} steps/s")


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures env", __doc__)
    parser.add_argument("--seeds", type=int, default=50, help="zero-residual episodes a mode (reset seeds 0..n-1)")
    parser.add_argument("--modes", nargs="+", default=["oracle", "pipeline"], choices=["oracle", "pipeline"],
                        help="perception modes to run")
    parser.add_argument("--throughput-steps", type=int, default=20_000, help="steps of the throughput run (0: skip)")
    parser.add_argument("--image-steps", type=int, default=2_000,
                        help="steps of the image-observation throughput run (0: skip)")
    parser.add_argument("--out", type=Path, default=None, help="write every episode's scores here (JSON)")
    parser.add_argument("--single-pass", action="store_true", help="no second clamping (one pass an episode)")
    parser.add_argument("--memory-resets", type=int, default=0,
                        help="only measure resident memory over this many pipeline resets of one env, once with "
                             "each box of the edge refiner, each in a new process (0: skip)")
    parser.set_defaults(argv=argv)  # the command line, for the rows it writes
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
