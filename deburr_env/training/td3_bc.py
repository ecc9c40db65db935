"""TD3+BC for residual RL: TD3 whose actor is held near the base controller while its critic says where to go.

On a residual task the base controller's own action is the zero residual, so keeping what
the controller knows is a behaviour-cloning term toward zero. The actor maximises
(Fujimoto & Gu 2021, "A Minimalist Approach to Offline Reinforcement Learning")

    J(π) = E_s [ λ Q(s, π(s)) - |π(s)|² ],   λ = α / E_s |Q(s, π(s))|,

the normalisation ``λ`` keeping the trade-off the same whatever the return's scale: with
``α`` small the actor stays the controller, with ``α`` large it is plain TD3. The critics are
TD3's (clipped double Q, target policy smoothing, delayed actor updates).

Two departures from SB3's TD3, both for a residual on a working controller:

* Exploration acts with the policy plus the action noise from the first step: during
  ``learning_starts`` SB3 draws uniform actions in [-1, 1], which here throw the controller
  away (uniform offsets cut 2 % of the burr), and the critic would learn from episodes no
  policy near the controller will see.
* ``bc_alpha`` sets ``α`` (2.5 in the paper).

Why TD3 rather than SAC: its exploration noise is a fixed Gaussian in action units, so what
the training episodes meet is what was measured (``deburr-bench-task --noise``); SAC's
entropy target moves it, and gSDE's scales with the policy's features.
"""

from __future__ import annotations

import numpy as np
import torch as th
import torch.nn.functional as F
from stable_baselines3 import TD3
from stable_baselines3.common.utils import polyak_update

__all__ = ["TD3BC"]


class TD3BC(TD3):
    """SB3's TD3 with the TD3+BC actor loss toward the zero residual (see the module docstring).

    Args:
        bc_alpha: ``α`` of the actor's objective (> 0).
        *args, **kwargs: Those of :class:`stable_baselines3.TD3`.
    """

    def __init__(self, *args, bc_alpha: float = 2.5, **kwargs) -> None:
        if not (isinstance(bc_alpha, (int, float)) and bc_alpha > 0 and np.isfinite(bc_alpha)):
            from deburr_env.exceptions import ConfigError

            raise ConfigError(f"bc_alpha must be a positive number, got {bc_alpha!r}")
        self.bc_alpha = float(bc_alpha)
        super().__init__(*args, **kwargs)

    def _sample_action(self, learning_starts: int, action_noise=None, n_envs: int = 1):
        # Never uniform: the policy (the controller at the start) and the exploration noise from step one.
        return super()._sample_action(0, action_noise, n_envs)

    def train(self, gradient_steps: int, batch_size: int = 100) -> None:
        self.policy.set_training_mode(True)
        self._update_learning_rate([self.actor.optimizer, self.critic.optimizer])
        actor_losses, critic_losses, bc_losses = [], [], []
        for _ in range(gradient_steps):
            self._n_updates += 1
            data = self.replay_buffer.sample(batch_size, env=self._vec_normalize_env)
            discounts = data.discounts if data.discounts is not None else self.gamma
            with th.no_grad():
                noise = (th.randn_like(data.actions) * self.target_policy_noise).clamp(
                    -self.target_noise_clip, self.target_noise_clip)
                next_actions = (self.actor_target(data.next_observations) + noise).clamp(-1, 1)
                next_q = th.cat(self.critic_target(data.next_observations, next_actions), dim=1)
                next_q, _ = th.min(next_q, dim=1, keepdim=True)
                target_q = data.rewards + (1 - data.dones) * discounts * next_q
            current_q = self.critic(data.observations, data.actions)
            critic_loss = sum(F.mse_loss(q, target_q) for q in current_q)
            critic_losses.append(float(critic_loss.item()))
            self.critic.optimizer.zero_grad()
            critic_loss.backward()
            self.critic.optimizer.step()
            if self._n_updates % self.policy_delay == 0:
                pi = self.actor(data.observations)
                q = self.critic.q1_forward(data.observations, pi)
                lam = self.bc_alpha / q.abs().mean().detach().clamp_min(1e-6)
                bc = (pi ** 2).sum(dim=1).mean()
                actor_loss = -lam * q.mean() + bc
                actor_losses.append(float(actor_loss.item()))
                bc_losses.append(float(bc.item()))
                self.actor.optimizer.zero_grad()
                actor_loss.backward()
                self.actor.optimizer.step()
                polyak_update(self.critic.parameters(), self.critic_target.parameters(), self.tau)
                polyak_update(self.actor.parameters(), self.actor_target.parameters(), self.tau)
                polyak_update(self.critic_batch_norm_stats, self.critic_batch_norm_stats_target, 1.0)
                polyak_update(self.actor_batch_norm_stats, self.actor_batch_norm_stats_target, 1.0)
        self.logger.record("train/n_updates", self._n_updates, exclude="tensorboard")
        if actor_losses:
            self.logger.record("train/actor_loss", np.mean(actor_losses))
            self.logger.record("train/bc_loss", np.mean(bc_losses))
        self.logger.record("train/critic_loss", np.mean(critic_losses))
