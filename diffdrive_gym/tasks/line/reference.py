"""The straight line: the line task's reference geometry (a point and a heading)."""

from __future__ import annotations

import math

import numpy as np

from diffdrive_gym.engine.geometry import Geometry, wrap_angle
from diffdrive_gym.engine.shapes import DirectedLine
from diffdrive_gym.simulation.codegen import kernel
from diffdrive_gym.simulation.layout import S_THETA, S_X, S_Y
from diffdrive_gym.tasks.tracking.quantities import (
    QTY_CROSS_TRACK_ERROR,
    QTY_HEADING_ERROR,
    QTY_PROGRESS,
)

LINE_X, LINE_Y, LINE_HEADING = range(3)
LINE_GEOMETRY_LENGTH = 3


@kernel()
def line_errors(s, p, settings, geometry, memory, quantities):
    """Errors against the straight line through (LINE_X, LINE_Y) along LINE_HEADING."""
    heading = geometry[LINE_HEADING]
    dx = s[S_X] - geometry[LINE_X]
    dy = s[S_Y] - geometry[LINE_Y]
    quantities[QTY_CROSS_TRACK_ERROR] = -math.sin(heading) * dx + math.cos(heading) * dy
    quantities[QTY_HEADING_ERROR] = wrap_angle(s[S_THETA] - heading)
    quantities[QTY_PROGRESS] = math.cos(heading) * dx + math.sin(heading) * dy


LINE = Geometry("line", line_errors, (wrap_angle,),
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


def line_shapes(geometry: np.ndarray) -> tuple[DirectedLine]:
    """The line, as the renderer draws it."""
    return (DirectedLine((geometry[LINE_X], geometry[LINE_Y]), geometry[LINE_HEADING]),)
