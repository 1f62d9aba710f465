"""How agents read the parking task's observation: :class:`GoalMeasurement`."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from diffdrive_gym.engine.terms import ObservationTerm, check_observation
from diffdrive_gym.tasks.parking.quantities import GOAL_SIZE, POSITION_SCALE, SPEED_SCALE


@dataclasses.dataclass(frozen=True)
class GoalMeasurement:
    """The parking task's observation decoded into SI units.

    Attributes:
        goal_forward, goal_left: m, the goal's position in the robot's frame (ahead, to
            its left).
        goal_heading: rad, the goal's heading - the robot's, in (-pi, pi].
        speed: m/s, forward speed (from the measured wheel rates).
        yaw_rate: rad/s (from the measured wheel rates).
        wheel_rates: (2,) rad/s; currents: (2,) A; previous_action: (2,) in [-1, 1].
        pose: (x m, y m, theta rad) of the robot, and goal: (x, y, theta) of the goal, in
            the world frame (None for the flat observation, which is in the robot's
            frame only).
        values: every component of ``observation`` decoded, by name.
    """

    goal_forward: float
    goal_left: float
    goal_heading: float
    speed: float
    yaw_rate: float
    wheel_rates: np.ndarray
    currents: np.ndarray
    previous_action: np.ndarray
    pose: np.ndarray | None
    goal: np.ndarray | None
    values: dict[str, float]


def _pose(vector: np.ndarray) -> np.ndarray:
    return np.array([vector[0] * POSITION_SCALE, vector[1] * POSITION_SCALE,
                     math.atan2(vector[3], vector[2])])


@dataclasses.dataclass(frozen=True)
class GoalDecoder:
    """``decode(obs) -> GoalMeasurement`` for the parking task's observation: a Dict with
    ``observation``, ``achieved_goal``, ``desired_goal`` (``flat`` False), or the flat
    array (a plain object, so agents that hold one pickle).

    Attributes:
        terms: the observation terms, the goal ones last.
        wheel_radius: m, the nominal robot's wheel radius.
        flat: whether observations are the flat array (``DiffDriveParkingFlat-v0``).
    """

    terms: tuple[ObservationTerm, ...]
    wheel_radius: float
    flat: bool

    def __call__(self, obs: Any) -> GoalMeasurement:
        terms, flat, wheel_radius = self.terms, self.flat, self.wheel_radius
        n_own = len(terms) - (4 if flat else 2 * GOAL_SIZE)
        if flat:
            row = check_observation(obs, len(terms))
            own, pose, goal = row[:n_own], None, None
            forward, left = row[n_own] * POSITION_SCALE, row[n_own + 1] * POSITION_SCALE
            goal_heading = math.atan2(row[n_own + 3], row[n_own + 2])
        else:
            if not isinstance(obs, Mapping) or not {"observation", "achieved_goal",
                                                    "desired_goal"} <= set(obs):
                raise ValueError("obs must be the goal env's Dict observation (observation, "
                                 f"achieved_goal, desired_goal), got {obs!r}")
            own = check_observation(obs["observation"], n_own)
            pose = _pose(check_observation(obs["achieved_goal"], GOAL_SIZE))
            goal = _pose(check_observation(obs["desired_goal"], GOAL_SIZE))
            dx, dy = goal[0] - pose[0], goal[1] - pose[1]
            c, s = math.cos(pose[2]), math.sin(pose[2])
            forward, left = c * dx + s * dy, -s * dx + c * dy
            goal_heading = math.atan2(math.sin(goal[2] - pose[2]), math.cos(goal[2] - pose[2]))
        values = {}
        for k, term in enumerate(terms[:n_own]):
            if term.decode is not None:
                values[term.name] = term.decode(own[k], term.params, SPEED_SCALE, wheel_radius)
        return GoalMeasurement(
            goal_forward=forward, goal_left=left, goal_heading=goal_heading,
            speed=values["speed"], yaw_rate=values["yaw_rate"],
            wheel_rates=np.array([values["wheel_rate_1"], values["wheel_rate_2"]]),
            currents=np.array([values["current_1"], values["current_2"]]),
            previous_action=np.array([values["previous_action_1"],
                                      values["previous_action_2"]]),
            pose=pose, goal=goal, values=values)


def goal_decoder(terms: Sequence[ObservationTerm], wheel_radius: float, flat: bool
                 ) -> Callable[[Any], GoalMeasurement]:
    """``decode(obs) -> GoalMeasurement`` for the parking task's observation: a Dict with
    ``observation``, ``achieved_goal``, ``desired_goal`` (``flat`` False), or the flat
    array (``terms``: the observation terms, the goal ones last)."""
    return GoalDecoder(tuple(terms), float(wheel_radius), bool(flat))
