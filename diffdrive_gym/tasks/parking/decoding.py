"""How agents read the parking task's observation: :class:`GoalMeasurement`.

An agent is given the env's own observation: the goal env's Dict (``observation``,
``achieved_goal``, ``desired_goal``) or the flat id's Box, one observation or a vector
env's batch of them (a Dict of (n, k) arrays, as Gymnasium's ``batch_space`` gives, or
(n, n_obs)). Both decode to the same measurement, the goal in the robot's frame, so an
agent that reads a :class:`GoalMeasurement` runs on either id unchanged.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from diffdrive_gym.engine.terms import ObservationTerm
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

    goal_forward: Any
    goal_left: Any
    goal_heading: Any
    speed: Any
    yaw_rate: Any
    wheel_rates: np.ndarray
    currents: np.ndarray
    previous_action: np.ndarray
    pose: np.ndarray | None
    goal: np.ndarray | None
    values: dict[str, Any]


def _rows(name: str, value: Any, size: int) -> tuple[np.ndarray, bool]:
    """``value`` as float64 (n, size) and whether it was one vector (size,); ValueError
    naming ``name`` for another shape or a non-finite value."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        array = np.full(size + 1, np.nan)
    if (array.ndim not in (1, 2) or array.shape[-1:] != (size,) or not array.size
            or not np.all(np.isfinite(array))):
        raise ValueError(f"{name} must be {size} finite numbers or a batch (n, {size}) of "
                         f"them, got {value!r}")
    return (array[None] if array.ndim == 1 else array), array.ndim == 1


def _poses(vectors: np.ndarray) -> np.ndarray:
    """(n, 3) poses (x m, y m, theta rad) of goal vectors (n, 6)."""
    return np.stack([vectors[:, 0] * POSITION_SCALE, vectors[:, 1] * POSITION_SCALE,
                     np.arctan2(vectors[:, 3], vectors[:, 2])], axis=1)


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
            rows, single = _rows("obs", obs, len(terms))
            own, pose, goal = rows[:, :n_own], None, None
            forward = rows[:, n_own] * POSITION_SCALE
            left = rows[:, n_own + 1] * POSITION_SCALE
            goal_heading = np.arctan2(rows[:, n_own + 3], rows[:, n_own + 2])
        else:
            if not isinstance(obs, Mapping) or not set(GOAL_KEYS) <= set(obs):
                raise ValueError("obs must be the goal env's Dict observation (observation, "
                                 f"achieved_goal, desired_goal), got {obs!r}")
            own, single = _rows("obs['observation']", obs["observation"], n_own)
            achieved, _ = _rows("obs['achieved_goal']", obs["achieved_goal"], GOAL_SIZE)
            desired, _ = _rows("obs['desired_goal']", obs["desired_goal"], GOAL_SIZE)
            if not len(own) == len(achieved) == len(desired):
                raise ValueError(f"obs's parts hold {len(own)}, {len(achieved)} and "
                                 f"{len(desired)} rows: a batch has as many of each")
            pose, goal = _poses(achieved), _poses(desired)
            dx, dy = goal[:, 0] - pose[:, 0], goal[:, 1] - pose[:, 1]
            c, s = np.cos(pose[:, 2]), np.sin(pose[:, 2])
            forward, left = c * dx + s * dy, -s * dx + c * dy
            turn = goal[:, 2] - pose[:, 2]
            goal_heading = np.arctan2(np.sin(turn), np.cos(turn))
        values = {term.name: term.decode(own[:, k], term.params, SPEED_SCALE, wheel_radius)
                  for k, term in enumerate(terms[:n_own]) if term.decode is not None}
        m = GoalMeasurement(
            goal_forward=forward, goal_left=left, goal_heading=goal_heading,
            speed=values["speed"], yaw_rate=values["yaw_rate"],
            wheel_rates=np.stack([values["wheel_rate_1"], values["wheel_rate_2"]], axis=1),
            currents=np.stack([values["current_1"], values["current_2"]], axis=1),
            previous_action=np.stack([values["previous_action_1"],
                                      values["previous_action_2"]], axis=1),
            pose=pose, goal=goal, values=values)
        return first_row(m) if single else m


def goal_decoder(terms: Sequence[ObservationTerm], wheel_radius: float, flat: bool
                 ) -> Callable[[Any], GoalMeasurement]:
    """``decode(obs) -> GoalMeasurement`` for the parking task's observation: a Dict with
    ``observation``, ``achieved_goal``, ``desired_goal`` (``flat`` False), or the flat
    array (``terms``: the observation terms, the goal ones last)."""
    return GoalDecoder(tuple(terms), float(wheel_radius), bool(flat))


def first_row(m: GoalMeasurement) -> GoalMeasurement:
    """The measurement of a batch's first row, as one observation's (floats, (2,), (3,))."""
    fields = {}
    for field in dataclasses.fields(GoalMeasurement):
        value = getattr(m, field.name)
        if field.name == "values":
            fields["values"] = {name: float(v[0]) for name, v in value.items()}
        elif value is None or np.ndim(value) > 1:
            fields[field.name] = None if value is None else value[0]
        else:
            fields[field.name] = float(value[0])
    return GoalMeasurement(**fields)
