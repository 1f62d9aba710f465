"""Register the envs with Gymnasium (done on ``import diffdrive_gym``)."""

import gymnasium as gym

ENV_ID = "DiffDriveLine-v0"
MAX_EPISODE_STEPS = 400  # 20 s at the default control_dt = 0.05 s

ENVS: dict[str, dict] = {
    "DiffDriveLine-v0": {"module": "line_tracking", "cls": "LineTracking", "kwargs": {}},
}
"""id -> where its single and vector env live and the kwargs that make the version."""


def register() -> None:
    """Register every env once (idempotent: re-imports do not warn)."""
    for env_id, entry in ENVS.items():
        if env_id in gym.registry:
            continue
        module = f"diffdrive_gym.envs.{entry['module']}"
        gym.register(
            id=env_id,
            entry_point=f"{module}:{entry['cls']}Env",
            vector_entry_point=f"{module}:{entry['cls']}VectorEnv",
            max_episode_steps=MAX_EPISODE_STEPS,
            kwargs=dict(entry["kwargs"]),
        )
