# PPO for DiffDriveLine-v0, in RL Baselines3 Zoo's format:
#   python scripts/train_ppo.py                       (the batched SB3 adapter, fast)
#   python -m rl_zoo3.train --algo ppo --env DiffDriveLine-v0 --gym-packages diffdrive_gym \
#       --conf-file hyperparams/ppo.yml               (the Zoo's own vectorisation)
DiffDriveLine-v0:
  n_envs: 32
  n_timesteps: !!float 1e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: !!float 1e-3
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, ortho_init=True)"

# DiffDrivePath-v0: the line entry's settings on the curved-path task.
DiffDrivePath-v0:
  n_envs: 32
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.98
  gae_lambda: 0.95
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, ortho_init=True)"
