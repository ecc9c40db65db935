"""The run-to-run baseline: a feed-forward fitted from what force-control held on the cell's training soles."""

from __future__ import annotations

from deburr_env.benchmark.registry import make_planner
from deburr_env.exceptions import ConfigError
from deburr_env.residual.run_to_run import RunToRun, fit_run_to_run

import gymnasium as gym
import numpy as np
import pytest


def test_it_fits_the_offset_and_height_from_the_held_offsets_and_leaves_the_rotations_alone():
    env = gym.make("SoleDeburrCellSevere-v3", cell=0)
    plan, samples = fit_run_to_run(env, [1_000_000_000 + 7])  # one training sole of cell 0
    assert samples > 5  # decisions in cuts with the force on target
    assert np.any(plan.weights["offset"] != 0.0)
    assert plan.weights["height"][1:].tolist() == [0.0, 0.0]
    for name in ("tilt_tangent", "tilt_normal", "turn"):
        assert not plan.weights[name].any()


def test_it_learns_in_a_cell_and_refuses_an_env_without_one():
    policy = RunToRun(soles=1)
    with pytest.raises(ConfigError, match="on_reset"):
        policy(np.zeros(74, np.float32))
    env = gym.make("SoleDeburrCellSevere-v3")
    env.reset(seed=0)
    with pytest.raises(ConfigError, match="learns in a cell"):
        policy.on_reset(env)
    with pytest.raises(ConfigError, match="training soles"):
        make_planner("run-to-run:zero")
