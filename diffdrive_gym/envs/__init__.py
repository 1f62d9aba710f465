"""Gymnasium environments made of named parts: tasks, terms, one batched step.

``DiffDriveEnv`` (one robot) and ``DiffDriveVectorEnv`` (a batch) run any
``TrackingTask``; ``LineTrackingEnv`` / ``LineTrackingVectorEnv`` are the line task's.
"""

from diffdrive_gym.envs.env import DiffDriveEnv
from diffdrive_gym.envs.line_tracking import LineTrackingEnv, LineTrackingVectorEnv
from diffdrive_gym.envs.path_following import PathFollowingEnv, PathFollowingVectorEnv
from diffdrive_gym.envs.path_task import PathTask
from diffdrive_gym.envs.task import (
    OBSERVATION_NAMES,
    TERMINATION_REASONS,
    LineTask,
    TrackingTask,
)
from diffdrive_gym.envs.terms import ObservationTerm, RewardTerm, TerminationTerm
from diffdrive_gym.envs.vector_env import DiffDriveVectorEnv

__all__ = [
    "OBSERVATION_NAMES", "TERMINATION_REASONS", "DiffDriveEnv", "DiffDriveVectorEnv",
    "LineTask", "LineTrackingEnv", "LineTrackingVectorEnv", "ObservationTerm",
    "PathFollowingEnv", "PathFollowingVectorEnv", "PathTask", "RewardTerm", "TerminationTerm",
    "TrackingTask",
]
