"""Register the envs with Gymnasium (done on ``import diffdrive_gym``).

The ids come from the tasks: each task package ``diffdrive_gym.tasks.<name>`` lists its
own in ``ids.py`` (``ENV_IDS``: id, env classes, kwargs, episode length), so adding a
task's ids is one entry in :data:`TASKS`.
"""

from __future__ import annotations

import importlib

import gymnasium as gym

from diffdrive_gym.engine.task import EnvId

ENV_ID = "DiffDriveLine-v0"

TASKS: tuple[str, ...] = ("line", "path", "parking")
"""The task packages whose ``ids.ENV_IDS`` are registered, in order."""


def env_ids() -> tuple[EnvId, ...]:
    """Every registered id's :class:`~diffdrive_gym.engine.task.EnvId`, task by task."""
    return tuple(entry for task in TASKS for entry in
                 importlib.import_module(f"diffdrive_gym.tasks.{task}.ids").ENV_IDS)


ENVS: dict[str, EnvId] = {entry.id: entry for entry in env_ids()}
"""id -> its :class:`~diffdrive_gym.engine.task.EnvId`."""


def register() -> None:
    """Register every env once (idempotent: re-imports do not warn)."""
    for env_id, entry in ENVS.items():
        if env_id in gym.registry:
            continue
        gym.register(
            id=env_id,
            entry_point=entry.entry_point,
            vector_entry_point=entry.vector_entry_point,
            max_episode_steps=entry.max_episode_steps,
            kwargs=dict(entry.kwargs),
        )
