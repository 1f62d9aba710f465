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

# DiffDriveLineRandomized-v1: the shipped DiffDriveLine-v1 policy. Training-only reward
# shaping through env_kwargs: a sharper tracking term (2 cm) and a softer action-rate scale
# (0.2). Variants measured on the robustness conditions (PPO nominal mean |e| / steady RMS
# / roughness under noise, 6 episodes; LQR 0.57 cm / 0 / 0.021 in the same check), all
# with a first, linear action-rate penalty (sum |da| / 4) until the saturating one: gamma
# 0.98, 5 cm, 1M steps: 0.72 cm / 0.29 cm / 0.094; the same, 3M steps: 0.94 / 0.42 /
# 0.079; 2 cm, gamma 0.99, 1.5M: 0.53 / 0.13 / 0.146 (chatters under latency); then the
# saturating penalty, scale 0.1: 0.83 / 0.24 / 0.011; this entry (scale 0.2): 0.54 /
# 0.043 / 0.019; this entry with action_delay (0, 2): 0.73 / 0.16 / 0.021.
DiffDriveLineRandomized-v1:
  env_kwargs:
    track_length: 0.02
    action_rate_scale: 0.2
  n_envs: 32
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: !!float 1e-3
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, ortho_init=True)"

# DiffDrivePath-v0: the line entry's network and batch, 2M steps with a linearly decaying
# learning rate (a constant 1e-3 collapsed after ~1.5M steps), rewards weighted towards
# the cross-track error with an action-rate penalty (env_kwargs: the env's constructor
# arguments). Alternatives measured (scripts/evaluate.py --task path, PPO's mean |e|):
# default weights 2M steps 0.67 cm, 3M 0.63 cm; this entry 0.62 cm, with 3M steps
# 0.58 cm, with gamma 0.99 0.70 cm, with heading_weight 0 no learning by 1M steps;
# effort_weight 0.05 (else default) 0.63 cm but 20x rougher actions. Pure pursuit: 0.50.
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
  env_kwargs:
    track_weight: 0.9
    heading_weight: 0.1
    action_rate_weight: 0.1
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, ortho_init=True)"
