# PPO for DiffDriveLine-v0, in RL Baselines3 Zoo's format:
#   python scripts/train_ppo.py                       (the batched SB3 adapter, fast)
#   python -m rl_zoo3.train --algo ppo --env DiffDriveLine-v0 --gym-packages diffdrive_gym \
#       --conf-file diffdrive_zoo/hyperparams/ppo.yml               (the Zoo's own vectorisation)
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

# DiffDriveLineRandomized-v1: the shipped DiffDriveLine-v1 policy. PPO learns a residual
# on the LQR (vec_env_wrapper: agents.residual_wrapper.LQRResidual, scale 0.5): the action
# is the LQR's plus 0.5 x the network's output, and the network sees the observation, the
# LQR's command and its own last three outputs before the previous one
# (diffdrive_gym.integrations.sb3.CommandHistory). Both wrappers are applied under VecNormalize by this
# script and by RL Zoo; PPOAgent and the C and ONNX exports run the same LQR and history.
# A zero residual is the LQR, so training starts from a controller that holds the line,
# has integral action (no steady offset) and tolerates 100 ms of latency, and PPO learns
# what improves on it: chiefly a faster, non-overshooting turn onto the line. Training
# episodes of 5 s (max_episode_steps: 100) instead of 20 s put four times as many
# approaches in each batch: with 20 s episodes the residual learned mostly to ride the
# sensor noise quietly and turned onto the line more slowly than the LQR alone (below).
# Training-only settings through env_kwargs (the env's constructor arguments): a sharp
# 1 cm tracking term, a wide approach term (0.1 at 0.5 m), the action-rate penalty at 0.5
# with scale 0.1, little effort penalty, motor constants from (0.8, 1.2), 0-2 steps of
# latency and half the low-cost robot's sensor noise; 2M steps, lr decaying linearly.
# Residual runs (2M steps; PPO nominal mean |e| cm / its ratio to LQR's in the seven
# robustness conditions / roughness under noise, LQR 0.50 cm / 1 / 0.021): this entry,
# seeds 0-2: 0.39 / 0.68-0.95 / 0.023 (shipped), 0.39 / 0.66-0.93 / 0.022, 0.37 /
# 0.68-0.91 / 0.022: no worse than LQR in all seven conditions for every seed. With 20 s
# episodes: scale 0.5 0.56 / 1.07-1.13 / 0.014, scale 1.0 0.58 / 1.08-1.22 / 0.021;
# heading weight 0 with approach 0.4 0.55 / 1.03-1.11 / 0.014; heading 0.1, approach 0.3,
# action-rate 0.25 0.56 / 1.09-1.13 / 0.025; action-rate 0.1 0.54 / 1.04-1.08 / 0.077
# (and 0.086 with heading 0, approach 0.4); 0-1 steps of latency, seeds 0-2 0.49 /
# 0.93-1.02 / 0.013, 0.55 / 1.01-1.09 / 0.014, 0.50 / 0.93-1.02 / 0.014; half that noise
# 0.57 / 1.08-1.13 / 0.021 (0-1 steps: 0.51 / 0.95-1.03 / 0.021); no latency 0.43 /
# 0.68-4.3 / 0.014 (weaves 5 cm under two steps); no noise 0.40 / 0.76-0.90 / 0.086 (4x
# LQR's roughness under noise: the target is 1.5x), no noise and no latency 0.29 /
# 0.47-11; the noise on wheel rates and currents only 0.40 / 0.75-0.93 / 0.073, on the
# cross-track error and heading only 0.56 / 1.06-1.13 / 0.014, the cross-track and
# heading noise a tenth 0.50 / 0.92-1.01 / 0.042: the cross-track and heading noise is
# what slowed the approach, and what a quiet policy must have seen.
# Before the residual, PPO learned the whole controller: the same entry without
# LQRResidual, with 20 s episodes and 4M steps, was the previous shipped policy (nominal
# 0.50 cm, 1.01-1.12x LQR's in four conditions).
# Whole-controller runs, measured by training with this script and scoring on the
# robustness conditions (PPO nominal mean |e| / steady RMS / roughness under noise, post
# case + 8 episodes; LQR 0.50 cm / 4e-5 / 0.021): that entry, seeds 0-4: 0.50 / 0.030 /
# 0.015 (the previous shipped policy: no weave under one or two steps of latency, 0.031 cm
# steady RMS and 0.55 cm mean |e| at two, LQR 0.49),
# 0.67 / 0.063 / 0.014, 2.10 / 0.107 / 0.019 (seed 2 turns onto the line slowly and weaves
# 2.2 cm p-p under two steps: the seed still decides the approach), 0.61 / 0.073 / 0.013,
# 0.63 / 0.054 / 0.014; the speed gate twice as wide (0.5 v_ref, a patched constant),
# seeds 0, 1: 0.49 / 0.039 / 0.012, 0.64 / 0.091 / 0.013; with 3M steps, seeds
# 0-2: 0.52 / 0.057 / 0.020, 0.67 / 0.077 / 0.021, 0.64 / 0.160 / 0.020 (none weaves under
# two steps); a history of two commands (3M): 0.70 / 0.122 / 0.025; approach 0.2 with
# track 0.5 (3M): 0.53 / 0.107 / 0.018; heading 0.1 with approach 0.3, seeds 0-2: 0.50 /
# 0.058 / 0.015, 0.64 / 0.060 / 0.014, 1.52 / 0.036 / 0.019. A CAPS-style spatial
# smoothness loss on the policy's mean instead of the history (lambda E||mu(s) - mu(s +
# N(0, 0.1^2))|| on the normalised observation, 3M steps, no history): lambda 0.5 1.63 /
# 0.324 / 0.0064, 2.0 17 cm (never settles); on the mean clipped to [-1, 1], 0.05 0.70 /
# 0.151 / 0.0085 and 0.15 0.89 / 0.284 / 0.0076, both still weaving 1.0-1.2 cm p-p under
# two steps: a smoother policy is a slower one, and it does not stop the weave.
# Before the history, the same entry with 3M steps and no vec_env_wrapper, seeds 0-2:
# 0.43 / 0.040 / 0.014 (the previous shipped policy: no weave under one step of latency,
# 0.047 cm steady RMS there; two steps 0.88 cm mean |e|, 1.2 cm p-p), 0.67 / 0.144 /
# 0.018, 0.66 / 0.076 / 0.019; the same with action-rate weight 0.35: 0.49 / 0.060 / 0.022; with
# delay (0, 3): 0.82 / 0.140 / 0.027 (two steps of latency without a weave, 0.95 cm mean
# |e|: slower onto the line); delay (1, 2): 0.71 / 0.235 / 0.030; log_std_init -0.5:
# 0.64 / 0.202 / 0.026; gamma 0.995: 0.48 / 0.080 / 0.021. Earlier
# entries and variants, in the order they were tried (each "this entry" below is the
# previous shipped entry: 0.35 weight, full noise, 0-1 steps of latency, 2M steps):
# the first entry (2 cm, scale 0.2, weight 0.5, K (0.9, 1.1), 1.5M,
# constant lr): 0.49 / 0.125 / 0.019; + K (0.8, 1.2): 0.44 / 0.103 / 0.021; + weight 0.35,
# effort 0.02, 2M, lin lr: seeds 0-3 0.42 / 0.063 / 0.023, collapsed (1.5 m off), 0.54 /
# 0.143, 1.04 / 0.195; the same with 1 cm tracking: 0.39 / 0.071 / 0.042 (rough), 0.52 /
# 0.081, 0.47 / 0.056, collapsed; + the approach term: seeds 0, 3 0.39 / 0.070 / 0.035,
# 0.96 / 0.097; this entry (+ scale 0.1): seeds 0-3 0.40 / 0.075 / 0.025, 0.49 / 0.085 /
# 0.021, 0.42 / 0.063 / 0.029, 1.19 / 0.098 / 0.030 (each seed meets the per-condition
# targets; seeds 0-2 weave under one step of latency, seed 3 does not); this entry with gamma 0.98: 0.43 / 0.081 / 0.024, n_epochs 10: 0.57 / 0.19 /
# 0.036, approach 0.3 (track 0.5, heading 0.2): 0.49 / 0.14 / 0.019, action-rate weight
# 0.25 at scale 0.05: 0.58 / 0.20 / 0.093, track_length 1.5 cm: 0.49 / 0.135 / 0.020,
# action_delay (0, 2): 0.67 / 0.23 / 0.030 but without the shipped policy's 0.7 cm weave
# under one step of latency (roughness there 5e-6 against 0.03) and 0.64 cm steady RMS
# under two (shipped: 1.31) (seed 0 each); action_delay (0, 2) with 3M steps: seed 0
# 0.77 / 0.108 / 0.022 (0.12 cm steady RMS at one and two steps of latency, no weave),
# seed 1 0.66 / 0.080 / 0.013 (one step 0.089 cm, no weave; two 0.60 cm), seed 0 with
# 4M 0.67 / 0.23 / 0.009, seeds 0, 1 with action-rate weight 0.25: 0.73 / 0.23 / 0.022,
# 0.81 / 0.24 / 0.022: steadier under latency and noise, but slower onto the line
# than LQR (0.50) in every condition, so not shipped. This entry with [128, 128]
# networks, seeds 0, 1: 0.47 / 0.073 / 0.023, 0.47 / 0.18 / 0.023, weaving under latency
# as this one does. The seed decides the approach
# speed (0.4-1.2 cm mean |e|) more than any setting tried.
# Later runs (seed 0 unless stated; the same columns): a line-of-sight heading term in
# place of the heading term, (1 + cos(psi + atan(e / L))) / 2 at weight 0.3, which pays
# for pointing at the line as pure pursuit does: L 0.4 m 0.45 / 0.137 / 0.061, L 0.2 m
# 0.45 / 0.143 / 0.099; track_length 0.3 cm: 0.44 / 0.061 / 0.029. The training noise
# sets a memoryless policy's trade-off between precision and riding the noise: half the
# low-cost robot's noise on every quantity 0.32 / 0.027 / 0.051 (2.4x LQR's roughness
# under the full noise), 0.7x 0.37 / 0.026 / 0.035; half the noise with action-rate
# weight 0.5, seeds 0-3: 0.37 / 0.044 / 0.030, 0.47 / 0.055 / 0.032, 0.45 / 0.062 /
# 0.033, 0.57 / 0.089 / 0.030 (seed 0 beats LQR's mean |e| in five conditions, 60 s
# included, and weaves less under one step of latency, 0.38 cm p-p; seeds 1 and 2 miss
# the 1.5x noise-roughness target and all but seed 0 approach more slowly than this
# entry's seed 0), with 3M steps 0.62 / 0.21 / 0.013, with delay (0, 2) 0.65 / 0.17 /
# 0.042 (two steps of latency: 0.84 cm mean |e| against LQR's 0.49); only the
# cross-track noise halved: 0.52 / 0.133 / 0.027. An observation history (SB3's
# VecFrameStack, 3 frames, which the C / ONNX export does not support; scored by a
# stacking copy of the PPO agent): 0.66 / 0.127 / 0.016 (rides the noise more quietly than
# LQR, weaves 0.12 cm p-p under one step of latency) but slower onto the line; with delay
# (0, 2) 0.74 / 0.149 / 0.050 (two steps of latency 0.97 cm; rough even nominally,
# 0.05). None replaced that entry; its delay (0, 2) and half-noise runs led to this one.
# Speed (issue 22): 128 envs x 64 steps per rollout, where the shipped policy and every
# run above used 32 x 256: the same 8192 steps and 40 gradient steps per update, in a
# quarter as many vector steps, so SB3's per-step work (the policy's forward pass, the
# rollout buffer) and the wrappers' run a quarter as often; with train_ppo's torch
# threads split (one while the env steps, two in the updates) it trains 2.5x as fast
# as the 32-env recipe did at revision 2df034a (scripts/benchmark.py --only training,
# two runs on revision 9458854). Rollouts of 64 steps are shorter than the 100-step episodes, so GAE
# bootstraps from the value function more often; the scores hold (the residual runs'
# columns above): 128 x 64, seeds 0-2: 0.39 / 0.67-0.93 / 0.022, 0.43 / 0.75-0.98 /
# 0.021, 0.39 / 0.69-0.93 / 0.025, no worse than LQR in all seven conditions for every
# seed (the 32 x 256 runs: 0.39 / 0.68-0.95 / 0.023, 0.39 / 0.66-0.93 / 0.022, 0.37 /
# 0.68-0.91 / 0.022); 64 x 128, seeds 0, 1: 0.36 / 0.64-1.04 / 0.025 (1.04x LQR and a
# 0.2 cm p-p weave under two steps of latency), 0.38 / 0.66-0.91 / 0.024. Two torch
# threads in the updates trained bitwise the same policies as one (seeds 0-2).
DiffDriveLineRandomized-v1:
  env_kwargs:
    track_weight: 0.6
    track_length: 0.01
    approach_weight: 0.1
    approach_length: 0.5
    effort_weight: 0.02
    action_rate_weight: 0.5
    action_rate_scale: 0.1
    motor_constant_range: [0.8, 1.2]
    action_delay: [0, 2]
    observation_noise:
      cross_track_error: 0.005
      heading_error: 0.00435
      wheel_rates: 0.065
      currents: 0.5
    max_episode_steps: 100
  vec_env_wrapper:
    - agents.residual_wrapper.LQRResidual:
        scale: 0.5
    - diffdrive_gym.integrations.sb3.CommandHistory:
        length: 3
  n_envs: 128
  n_timesteps: !!float 2e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 64
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, ortho_init=True)"

