"""The tasks, one folder each: what the robot is asked to do (``registration.TASKS``
lists them; :mod:`~diffdrive_gym.tasks.tracking` holds what the line and path tasks
share: speed, start spread, their quantities, memory, sensors, terms and decoding).

Each task folder holds ``task.py`` (the task: settings, quantities, terms, start,
drawing, decoding), ``env.py`` (its env classes and MDP docstring) and ``ids.py`` (its
registered ids), which ``diffdrive_gym.registration`` reads.
"""

from diffdrive_gym.tasks.line.env import DiffDriveLineEnv, DiffDriveLineVectorEnv
from diffdrive_gym.tasks.line.task import OBSERVATION_NAMES, TERMINATION_REASONS, LineTask
from diffdrive_gym.tasks.path.env import DiffDrivePathEnv, DiffDrivePathVectorEnv
from diffdrive_gym.tasks.path.task import PathTask
from diffdrive_gym.tasks.tracking.task import TrackingTask

__all__ = [
    "OBSERVATION_NAMES", "TERMINATION_REASONS", "DiffDriveLineEnv", "DiffDriveLineVectorEnv",
    "DiffDrivePathEnv", "DiffDrivePathVectorEnv", "LineTask", "PathTask", "TrackingTask",
]
