"""How robust is cutting to a moving tool? Removal and gouge under residual noise and constant residuals.

    deburr-figures noise [--seeds 20] [--uniform 0.1 0.3 1 3] [--white 0.3 1 3] [--smooth 1 3]
                       [--constant 2 5 10] [--workers 2] [--out docs/noise] [--figure docs/noise/noise.png]
    deburr-figures noise --explore [--seeds 20] [--explore-env SoleDeburrCell-v0 SoleDeburrCellForce-v0]
                       [--explore-std 0.05 0.1 0.5]   # random actions on the residual tasks against zero

Every episode is a ``dev``-suite episode (oracle perception) run with a residual
on the tool orientation, in degrees of rotation per axis (tangent, normal, z of the burr frame):

* ``uniform A``: i.i.d. per control step, uniform in [-A, A] on each axis;
* ``white A``: i.i.d. Gaussian, A rms on each axis;
* ``smooth A``: Gaussian low-passed with a 1 s time constant, A rms;
* ``constant A axis``: A on one axis for the whole episode;

and ``zero``, the baseline. The same seeds run every condition (paired). Reported per
condition: clamp-free removal, removal, gouge and the mean/max tracking error during cuts,
with the paired difference of clamp-free removal to ``zero`` and its 95 % CI.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from deburr_env.cli import make_parser, run
from deburr_env.results.tables import noise_table

import numpy as np

#: Time constant of the ``smooth`` noise [s].
SMOOTH_TAU_S = 1.0
_ENV: dict = {}


def residual_sequence(kind: str, amp_deg: float, axis: int, n: int, dt: float, max_residual_deg,
                      rng: np.random.Generator) -> np.ndarray:
    """``(n, 3)`` actions in [-1, 1] for a condition (amplitudes in degrees, scaled by ``max_residual_deg``,
    a number or one per axis)."""
    if kind == "zero":
        deg = np.zeros((n, 3))
    elif kind == "uniform":
        deg = rng.uniform(-amp_deg, amp_deg, (n, 3))
    elif kind == "white":
        deg = rng.normal(0.0, amp_deg, (n, 3))
    elif kind == "smooth":
        a = np.exp(-dt / SMOOTH_TAU_S)
        w = rng.normal(0.0, amp_deg * np.sqrt(1 - a * a), (n, 3))
        deg = np.zeros((n, 3))
        x = rng.normal(0.0, amp_deg, 3)  # stationary from the start
        for k in range(n):
            x = a * x + w[k]
            deg[k] = x
    elif kind == "constant":
        deg = np.zeros((n, 3))
        deg[:, axis] = amp_deg
    else:
        raise ValueError(f"unknown noise kind {kind!r}")
    return np.clip(deg / max_residual_deg, -1.0, 1.0).astype(np.float32)


def _episode(task: tuple[str, float, int, int, dict]) -> dict:
    from deburr_env.envs.sole_deburr import SoleDeburrEnv

    kind, amp, axis, seed, options = task
    if "env" not in _ENV:
        _ENV["env"] = SoleDeburrEnv(reclamp=False)  # the study is of one lap: a second pass would re-cut its misses
    env = _ENV["env"]
    env.reset(seed=seed, options=options)
    rng = np.random.default_rng([seed, 0x9015E])
    actions = residual_sequence(kind, amp, axis, len(env.path) + 1, env.dt,
                                np.degrees(env.max_residual), rng)
    k = 0
    while True:
        _, _, term, trunc, info = env.step(actions[min(k, len(actions) - 1)])
        k += 1
        if term or trunc:
            break
    return {"kind": kind, "amp_deg": amp, "axis": axis, "seed": seed, "failure": info["failure"],
            **{key: float(info[key]) for key in ("removed_clamp_free_fraction", "removed_burr_fraction",
                                                 "gouge_mm2", "tracking_error_mm", "tracking_error_max_mm")}}


def _explore_episode(task: tuple[str, str, float, int, dict, tuple]) -> dict:
    """One episode of a residual task (``SoleDeburrCell-v0``) under an exploring policy (random actions)."""
    import gymnasium as gym

    env_id, kind, std, seed, options, bounds = task
    key = (env_id, bounds)
    if key not in _ENV:
        _ENV[key] = gym.make(f"deburr_env:{env_id}", **({} if bounds is None else {"max_residual_deg": bounds}))
    env = _ENV[key]
    env.reset(seed=seed, options=options)
    rng = np.random.default_rng([seed, 0xE8])
    n = env.action_space.shape[0]
    total = 0.0
    while True:
        if kind == "zero":
            a = np.zeros(n, np.float32)
        elif kind == "uniform":
            a = rng.uniform(-1.0, 1.0, n).astype(np.float32)
        else:  # a fresh SAC/PPO policy with state-independent noise: Gaussian, clipped
            a = np.clip(rng.normal(0.0, std, n), -1.0, 1.0).astype(np.float32)
        _, r, term, trunc, info = env.step(a)
        total += r
        if term or trunc:
            break
    return {"env": env_id, "kind": kind, "std": std, "seed": seed, "bounds": bounds, "return": total,
            "failure": info["failure"], "removed_clamp_free_fraction": float(info["removed_clamp_free_fraction"]),
            "gouge_mm2": float(info["gouge_mm2"])}


def _explore(args: argparse.Namespace) -> None:
    """``--explore``: does exploration destroy the task's reward? Random actions against the zero residual."""
    import multiprocessing as mp

    from deburr_env.benchmark.suites import suite

    episodes = suite("dev")[: args.seeds]
    conditions = [(env_id, None, kind, std) for env_id in args.explore_env
                  for kind, std in [("zero", 0.0)] + [("gaussian", s) for s in args.explore_std] + [("uniform", 1.0)]]
    # Wide tilts: why the cell task bounds them (the handle meets the clamps).
    conditions += [("SoleDeburrCell-v0", (15.0, 15.0, 15.0), kind, std)
                   for kind, std in (("zero", 0.0), ("gaussian", 0.5), ("uniform", 1.0))]
    tasks = [(env_id, kind, std, ep.seed, ep.options, bounds)
             for env_id, bounds, kind, std in conditions for ep in episodes]
    with mp.get_context("forkserver").Pool(args.workers) as pool:
        rows = pool.map(_explore_episode, tasks)
    print("| env | rotation bounds [deg] | actions | clamp-free removed | gouge [mm²] | return | failures |")
    print("|---|---|---|---|---|---|---|")
    for env_id, bounds, kind, std in conditions:
        mine = [r for r in rows if (r["env"], r["bounds"], r["kind"], r["std"]) == (env_id, bounds, kind, std)]
        label = {"zero": "zero", "gaussian": f"Gaussian, std {std:g}", "uniform": "uniform in [-1, 1]"}[kind]
        print(f"| {env_id} | {'task default (2, 2, 15)' if bounds is None else '15 on every axis'} | {label} | "
              f"{100 * np.mean([r['removed_clamp_free_fraction'] for r in mine]):.1f} % | "
              f"{np.mean([r['gouge_mm2'] for r in mine]):.1f} | {np.mean([r['return'] for r in mine]):.2f} | "
              f"{sum(bool(r['failure']) for r in mine)} |")


