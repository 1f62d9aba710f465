"""The line task: follow a straight line at a set speed with mismatched motors."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from diffdrive_gym.engine.geometry import Geometry
from diffdrive_gym.engine.settings import FINITE, Vector, setting
from diffdrive_gym.engine.task import task_dataclass
from diffdrive_gym.tasks.line import reference as line_reference
from diffdrive_gym.tasks.tracking.task import TrackingTask


@task_dataclass
class LineTask(TrackingTask):
    """Follow the straight line through ``line_point`` (m) along ``line_heading`` (rad,
    0 = +x), driving in its direction; see
    :class:`~diffdrive_gym.tasks.tracking.task.TrackingTask` for the rest."""

    line_point: tuple[float, float] = setting(
        (0.0, 0.0), "a point of the line (the start's projection onto it)", Vector(2),
        unit="m", episode=True)
    line_heading: float = setting(0.0, "the line's direction (0: along +x), driven forwards",
                                  FINITE, unit="rad", episode=True)

    @property
    def geometry(self) -> Geometry:
        return line_reference.LINE

    def new_geometry(self, rng: np.random.Generator, options: Mapping[str, Any]) -> np.ndarray:
        return line_reference.line_geometry(self.line_point, self.line_heading)

    def start_pose(self, geometry: np.ndarray, offset: float, heading: float) -> np.ndarray:
        return line_reference.line_start_pose(geometry, offset, heading)

    def shapes(self, geometry: np.ndarray) -> tuple:
        return line_reference.line_shapes(geometry)


OBSERVATION_NAMES: tuple[str, ...] = LineTask().observation_names()
"""The line task's observation, component by component."""
TERMINATION_REASONS: tuple[str, ...] = LineTask().termination_reasons()
"""The line task's ``info["termination_reason"]`` codes, by name."""
