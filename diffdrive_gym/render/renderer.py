"""Top-down pictures of the robot: frames (``"rgb_array"``) and a window (``"human"``).

The view follows the robot. It shows the shapes the task asks for (a line to follow, a
path, a goal pose: :mod:`diffdrive_gym.engine.shapes`), the body, both wheels (with a
tread pattern that turns with the wheel angles), the recent path of the wheel-base centre
Cw, a light metre grid, a 1 m scale bar, the world axes and a small readout of what the
task reports (e.g. the cross-track error and speed).

World coordinates are the post's frame N in metres: N.x points right on the screen, N.y up.
The drawing is split by what is drawn: :mod:`~diffdrive_gym.render.world` (grid, shapes,
trail), :mod:`~diffdrive_gym.render.robot`, :mod:`~diffdrive_gym.render.overlay` (readout,
scale bar, axes, pointers), with the colours in :mod:`~diffdrive_gym.render.palette`.

pygame is imported lazily (``pip install "diffdrive-gym[render]"``). ``"rgb_array"`` mode
never touches ``pygame.display``, so it works on a machine without a display and with
``SDL_VIDEODRIVER`` unset. The code uses only API common to pygame and pygame-ce.

>>> renderer = Renderer("rgb_array", render_fps=20)              # doctest: +SKIP
>>> frame = renderer.draw((0, 0, 0), (0, 0), [DirectedLine((0, 0), 0.0)])  # doctest: +SKIP
>>> frame.shape, frame.dtype                                        # doctest: +SKIP
((400, 600, 3), dtype('uint8'))
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from diffdrive_gym.engine.shapes import Reading, Shape
from diffdrive_gym.render.overlay import Overlay
from diffdrive_gym.render.palette import BACKGROUND
from diffdrive_gym.render.robot import draw_robot
from diffdrive_gym.render.view import View
from diffdrive_gym.render.window import Window, bounded_positive, import_pygame
from diffdrive_gym.render.world import DRAWABLE_SHAPES, draw_grid, draw_shape, draw_trail
from diffdrive_gym.validation import positive_integer

__all__ = ["RENDER_MODES", "Renderer"]

RENDER_MODES: tuple[str, ...] = ("rgb_array", "human")

_PIXELS_PER_METRE_MAX = 10_000.0


def _number(name: str, value: Any) -> float:
    """``value`` as a float (non-finite allowed: the readout shows "n/a")."""
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None


def _vector(name: str, value: Any, size: int) -> np.ndarray:
    """``value`` as float64 (size,); non-finite entries are allowed (a diverged state)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} real numbers, got {value!r}") from None
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {array.shape}")
    return array


def _format(value: float, spec: str, unit: str) -> str:
    return f"{value:{spec}} {unit}" if math.isfinite(value) else "n/a"


