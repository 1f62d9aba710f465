"""Reference geometries: what "the error" means for a task.

A reference owns one float64 row of geometry per robot (``geometry_length`` numbers) and
an ``errors`` kernel

    errors(s, p, geometry, memory, errors) -> None

that writes the cross-track error, heading error, progress and curvature slots of
``errors`` (``slots.ERR_*``; the forward speed is filled by the step itself) and may keep
a search index in ``memory[MEM_REFERENCE_INDEX]``. On the Python side it makes each
episode's geometry row and places the start pose relative to it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from diffdrive_gym.codegen import kernel
from diffdrive_gym.envs.slots import (
    ERR_CROSS_TRACK,
    ERR_CURVATURE,
    ERR_HEADING,
    ERR_PREVIEW_0,
    ERR_PREVIEW_1,
    ERR_PREVIEW_2,
    ERR_PROGRESS,
)
from diffdrive_gym.layout import S_THETA, S_X, S_Y

LINE_X, LINE_Y, LINE_HEADING = range(3)
LINE_GEOMETRY_LENGTH = 3


@kernel()
def wrap_angle(angle):
    """The angle in [-pi, pi)."""
    return angle - 2.0 * math.pi * math.floor((angle + math.pi) / (2.0 * math.pi))


@kernel()
def line_errors(s, p, geometry, memory, errors):
    """Errors against the straight line through (LINE_X, LINE_Y) along LINE_HEADING."""
    heading = geometry[LINE_HEADING]
    dx = s[S_X] - geometry[LINE_X]
    dy = s[S_Y] - geometry[LINE_Y]
    errors[ERR_CROSS_TRACK] = -math.sin(heading) * dx + math.cos(heading) * dy
    errors[ERR_HEADING] = wrap_angle(s[S_THETA] - heading)
    errors[ERR_PROGRESS] = math.cos(heading) * dx + math.sin(heading) * dy
    errors[ERR_CURVATURE] = 0.0
    errors[ERR_PREVIEW_0] = 0.0
    errors[ERR_PREVIEW_1] = 0.0
    errors[ERR_PREVIEW_2] = 0.0


@dataclasses.dataclass(frozen=True)
class Reference:
    """A reference geometry.

    Attributes:
        name: "line", "path", ...
        errors: the ``@kernel`` errors function (see the module docstring).
        helpers: other ``@kernel`` functions ``errors`` calls.
        constants: named integer offsets the kernels use (emitted by codegen).
        geometry_length: numbers per robot in the geometry row.
    """

    name: str
    errors: Callable
    helpers: tuple[Callable, ...]
    constants: Mapping[str, int]
    geometry_length: int


LINE = Reference("line", line_errors, (wrap_angle,),
                 {"LINE_X": LINE_X, "LINE_Y": LINE_Y, "LINE_HEADING": LINE_HEADING},
                 LINE_GEOMETRY_LENGTH)


def line_geometry(point: tuple[float, float], heading: float) -> np.ndarray:
    """The geometry row (3,) of the line through ``point`` (m) along ``heading`` (rad)."""
    row = np.empty(LINE_GEOMETRY_LENGTH)
    row[LINE_X], row[LINE_Y] = point
    row[LINE_HEADING] = heading
    return row


def line_start_pose(geometry: np.ndarray, offset: float, heading_error: float) -> np.ndarray:
    """(x, y, theta): ``offset`` m to the left of the line's point, ``heading_error`` rad."""
    heading = geometry[LINE_HEADING]
    normal = (-math.sin(heading), math.cos(heading))
    return np.array([geometry[LINE_X] + offset * normal[0],
                     geometry[LINE_Y] + offset * normal[1],
                     heading + heading_error])


def line_drawing(geometry: np.ndarray) -> dict[str, Any]:
    """The renderer's keywords for the line."""
    return {"line_point": (geometry[LINE_X], geometry[LINE_Y]),
            "line_heading": geometry[LINE_HEADING]}
