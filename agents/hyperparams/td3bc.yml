# TD3+BC hyperparameters (deburr_env.training.td3_bc: SB3's TD3 with a behaviour-cloning term toward the
# base controller) in rl-baselines3-zoo's format, one entry per env id. Trains with
#   deburr-train --algo td3bc --env SoleDeburrCellSevere-v1 --conf agents/hyperparams/td3bc.yml --out runs/td3bc-severe
# rl_zoo3 has no td3bc algorithm: `python -m rl_zoo3.train --algo td3` reads these entries once `bc_alpha`
# is taken out (plain TD3 then, which leaves the controller faster).
# A step is one decision of the agent (action_repeat = 5 control steps, 0.1 s). Why these values: agents/README.md.
SoleDeburrCellSevere-v1: &td3bc
  n_timesteps: !!float 1e5
  policy: 'MlpPolicy'
  normalize: "dict(norm_obs=True, norm_reward=False)"
  learning_rate: !!float 1e-4
  buffer_size: 300000
  batch_size: 256
  learning_starts: 2000
  gamma: 0.98
  tau: 0.005
  train_freq: 1
  gradient_steps: 1
  policy_delay: 2
  noise_type: 'normal'
  noise_std: [0.1, 0.02]
  bc_alpha: 0.5
  policy_kwargs: "dict(net_arch=[256, 256])"

SoleDeburrCellTypical-v1:
  <<: *td3bc
