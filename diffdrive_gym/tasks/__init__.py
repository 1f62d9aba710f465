"""The tasks, one folder each: what the robot is asked to do.

- :mod:`~diffdrive_gym.tasks.tracking`: what the tracking tasks share (speeds, motor
  mismatch, start spread, limits, reward weights, sensors; their terms);
- :mod:`~diffdrive_gym.tasks.line`: follow a straight line (``DiffDriveLine-v0/v1``);
- :mod:`~diffdrive_gym.tasks.path`: follow a smooth curved path (``DiffDrivePath-v0/v1``).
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
