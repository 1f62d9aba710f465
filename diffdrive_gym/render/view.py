"""Where a frame looks: world points (the post's frame N, m) to canvas pixels."""

from __future__ import annotations

import dataclasses

import numpy as np


@dataclasses.dataclass(frozen=True)
class View:
    """A top-down view centred on a point of N, drawn on a supersampled canvas.

    Attributes:
        centre: the world point at the middle of the frame, m, float64 (2,).
        width, height: the frame's size, pixels.
        pixels_per_metre: frame pixels per metre.
        supersample: canvas pixels per frame pixel (the canvas is scaled down at the end).
    """

    centre: np.ndarray
    width: int
    height: int
    pixels_per_metre: float
    supersample: int

    @property
    def scale(self) -> float:
        """Canvas pixels per metre."""
        return self.pixels_per_metre * self.supersample

    @property
    def half_extent(self) -> tuple[float, float]:
        """Half the view's width and height, m."""
        return (0.5 * self.width / self.pixels_per_metre,
                0.5 * self.height / self.pixels_per_metre)

    def to_canvas(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 2), m, to canvas pixels (n, 2): the centre at mid-canvas, y up."""
        offset = (np.asarray(points, dtype=np.float64) - self.centre) * self.scale
        return np.column_stack((0.5 * self.width * self.supersample + offset[:, 0],
                                0.5 * self.height * self.supersample - offset[:, 1]))
