"""``run-to-run``: what a process engineer does in a cell: learn the miss from one sole to the next, freeze it.

Run-to-run control (iterative learning control over batches) keeps what the controller
learned on the last parts as a feed-forward for the next. Here ``force-control`` runs on the
cell's training soles (:func:`~deburr_env.sim.cells.cell_seeds`) under the feed-forward fitted
so far; at every control step of a cut where the force is on target (within ``on_target_n``
of ``F*``: the kerf on the root), the offset the controller held is one sample of the cell's
miss at that plan point. After each sole the offset weights of a
:class:`~deburr_env.residual.plan_map.PlanMap` are refitted by ridge least squares on every
sample so far, and the height is the median height held on target; the map then runs as the
controller's feed-forward on the next sole. The tilts and the turn stay zero: the force
tells nothing of them. After ``soles`` training soles the map is frozen and scores.

No privileged input: only the observation (force, segment, applied residual, the plan's
place) of the controller's own runs.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["RunToRun", "fit_run_to_run"]


def fit_run_to_run(env, seeds: list[int], ridge: float = 1e-2, on_target_n: float = 0.5,
                   target_force_n: float = 2.5):
    """The frozen plan map after ``force-control`` ran on the soles ``seeds`` of ``env``'s cell, and the samples.

    ``env`` is an in-cell task (``observe_plan``, ``residual_on="feedforward"``); ``ridge`` is the prior on the
    offset weights (action units, relative to one sample's weight).
    """
    from deburr_env.planning.toolpath import CUT
    from deburr_env.residual.plan_map import ALL_FEATURES, FEATURES, PlanMap

    plan = PlanMap.zeros(env)
    s = env.unwrapped.observation_structure
    idx = [ALL_FEATURES.index(t) for t in FEATURES["offset"]]
    X: list[NDArray[np.float64]] = []
    y: list[float] = []
    heights: list[float] = []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        while True:
            state = obs
            on_root = state[s["segment"]][CUT] == 1 and abs(np.linalg.norm(state[s["force_n"]]) - target_force_n) \
                < on_target_n
            if on_root:
                X.append(plan.features(state)[idx].copy())
                y.append(float(state[s["offset"]][0]))
                heights.append(float(state[s["height"]][0]))
            obs, _, terminated, truncated, _ = env.step(plan(obs))
            if terminated or truncated:
                break
        if y:
            A, b = np.asarray(X), np.asarray(y)
            w = np.linalg.solve(A.T @ A + ridge * np.eye(A.shape[1]), A.T @ b)
            weights = dict(plan.weights, offset=w)
            if "height" in weights:
                weights["height"] = np.r_[np.median(heights), np.zeros(len(FEATURES["height"]) - 1)]
            plan = PlanMap(plan.components, weights, dict(plan.slices), plan.obs_size)
    return plan, len(y)


class RunToRun:
    """The run-to-run baseline as a residual policy: fitted in its cell at the first reset, then frozen.

    Args:
        soles: Training soles of the cell it learns on.
    """

    def __init__(self, soles: int = 8) -> None:
        self.soles = int(soles)
        self.plan_map = None
        self.samples = 0
        self._fitted_for: tuple | None = None

    def on_reset(self, env) -> None:
        """Fit the map on the cell's training soles the first time this cell is met (a twin env, same arguments)."""
        core = env.unwrapped
        key = (core.cell, repr(core.uncertainty))
        if self._fitted_for == key:
            return
        from deburr_env.envs.sole_deburr import SoleDeburrEnv
        from deburr_env.exceptions import ConfigError
        from deburr_env.sim.cells import cell_seeds

        if core.cell is None:
            raise ConfigError("run-to-run learns in a cell: give the env a cell (deburr-bench --cell N)")
        twin = SoleDeburrEnv(**core._ezpickle_kwargs)
        try:
            self.plan_map, self.samples = fit_run_to_run(twin, cell_seeds(core.cell, "train", self.soles))
        finally:
            twin.close()
        self._fitted_for = key

    def __call__(self, obs) -> NDArray[np.float32]:
        if self.plan_map is None:
            from deburr_env.exceptions import ConfigError

            raise ConfigError("RunToRun: call on_reset(env) after each reset")
        return self.plan_map(obs)
