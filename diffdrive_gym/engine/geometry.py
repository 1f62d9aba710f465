"""A task's geometry: its reference or goal, and how the robot is measured against it.

A geometry owns one float64 row per robot (``length`` numbers: a line, a packed path, a
goal pose) and a ``measure`` kernel

    measure(s, p, settings, geometry, memory, quantities) -> None

that writes the task's named quantities (``QTY_*``: errors, distances, preview
readings) from the robot's true state and may keep what it needs between steps in the
task's memory (e.g. a path's search index). On the Python side the task makes each
episode's row and places the start pose relative to it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

from diffdrive_gym.simulation.codegen import kernel


@kernel()
def wrap_angle(angle):
    """The angle in [-pi, pi)."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))


@dataclasses.dataclass(frozen=True)
class Geometry:
    """A task's reference or goal geometry.

    Attributes:
        name: "line", "path", "goal", ...
        measure: the ``@kernel`` measure function (see the module docstring).
        helpers: other ``@kernel`` functions ``measure`` calls.
        constants: named offsets the kernels use (emitted by codegen).
        length: numbers per robot in the geometry row.
    """

    name: str
    measure: Callable
    helpers: tuple[Callable, ...]
    constants: Mapping[str, int | float]
    length: int
