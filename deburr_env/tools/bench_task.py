"""``deburr-figures task``: is the residual task learnable? The checks to pass before training on it.

* ``--rank``: does the return rank the known policies as the score does? On held-out episodes
  (seeds outside every suite), the zero residual, ``force-control`` and ``oracle-correction``
  (the privileged ceiling) act on the task's reward with no base policy (one control step an
  action, as the controllers run); the paired differences of their returns, and the Spearman
  correlation of episode return with net removed area (removed minus gouge) over all of them.
* ``--probe``: can the observation see the errors? With the task as an agent meets it
  (``force-control`` underneath, a zero agent), a ridge regression on the decision-time
  observations in cuts predicts ``oracle-correction``'s correction, component by component;
  R² on other episodes. A component no observation predicts cannot be learned and has no place
  in the action. With ``--cell N`` the probe runs in that fixed cell: fitted on its training
  soles, scored on its validation soles; with the plan in the observation (``observe_plan``),
  the inputs are the observation and the plan map's features of it
  (:mod:`~deburr_env.residual.plan_map`: products of the plan's normal and position, a fixed
  function of the observation), as a corrector that multiplies them would use.

* ``--noise FILE...``: the exploration noise each hyperparameter entry really applies, in
  action units: a fresh policy of the entry (as ``deburr-train`` starts it) acts stochastically
  on the observations of a zero-residual episode; the standard deviation of (stochastic -
  deterministic) action per component, plus the entry's action noise (TD3). gSDE's noise
  scales with the policy's latent features, so its ``log_std_init`` alone does not tell it.

* ``--search``: what ``force-control``'s height search wins: the task with a zero agent, the
  controller with the search and without it (``search_rate_mm_s=0``) on the same episodes.

Results go to ``--out`` as JSON (and are printed as Markdown tables).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

__all__ = ["exploration_noise", "height_search", "main", "probe", "rank"]

#: First seeds of the checks' episodes: outside every suite (700 000-730 049) and every training range.
PROBE_FIT_SEED, PROBE_TEST_SEED, RANK_SEED, SEARCH_SEED = 800_000, 810_000, 820_000, 871_000


def _task_kwargs(env_id: str) -> dict:
    from deburr_env.training.train import effective_env_kwargs

    return effective_env_kwargs(env_id, {})


def _run(env, policy, episode) -> dict:
    obs, _ = env.reset(seed=episode.seed, options=episode.options)
    if policy is not None and callable(getattr(policy, "on_reset", None)):
        policy.on_reset(env)
    total = 0.0
    zero = np.zeros(env.action_space.shape, np.float32)
    while True:
        obs, reward, terminated, truncated, info = env.step(zero if policy is None else policy(obs))
        total += reward
        if terminated or truncated:
            break
    return {"return": total, "removed_mm2": info["removed_burr_mm2"], "gouge_mm2": info["gouge_mm2"],
            "removed_fraction": info["removed_burr_fraction"],
            "net_mm2": info["removed_burr_mm2"] - info["gouge_mm2"], "failure": info["failure"]}


def rank(env_id: str, episodes: int, seed: int = RANK_SEED, cell: int | None = None) -> dict:
    """Returns and net removal of zero residual, ``force-control`` and ``oracle-correction`` on the task's reward
    (in a fixed ``cell``: on its first ``episodes`` validation soles)."""
    from deburr_env.benchmark.compare import paired_difference
    from deburr_env.benchmark.suites import seed_range
    from deburr_env.residual.force_control import ForceControl
    from deburr_env.residual.oracle_correction import OracleCorrection

    import gymnasium as gym
    from scipy.stats import spearmanr

    kwargs = {k: v for k, v in _task_kwargs(env_id).items() if k not in ("base_policy", "residual_on")}
    kwargs["action_repeat"] = 1  # the controllers act every control step; the reward sums the same steps
    episodes_run = seed_range(seed, seed + episodes)
    if cell is not None:
        from deburr_env.benchmark.suites import suite
        from deburr_env.sim.cells import cell_suite_name

        kwargs["cell"] = cell
        episodes_run = suite(cell_suite_name(cell, "val"))[:episodes]
    env = gym.make("SoleDeburr-v0", **kwargs)  # the task's arguments without its base (gym.make(env_id) keeps it)
    policies = {"zero residual": None, "force-control": ForceControl(), "oracle-correction": OracleCorrection()}
    rows = {name: [_run(env, policy, ep) for ep in episodes_run] for name, policy in policies.items()}
    env.close()
    returns = {name: np.array([r["return"] for r in rs]) for name, rs in rows.items()}
    pairs = {}
    for a, b in (("oracle-correction", "force-control"), ("force-control", "zero residual"),
                 ("oracle-correction", "zero residual")):
        pairs[f"{a} - {b}"] = paired_difference(returns[a], returns[b])
    all_rows = [r for rs in rows.values() for r in rs]
    rho = float(spearmanr([r["return"] for r in all_rows], [r["net_mm2"] for r in all_rows]).statistic)
    means = {name: {k: float(np.mean([r[k] for r in rs])) for k in ("return", "removed_mm2", "gouge_mm2", "net_mm2")}
             for name, rs in rows.items()}
    for name, rs in rows.items():
        means[name]["failures"] = sum(bool(r["failure"]) for r in rs)
    return {"env_id": env_id, "cell": cell, "episodes": len(episodes_run), "first_seed": episodes_run[0].seed,
            "means": means, "paired_return": pairs, "spearman_return_net": rho}


def height_search(env_id: str, episodes: int, seed: int = SEARCH_SEED) -> dict:
    """Scores of the task's ``force-control`` with and without its height search, and their paired differences."""
    from deburr_env.benchmark.compare import paired_difference
    from deburr_env.benchmark.suites import seed_range
    from deburr_env.exceptions import ConfigError
    from deburr_env.residual.force_control import ForceControl, ForceControlConfig

    import gymnasium as gym

    env = gym.make(env_id)
    if not isinstance(env.unwrapped.base_policy, ForceControl):
        raise ConfigError(f"{env_id} has no force-control under its agent: the search check needs one")
    rows = {}
    for name, config in (("without", ForceControlConfig(search_rate_mm_s=0.0)), ("with", ForceControlConfig())):
        env.unwrapped.base_policy.config = config
        rows[name] = [_run(env, None, ep) for ep in seed_range(seed, seed + episodes)]
    env.close()
    keys = ("removed_fraction", "gouge_mm2", "net_mm2")
    out = {"env_id": env_id, "episodes": episodes, "first_seed": seed,
           "means": {n: {k: float(np.mean([r[k] for r in rs])) for k in keys} for n, rs in rows.items()},
           "changed": sum(abs(a["removed_fraction"] - b["removed_fraction"]) > 0.005
                          for a, b in zip(rows["with"], rows["without"]))}
    out["paired"] = {k: paired_difference(np.array([r[k] for r in rows["with"]]),
                                          np.array([r[k] for r in rows["without"]])) for k in keys}
    for name, rs in rows.items():
        out["means"][name]["failures"] = sum(bool(r["failure"]) for r in rs)
    return out


