# RLlib PPO (new API stack) for DiffDriveLine-v0, read by scripts/train_rllib.py and
# scripts/tune_rllib.py (diffdrive_gym.integrations.rllib.load_hyperparams). Keys other than the three
# script defaults and `model` / `rollout_fragment_length` go to PPOConfig.training(); `model`
# goes to DefaultModelConfig. Mirrors diffdrive_zoo/hyperparams/ppo.yml (SB3) where RLlib has the same knob.
DiffDriveLine-v0:
  # script defaults (overridden by --num-env-runners, --envs-per-runner, --timesteps)
  num_env_runners: 2
  envs_per_runner: 64
  timesteps: !!float 1e6
  # train batch = rollout_fragment_length x envs_per_runner x max(num_env_runners, 1)
  rollout_fragment_length: 64
  minibatch_size: 1024
  num_epochs: 5
  lr: [[0, 1.0e-3], [1000000, 1.0e-4]]   # piecewise linear in env steps (constant 1e-3 drifted late)
  gamma: 0.98
  lambda_: 0.95
  clip_param: 0.2
  vf_clip_param: 100.0   # returns reach ~40; RLlib's default 10 would clip the value loss
  vf_loss_coeff: 0.5
  entropy_coeff: 0.0
  grad_clip: 0.5
  model:
    fcnet_hiddens: [64, 64]
    fcnet_activation: tanh
    vf_share_layers: false
