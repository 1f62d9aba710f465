"""Register ``DiffDriveLine-v0`` with Gymnasium (done on ``import diffdrive_gym``)."""

import gymnasium as gym

ENV_ID = "DiffDriveLine-v0"
MAX_EPISODE_STEPS = 400  # 20 s at the default control_dt = 0.05 s


def register() -> None:
    """Register the env once (idempotent: re-imports do not warn)."""
    if ENV_ID in gym.registry:
        return
    gym.register(
        id=ENV_ID,
        entry_point="diffdrive_gym.envs:LineTrackingEnv",
        vector_entry_point="diffdrive_gym.envs:LineTrackingVectorEnv",
        max_episode_steps=MAX_EPISODE_STEPS,
    )
