"""The robot seen from above, on the supersampled canvas: shadow, body, both wheels with a
tread pattern that turns with the wheel angles, the axle and Cw.

The robot's frame R has R.x forward and R.y to the left; hub 1 sits at -w R.y, hub 2 at
+w R.y (the post's geometry).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from diffdrive_gym.render.palette import (
    BODY_COLOUR,
    BODY_EDGE,
    BODY_MARK,
    SHADOW_COLOUR,
    TREAD_COLOUR,
    WHEEL_COLOUR,
    blend,
)
from diffdrive_gym.render.view import View

TREAD_STRIPES = 10
"""Tread stripes around each wheel; a stripe at wheel angle a is seen at r sin(a) along R.x."""


def rounded_rectangle(x0: float, x1: float, y0: float, y1: float, radius: float,
                      points_per_corner: int = 6) -> np.ndarray:
    """Outline of the rectangle [x0, x1] x [y0, y1] with rounded corners, (n, 2), CCW."""
    corners = ((x1 - radius, y1 - radius, 0.0), (x0 + radius, y1 - radius, 0.5 * math.pi),
               (x0 + radius, y0 + radius, math.pi), (x1 - radius, y0 + radius, 1.5 * math.pi))
    outline = []
    for cx, cy, start in corners:
        for angle in np.linspace(start, start + 0.5 * math.pi, points_per_corner):
            outline.append((cx + radius * math.cos(angle), cy + radius * math.sin(angle)))
    return np.array(outline)


def body_to_world(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Points (n, 2) in R (R.x forward, R.y left) to N, for pose (x, y, theta)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rotation = np.array([[c, -s], [s, c]])
    return points @ rotation.T + pose[:2]


def draw_robot(pygame: Any, canvas: Any, view: View, pose: np.ndarray,
               wheel_angles: np.ndarray, w: float, r: float, thickness: float) -> None:
    """Shadow, wheels with tread, body, heading marker and the axle centre Cw.

    Args:
        pose: (x, y, theta) of Cw in N, m, m, rad.
        wheel_angles: (phi1, phi2), rad.
        w, r, thickness: half the wheel base, the wheel radius and the wheel's width, m.
    """
    draw, ss = pygame.draw, view.supersample
    inner = max(w - 0.5 * thickness - 0.25 * thickness, 0.5 * w)  # body half-width
    rear, front = -max(0.55 * w, 1.3 * r), max(0.95 * w, 1.3 * r)
    corner = 0.2 * min(front - rear, 2 * inner)
    body = rounded_rectangle(rear, front, -inner, inner, corner)

    def to_canvas(points: np.ndarray) -> np.ndarray:
        return view.to_canvas(body_to_world(points, pose))

    shadow = to_canvas(body) + 2.0 * ss
    draw.polygon(canvas, SHADOW_COLOUR, shadow)
    for side, phi in ((-1.0, wheel_angles[0]), (1.0, wheel_angles[1])):
        _draw_wheel(pygame, canvas, to_canvas, ss, side * w, r, thickness, float(phi))
    outline = to_canvas(body)
    draw.polygon(canvas, BODY_COLOUR, outline)
    draw.polygon(canvas, BODY_EDGE, outline, ss)
    # Axle (hub to hub) and Cw, as on a drawing; a chevron marks the heading.
    hubs = to_canvas(np.array([(0.0, -w), (0.0, w)]))
    draw.line(canvas, blend(BODY_COLOUR, BODY_MARK, 0.35), hubs[0], hubs[1], ss)
    arrow = np.array([(front - 0.12 * w, 0.0), (front - 0.42 * w, 0.3 * inner),
                      (front - 0.34 * w, 0.0), (front - 0.42 * w, -0.3 * inner)])
    draw.polygon(canvas, BODY_MARK, to_canvas(arrow))
    cw = to_canvas(np.zeros((1, 2)))[0]
    draw.circle(canvas, BODY_MARK, cw, 3.5 * ss)
    draw.circle(canvas, BODY_COLOUR, cw, 1.5 * ss)


def _draw_wheel(pygame: Any, canvas: Any, to_canvas: Callable[[np.ndarray], np.ndarray],
                ss: int, hub_y: float, r: float, thickness: float, phi: float) -> None:
    """A wheel seen from above, 2r long; tread stripes at r sin(phi + 2 pi k / n).

    A stripe at angle a from the top of the wheel is on the visible upper half when
    cos(a) > 0; it is drawn brighter the more it faces the viewer. Positive phi (about
    R.y) moves the top of the wheel forward, so the stripes run towards +R.x.
    """
    y0, y1 = hub_y - 0.5 * thickness, hub_y + 0.5 * thickness
    tyre = to_canvas(rounded_rectangle(-r, r, y0, y1, 0.25 * min(r, thickness), 3))
    pygame.draw.polygon(canvas, WHEEL_COLOUR, tyre)
    inset = 0.12 * thickness
    for k in range(TREAD_STRIPES):
        angle = phi + 2.0 * math.pi * k / TREAD_STRIPES
        facing = math.cos(angle)
        if facing <= 0.05:
            continue
        x = 0.92 * r * math.sin(angle)
        ends = to_canvas(np.array([(x, y0 + inset), (x, y1 - inset)]))
        pygame.draw.line(canvas, blend(WHEEL_COLOUR, TREAD_COLOUR, facing), ends[0], ends[1],
                         max(1, round(1.2 * ss)))