# DiffDrivePath-v0: the shipped path policy, a residual on the LQR as the
# DiffDriveLineRandomized-v1 entry (vec_env_wrapper: agents.residual_wrapper.LQRResidual,
# here at scale 1.0, and a command history of three): the action is the path LQR's (with
# its curvature feed-forward) plus 1.0 x the network's output. The LQR alone holds a
# path exactly once on it but turns onto it slowly from the 0.5 m / 0.3 rad starts (mean
# |e| 0.78 cm on the evaluation set against pure pursuit's 0.50), and the starts are what
# the evaluation's mean |e| measures; so, as on the line, 5 s training episodes
# (max_episode_steps: 100, four approaches per 20 s), the sharp 1 cm tracking term with a
# wide approach term (0.1 at 0.5 m), little effort penalty, the action-rate penalty at
# 0.3 with scale 0.1, K1, K2 from (0.9, 1.1) (the evaluation's range); 1.5M steps, lr
# decaying linearly.
# Measured with scripts/evaluate.py --task path (mean |e| cm on the evaluation set / the
# shape check's 6 m circle and S-bend from drawn starts / the same from rest on the path;
# pure pursuit 0.50 / 0.412, 0.275 / 0.0003, 0.0113; LQR 0.78 / 0.730, 0.597 / 0.0159,
# 0.0289): this entry, seed 0: 0.45 / 0.388, 0.261 / 0.0061, 0.0094 (shipped: no worse
# than pure pursuit, the best classical agent, everywhere but from rest on the circle,
# where pure pursuit's arc is exact; 0.38x the LQR's there), seed 1: 0.45 / 0.387, 0.262
# / 0.0043, 0.0057. Scored with the scratch
# harness that preceded the shape check (another draw of starts: the evaluation set's
# mean |e| / a 6 m circle and the S-bend from 8 drawn starts each; pure pursuit 0.504 /
# 0.245, 0.480, LQR 0.775 / 0.498, 0.748, the previous policy 0.603 / 0.371, 0.593):
# this entry at 0.7M steps 0.472 / 0.249, 0.439, at 1.5M 0.451 / 0.238, 0.428; scale 0.5
# (2M budget, stopped at 1.1M) 0.482 / 0.269, 0.457 (at 0.6M 0.498 / 0.286, 0.471).
# Before the residual, PPO learned the whole controller with the line's network and
# batch, 20 s episodes and the default reward reweighted (track 0.9, heading 0.1,
# action-rate 0.1; 2M steps, lin_1e-3: a constant 1e-3 collapsed after ~1.5M steps): the
# previous shipped policy, evaluation set 0.60 cm, shape check 0.531, 0.330 / 0.099,
# 0.083 (from rest on the path 6.2x and 2.9x the LQR's: it never settled on a curve,
# 0.1 cm steady RMS on the circle). Its alternatives (the evaluation set's mean |e|): default weights
# 2M steps 0.67 cm, 3M 0.63 cm; that entry 0.62 cm, with 3M steps 0.58 cm, with gamma
# 0.99 0.70 cm, with heading_weight 0 no learning by 1M steps; effort_weight 0.05 (else
# default) 0.63 cm but 20x rougher actions.
DiffDrivePath-v0:
  env_kwargs:
    track_weight: 0.6
    track_length: 0.01
    approach_weight: 0.1
    approach_length: 0.5
    effort_weight: 0.02
    action_rate_weight: 0.3
    action_rate_scale: 0.1
    motor_constant_range: [0.9, 1.1]
    max_episode_steps: 100
  vec_env_wrapper:
    - agents.residual_wrapper.LQRResidual:
        scale: 1.0
    - diffdrive_gym.integrations.sb3.CommandHistory:
        length: 3
  n_envs: 32
  n_timesteps: !!float 1.5e6
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_1e-3
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.0, ortho_init=True)"

