"""The parking task: drive to a goal pose and stop, with mismatched motors."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine import draws
from diffdrive_gym.engine.geometry import Geometry
from diffdrive_gym.engine.settings import Number, Range, setting
from diffdrive_gym.engine.shapes import PoseMarker, Reading
from diffdrive_gym.engine.task import Task, task_dataclass
from diffdrive_gym.engine.terms import ObservationTerm
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.parking import quantities, terms
from diffdrive_gym.tasks.parking.decoding import GoalMeasurement, goal_decoder
from diffdrive_gym.tasks.parking.quantities import (
    GOAL_HEADING,
    GOAL_X,
    GOAL_Y,
    QTY_DISTANCE_TO_GOAL,
    QTY_HEADING_ERROR,
    QTY_SPEED,
)
from diffdrive_gym.validation import finite_vector


@task_dataclass
class ParkingTask(Task):
    """Drive to a goal pose (x, y, theta) and stop there. Lengths m, angles rad.

    Each episode starts at rest at the origin, heading uniform in +-``start_heading``; the
    goal lies ``goal_distance_range`` m away in a uniformly drawn direction, with a
    uniformly drawn heading (or the reset option ``"goal": (x, y, theta)``). The episode
    succeeds (and ends) when the robot is within ``position_tolerance`` and
    ``heading_tolerance`` of the goal with its speed below ``speed_tolerance`` and its
    yaw rate below ``yaw_rate_tolerance``.
    """

    goal_distance_range: tuple[float, float] = setting(
        (1.0, 4.0), "the goal's distance from the start, drawn uniformly per episode",
        Range(Number(0.0, 50.0)), unit="m", episode=True)
    start_heading: float = setting(
        math.pi, "start heading uniform in +-start_heading (the goal's heading is uniform "
        "in +-pi)", Number(0.0, math.pi), unit="rad", episode=True)

    QUANTITIES: ClassVar = quantities.QUANTITIES
    DERIVE: ClassVar = quantities.robot_motion
    HELPERS: ClassVar = terms.HELPERS
    OBSERVATION_TERMS: ClassVar = (*terms.ROBOT_TERMS, *terms.GOAL_TERMS)
    REWARD_TERMS: ClassVar = terms.REWARD_TERMS
    TERMINATION_TERMS: ClassVar = terms.TERMINATION_TERMS
    OBSERVATION_GROUPS: ClassVar = (("observation", len(terms.ROBOT_TERMS)),
                                    ("achieved_goal", quantities.GOAL_SIZE),
                                    ("desired_goal", quantities.GOAL_SIZE))
    RESET_OPTIONS: ClassVar[tuple[str, ...]] = (*Task.RESET_OPTIONS, "goal")
    REWARD_FROM_QUANTITIES: ClassVar = True
    MEASUREMENT: ClassVar = GoalMeasurement
    MAX_EPISODE_STEPS: ClassVar[int] = 400

    @property
    def geometry(self) -> Geometry:
        return quantities.GOAL

    FLAT: ClassVar[bool] = False
    """False: Gymnasium-Robotics' goal-env Dict (observation, achieved_goal, desired_goal;
    for HER); True (:class:`FlatParkingTask`): one Box with the goal in the robot's frame."""

    # Episodes ----------------------------------------------------------------------------

    def check_own_options(self, options: Mapping[str, Any]) -> dict[str, Any]:
        if "goal" not in options:
            return {}
        return {"goal": finite_vector("options['goal']", options["goal"], 3)}

    def start_episode(self, rng: np.random.Generator, options: Mapping[str, Any],
                      geometry: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """At the origin, heading uniform in +-start_heading; the goal drawn around it (or
        given)."""
        heading = draws.uniform(rng, -self.start_heading, self.start_heading)
        distance = draws.uniform(rng, *self.goal_distance_range)
        bearing = draws.uniform(rng, -math.pi, math.pi)
        goal_heading = draws.uniform(rng, -math.pi, math.pi)
        drawn = (distance * math.cos(bearing), distance * math.sin(bearing), goal_heading)
        geometry[:] = quantities.goal_row(options.get("goal", drawn))
        return np.array([0.0, 0.0, heading])

    # Drawing and decoding ----------------------------------------------------------------

    def shapes(self, geometry: np.ndarray) -> tuple:
        return (PoseMarker(geometry[GOAL_X], geometry[GOAL_Y], geometry[GOAL_HEADING],
                           radius=self.position_tolerance),)

    def readout(self, quantities_row: np.ndarray) -> list[Reading]:
        return [Reading("to goal", float(quantities_row[QTY_DISTANCE_TO_GOAL]), ".3f", "m"),
                Reading("heading", math.degrees(float(quantities_row[QTY_HEADING_ERROR])),
                        "+.1f", "deg"),
                Reading("speed", float(quantities_row[QTY_SPEED]), ".2f", "m/s")]

    def decoder(self, params: RobotParams) -> Callable[[Any], GoalMeasurement]:
        return goal_decoder(self.observation_terms(), params.r, self.FLAT)


@task_dataclass
class FlatParkingTask(ParkingTask):
    """The parking task with one flat Box observation: the robot's own terms and
    ``extra_observations``, then the goal in the robot's frame (ahead, to the left, and
    its heading relative to the robot's), for PPO and agents without HER. No goal
    vectors in the observation (so no goal-env API); the reward is the Dict task's."""

    FLAT: ClassVar[bool] = True
    OBSERVATION_TERMS: ClassVar = (*terms.ROBOT_TERMS, *terms.FLAT_GOAL_TERMS)
    OBSERVATION_GROUPS: ClassVar = None

    def observation_terms(self) -> tuple[ObservationTerm, ...]:
        own = self.OBSERVATION_TERMS[:len(terms.ROBOT_TERMS)]
        return (*own, *self.extra_observations, *terms.FLAT_GOAL_TERMS)
