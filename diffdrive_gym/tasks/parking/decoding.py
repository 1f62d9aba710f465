"""How agents read the parking task's observation: :class:`GoalMeasurement`.

An agent is given the env's own observation: the goal env's Dict (``observation``,
``achieved_goal``, ``desired_goal``) or the flat id's Box, one observation or a vector
env's batch of them (a Dict of (n, k) arrays, as Gymnasium's ``batch_space`` gives, or
(n, n_obs)), decoded by the same code. Both decode to the same measurement, the goal in
the robot's frame, so an agent that reads a :class:`GoalMeasurement` runs on either id
unchanged.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from diffdrive_gym.engine.terms import (
    ObservationTerm,
    check_observations,
    column_pairs,
    measurement_row,
)
from diffdrive_gym.tasks.parking.quantities import GOAL_SIZE, POSITION_SCALE, SPEED_SCALE

GOAL_KEYS = ("observation", "achieved_goal", "desired_goal")
"""The goal env's Dict keys, in the order their components follow one another in the
task's observation terms (``env.observation_names``)."""


@dataclasses.dataclass(frozen=True)
class GoalMeasurement:
    """The parking task's observation decoded into SI units: each field as listed for one
    observation; for a batch each gains a leading row axis ((n,), (n, 2), (n, 3)).

    Attributes:
        goal_forward, goal_left: m, the goal's position in the robot's frame (ahead, to
            its left).
        goal_heading: rad, the goal's heading - the robot's, in [-pi, pi].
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

    def row(self, j: int) -> GoalMeasurement:
        """Row j of a batch's measurement, as one observation's (floats, arrays)."""
        return measurement_row(self, j)


def _poses(vectors: np.ndarray) -> np.ndarray:
    """(n, 3) x m, y m, theta rad of goal vectors (n, GOAL_SIZE): x, y scaled, cos, sin."""
    out = np.empty((len(vectors), 3))
    out[:, 0] = vectors[:, 0] * POSITION_SCALE
    out[:, 1] = vectors[:, 1] * POSITION_SCALE
    out[:, 2] = np.arctan2(vectors[:, 3], vectors[:, 2])
    return out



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

    @property
    def n_own(self) -> int:
        """Components of the robot's own observation (the goal's come after them)."""
        return len(self.terms) - (4 if self.flat else 2 * GOAL_SIZE)

    def __call__(self, obs: Any) -> GoalMeasurement:
        """One observation decoded, or a batch (each array (n, ...)) with a leading row
        axis on every field; ValueError for another shape or a non-finite value."""
        rows, single = self.batch(obs)
        measurement = self.rows(rows)
        return measurement.row(0) if single else measurement

    def batch(self, obs: Any) -> tuple[Any, bool]:
        """``obs`` checked, each array as float64 with a row axis ((n, k); a Dict stays a
        dict), and whether it was one observation."""
        if self.flat:
            return check_observations(obs, len(self.terms))
        if not isinstance(obs, Mapping) or not set(GOAL_KEYS) <= set(obs):
            raise ValueError("obs must be the goal env's Dict observation (observation, "
                             f"achieved_goal, desired_goal), got {obs!r}")
        sizes = {"observation": self.n_own, "achieved_goal": GOAL_SIZE,
                 "desired_goal": GOAL_SIZE}
        checked = {key: check_observations(obs[key], size, f"obs[{key!r}]")
                   for key, size in sizes.items()}
        singles = {single for _, single in checked.values()}
        counts = [len(rows) for rows, _ in checked.values()]
        if len(singles) != 1 or len(set(counts)) != 1:
            raise ValueError(f"obs's parts hold {counts[0]}, {counts[1]} and {counts[2]} rows: "
                             "a batch has as many of each")
        return {key: rows for key, (rows, _) in checked.items()}, singles.pop()

    def rows(self, obs: Any) -> GoalMeasurement:
        """A checked batch (:meth:`batch`) decoded: every field with a row axis."""
        n_own = self.n_own
        if self.flat:
            own, pose, goal = obs[:, :n_own], None, None
            forward, left = obs[:, n_own] * POSITION_SCALE, obs[:, n_own + 1] * POSITION_SCALE
            goal_heading = np.arctan2(obs[:, n_own + 3], obs[:, n_own + 2])
        else:
            own = obs["observation"]
            pose, goal = _poses(obs["achieved_goal"]), _poses(obs["desired_goal"])
            dx, dy = goal[:, 0] - pose[:, 0], goal[:, 1] - pose[:, 1]
            c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
            forward, left = c * dx + s * dy, -s * dx + c * dy
            turn = goal[:, 2] - pose[:, 2]
            goal_heading = np.arctan2(np.sin(turn), np.cos(turn))
        values = {}
        for k, term in enumerate(self.terms[:n_own]):
            if term.decode is not None:
                values[term.name] = term.decode(own[:, k], term.params, SPEED_SCALE,
                                                self.wheel_radius)
        return GoalMeasurement(
            goal_forward=forward, goal_left=left, goal_heading=goal_heading,
            speed=values["speed"], yaw_rate=values["yaw_rate"],
            wheel_rates=column_pairs(values["wheel_rate_1"], values["wheel_rate_2"]),
            currents=column_pairs(values["current_1"], values["current_2"]),
            previous_action=column_pairs(values["previous_action_1"], values["previous_action_2"]),
            pose=pose, goal=goal, values=values)


def goal_decoder(terms: Sequence[ObservationTerm], wheel_radius: float, flat: bool
                 ) -> Callable[[Any], GoalMeasurement]:
    """``decode(obs) -> GoalMeasurement`` for the parking task's observation: a Dict with
    ``observation``, ``achieved_goal``, ``desired_goal`` (``flat`` False), or the flat
    array (``terms``: the observation terms, the goal ones last)."""
    return GoalDecoder(tuple(terms), float(wheel_radius), bool(flat))
