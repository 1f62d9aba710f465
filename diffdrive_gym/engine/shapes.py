"""What a task asks the renderer to draw: plain shapes in world coordinates (m, rad).

A task's ``shapes(geometry)`` returns a tuple of these for its reference or goal; the
renderer (:mod:`diffdrive_gym.render.renderer`) draws each kind and knows no task.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


def _finite(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a finite number, got {value!r}") from None
    if not math.isfinite(number):
        raise ValueError(f"{name} must be a finite number, got {value!r}")
    return number


def _point(name: str, value: object) -> tuple[float, float]:
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be 2 finite numbers, got {value!r}") from None
    if array.shape != (2,) or not np.all(np.isfinite(array)):
        raise ValueError(f"{name} must be 2 finite numbers, got {value!r}")
    return float(array[0]), float(array[1])


@dataclasses.dataclass(frozen=True)
class DirectedLine:
    """An infinite straight line through ``point`` (m) along ``heading`` (rad), drawn with
    chevrons pointing along it; off view, an arrow at the frame's edge points to it,
    labelled ``label`` and the distance."""

    point: tuple[float, float]
    heading: float
    label: str = "line"

    def __post_init__(self) -> None:
        object.__setattr__(self, "point", _point("DirectedLine.point", self.point))
        object.__setattr__(self, "heading", _finite("DirectedLine.heading", self.heading))

    @property
    def anchor(self) -> np.ndarray:
        return np.array(self.point)


@dataclasses.dataclass(frozen=True, eq=False)
class Polyline:
    """Points (n >= 2, 2) m joined in order, with a dot every ``dot_spacing`` m of points."""

    points: np.ndarray
    dot_spacing: float = 2.0

    def __post_init__(self) -> None:
        points = np.asarray(self.points, dtype=np.float64)
        if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2 \
                or not np.all(np.isfinite(points)):
            raise ValueError("Polyline.points must be (n >= 2, 2) finite numbers, got shape "
                             f"{points.shape}")
        object.__setattr__(self, "points", points)
        spacing = _finite("Polyline.dot_spacing", self.dot_spacing)
        if spacing <= 0:
            raise ValueError(f"Polyline.dot_spacing must be > 0, got {self.dot_spacing!r}")
        object.__setattr__(self, "dot_spacing", spacing)

    @property
    def anchor(self) -> np.ndarray:
        return self.points[0].copy()


@dataclasses.dataclass(frozen=True)
class PoseMarker:
    """A target pose: a circle of ``radius`` m around (x, y) and an arrow along ``theta``
    (rad); off view, an arrow at the frame's edge points to it, labelled ``label``."""

    x: float
    y: float
    theta: float
    radius: float = 0.05
    label: str = "goal"

    def __post_init__(self) -> None:
        for name in ("x", "y", "theta", "radius"):
            object.__setattr__(self, name, _finite(f"PoseMarker.{name}", getattr(self, name)))
        if self.radius <= 0:
            raise ValueError(f"PoseMarker.radius must be > 0, got {self.radius!r}")

    @property
    def anchor(self) -> np.ndarray:
        return np.array([self.x, self.y])


Shape = DirectedLine | Polyline | PoseMarker
"""Every kind of shape the renderer draws."""


@dataclasses.dataclass(frozen=True)
class Reading:
    """One row of a frame's readout: ``label``, ``value`` printed with ``spec`` and
    ``unit`` (a non-finite value prints "n/a")."""

    label: str
    value: float
    spec: str = ".3f"
    unit: str = ""
