"""TD3+BC: the cloning term holds the actor at the controller (the zero residual); exploration is never uniform."""

from __future__ import annotations

from deburr_env.exceptions import ConfigError
from deburr_env.training.td3_bc import TD3BC
from deburr_env.training.train import start_at_zero_residual

import gymnasium as gym
import numpy as np
import pytest
import torch


def _model(alpha: float, **kw) -> TD3BC:
    env = gym.make("Pendulum-v1")
    model = TD3BC("MlpPolicy", env, bc_alpha=alpha, learning_starts=100, batch_size=64, seed=0, device="cpu",
                  policy_kwargs={"net_arch": [32, 32]}, **kw)
    start_at_zero_residual(model)
    return model


@pytest.mark.parametrize("alpha", [0, -1, float("nan"), "2"])
def test_bc_alpha_must_be_positive(alpha):
    with pytest.raises(ConfigError, match="bc_alpha"):
        _model(alpha)


def test_a_fresh_actor_acts_as_the_zero_residual_and_explores_around_it():
    from stable_baselines3.common.noise import NormalActionNoise

    model = _model(2.5, action_noise=NormalActionNoise(np.zeros(1), 0.1 * np.ones(1)))
    obs = np.zeros((1, 3), np.float32)
    assert np.all(model.predict(obs, deterministic=True)[0] == 0.0)
    model._last_obs = obs
    actions = np.array([model._sample_action(10**9, model.action_noise)[1] for _ in range(300)]).ravel()
    assert abs(actions.mean()) < 0.03 and 0.08 < actions.std() < 0.12  # the noise, not uniform in [-1, 1]


def test_a_small_alpha_keeps_the_actor_nearer_the_controller():
    """Trained on the same data, the actor of a small alpha moves less far from zero than that of a large one."""
    moved = {}
    for alpha in (0.01, 100.0):
        model = _model(alpha)
        model.learn(400)
        obs = torch.as_tensor(np.random.default_rng(0).normal(size=(64, 3)), dtype=torch.float32)
        with torch.no_grad():
            moved[alpha] = float(model.actor(obs).abs().mean())
    assert moved[0.01] < moved[100.0]


@pytest.mark.parametrize("bad", [{"actor_update": "awac"}, {"awr_beta": 0.0}, {"awr_max_weight": float("inf")}])
def test_bad_awr_settings_are_refused(bad):
    with pytest.raises(ConfigError, match=next(iter(bad))):
        _model(1.0, **bad)


def test_the_advantage_weighted_actor_moves_toward_replayed_actions_the_critic_ranks_higher():
    """With a critic that prefers larger actions, the AWR actor moves toward the better replayed actions."""
    model = _model(1.0, actor_update="awr", awr_beta=2.0)
    model.learn(200)  # fills the buffer with the policy's noisy actions
    obs = torch.zeros((256, 3))
    taken = torch.linspace(-1.0, 1.0, 256).unsqueeze(1)

    class Data:
        observations, actions = obs, taken

    # A critic whose value grows with the action: the weights favour the replayed actions above pi(s).
    model.critic.q1_forward = lambda s, a: a.sum(dim=1, keepdim=True)
    for _ in range(200):
        pi = model.actor(obs)
        loss, _ = model._awr_loss(Data, pi)
        model.actor.optimizer.zero_grad()
        loss.backward()
        model.actor.optimizer.step()
    with torch.no_grad():
        assert float(model.actor(obs).mean()) > 0.2


def test_the_awr_actor_trains_under_a_critic_warm_up_that_holds_it():
    from deburr_env.training.callbacks import CriticWarmUp

    model = _model(1.0, actor_update="awr")
    before = [p.detach().clone() for p in model.actor.parameters()]
    model.learn(300, callback=CriticWarmUp(300))  # the actor's parameters are frozen: its loss has no gradient
    assert all(torch.equal(a, b) for a, b in zip(before, model.actor.parameters()))