def summarise(rows: list[dict]) -> list[dict]:
    """One line per condition: means, and the paired difference of clamp-free removal to ``zero`` (95 % CI)."""
    from scipy import stats

    zero = {r["seed"]: r for r in rows if r["kind"] == "zero"}
    out = []
    keys = sorted({(r["kind"], r["amp_deg"], r["axis"]) for r in rows},
                  key=lambda c: (["zero", "uniform", "white", "smooth", "constant"].index(c[0]), c[2], c[1]))
    for kind, amp, axis in keys:
        mine = [r for r in rows if (r["kind"], r["amp_deg"], r["axis"]) == (kind, amp, axis)]
        diff = np.array([100 * (r["removed_clamp_free_fraction"] - zero[r["seed"]]["removed_clamp_free_fraction"])
                         for r in mine if r["seed"] in zero])
        half = float(stats.t.ppf(0.975, len(diff) - 1) * diff.std(ddof=1) / np.sqrt(len(diff))) if len(diff) > 1 \
            else float("nan")
        out.append({"kind": kind, "amp_deg": amp, "axis": axis, "episodes": len(mine),
                    "clamp_free_pct": 100 * np.mean([r["removed_clamp_free_fraction"] for r in mine]),
                    "removed_pct": 100 * np.mean([r["removed_burr_fraction"] for r in mine]),
                    "gouge_mm2": float(np.mean([r["gouge_mm2"] for r in mine])),
                    "tracking_mm": float(np.mean([r["tracking_error_mm"] for r in mine])),
                    "tracking_max_mm": float(np.max([r["tracking_error_max_mm"] for r in mine])),
                    "failures": sum(bool(r["failure"]) for r in mine),
                    "diff_pct": float(diff.mean()) if len(diff) else float("nan"), "ci_pct": half})
    return out


