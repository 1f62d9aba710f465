"""The tracking tasks: follow a reference (a line, a path) at a set speed.

:class:`TrackingTask` holds what the tracking tasks share beyond every task's settings
(:class:`~diffdrive_gym.engine.task.Task`): the target speed, the start spread around the
reference, their quantities, memory and terms (:mod:`~diffdrive_gym.tasks.tracking.terms`,
:mod:`~diffdrive_gym.tasks.tracking.quantities`), their readout and decoding. A tracking
task names its reference geometry and places the start relative to it
(``tasks/line/task.py``, ``tasks/path/task.py``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine import draws
from diffdrive_gym.engine.settings import NONNEGATIVE, POSITIVE, setting
from diffdrive_gym.engine.shapes import Reading
from diffdrive_gym.engine.task import LOW_COST_ROBOT as ROBOT_LOW_COST
from diffdrive_gym.engine.task import Task, UnknownSettingError, task_dataclass
from diffdrive_gym.simulation.params import RobotParams
from diffdrive_gym.tasks.tracking import quantities, terms
from diffdrive_gym.tasks.tracking.decoding import TrackingMeasurement, tracking_decoder
from diffdrive_gym.tasks.tracking.quantities import QTY_CROSS_TRACK_ERROR, QTY_SPEED
from diffdrive_gym.tasks.tracking.terms import (  # noqa: F401 (the tracking tasks' constants)
    ACTION_RATE_SCALE,
    APPROACH_LENGTH,
    CROSS_TRACK_SCALE,
    CURRENT_SCALE,
    INTEGRAL_LIMIT,
    INTEGRAL_SCALE,
    SPEED_WIDTH,
    TRACK_LENGTH,
    YAW_RATE_SCALE,
)

ACTION_RATE_WEIGHT_V1 = 0.5
"""The v1 tasks' action-rate penalty weight: a policy that flips its commands by 0.34
every step (the v0 PPO's limit cycle) loses 48 % of its reward, one whose commands move
by 0.01 per step 5 %."""

LOW_COST_ROBOT: dict[str, Any] = {
    **ROBOT_LOW_COST,
    "observation_noise": {
        "cross_track_error": 0.01,   # m: a camera or line sensor resolves about 1 cm
        "heading_error": 0.0087,     # rad: 0.5 degree, a filtered IMU / compass heading
        **ROBOT_LOW_COST["observation_noise"],
    },
}
"""The tracking ``*Randomized-v1`` settings: what a low-cost robot's sensors, bus and
build give (``engine.task.LOW_COST_ROBOT``), and a camera's cross-track and an IMU's
heading noise."""

NOISE_QUANTITIES = ("cross_track_error", "heading_error", "wheel_rates", "currents")
"""What a tracking robot measures, as ``observation_noise`` names it."""

__all__ = ["ACTION_RATE_WEIGHT_V1", "INTEGRAL_LIMIT", "LOW_COST_ROBOT", "NOISE_QUANTITIES",
           "TrackingTask", "UnknownSettingError"]


@task_dataclass
class TrackingTask(Task):
    """What every tracking task shares. Lengths m, angles rad, speeds m/s.

    The reward weights and lengths and the termination limits are the settings of the
    tracking terms (:mod:`diffdrive_gym.tasks.tracking.terms`): ``track_weight``,
    ``track_length``, ``heading_weight``, ``approach_weight``, ``approach_length``,
    ``effort_weight``, ``action_rate_weight``, ``action_rate_scale``,
    ``max_cross_track``, ``max_heading_error``.
    """

    v_ref: float = setting(2.0, "target forward speed", POSITIVE, unit="m/s", episode=True)
    start_offset: float = setting(0.5, "start across the reference uniform in "
                                  "+-start_offset (< max_cross_track)", NONNEGATIVE,
                                  unit="m", episode=True)
    start_heading: float = setting(0.3, "start heading error uniform in +-start_heading "
                                   "(< max_heading_error)", NONNEGATIVE, unit="rad",
                                   episode=True)

    QUANTITIES: ClassVar = quantities.QUANTITIES
    MEMORY: ClassVar = quantities.MEMORY
    ROW_SETTINGS: ClassVar = quantities.ROW_SETTINGS
    DERIVE: ClassVar = quantities.forward_speed
    REMEMBER: ClassVar = quantities.integrate_cross_track
    OBSERVATION_TERMS: ClassVar = terms.OBSERVATION_TERMS
    REWARD_TERMS: ClassVar = terms.REWARD_TERMS
    TERMINATION_TERMS: ClassVar = terms.TERMINATION_TERMS
    MEASUREMENT: ClassVar = TrackingMeasurement
    CURVATURE_PREVIEW: ClassVar[tuple[tuple[str, float], ...]] = ()
    """(observation name, m ahead of the foot point) of the curvature readings the
    decoding reports (the path task's)."""

    def check_consistency(self) -> None:
        if self.start_offset >= self.max_cross_track:
            raise ValueError(f"start_offset must be < max_cross_track={self.max_cross_track}, "
                             f"got {self.start_offset!r}")
        if self.start_heading >= self.max_heading_error:
            raise ValueError(f"start_heading must be < max_heading_error="
                             f"{self.max_heading_error}, got {self.start_heading!r}")

    def row_settings(self) -> dict[str, float]:
        return {"v_ref": self.v_ref, "integral_limit": INTEGRAL_LIMIT}

    # Episodes ----------------------------------------------------------------------------

    def start_episode(self, rng: np.random.Generator, options: Mapping[str, Any],
                      geometry: np.ndarray, memory: np.ndarray) -> np.ndarray:
        """Offset across the reference and heading error drawn uniformly (``start_offset``,
        ``start_heading``), then the episode's reference."""
        offset = draws.uniform(rng, -self.start_offset, self.start_offset)
        heading = draws.uniform(rng, -self.start_heading, self.start_heading)
        geometry[:] = self.new_geometry(rng, options)
        return self.start_pose(geometry, offset, heading)

    def new_geometry(self, rng: np.random.Generator, options: Mapping[str, Any]) -> np.ndarray:
        """This episode's reference geometry row (may draw from ``rng``)."""
        raise NotImplementedError

    def start_pose(self, geometry: np.ndarray, offset: float, heading: float) -> np.ndarray:
        """(x, y, theta) ``offset`` m left of the reference's start, ``heading`` rad off."""
        raise NotImplementedError

    # Drawing and decoding ----------------------------------------------------------------

    def readout(self, quantities: np.ndarray) -> list[Reading]:
        return [Reading("cross-track", float(quantities[QTY_CROSS_TRACK_ERROR]), "+.3f", "m"),
                Reading("speed", float(quantities[QTY_SPEED]), ".2f", "m/s")]

    def decoder(self, params: RobotParams) -> Callable[[np.ndarray], TrackingMeasurement]:
        return tracking_decoder(self.observation_terms(), self.v_ref, params.r,
                                self.CURVATURE_PREVIEW)
