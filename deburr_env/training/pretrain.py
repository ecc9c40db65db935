"""Behaviour cloning before RL: a fresh policy first imitates a baseline's actions (``deburr-train --pretrain``).

Residual RL from the zero residual must find, by exploration alone, that moving the blade
onto the true root pays, while lifting it off the slab (no cut, no gouge) is an easy local
optimum: PPO found that one within 50 000 steps (held-out removal 3 %). Starting instead
from a baseline's behaviour is the standard cure (demonstrations before RL, as in DQfD or
"BC + fine-tuning"): the episodes of a registered policy (``force-control``) are recorded,
the observation normaliser is fitted on them, and the policy's mean action is regressed on
the recorded actions; RL then improves on it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["behaviour_clone", "record_demonstrations"]


def record_demonstrations(env, policy, seeds) -> tuple[NDArray[np.float32], NDArray[np.float32]]:
    """(observations, actions) of ``policy`` (with ``on_reset(env)`` if it has one) on episodes ``seeds``."""
    obs_list, act_list = [], []
    for seed in seeds:
        obs, _ = env.reset(seed=int(seed))
        if callable(getattr(policy, "on_reset", None)):
            policy.on_reset(env)
        while True:
            action = np.asarray(policy(obs), np.float32)
            obs_list.append(np.asarray(obs, np.float32))
            act_list.append(action)
            obs, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
    return np.stack(obs_list), np.stack(act_list)


def behaviour_clone(model, obs: NDArray[np.float32], actions: NDArray[np.float32], epochs: int = 20,
                    batch_size: int = 512, lr: float = 1e-3, seed: int = 0) -> float:
    """Regress the deterministic action of ``model``'s policy on ``actions`` (MSE); the last epoch's loss.

    ``obs`` must already be normalised as the policy sees them. Works for PPO (the Gaussian's
    mean) and SAC / TD3 (the actor's squashed action).
    """
    import torch

    policy = model.policy
    policy.set_training_mode(True)
    x = torch.as_tensor(obs, dtype=torch.float32)
    y = torch.as_tensor(np.clip(actions, -0.999, 0.999), dtype=torch.float32)
    if hasattr(policy, "actor"):  # SAC, TD3
        params = list(policy.actor.parameters())

        def act(batch):
            return policy.actor(batch, deterministic=True) if hasattr(policy.actor, "action_dist") else \
                policy.actor(batch)
    else:  # PPO
        params = [p for n, p in policy.named_parameters() if not n.startswith(("value_net", "mlp_extractor.value"))
                  and n != "log_std"]

        def act(batch):
            features = policy.extract_features(batch, policy.pi_features_extractor)
            return policy.action_net(policy.mlp_extractor.forward_actor(features))
    optimiser = torch.optim.Adam(params, lr=lr)
    gen = torch.Generator().manual_seed(seed)
    loss_value = float("nan")
    for _ in range(epochs):
        order = torch.randperm(len(x), generator=gen)
        total, n = 0.0, 0
        for i in range(0, len(x), batch_size):
            idx = order[i:i + batch_size]
            loss = torch.mean((act(x[idx]) - y[idx]) ** 2)
            optimiser.zero_grad()
            loss.backward()
            optimiser.step()
            total, n = total + float(loss.detach()) * len(idx), n + len(idx)
        loss_value = total / n
    policy.set_training_mode(False)
    if getattr(policy, "actor_target", None) is not None:
        policy.actor_target.load_state_dict(policy.actor.state_dict())
    return loss_value