def _probe_samples(env_id: str, episodes, history: int | None, cell: int | None = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """Decision-time observations in cuts (with the plan map's features when the plan is observed), and the
    oracle's correction there (every component)."""
    from deburr_env.planning.toolpath import CUT
    from deburr_env.residual.oracle_correction import OracleCorrection
    from deburr_env.residual.plan_map import PlanMap

    import gymnasium as gym

    extra = {} if history is None else {"history": history}
    if cell is not None:
        extra["cell"] = cell
    env = gym.make(env_id, **extra)
    core = env.unwrapped
    plan = PlanMap.zeros(env) if core.observe_plan else None
    X, Y = [], []
    zero = np.zeros(env.action_space.shape, np.float32)
    segment = core.observation_structure["segment"]
    for ep in episodes:
        obs, _ = env.reset(seed=ep.seed, options=ep.options)
        oracle = OracleCorrection()
        oracle.on_reset(env)
        while True:
            if int(np.argmax(obs[segment])) == CUT:
                X.append(obs.copy() if plan is None else np.r_[obs, plan.features(obs)])
                Y.append(oracle.corrections[min(core._k, len(oracle.corrections) - 1)])
            obs, _, terminated, truncated, _ = env.step(zero)
            if terminated or truncated:
                break
    env.close()
    return np.array(X, np.float64), np.array(Y, np.float64)


def probe(env_id: str, fit_episodes: int, test_episodes: int, history: int | None = None,
          ridge: float = 1.0, cell: int | None = None) -> dict:
    """Held-out R² of a ridge probe from the observation to each component of the oracle's correction
    (in a fixed ``cell``: fitted on its training soles, scored on its first ``test_episodes`` validation soles)."""
    from deburr_env.benchmark.suites import seed_range, suite
    from deburr_env.envs.sole_deburr import RESIDUAL_COMPONENTS

    if cell is None:
        fit = seed_range(PROBE_FIT_SEED, PROBE_FIT_SEED + fit_episodes)
        test = seed_range(PROBE_TEST_SEED, PROBE_TEST_SEED + test_episodes)
    else:
        from deburr_env.sim.cells import cell_seeds, cell_suite_name

        first = cell_seeds(cell, "train", 1, PROBE_FIT_SEED)[0]  # clear of the searches' first soles
        fit = seed_range(first, first + fit_episodes)
        test = suite(cell_suite_name(cell, "val"))[:test_episodes]
    X, Y = _probe_samples(env_id, fit, history, cell)
    Xt, Yt = _probe_samples(env_id, test, history, cell)
    mu, sd = X.mean(0), X.std(0)
    sd[sd < 1e-9] = 1.0
    A, At = np.c_[(X - mu) / sd, np.ones(len(X))], np.c_[(Xt - mu) / sd, np.ones(len(Xt))]
    penalty = ridge * np.eye(A.shape[1])
    penalty[-1, -1] = 0.0
    W = np.linalg.solve(A.T @ A + penalty, A.T @ Y)
    pred = At @ W
    r2 = {}
    for i, name in enumerate(RESIDUAL_COMPONENTS):
        var = float(np.var(Yt[:, i]))
        r2[name] = float(1.0 - np.mean((Yt[:, i] - pred[:, i]) ** 2) / var) if var > 1e-12 else float("nan")
    return {"env_id": env_id, "cell": cell, "history": history, "fit_episodes": fit_episodes,
            "test_episodes": len(test),
            "samples": [len(X), len(Xt)], "ridge": ridge, "observation_size": int(X.shape[1]), "r2": r2,
            "target_std": dict(zip(RESIDUAL_COMPONENTS, map(float, Yt.std(0))))}


def _noisy_returns(model, vec, hp, episodes) -> tuple[list[float], list[float]]:
    """Returns of ``model``'s deterministic and exploring policy on the same episodes of the entry's env."""
    import gymnasium as gym

    env = gym.make(hp.env_id, **hp.env_kwargs)
    noise = getattr(model, "action_noise", None)
    out = []
    for deterministic in (True, False):
        returns = []
        for ep in episodes:
            obs, _ = env.reset(seed=ep.seed, options=ep.options)
            total = 0.0
            while True:
                a, _ = model.predict(vec.normalize_obs(obs), deterministic=deterministic)
                if not deterministic and noise is not None:
                    a = np.clip(a + noise(), -1.0, 1.0)
                obs, reward, terminated, truncated, _ = env.step(a)
                total += reward
                if terminated or truncated:
                    break
            returns.append(total)
        out.append(returns)
    env.close()
    return out[0], out[1]


def exploration_noise(conf: Path, samples_seed: int = RANK_SEED, episodes: int = 0) -> dict:
    """Per entry of an rl-zoo file: the effective exploration noise std per action component (action units), and
    with ``episodes`` the mean return of the fresh policy with and without it on the same episodes."""
    from deburr_env.benchmark.suites import seed_range
    from deburr_env.training.hyperparams import build_algo_kwargs, load_hyperparams, read_yaml
    from deburr_env.training.train import _algo_class, start_at_zero_residual

    import gymnasium as gym
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    out = {}
    algo = conf.stem
    for env_id in read_yaml(conf, "hyperparameter file"):
        hp = load_hyperparams(conf, env_id, algo)
        env = gym.make(hp.env_id, **hp.env_kwargs)
        obs, _ = env.reset(seed=seed_range(samples_seed, samples_seed + 1)[0].seed)
        states = [obs]
        for _ in range(200):
            obs, _, terminated, truncated, _ = env.step(np.zeros(env.action_space.shape, np.float32))
            states.append(obs)
            if terminated or truncated:
                break
        venv = DummyVecEnv([lambda: gym.make(hp.env_id, **hp.env_kwargs)])
        vec = VecNormalize(venv, norm_reward=False)
        x = np.array(states, np.float32)
        vec.obs_rms.mean, vec.obs_rms.var = x.mean(0), x.var(0) + 1e-8
        model = _algo_class(hp.algo)(hp.policy, vec, seed=0, device="cpu", verbose=0,
                                     **build_algo_kwargs(hp, env.action_space.shape[0]))
        start_at_zero_residual(model)
        xn = vec.normalize_obs(x)
        det, _ = model.predict(xn, deterministic=True)
        if getattr(model, "use_sde", False):
            model.policy.reset_noise(len(xn))
        sto, _ = model.predict(xn, deterministic=False)
        std = np.std(sto - det, axis=0)
        noise = getattr(model, "action_noise", None)
        if noise is not None:
            std = np.sqrt(std ** 2 + np.asarray(noise._sigma) ** 2)
        out[env_id] = {"algo": hp.algo, "noise_std": [round(float(v), 4) for v in std],
                       "use_sde": bool(getattr(model, "use_sde", False))}
        if episodes:
            det_r, noisy_r = _noisy_returns(model, vec, hp, seed_range(samples_seed, samples_seed + episodes))
            out[env_id].update({"episodes": episodes, "return_deterministic": float(np.mean(det_r)),
                                "return_exploring": float(np.mean(noisy_r))})
        env.close()
        vec.close()
    return out


def main(argv: list[str] | None = None) -> None:
    from deburr_env.cli import check_counts, make_parser, run

    parser = make_parser("deburr-figures task", __doc__)
    parser.add_argument("--env", nargs="+", default=["SoleDeburrCellTypical-v1", "SoleDeburrCellSevere-v1"],
                        help="the residual tasks to check (Gymnasium ids)")
    parser.add_argument("--rank", type=int, default=0, metavar="EPISODES", help="rank check on this many episodes")
    parser.add_argument("--probe", type=int, nargs=2, default=None, metavar=("FIT", "TEST"),
                        help="probe on FIT episodes, scored on TEST others")
    parser.add_argument("--cell", type=int, nargs="+", default=None, metavar="N",
                        help="with --probe and --rank: in these fixed cells (their training and validation soles)")
    parser.add_argument("--probe-history", type=int, nargs="+", default=None,
                        help="also probe with these history lengths (0: the observation without memory)")
    parser.add_argument("--search", type=int, default=0, metavar="EPISODES",
                        help="force-control with and without its height search on this many episodes")
    parser.add_argument("--noise", nargs="+", default=None, metavar="FILE",
                        help="measure the exploration noise of each entry of these rl-zoo files (paths, or shipped "
                        "names: sac ppo td3bc)")
    parser.add_argument("--noise-episodes", type=int, default=0,
                        help="with --noise: also the return with and without the noise on this many episodes")
    parser.add_argument("--out", type=Path, default=Path("docs/results/task_checks.json"),
                        help="JSON file the results are merged into")

    def go(args: argparse.Namespace) -> None:
        from deburr_env.tools.train import resolve_conf

        check_counts(args, rank=0, noise_episodes=0, search=0)
        results = json.loads(args.out.read_text()) if args.out.is_file() else {}
        for env_id in args.env:
            for cell in (args.cell or [None]) if args.rank else ():
                r = rank(env_id, args.rank, cell=cell)
                results.setdefault(env_id, {})["rank" if cell is None else f"rank_cell{cell}"] = r
                where = "" if cell is None else f" in cell {cell}"
                print(f"{env_id}{where}: Spearman(return, net removed) = {r['spearman_return_net']:.3f}")
                for name, m in r["means"].items():
                    print(f"  {name}: return {m['return']:.2f}, net {m['net_mm2']:.0f} mm², failures {m['failures']}")
                for name, d in r["paired_return"].items():
                    print(f"  {name}: {d['mean']:+.3f} ± {d['ci95']:.3f}")
            if args.search:
                r = results.setdefault(env_id, {})["height_search"] = height_search(env_id, args.search)
                for name, m in r["means"].items():
                    print(f"  {name} the search: removed {100 * m['removed_fraction']:.1f} %, "
                          f"gouge {m['gouge_mm2']:.1f} mm², failures {m['failures']}")
                d = r["paired"]["removed_fraction"]
                print(f"  removed, with - without: {100 * d['mean']:+.1f} ± {100 * d['ci95']:.1f} points, "
                      f"{d['wins']}/{d['losses']}, p {d['p_signed_rank']:.2g}; {r['changed']} soles changed")
            if args.probe:
                for history in [None] + list(args.probe_history or []):
                    for cell in args.cell or [None]:
                        p = probe(env_id, *args.probe, history=history, cell=cell)
                        key = str(p["observation_size"]) if cell is None else f"cell{cell}"
                        results.setdefault(env_id, {}).setdefault("probe", {})[key] = p
                        where = "" if cell is None else f" in cell {cell}"
                        print(f"{env_id} probe{where}, observation {p['observation_size']}: "
                              + ", ".join(f"{k} {v:.2f}" for k, v in p["r2"].items()))
        for conf in args.noise or ():
            measured = exploration_noise(resolve_conf(conf, conf), episodes=args.noise_episodes)
            results.setdefault("exploration_noise", {})[conf.name] = measured
            for env_id, m in measured.items():
                kept = (f", return {m['return_exploring']:.2f} exploring against {m['return_deterministic']:.2f}"
                        if "episodes" in m else "")
                print(f"{conf.name} {env_id}: noise std {m['noise_std']} (gSDE: {m['use_sde']}){kept}")
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(results, indent=1))

    run(parser, go, argv)


if __name__ == "__main__":
    main()
