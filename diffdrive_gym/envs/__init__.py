"""Gymnasium environments: ``LineTrackingEnv`` and its natively batched twin."""

from diffdrive_gym.envs.line_tracking import LineTrackingEnv
from diffdrive_gym.envs.line_tracking_vector import LineTrackingVectorEnv

__all__ = ["LineTrackingEnv", "LineTrackingVectorEnv"]