# DiffDriveParkingFlat-v0: the shipped parking policy (make_agent("ppo", env=<the flat
# parking id>)). PPO learns a residual on move_to_pose (vec_env_wrapper:
# agents.residual_wrapper.MoveToPoseResidual): the action is the posture controller's
# plus SCALE x the network's output, and the network sees the flat observation and the
# controller's command. A zero residual is move_to_pose, which parks every goal of the
# evaluation set, so training starts from a controller that parks and learns what
# improves on it. The task's own reward (costs on distance, heading and motion, a bonus
# of 10 on success). Measured with scripts/evaluate.py --task parking (32 seeded goals,
# DiffDriveParkingFlat-v0; move_to_pose: 100 % success, median time to park 3.20 s;
# target: success >= move_to_pose's, median time <= 1.25x). Columns: success / median
# time to park / its ratio to move_to_pose's / median final position error / heading
# error / path length / roughness; move_to_pose 100 % / 3.20 s / 1 / 2.32 cm / 1.66 deg /
# 3.24 m / 0.029. Budgets of ~15 min a run on a shared 2-core machine, 1 torch thread.
# This entry (scale 0.3, 491520 steps, 480 steps/s: the per-env controllers run in
# Python): 100 % / 3.58 s / 1.12 / 2.21 cm / 2.41 deg / 3.24 m / 0.026 (shipped); its
# best/ (98k steps) 100 % / 3.45 s. Scale 0.5: 100 % / 3.73 s / 1.17 / 2.35 cm; its best/
# (98k steps) 100 % / 3.15 s / 0.98 / 1.75 cm. Scale 0.5 with log_std_init -2.5 (less
# exploration noise near the goal) and lr lin_1e-3: 100 % / 3.55 s / 1.11 / 2.38 cm / 1.80
# deg / 3.23 m / 0.028.
# The training reward barely moved in any residual run (-32 to -33 per episode, 16
# evaluation episodes): the residual keeps move_to_pose's parking and does not learn a
# faster approach in this budget.
# Without the residual: PPO on the flat id, this entry without vec_env_wrapper,
# log_std_init -1, lr lin_1e-3, 2M steps (3030 steps/s, 11 min): 3 % / 7.80 s (the one
# episode that parked) / 10.4 cm final error: it drives to within ~10 cm and does not
# settle; its best/ 0 %. SAC + HER (SB3's HerReplayBuffer on DiffDriveParking-v0, future
# strategy, 4 sampled goals, [256, 256], lr 1e-3, batch 256, gamma 0.98, tau 0.05, one
# gradient step per env step), 14 min: 2 envs 24.7k steps (29 steps/s) 0 of 16 / 2.77 m
# final error; 8 envs 41.6k steps (50 steps/s) 0 % / 2.05 m: far too few steps at this
# speed to learn to park.
DiffDriveParkingFlat-v0:
  vec_env_wrapper:
    - agents.residual_wrapper.MoveToPoseResidual:
        scale: 0.3
  n_envs: 32
  n_timesteps: 491520
  policy: 'MlpPolicy'
  normalize: "{'norm_obs': True, 'norm_reward': False}"
  n_steps: 256
  batch_size: 1024
  n_epochs: 5
  gamma: 0.99
  gae_lambda: 0.95
  learning_rate: lin_3e-4
  clip_range: 0.2
  ent_coef: 0.0
  vf_coef: 0.5
  max_grad_norm: 0.5
  policy_kwargs: "dict(net_arch=dict(pi=[64, 64], vf=[64, 64]), log_std_init=-1.5, ortho_init=True)"