def figure(summary: list[dict], path: Path) -> None:
    """Clamp-free removal and gouge against noise amplitude (per kind) and against constant residual (per axis)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    zero = next(s for s in summary if s["kind"] == "zero")
    fig, axes = plt.subplots(2, 2, figsize=(10, 7), sharex="col")
    for kind in ("uniform", "white", "smooth"):
        pts = sorted((s["amp_deg"], s) for s in summary if s["kind"] == kind)
        if pts:
            x = [0.0] + [p[0] for p in pts]
            axes[0, 0].plot(x, [zero["clamp_free_pct"]] + [p[1]["clamp_free_pct"] for p in pts], "o-", label=kind)
            axes[1, 0].plot(x, [zero["gouge_mm2"]] + [p[1]["gouge_mm2"] for p in pts], "o-", label=kind)
    for axis, name in enumerate(("tangent", "normal", "z")):
        pts = sorted((s["amp_deg"], s) for s in summary if s["kind"] == "constant" and s["axis"] == axis)
        if pts:
            x = [0.0] + [p[0] for p in pts]
            axes[0, 1].plot(x, [zero["clamp_free_pct"]] + [p[1]["clamp_free_pct"] for p in pts], "o-", label=name)
            axes[1, 1].plot(x, [zero["gouge_mm2"]] + [p[1]["gouge_mm2"] for p in pts], "o-", label=name)
    axes[0, 0].set_ylabel("clamp-free burr removed [%]")
    axes[1, 0].set_ylabel("gouge [mm²]")
    axes[1, 0].set_xlabel("noise amplitude [deg] (uniform: half-range; white, smooth: rms)")
    axes[1, 1].set_xlabel("constant residual [deg]")
    for ax in axes.ravel():
        ax.grid(alpha=0.3)
        ax.legend()
    fig.suptitle("Residual on the tool orientation: dev suite, oracle perception")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)


def _bench(args: argparse.Namespace) -> None:
    import multiprocessing as mp

    if args.explore:
        _explore(args)
        return
    from deburr_env.benchmark.suites import suite

    from tqdm import tqdm

    episodes = suite("dev")[: args.seeds]
    conditions = [("zero", 0.0, -1)]
    conditions += [("uniform", a, -1) for a in args.uniform] + [("white", a, -1) for a in args.white]
    conditions += [("smooth", a, -1) for a in args.smooth]
    conditions += [("constant", a, axis) for a in args.constant for axis in range(3)]
    tasks = [(kind, amp, axis, ep.seed, ep.options) for kind, amp, axis in conditions for ep in episodes]
    with mp.get_context("forkserver").Pool(args.workers) as pool:
        rows = list(tqdm(pool.imap(_episode, tasks), total=len(tasks), desc="episodes"))
    summary = summarise(rows)
    print(noise_table(summary))
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "rows.json").write_text(json.dumps(rows, indent=1))
        (args.out / "summary.json").write_text(json.dumps(summary, indent=1))
    if args.figure:
        figure(summary, args.figure)


def main(argv: list[str] | None = None) -> None:
    parser = make_parser("deburr-figures noise", __doc__)
    parser.add_argument("--seeds", type=int, default=20, help="dev-suite episodes per condition")
    parser.add_argument("--uniform", type=float, nargs="*", default=[0.1, 0.3, 1.0, 3.0], help="half-ranges [deg]")
    parser.add_argument("--white", type=float, nargs="*", default=[0.3, 1.0, 3.0], help="rms [deg]")
    parser.add_argument("--smooth", type=float, nargs="*", default=[1.0, 3.0], help="rms [deg], 1 s time constant")
    parser.add_argument("--constant", type=float, nargs="*", default=[2.0, 5.0, 10.0], help="per axis [deg]")
    parser.add_argument("--workers", type=int, default=2, help="processes")
    parser.add_argument("--out", type=Path, default=None, help="folder for rows.json and summary.json")
    parser.add_argument("--figure", type=Path, default=None, help="PNG of removal and gouge against the residual")
    parser.add_argument("--explore-env", nargs="+", default=["SoleDeburrCell-v0"],
                        help="--explore: the residual tasks to explore")
    parser.add_argument("--explore-std", type=float, nargs="+", default=[0.5],
                        help="--explore: std of the Gaussian actions (in action units)")
    parser.add_argument("--explore", action="store_true",
                        help="instead: random actions on SoleDeburrCell-v0 (does exploration destroy the reward?)")
    run(parser, _bench, argv)


if __name__ == "__main__":
    main()
