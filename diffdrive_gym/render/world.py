"""What is drawn in the world under the robot, on the supersampled canvas: the metre grid,
the task's shapes (:mod:`diffdrive_gym.engine.shapes`) and the trail of Cw.

Each function takes pygame, the canvas (a pygame Surface) and the view
(:class:`~diffdrive_gym.render.view.View`); sizes in
pixels are frame pixels times ``view.supersample``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from diffdrive_gym.engine.shapes import DirectedLine, Polyline, PoseMarker, Shape
from diffdrive_gym.render.palette import (
    BACKGROUND,
    GOAL_COLOUR,
    GRID_COLOUR,
    LINE_COLOUR,
    TRAIL_COLOUR,
)
from diffdrive_gym.render.view import View

DRAWABLE_SHAPES = (DirectedLine, Polyline, PoseMarker)


def draw_grid(pygame: Any, canvas: Any, view: View) -> None:
    """Lines at every whole metre of N.x and N.y; they scroll as the robot moves."""
    (half_x, half_y), centre = view.half_extent, view.centre
    width, height = canvas.get_size()
    for gx in range(math.ceil(centre[0] - half_x), math.floor(centre[0] + half_x) + 1):
        px = view.to_canvas(np.array([[gx, centre[1]]]))[0, 0]
        pygame.draw.line(canvas, GRID_COLOUR, (px, 0), (px, height), view.supersample)
    for gy in range(math.ceil(centre[1] - half_y), math.floor(centre[1] + half_y) + 1):
        py = view.to_canvas(np.array([[centre[0], gy]]))[0, 1]
        pygame.draw.line(canvas, GRID_COLOUR, (0, py), (width, py), view.supersample)


def draw_shape(pygame: Any, canvas: Any, view: View, shape: Shape) -> bool:
    """Draw one of the task's shapes; False if it is out of view."""
    if isinstance(shape, DirectedLine):
        return _draw_line(pygame, canvas, view, np.array(shape.point), shape.heading)
    if isinstance(shape, Polyline):
        return _draw_polyline(pygame, canvas, view, shape.points, shape.dot_spacing)
    return _draw_pose_marker(pygame, canvas, view, shape)


def line_geometry(view: View, line_point: np.ndarray, line_heading: float
                  ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """(foot of the perpendicular from the view's centre, unit direction, distance, reach), m."""
    direction = np.array([math.cos(line_heading), math.sin(line_heading)])
    along = float(np.dot(view.centre - line_point, direction))
    foot = line_point + along * direction
    reach = math.hypot(*view.half_extent) + 1.0
    return foot, direction, float(np.linalg.norm(view.centre - foot)), reach


def _draw_line(pygame: Any, canvas: Any, view: View, line_point: np.ndarray,
               line_heading: float) -> bool:
    """The infinite line with chevrons pointing along its heading; False if off view."""
    foot, direction, distance, reach = line_geometry(view, line_point, line_heading)
    if distance > reach:
        return False
    ends = view.to_canvas(np.array([foot - reach * direction, foot + reach * direction]))
    if not canvas.get_rect().clipline(tuple(ends[0]), tuple(ends[1])):
        return False
    pygame.draw.line(canvas, LINE_COLOUR, ends[0], ends[1], 3 * view.supersample)
    # Chevrons every metre along the line, fixed in the world (they scroll with motion).
    normal = np.array([-direction[1], direction[0]])
    size = 7.0 / view.pixels_per_metre  # m, so the chevrons keep their size on screen
    along_line = float(np.dot(foot - line_point, direction))
    for k in range(math.ceil(along_line - reach), math.floor(along_line + reach) + 1):
        tip = line_point + (k + 0.5) * direction
        arms = np.array([tip - size * (direction + normal), tip,
                         tip - size * (direction - normal)])
        pygame.draw.lines(canvas, LINE_COLOUR, False, view.to_canvas(arms),
                          2 * view.supersample)
    return True


def _draw_polyline(pygame: Any, canvas: Any, view: View, points: np.ndarray,
                   dot_spacing: float) -> bool:
    """The points within view as a polyline, with a dot every ``dot_spacing`` m of points;
    False if none is in view."""
    (half_x, half_y), centre = view.half_extent, view.centre
    visible = (np.abs(points[:, 0] - centre[0]) <= half_x + 1.0) & \
        (np.abs(points[:, 1] - centre[1]) <= half_y + 1.0)
    if not visible.any():
        return False
    keep = visible | np.roll(visible, 1) | np.roll(visible, -1)
    runs = np.split(np.arange(len(points)), np.flatnonzero(np.diff(keep.astype(int))) + 1)
    for run in runs:
        if len(run) >= 2 and keep[run[0]]:
            pygame.draw.lines(canvas, LINE_COLOUR, False, view.to_canvas(points[run]),
                              3 * view.supersample)
    step = max(1, round(dot_spacing / max(np.hypot(*(points[1] - points[0])), 1e-9)))
    for point in view.to_canvas(points[::step][visible[::step]]):
        pygame.draw.circle(canvas, LINE_COLOUR, point, 3 * view.supersample)
    return True


def _draw_pose_marker(pygame: Any, canvas: Any, view: View, marker: PoseMarker) -> bool:
    """A ring of the marker's radius (at least 6 px), a dot, and an arrow 0.4 m long along
    its heading; False if out of view."""
    target = np.array([marker.x, marker.y])
    if np.any(np.abs(target - view.centre) > np.array(view.half_extent) + 0.5):
        return False
    ss = view.supersample
    tip = target + 0.4 * np.array([math.cos(marker.theta), math.sin(marker.theta)])
    points = view.to_canvas(np.array([target, tip]))
    radius = max(marker.radius * view.scale, 6 * ss)
    pygame.draw.circle(canvas, GOAL_COLOUR, points[0], radius, 2 * ss)
    pygame.draw.circle(canvas, GOAL_COLOUR, points[0], 3 * ss)
    pygame.draw.line(canvas, GOAL_COLOUR, points[0], points[1], 3 * ss)
    direction = (points[1] - points[0]) / max(np.linalg.norm(points[1] - points[0]), 1e-9)
    side = np.array([-direction[1], direction[0]])
    head = [points[1], points[1] - 10 * ss * direction + 6 * ss * side,
            points[1] - 10 * ss * direction - 6 * ss * side]
    pygame.draw.polygon(canvas, GOAL_COLOUR, head)
    return True


def draw_trail(pygame: Any, canvas: Any, view: View, trail: Sequence[tuple[float, float]]
               ) -> None:
    """The recent path of Cw (oldest first, m), fading with age; segments far off the view
    are skipped."""
    if len(trail) < 2:
        return
    points = view.to_canvas(np.array(trail))
    width, height = canvas.get_size()
    margin = 0.25 * max(width, height)
    inside = ((points[:, 0] > -margin) & (points[:, 0] < width + margin)
              & (points[:, 1] > -margin) & (points[:, 1] < height + margin))
    age = np.linspace(0.25, 1.0, len(points) - 1)[:, None]  # 1 = newest segment
    colours = np.rint(np.add(BACKGROUND, age * np.subtract(TRAIL_COLOUR, BACKGROUND)))
    colours, points = colours.astype(int).tolist(), points.tolist()
    for i in np.flatnonzero(inside[:-1] | inside[1:]).tolist():
        pygame.draw.line(canvas, colours[i], points[i], points[i + 1], 3 * view.supersample)
