"""The line task: follow a straight line at a set speed with mismatched motors."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, ClassVar

import numpy as np

from diffdrive_gym.engine.reference import Reference
from diffdrive_gym.tasks.line import reference as line_reference
from diffdrive_gym.tasks.tracking.task import TrackingTask
from diffdrive_gym.validation import finite_number, finite_vector


@dataclasses.dataclass(frozen=True)
class LineTask(TrackingTask):
    """Follow the straight line through ``line_point`` (m) along ``line_heading`` (rad,
    0 = +x), driving in its direction; see
    :class:`~diffdrive_gym.tasks.tracking.task.TrackingTask` for the rest.

    Attributes:
        line_point: (x, y) m, a point of the line (the start's projection onto it).
        line_heading: rad, the line's direction (0: along +x), driven forwards.
    """

    line_point: tuple[float, float] = (0.0, 0.0)
    line_heading: float = 0.0

    reference: ClassVar[Reference] = line_reference.LINE
    EPISODE_SETTINGS: ClassVar[tuple[str, ...]] = (
        *TrackingTask.EPISODE_SETTINGS, "line_point", "line_heading")

    def __post_init__(self) -> None:
        super().__post_init__()
        self._set("line_heading", finite_number("line_heading", self.line_heading))
        self._set("line_point", tuple(finite_vector("line_point", self.line_point, 2)))

    def new_geometry(self, rng: np.random.Generator, options: Mapping[str, Any]) -> np.ndarray:
        return line_reference.line_geometry(self.line_point, self.line_heading)

    def start_pose(self, geometry: np.ndarray, offset: float, heading: float) -> np.ndarray:
        return line_reference.line_start_pose(geometry, offset, heading)

    def drawing(self, geometry: np.ndarray) -> dict[str, Any]:
        return line_reference.line_drawing(geometry)


OBSERVATION_NAMES: tuple[str, ...] = LineTask().observation_names()
"""The line task's observation, component by component."""
TERMINATION_REASONS: tuple[str, ...] = LineTask().termination_reasons()
"""The line task's ``info["termination_reason"]`` codes, by name."""
