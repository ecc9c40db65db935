# PPO hyperparameters in rl-baselines3-zoo's format, one entry per env id. Trains with
#   deburr-train --algo ppo --env SoleDeburrCell-v0 --conf agents/hyperparams/ppo.yml --out runs/ppo
#   python -m rl_zoo3.train --algo ppo --env SoleDeburrCell-v0 --gym-packages deburr_env --conf-file agents/hyperparams/ppo.yml --num-threads 1
# Why these values: agents/README.md.
SoleDeburrCell-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 2048
  batch_size: 256
  gamma: 0.999
  gae_lambda: 0.98
  n_epochs: 5
  ent_coef: 0.0
  learning_rate: !!float 1e-4
  clip_range: 0.1
  use_sde: True
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-3, net_arch=dict(pi=[256, 256], vf=[256, 256]))"

SoleDeburr-v0:
  n_timesteps: !!float 2e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 2048
  batch_size: 256
  gamma: 0.99
  gae_lambda: 0.95
  n_epochs: 10
  learning_rate: !!float 3e-4
  use_sde: True
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-3, net_arch=dict(pi=[256, 256], vf=[256, 256]))"

# The residual on force-control (residual policy learning): the action is added to the
# controller's, so a fresh policy starts at its score. State-independent noise (no gSDE:
# its noise scales with the latent features' norm, millimetres at log_std -3), std 0.02:
# i.i.d. noise of std 0.05 already costs 14 points of removal (deburr-figures noise --explore).
SoleDeburrCellForce-v0:
  n_timesteps: !!float 3e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  n_steps: 8192
  batch_size: 512
  gamma: 0.999
  gae_lambda: 0.98
  n_epochs: 5
  ent_coef: 0.0
  learning_rate: !!float 3e-5
  clip_range: 0.1
  target_kl: 0.02
  use_sde: False
  policy_kwargs: "dict(log_std_init=-4, net_arch=dict(pi=[256, 256], vf=[256, 256]))"