class Renderer:
    """Top-down view that follows the robot: the task's shapes, body, both wheels, recent
    trail, readout.

    Args:
        render_mode: ``"rgb_array"`` (``draw`` returns frames; no display needed) or
            ``"human"`` (``draw`` shows a pygame window, at most ``render_fps`` frames/s).
        render_fps: frames per second of the window (and of videos made from the frames).
        width, height: frame size in pixels, integers >= 64 (keep them even for video codecs).
        pixels_per_metre: zoom, > 0. The default shows 7.5 m x 5 m around the robot.
        trail_length: how many past positions of Cw to draw (one per ``draw``), >= 0.
        supersample: draw at this many times the resolution and scale down (anti-aliasing),
            integer in 1..4.

    Raises:
        ValueError: an unknown ``render_mode`` or an argument out of range.
        gymnasium.error.DependencyNotInstalled: pygame is missing.
    """

    def __init__(self, render_mode: str, render_fps: float, width: int = 600, height: int = 400,
                 pixels_per_metre: float = 80.0, trail_length: int = 400, *,
                 supersample: int = 2) -> None:
        if render_mode not in RENDER_MODES:
            raise ValueError(f"render_mode must be one of {list(RENDER_MODES)}, "
                             f"got {render_mode!r}")
        self.render_mode = render_mode
        self.render_fps = bounded_positive("render_fps", render_fps)
        self.width = positive_integer("width", width, 64)
        self.height = positive_integer("height", height, 64)
        self.pixels_per_metre = bounded_positive("pixels_per_metre", pixels_per_metre,
                                                 _PIXELS_PER_METRE_MAX)
        self.trail_length = positive_integer("trail_length", trail_length, 0)
        self.supersample = positive_integer("supersample", supersample, 1)
        if self.supersample > 4:
            raise ValueError(f"supersample must be an integer in 1..4, got {supersample!r}")
        self._trail: collections.deque[tuple[float, float]] = collections.deque(
            maxlen=self.trail_length)
        self._pygame = import_pygame()
        size = (self.width * self.supersample, self.height * self.supersample)
        self._canvas = self._pygame.Surface(size, 0, 32)
        self._overlay = Overlay(self._pygame)
        self._window = Window(self.render_fps) if render_mode == "human" else None

    @property
    def trail(self) -> np.ndarray:
        """The remembered positions of Cw, oldest first, m, float64 (n, 2)."""
        return np.array(self._trail, dtype=np.float64).reshape(-1, 2)

    @property
    def has_text(self) -> bool:
        """Whether a font could be loaded (without one the readout is left out)."""
        return self._overlay.has_text

    def reset(self) -> None:
        """Forget the trail (call at the start of an episode)."""
        self._trail.clear()

    def draw(self, pose: Sequence[float] | np.ndarray, wheel_angles: Sequence[float] | np.ndarray,
             shapes: Sequence[Shape] = (), half_width: float = 0.6, wheel_radius: float = 0.15,
             readout: Sequence[Reading] = (), time: float | None = None,
             title: str | None = None, *, wheel_thickness: float | None = None
             ) -> np.ndarray | None:
        """Draw one frame centred on the robot and add its position to the trail.

        Args:
            pose: (x, y, theta) of Cw in N, m, m, rad.
            wheel_angles: (phi1, phi2), rad, the wheels' rotations about R.y.
            shapes: what the task asks to draw (``diffdrive_gym.engine.shapes``): a
                directed line, a polyline, a pose marker; a line or a marker out of view
                gets an arrow at the frame's edge pointing to it.
            half_width: w, m, > 0 (hubs at -w R.y and +w R.y).
            wheel_radius: r, m, > 0 (the wheels are drawn 2r long).
            readout: rows of the readout panel (``Reading``: label, value, format, unit).
            time: s (optional), the readout's first row.
            title: optional first line of the readout (e.g. "env 3").
            wheel_thickness: m, > 0, default min(r, w/2).

        A non-finite pose or wheel angle (a diverged simulation) is not an error: the frame
        then shows the last position without the robot and says "state not finite". With
        no readout, no time, no title and a finite state there is no panel.

        Returns:
            ``"rgb_array"``: the frame, uint8 (height, width, 3). ``"human"``: None.
        """
        pose = _vector("pose", pose, 3)
        wheel_angles = _vector("wheel_angles", wheel_angles, 2)
        shapes = tuple(shapes)
        for shape in shapes:
            if not isinstance(shape, DRAWABLE_SHAPES):
                raise ValueError(f"shapes must be DirectedLine, Polyline or PoseMarker, got "
                                 f"{shape!r}")
        half_width = bounded_positive("half_width", half_width)
        wheel_radius = bounded_positive("wheel_radius", wheel_radius)
        if wheel_thickness is None:
            wheel_thickness = min(wheel_radius, 0.5 * half_width)
        wheel_thickness = bounded_positive("wheel_thickness", wheel_thickness)
        rows = [("time", _format(_number("time", time), ".2f", "s"))] if time is not None else []
        for reading in readout:
            value = _number(reading.label, reading.value)
            rows.append((reading.label, _format(value, reading.spec, reading.unit)))

        state_finite = bool(np.all(np.isfinite(pose)) and np.all(np.isfinite(wheel_angles)))
        if state_finite and self.trail_length > 0:
            self._trail.append((float(pose[0]), float(pose[1])))
        if self._window is not None and self._window.closed_by_user:
            return None
        if state_finite:
            centre = pose[:2].copy()
        elif self._trail:
            centre = np.array(self._trail[-1])
        else:
            centre = shapes[0].anchor if shapes else np.zeros(2)
        view = View(centre, self.width, self.height, self.pixels_per_metre, self.supersample)

        pygame, canvas = self._pygame, self._canvas
        canvas.fill(BACKGROUND)
        draw_grid(pygame, canvas, view)
        hidden = [shape for shape in shapes if not draw_shape(pygame, canvas, view, shape)]
        draw_trail(pygame, canvas, view, self._trail)
        if state_finite:
            draw_robot(pygame, canvas, view, pose, wheel_angles, half_width, wheel_radius,
                       wheel_thickness)
        frame = (canvas.copy() if self.supersample == 1 else
                 pygame.transform.smoothscale(canvas, (self.width, self.height)))
        for shape in hidden:
            self._overlay.draw_pointer(frame, view, shape)
        self._overlay.draw_scale_bar(frame, view)
        self._overlay.draw_axes(frame, view)
        self._overlay.draw_readout(frame, title, rows,
                                   None if state_finite else "state not finite")

        if self._window is not None:
            self._window.show_surface(frame)
            return None
        pixels = np.frombuffer(pygame.image.tobytes(frame, "RGB"), dtype=np.uint8)
        return pixels.reshape(self.height, self.width, 3).copy()

    def close(self) -> None:
        """Close the window, if one was opened (safe to call twice)."""
        if self._window is not None:
            self._window.close()
