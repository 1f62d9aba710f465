"""The Gymnasium envs over the engine: :class:`DiffDriveEnv` (one robot) and
:class:`DiffDriveVectorEnv` (a batch), for any task; the tasks' own env classes (with
their MDP docstrings) live in :mod:`diffdrive_gym.tasks`."""

from diffdrive_gym.envs.env import DiffDriveEnv
from diffdrive_gym.envs.vector_env import DiffDriveVectorEnv

__all__ = ["DiffDriveEnv", "DiffDriveVectorEnv"]
