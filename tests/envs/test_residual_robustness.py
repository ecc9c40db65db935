"""A moving tool still cuts: the residual filter, and cutting under exploration noise (small scale).

The full figures come from ``deburr-figures noise`` (docs/results/cutting.md); here two ``dev`` episodes.
"""

from __future__ import annotations

import math

import deburr_env  # noqa: F401
from deburr_env.benchmark.suites import suite
from deburr_env.envs.sole_deburr import SoleDeburrEnv
from deburr_env.exceptions import ConfigError
from deburr_env.tools.bench_noise import residual_sequence

import numpy as np
import pytest


def test_the_applied_residual_follows_the_action_through_a_first_order_filter():
    env = SoleDeburrEnv(residual_filter_s=0.25)
    env.reset(seed=3)
    block = env.observation_structure["residual"]
    a = np.array([1.0, -0.5, 0.0], np.float32)
    gain = 1.0 - math.exp(-env.dt / 0.25)
    for k in range(1, 6):
        obs, *_ = env.step(a)
        assert np.allclose(obs[block], a * (1.0 - (1.0 - gain) ** k), atol=1e-6)
    unfiltered = SoleDeburrEnv(residual_filter_s=0.0)
    unfiltered.reset(seed=3)
    obs, *_ = unfiltered.step(a)
    assert np.allclose(obs[unfiltered.observation_structure["residual"]], a)
    with pytest.raises(ConfigError, match="residual_filter_s"):
        SoleDeburrEnv(residual_filter_s=-1.0)
    env.close()
    unfiltered.close()


def _run(env, ep, kind, amp):
    env.reset(seed=ep.seed, options=ep.options)
    acts = residual_sequence(kind, amp, -1, len(env.path) + 1, env.dt, 15.0, np.random.default_rng([ep.seed, 7]))
    k = 0
    while True:
        *_, term, trunc, info = env.step(acts[min(k, len(acts) - 1)])
        k += 1
        if term or trunc:
            return info


@pytest.mark.parametrize("index", [0, 1])
def test_uniform_noise_of_0_3_deg_a_step_costs_no_removal_and_keeps_tracking(index):
    env = SoleDeburrEnv()
    ep = suite("dev")[index]
    zero, noisy = _run(env, ep, "zero", 0.0), _run(env, ep, "uniform", 0.3)
    assert noisy["failure"] == "" and zero["failure"] == ""
    assert noisy["removed_clamp_free_fraction"] >= zero["removed_clamp_free_fraction"] - 0.02
    assert noisy["tracking_error_mm"] <= 0.1
    env.close()
