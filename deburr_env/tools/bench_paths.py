"""Are planned paths executable? Run many episodes over built-in and user-like outlines and count losses.

    deburr-figures paths [--oracle 1000] [--pipeline 200] [--workers 2] [--out runs/paths.json]

Outlines: half the episodes use the built-in families; the other half user
outlines made here, 120-360 mm long: the families stretched or squeezed
(wide flats, narrow boots), skewed into asymmetric shapes, and superellipses
(from nearly elliptic to nearly rectangular). Each runs with a zero residual.
Counted per mode: episodes, tracking losses (TCP error above 2 mm during a cut),
contacts of the arm or tool with the fixture (``"collision"``), other failures,
episodes whose path needed a re-plan (and of those, a new placement), refused
outlines, the path check's verdicts, and the reset time with and without the check.

``--rows ROWS.json`` prints the tables of an earlier run from its rows instead of running.
``--baseline ROWS.json`` (the ``--out`` of an earlier run, on the same episodes) adds the paired
differences, this run minus that one, of the removed burr and the cycle time: mean with its
95 % t-interval, median, wins / losses and the signed-rank test's p.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deburr_env.cli import check_counts, make_parser, run
from deburr_env.results.tables import paths_paired_table, paths_table


def user_outline(seed: int):
    """A user-like outline ``(N, 2)`` [mm], 120-360 mm long (not one of the built-in families as they are)."""
    from deburr_env.geometry.outline import FAMILIES, make_outline

    import numpy as np

    rng = np.random.default_rng([seed, 0x0B1])
    length = rng.uniform(120.0, 360.0)
    kind = seed % 3
    if kind == 2:  # superellipse: elliptic (n=2) to nearly rectangular (n=6)
        n = rng.uniform(2.0, 6.0)
        t = np.linspace(0.0, 2 * np.pi, 400, endpoint=False)
        a, b = 0.5 * length * rng.uniform(0.30, 0.45), 0.5 * length
        c, s = np.cos(t), np.sin(t)
        return np.c_[a * np.sign(c) * np.abs(c) ** (2 / n), b * np.sign(s) * np.abs(s) ** (2 / n)]
    family = sorted(FAMILIES)[int(rng.integers(len(FAMILIES)))]
    pts = make_outline(family, 40.0, "left" if rng.uniform() < 0.5 else "right", rng)
    pts = pts - pts.mean(axis=0)
    pts *= length / np.ptp(pts[:, 1])
    pts[:, 0] *= rng.uniform(0.75, 1.35)  # narrow boots to wide flats
    if kind == 1:  # asymmetric: skew the forefoot sideways
        pts[:, 0] += rng.uniform(-0.15, 0.15) * pts[:, 1] * (pts[:, 1] > 0)
    return pts


_ENVS: dict = {}  # per worker: one env per mode (a new sole is written in place at each reset)


def _episode(args: tuple[str, int, bool]) -> dict:
    from deburr_env.envs.sole_deburr import SoleDeburrEnv
    from deburr_env.exceptions import DeburrError

    import numpy as np

    mode, seed, user = args
    outline = user_outline(seed) if user else None
    if mode not in _ENVS:
        _ENVS[mode] = SoleDeburrEnv(perception=mode, reclamp=False)  # one lap per path checked, as measured
    env = _ENVS[mode]
    env.outline = outline  # read at each reset
    try:
        _, info = env.reset(seed=seed)
    except DeburrError as exc:
        return {"mode": mode, "seed": seed, "user": user, "refused": f"{type(exc).__name__}: {exc}"}
    zero = np.zeros(3, np.float32)
    max_all = 0.0  # over every step, transits included
    while True:
        _, _, term, trunc, end = env.step(zero)
        max_all = max(max_all, end["tracking_error_mm_now"])
        if term or trunc:
            break
    return {"mode": mode, "seed": seed, "user": user, "refused": "", "failure": end["failure"],
            "tracking_error_max_mm": end["tracking_error_max_mm"],
            "removed_burr_fraction": end["removed_burr_fraction"],
            "path_check": info["path_check"], "path_replans": info["path_replans"],
            "path_retimes": info["path_retimes"], "peak_speed_fraction": env.path_check.peak_speed_fraction,
            "tracking_error_all_max_mm": max_all, "path_steps": len(env.path),
            "path_planned_steps": info.get("path_planned_steps", len(env.path)), "cycle_s": len(env.path) * env.dt,
            "reset_ms": 1e3 * info["reset_seconds"]}


def _bench(args: argparse.Namespace) -> None:
    check_counts(args, oracle=0, pipeline=0, workers=1)
    import multiprocessing as mp

    from tqdm import tqdm

    if args.rows:  # the table of an earlier run, from its rows
        rows = json.loads(args.rows.read_text())
    else:
        tasks = [("oracle", 900_000 + i, bool(i % 2)) for i in range(args.oracle)]
        tasks += [("pipeline", 950_000 + i, bool(i % 2)) for i in range(args.pipeline)]
        with mp.get_context("forkserver").Pool(args.workers) as pool:
            rows = list(tqdm(pool.imap(_episode, tasks), total=len(tasks), desc="episodes"))
    print(paths_table(rows))
    if args.baseline:
        print(paths_paired_table(rows, json.loads(args.baseline.read_text())))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(rows, indent=1))


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures paths", __doc__)
    parser.add_argument("--oracle", type=int, default=1000, help="oracle episodes (half on user outlines)")
    parser.add_argument("--pipeline", type=int, default=200, help="pipeline episodes (half on user outlines)")
    parser.add_argument("--workers", type=int, default=2, help="processes")
    parser.add_argument("--out", type=Path, default=None, help="write every episode's row here (JSON)")
    parser.add_argument("--rows", type=Path, default=None,
                        help="print the tables of an earlier run from its rows (--out) instead of running")
    parser.add_argument("--baseline", type=Path, default=None,
                        help="rows (--out) of an earlier run on the same episodes: print the paired differences")
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
