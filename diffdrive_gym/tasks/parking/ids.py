"""The parking task's registered ids."""

from diffdrive_gym.engine.task import LOW_COST_ROBOT, EnvId
from diffdrive_gym.tasks.parking.task import ParkingTask

ENV = "diffdrive_gym.tasks.parking.env:DiffDriveParking"
FLAT_ENV = "diffdrive_gym.tasks.parking.env:DiffDriveParkingFlat"

ENV_IDS = (
    EnvId("DiffDriveParking-v0", ENV, {}, ParkingTask.MAX_EPISODE_STEPS,
          "drive to a goal pose 1-4 m away and stop (goal env: Dict observation, "
          "compute_reward); reward negative (costs) plus a bonus on success"),
    EnvId("DiffDriveParkingRandomized-v0", ENV, dict(LOW_COST_ROBOT),
          ParkingTask.MAX_EPISODE_STEPS,
          "parking on a low-cost robot (sensor noise, delay, randomised parameters)"),
    EnvId("DiffDriveParkingFlat-v0", FLAT_ENV, {}, ParkingTask.MAX_EPISODE_STEPS,
          "parking with one flat Box observation (the goal in the robot's frame), for PPO"),
)
