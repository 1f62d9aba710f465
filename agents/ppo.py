"""The shipped PPO policy (stable-baselines3), as an agent with ``reset()`` and ``act(obs)``."""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import numpy as np

POLICY_DIR = "policies"
MODEL_FILE = "ppo_diffdrive.zip"
STATS_FILE = "ppo_diffdrive_vecnormalize.pkl"


def shipped_policy_files() -> tuple[Path, Path]:
    """Paths of the packaged model and its observation-normalisation statistics."""
    root = Path(__file__).resolve().parent / POLICY_DIR  # package data, installed with agents
    return root / MODEL_FILE, root / STATS_FILE


class PPOAgent:
    """A trained SB3 PPO policy, deterministic, with VecNormalize's observation scaling.

    Args:
        model_path: an SB3 ``model.zip``; default: the policy shipped with the package.
        stats_path: the ``vecnormalize.pkl`` saved beside it; default: the shipped one.
        **env_kwargs: accepted for a uniform ``make_agent`` interface; the policy was
            trained on the default env and does not use them.
    """

    def __init__(self, model_path: str | os.PathLike | None = None,
                 stats_path: str | os.PathLike | None = None, **env_kwargs: object) -> None:
        from stable_baselines3 import PPO

        if model_path is None:
            model_path, default_stats = shipped_policy_files()
        else:
            default_stats = Path(model_path).with_name("vecnormalize.pkl")
        model_path = Path(model_path)
        stats_path = Path(stats_path or default_stats)
        for name, path in (("model_path", model_path), ("stats_path", stats_path)):
            if not path.is_file():
                raise ValueError(f"{name} {str(path)!r} is not a file")
        self.model = PPO.load(model_path, device="cpu")
        with open(stats_path, "rb") as handle:
            normalizer = pickle.load(handle)
        self._mean = normalizer.obs_rms.mean.astype(np.float64)
        self._scale = 1.0 / np.sqrt(normalizer.obs_rms.var + normalizer.epsilon)
        self._clip = float(normalizer.clip_obs) if normalizer.norm_obs else np.inf
        self._normalize = bool(normalizer.norm_obs)
        self._policy = self.model.policy
        self._policy.set_training_mode(False)

    def reset(self) -> None:
        """The policy is memoryless: nothing to reset."""

    def normalize(self, obs: np.ndarray) -> np.ndarray:
        """VecNormalize's observation transform, float32."""
        obs = np.asarray(obs, dtype=np.float64)
        if self._normalize:
            obs = np.clip((obs - self._mean) * self._scale, -self._clip, self._clip)
        return obs.astype(np.float32)

    def act(self, obs: np.ndarray) -> np.ndarray:
        """The deterministic action for one observation (12,), float32 (2,) in [-1, 1]."""
        import torch

        with torch.no_grad():
            tensor = torch.as_tensor(self.normalize(obs)[None])
            action = self._policy._predict(tensor, deterministic=True).numpy()[0]
        return np.clip(action, -1.0, 1.0).astype(np.float32)
