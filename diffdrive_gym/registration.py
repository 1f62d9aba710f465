"""Register the envs with Gymnasium (done on ``import diffdrive_gym``)."""

import gymnasium as gym

from diffdrive_gym.envs.task import ACTION_RATE_WEIGHT_V1, LOW_COST_ROBOT

ENV_ID = "DiffDriveLine-v0"
MAX_EPISODE_STEPS = 400  # 20 s at the default control_dt = 0.05 s

ENVS: dict[str, dict] = {
    "DiffDriveLine-v0": {"cls": "LineTracking", "kwargs": {}},
    "DiffDriveLine-v1": {"cls": "LineTracking",
                         "kwargs": {"action_rate_weight": ACTION_RATE_WEIGHT_V1}},
    "DiffDriveLineRandomized-v1": {"cls": "LineTracking", "kwargs": {
        "action_rate_weight": ACTION_RATE_WEIGHT_V1, **LOW_COST_ROBOT}},
    "DiffDrivePath-v0": {"cls": "PathFollowing", "kwargs": {}},
    "DiffDrivePath-v1": {"cls": "PathFollowing",
                         "kwargs": {"action_rate_weight": ACTION_RATE_WEIGHT_V1}},
    "DiffDrivePathRandomized-v1": {"cls": "PathFollowing", "kwargs": {
        "action_rate_weight": ACTION_RATE_WEIGHT_V1, **LOW_COST_ROBOT}},
}
"""id -> its env classes (``diffdrive_gym.envs.<cls>Env`` and ``<cls>VectorEnv``) and
the constructor kwargs that make the version."""


def register() -> None:
    """Register every env once (idempotent: re-imports do not warn)."""
    for env_id, entry in ENVS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"diffdrive_gym.envs:{entry['cls']}Env",
            vector_entry_point=f"diffdrive_gym.envs:{entry['cls']}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(entry["kwargs"]),
        )
