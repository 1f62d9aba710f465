"""Register the envs with Gymnasium (done on ``import diffdrive_gym``)."""

import gymnasium as gym

from diffdrive_gym.tasks.tracking.task import ACTION_RATE_WEIGHT_V1, LOW_COST_ROBOT

ENV_ID = "DiffDriveLine-v0"
MAX_EPISODE_STEPS = 400  # 20 s at the default control_dt = 0.05 s

ENVS: dict[str, dict] = {
    "DiffDriveLine-v0": {"cls": "line.env:DiffDriveLine", "kwargs": {}},
    "DiffDriveLine-v1": {"cls": "line.env:DiffDriveLine",
                         "kwargs": {"action_rate_weight": ACTION_RATE_WEIGHT_V1}},
    "DiffDriveLineRandomized-v1": {"cls": "line.env:DiffDriveLine", "kwargs": {
        "action_rate_weight": ACTION_RATE_WEIGHT_V1, **LOW_COST_ROBOT}},
    "DiffDrivePath-v0": {"cls": "path.env:DiffDrivePath", "kwargs": {}},
    "DiffDrivePath-v1": {"cls": "path.env:DiffDrivePath",
                         "kwargs": {"action_rate_weight": ACTION_RATE_WEIGHT_V1}},
    "DiffDrivePathRandomized-v1": {"cls": "path.env:DiffDrivePath", "kwargs": {
        "action_rate_weight": ACTION_RATE_WEIGHT_V1, **LOW_COST_ROBOT}},
}
"""id -> its env classes (``diffdrive_gym.tasks.<cls>Env`` and ``<cls>VectorEnv``) and
the constructor kwargs that make the version."""


def register() -> None:
    """Register every env once (idempotent: re-imports do not warn)."""
    for env_id, entry in ENVS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=f"diffdrive_gym.tasks.{entry['cls']}Env",
            vector_entry_point=f"diffdrive_gym.tasks.{entry['cls']}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(entry["kwargs"]),
        )
