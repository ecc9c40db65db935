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

``actor_update="awr"`` replaces that actor loss by advantage-weighted regression toward the
replayed actions (AWR, Peng et al. 2019; the actor step of AWAC, Nair et al. 2020, for a
deterministic actor):

    L(π) = E_(s,a)~D [ w(s, a) |π(s) - a|² ],   w = min(exp(β Â), w_max),   Â = (Q(s, a) - Q(s, π(s))) / std

so the actor only moves toward actions that were tried and that the critic ranks above its
own; it never follows the critic's gradient into actions no episode took (which is where the
TD3+BC runs left the controller). ``awr_beta`` is ``β`` (on advantages in units of their batch
standard deviation), ``awr_max_weight`` is ``w_max``.

Why TD3 rather than SAC: its exploration noise is a fixed Gaussian in action units, so what
the training episodes meet is what was measured (``deburr-figures task --noise``); SAC's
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

    def __init__(self, *args, bc_alpha: float = 2.5, actor_update: str = "bc", awr_beta: float = 1.0,
                 awr_max_weight: float = 20.0, **kwargs) -> None:
        from deburr_env.exceptions import ConfigError

        for name, v in (("bc_alpha", bc_alpha), ("awr_beta", awr_beta), ("awr_max_weight", awr_max_weight)):
            if not (isinstance(v, (int, float)) and not isinstance(v, bool) and v > 0 and np.isfinite(v)):
                raise ConfigError(f"{name} must be a positive number, got {v!r}")
        if actor_update not in ("bc", "awr"):
            raise ConfigError(f"actor_update must be 'bc' (TD3+BC) or 'awr' (advantage-weighted), got {actor_update!r}")
        self.bc_alpha, self.actor_update = float(bc_alpha), actor_update
        self.awr_beta, self.awr_max_weight = float(awr_beta), float(awr_max_weight)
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
                if self.actor_update == "awr":
                    actor_loss, bc = self._awr_loss(data, pi)
                else:
                    q = self.critic.q1_forward(data.observations, pi)
                    lam = self.bc_alpha / q.abs().mean().detach().clamp_min(1e-6)
                    bc = (pi ** 2).sum(dim=1).mean()
                    actor_loss = -lam * q.mean() + bc
                actor_losses.append(float(actor_loss.item()))
                bc_losses.append(float(bc.item()))
                if actor_loss.requires_grad:  # not while a critic warm-up holds the actor's parameters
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

    def _awr_loss(self, data, pi: th.Tensor) -> tuple[th.Tensor, th.Tensor]:
        """Advantage-weighted regression toward the replayed actions (module docstring); and the residual's size."""
        with th.no_grad():
            q_data = self.critic.q1_forward(data.observations, data.actions)
            q_pi = self.critic.q1_forward(data.observations, pi)
            advantage = q_data - q_pi
            advantage = advantage / advantage.std().clamp_min(1e-6)
            weight = th.exp(self.awr_beta * advantage).clamp_max(self.awr_max_weight)
        loss = (weight * ((pi - data.actions) ** 2).sum(dim=1, keepdim=True)).mean()
        return loss, (pi ** 2).sum(dim=1).mean()
