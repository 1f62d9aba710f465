"""Record episodes of DiffDriveLine-v0 (run at revision cbc96de, before the env was made
of terms, to write ``line_v0_cbc96de.npz``; ``tests/test_golden.py`` replays them)."""

import gymnasium as gym
import numpy as np

import diffdrive_gym  # noqa: F401

POST_CASE = {"motor_constants": (1.0, 0.99), "initial_pose": (0.0, 0.0, 0.0)}
out = {}
for case, (seed, options) in enumerate([(0, None), (7, POST_CASE), (123, None)]):
    env = gym.make("DiffDriveLine-v0")
    obs, info = env.reset(seed=seed, options=options)
    rng = np.random.default_rng(seed)
    observations, rewards, dones, errors = [obs], [], [], []
    for _ in range(400):
        action = (np.array([0.5, 0.5], np.float32) if case == 1 else
                  np.clip(rng.normal(0.45, 0.3, 2), -1, 1).astype(np.float32))
        obs, reward, terminated, truncated, info = env.step(action)
        observations.append(obs)
        rewards.append(reward)
        dones.append([terminated, truncated])
        errors.append([info["cross_track_error"], info["heading_error"], info["speed"]])
        if terminated or truncated:
            break
    out[f"obs_{case}"], out[f"reward_{case}"] = np.array(observations), np.array(rewards)
    out[f"done_{case}"], out[f"errors_{case}"] = np.array(dones), np.array(errors)
venv = gym.make_vec("DiffDriveLine-v0", num_envs=4)
obs, _ = venv.reset(seed=5)
rng = np.random.default_rng(5)
observations, rewards, terminated, truncated = [obs], [], [], []
for _ in range(300):
    obs, reward, term, trunc, info = venv.step(np.clip(rng.normal(0.5, 0.6, (4, 2)), -1, 1))
    observations.append(obs)
    rewards.append(reward)
    terminated.append(term)
    truncated.append(trunc)
out["vec_obs"], out["vec_reward"] = np.array(observations), np.array(rewards)
out["vec_terminated"], out["vec_truncated"] = np.array(terminated), np.array(truncated)
np.savez_compressed("tests/data/line_v0_cbc96de.npz", **out)
