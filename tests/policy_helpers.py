"""Small PPO policies for the tests: trained for a few hundred steps by the training
script, or untrained with random statistics and an action layer that acts."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]


def train_tiny(directory: Path, env_id: str, extra_yaml: str) -> Path:
    """``scripts/train_ppo.py``'s ``train`` on a 512-step YAML entry for ``env_id`` with
    ``extra_yaml`` (indented entry lines, such as a ``vec_env_wrapper``); the run's
    directory (model.zip, model.json, vecnormalize.pkl)."""
    from diffdrive_zoo import train_ppo

    config = directory / "ppo.yml"
    config.write_text(
        f"{env_id}:\n  n_envs: 4\n  n_timesteps: 512\n  policy: 'MlpPolicy'\n"
        "  normalize: \"{'norm_obs': True, 'norm_reward': False}\"\n  n_steps: 64\n"
        "  batch_size: 128\n  n_epochs: 1\n" + extra_yaml)
    out = directory / "run"
    train_ppo.train(train_ppo.parse_args(
        ["--config", str(config), "--env-id", env_id, "--out", str(out), "--eval-every",
         "256", "--eval-episodes", "1", "--no-progress-bar", "--threads", "1"]))
    return out


def save_untrained(directory: Path, venv, env_id: str, seed: int, action_std: float):
    """An untrained PPO on ``venv`` (a VecNormalize over the training stack) with random
    observation statistics and action weights of ``action_std`` (SB3 starts them near
    zero), saved with its statistics and metadata; its ``PolicyWeights``."""
    import torch
    from stable_baselines3 import PPO

    from agents.export.policy_weights import load_policy_weights
    from agents.ppo import metadata_path, training_metadata

    rng = np.random.default_rng(seed)
    n_inputs = venv.observation_space.shape[0]
    venv.obs_rms.mean = rng.normal(0.0, 0.3, n_inputs)
    venv.obs_rms.var = rng.uniform(0.01, 1.0, n_inputs)
    model = PPO("MlpPolicy", venv, policy_kwargs={"net_arch": [16, 16]}, seed=0)
    with torch.no_grad():
        model.policy.action_net.weight.normal_(0.0, action_std)
    model.save(directory / "model.zip")
    venv.save(directory / "vecnormalize.pkl")
    metadata_path(directory / "model.zip").write_text(
        json.dumps(training_metadata(venv, env_id)))
    return load_policy_weights(directory / "model.zip")
