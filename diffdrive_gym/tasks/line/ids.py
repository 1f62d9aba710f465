"""The line task's registered ids."""

from diffdrive_gym.engine.task import EnvId
from diffdrive_gym.tasks.tracking.task import ACTION_RATE_WEIGHT_V1, LOW_COST_ROBOT

ENV = "diffdrive_gym.tasks.line.env:DiffDriveLine"

ENV_IDS = (
    EnvId("DiffDriveLine-v0", ENV, {}, 400,
          "the line (x-axis by default): tracking, heading, speed gate, effort"),
    EnvId("DiffDriveLine-v1", ENV, {"action_rate_weight": ACTION_RATE_WEIGHT_V1}, 400,
          "the line, v0 + action-rate penalty (weight 0.5)"),
    EnvId("DiffDriveLineRandomized-v1", ENV,
          {"action_rate_weight": ACTION_RATE_WEIGHT_V1, **LOW_COST_ROBOT}, 400,
          "the line as v1, on a low-cost robot (noise, delay, randomised parameters)"),
)
