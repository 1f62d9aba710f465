"""The straight line: the line task's reference geometry (a point and a heading)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from diffdrive_gym.engine.reference import Reference, wrap_angle
from diffdrive_gym.engine.slots import (
    ERR_CROSS_TRACK,
    ERR_CURVATURE,
    ERR_HEADING,
    ERR_PREVIEW_0,
    ERR_PREVIEW_1,
    ERR_PREVIEW_2,
    ERR_PROGRESS,
)
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import S_THETA, S_X, S_Y

LINE_X, LINE_Y, LINE_HEADING = range(3)
LINE_GEOMETRY_LENGTH = 3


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
