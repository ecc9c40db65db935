# SAC hyperparameters in rl-baselines3-zoo's format, one entry per env id. Trains with
#   deburr-train --algo sac --env SoleDeburrCell-v0 --conf agents/hyperparams/sac.yml --out runs/sac
#   python -m rl_zoo3.train --algo sac --env SoleDeburrCell-v0 --gym-packages deburr_env --conf-file agents/hyperparams/sac.yml --num-threads 1
# Why these values: agents/README.md.
SoleDeburrCell-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-4
  buffer_size: 100000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.999
  tau: 0.01
  train_freq: 4
  gradient_steps: 1
  ent_coef: 'auto'
  use_sde: True
  use_sde_at_warmup: True
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-3, net_arch=[256, 256])"

SoleDeburr-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 3e-4
  buffer_size: 100000
  batch_size: 256
  learning_starts: 5000
  gamma: 0.99
  tau: 0.01
  ent_coef: 'auto'
  use_sde: True
  sde_sample_freq: 8
  policy_kwargs: "dict(log_std_init=-3, net_arch=[256, 256])"

# The residual on force-control (residual policy learning): the action is added to the
# controller's, so a fresh policy starts at its score. No gSDE (its noise scales with the
# latent features' norm). The std starts at 0.018 and the entropy target (-15: about 0.01 per
# axis) keeps it small: i.i.d. noise of std 0.05 already costs 14 points of removal
# (deburr-figures noise --explore), and SB3's default target (-5) would drive it to about 0.1.
SoleDeburrCellForce-v0:
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-4
  buffer_size: 100000
  batch_size: 256
  learning_starts: 10000
  gamma: 0.999
  tau: 0.01
  train_freq: 4
  gradient_steps: 1
  ent_coef: 'auto_0.001'
  target_entropy: -15
  use_sde: False
  policy_kwargs: "dict(log_std_init=-4, net_arch=[256, 256])"
