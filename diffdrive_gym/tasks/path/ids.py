"""The path task's registered ids."""

from diffdrive_gym.engine.task import EnvId
from diffdrive_gym.tasks.tracking.task import ACTION_RATE_WEIGHT_V1, LOW_COST_ROBOT

ENV = "diffdrive_gym.tasks.path.env:DiffDrivePath"

ENV_IDS = (
    EnvId("DiffDrivePath-v0", ENV, {}, 400,
          "a random smooth path per episode, or options={'path': waypoints}; as Line-v0"),
    EnvId("DiffDrivePath-v1", ENV, {"action_rate_weight": ACTION_RATE_WEIGHT_V1}, 400,
          "the path, as Line-v1"),
    EnvId("DiffDrivePathRandomized-v1", ENV,
          {"action_rate_weight": ACTION_RATE_WEIGHT_V1, **LOW_COST_ROBOT}, 400,
          "the path as v1, on a low-cost robot"),
)
