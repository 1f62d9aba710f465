"""Top-down pictures of the robot: frames (``"rgb_array"``) and a window (``"human"``).

The view follows the robot. It shows the shapes the task asks for (a line to follow, a
path, a goal pose: :mod:`diffdrive_gym.engine.shapes`), the body, both wheels (with a
tread pattern that turns with the wheel angles), the recent path of the wheel-base centre
Cw, a light metre grid, a 1 m scale bar, the world axes and a small readout of what the
task reports (e.g. the cross-track error and speed).

World coordinates are the post's frame N in metres: N.x points right on the screen, N.y up.
The robot's frame R has R.x forward and R.y to the left; hub 1 sits at -w R.y, hub 2 at +w R.y.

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
import os
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

from diffdrive_gym.engine.shapes import DirectedLine, Polyline, PoseMarker, Reading, Shape

RENDER_MODES: tuple[str, ...] = ("rgb_array", "human")

# Palette (RGB). Public so tests and callers can find things in a frame.
BACKGROUND = (247, 248, 250)
GRID_COLOUR = (226, 230, 236)
LINE_COLOUR = (234, 118, 24)
GOAL_COLOUR = (22, 163, 74)
TRAIL_COLOUR = (37, 99, 235)
BODY_COLOUR = (51, 65, 85)
BODY_EDGE = (15, 23, 42)
BODY_MARK = (226, 232, 240)
SHADOW_COLOUR = (222, 226, 232)
WHEEL_COLOUR = (28, 28, 32)
TREAD_COLOUR = (190, 190, 198)
TEXT_COLOUR = (15, 23, 42)
TEXT_MUTED = (100, 116, 139)
WARNING_COLOUR = (220, 38, 38)
PANEL_COLOUR = (255, 255, 255, 230)
PANEL_EDGE = (214, 219, 226)

TREAD_STRIPES = 10
"""Tread stripes around each wheel; a stripe at wheel angle a is seen at r sin(a) along R.x."""

_PIXELS_PER_METRE_MAX = 10_000.0


def _import_pygame() -> Any:
    """pygame (or pygame-ce, which installs as ``pygame``), or a clear install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as error:
        raise DependencyNotInstalled(
            'pygame is not installed; rendering needs it: pip install "diffdrive-gym[render]"'
        ) from error
    return pygame


# ---------------------------------------------------------------------------- validation


def _number(name: str, value: Any) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{name} must be a real number, got {value!r}")
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None


def _finite(name: str, value: Any) -> float:
    number = _number(name, value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return number


def _positive(name: str, value: Any, upper: float = math.inf) -> float:
    number = _finite(name, value)
    if not 0.0 < number <= upper:
        bound = "" if math.isinf(upper) else f" and <= {upper:g}"
        raise ValueError(f"{name} must be > 0{bound}, got {value!r}")
    return number


def _integer(name: str, value: Any, lower: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < lower:
        raise ValueError(f"{name} must be an integer >= {lower}, got {value!r}")
    return int(value)


def _vector(name: str, value: Any, size: int) -> np.ndarray:
    """``value`` as float64 (size,); non-finite entries are allowed (checked by the caller)."""
    try:
        array = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be {size} real numbers, got {value!r}") from None
    if array.shape != (size,):
        raise ValueError(f"{name} must have shape ({size},), got shape {array.shape}")
    return array


def _format(value: float | None, spec: str, unit: str) -> str:
    if value is None or not math.isfinite(value):
        return "n/a"
    return f"{value:{spec}} {unit}"


def _blend(colour_a: Sequence[int], colour_b: Sequence[int], weight: float) -> tuple[int, ...]:
    """(1 - weight) a + weight b, per channel."""
    return tuple(round(a + (b - a) * weight) for a, b in zip(colour_a, colour_b, strict=True))


# ------------------------------------------------------------------------------- geometry


def _rounded_rectangle(x0: float, x1: float, y0: float, y1: float, radius: float,
                       points_per_corner: int = 6) -> np.ndarray:
    """Outline of the rectangle [x0, x1] x [y0, y1] with rounded corners, (n, 2), CCW."""
    corners = ((x1 - radius, y1 - radius, 0.0), (x0 + radius, y1 - radius, 0.5 * math.pi),
               (x0 + radius, y0 + radius, math.pi), (x1 - radius, y0 + radius, 1.5 * math.pi))
    outline = []
    for cx, cy, start in corners:
        for angle in np.linspace(start, start + 0.5 * math.pi, points_per_corner):
            outline.append((cx + radius * math.cos(angle), cy + radius * math.sin(angle)))
    return np.array(outline)


def _rectangle(x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    return np.array([(x0, y0), (x1, y0), (x1, y1), (x0, y1)])


def _body_to_world(points: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """Points (n, 2) in R (R.x forward, R.y left) to N, for pose (x, y, theta)."""
    c, s = math.cos(pose[2]), math.sin(pose[2])
    rotation = np.array([[c, -s], [s, c]])
    return points @ rotation.T + pose[:2]


# --------------------------------------------------------------------------------- window


class Window:
    """A pygame window showing frames at a fixed rate (``"human"`` rendering).

    Opens on the first :meth:`show`, sized to that frame. Closing the window (the window
    manager's close button) closes the display; later calls to :meth:`show` do nothing and
    return False. pygame has one display per process, so use one Window at a time.

    Args:
        render_fps: frames per second; :meth:`show` ticks a pygame Clock at this rate.
        caption: the window title.
    """

    def __init__(self, render_fps: float, caption: str = "diffdrive-gym") -> None:
        self.render_fps = _positive("render_fps", render_fps)
        self.caption = str(caption)
        self._pygame = _import_pygame()
        self._screen = None
        self._clock = None
        self.closed_by_user = False

    @property
    def is_open(self) -> bool:
        """True while the window is on screen."""
        return self._screen is not None

    def show(self, frame: np.ndarray) -> bool:
        """Show an RGB frame, uint8 (H, W, 3); False if the user has closed the window."""
        frame = np.asarray(frame)
        if frame.ndim != 3 or frame.shape[2] != 3 or frame.dtype != np.uint8:
            raise ValueError(f"frame must be uint8 (H, W, 3), got {frame.dtype} {frame.shape}")
        surface = self._pygame.surfarray.make_surface(np.ascontiguousarray(frame.swapaxes(0, 1)))
        return self.show_surface(surface)

    def show_surface(self, surface: Any) -> bool:
        """Show a pygame Surface; False if the user has closed the window."""
        pygame = self._pygame
        if self.closed_by_user:
            return False
        if self._screen is None or self._screen.get_size() != surface.get_size():
            pygame.display.init()
            pygame.display.set_caption(self.caption)
            self._screen = pygame.display.set_mode(surface.get_size())
            self._clock = pygame.time.Clock()
        for event in pygame.event.get():
            if event.type == pygame.QUIT:
                self.closed_by_user = True
                self.close()
                return False
        self._screen.blit(surface, (0, 0))
        pygame.display.flip()
        self._clock.tick(self.render_fps)
        return True

    def close(self) -> None:
        """Close the window and pygame's display (safe to call twice)."""
        if self._screen is not None:
            self._pygame.display.quit()
            self._screen = None
            self._clock = None


# ------------------------------------------------------------------------------- renderer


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
        self.render_fps = _positive("render_fps", render_fps)
        self.width = _integer("width", width, 64)
        self.height = _integer("height", height, 64)
        self.pixels_per_metre = _positive("pixels_per_metre", pixels_per_metre,
                                          _PIXELS_PER_METRE_MAX)
        self.trail_length = _integer("trail_length", trail_length, 0)
        self.supersample = _integer("supersample", supersample, 1)
        if self.supersample > 4:
            raise ValueError(f"supersample must be an integer in 1..4, got {supersample!r}")
        self._trail: collections.deque[tuple[float, float]] = collections.deque(
            maxlen=self.trail_length)
        self._pygame = _import_pygame()
        size = (self.width * self.supersample, self.height * self.supersample)
        self._canvas = self._pygame.Surface(size, 0, 32)
        self._fonts = self._load_fonts()
        self._window = Window(self.render_fps) if render_mode == "human" else None

    # ---------------------------------------------------------------------- public API

    @property
    def trail(self) -> np.ndarray:
        """The remembered positions of Cw, oldest first, m, float64 (n, 2)."""
        return np.array(self._trail, dtype=np.float64).reshape(-1, 2)

    @property
    def has_text(self) -> bool:
        """Whether a font could be loaded (without one the readout is left out)."""
        return self._fonts is not None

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
        then shows the last position without the robot and says "state not finite".

        Returns:
            ``"rgb_array"``: the frame, uint8 (height, width, 3). ``"human"``: None.
        """
        pose = _vector("pose", pose, 3)
        wheel_angles = _vector("wheel_angles", wheel_angles, 2)
        shapes = tuple(shapes)
        for shape in shapes:
            if not isinstance(shape, (DirectedLine, Polyline, PoseMarker)):
                raise ValueError(f"shapes must be DirectedLine, Polyline or PoseMarker, got "
                                 f"{shape!r}")
        half_width = _positive("half_width", half_width)
        wheel_radius = _positive("wheel_radius", wheel_radius)
        if wheel_thickness is None:
            wheel_thickness = min(wheel_radius, 0.5 * half_width)
        wheel_thickness = _positive("wheel_thickness", wheel_thickness)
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

        canvas = self._canvas
        canvas.fill(BACKGROUND)
        self._draw_grid(canvas, centre)
        hidden = [shape for shape in shapes if not self._draw_shape(canvas, centre, shape)]
        self._draw_trail(canvas, centre)
        if state_finite:
            self._draw_robot(canvas, centre, pose, wheel_angles, half_width, wheel_radius,
                             wheel_thickness)
        frame = self._downsample(canvas)
        for shape in hidden:
            self._draw_pointer(frame, centre, shape)
        self._draw_scale_bar(frame)
        self._draw_axes(frame)
        self._draw_readout(frame, title, rows, None if state_finite else "state not finite")

        if self._window is not None:
            self._window.show_surface(frame)
            return None
        pixels = np.frombuffer(self._pygame.image.tobytes(frame, "RGB"), dtype=np.uint8)
        return pixels.reshape(self.height, self.width, 3).copy()

    def close(self) -> None:
        """Close the window, if one was opened (safe to call twice)."""
        if self._window is not None:
            self._window.close()

    # ------------------------------------------------------------------ drawing helpers

    @property
    def _scale(self) -> float:
        """Canvas pixels per metre."""
        return self.pixels_per_metre * self.supersample

    def _to_canvas(self, points: np.ndarray, centre: np.ndarray) -> np.ndarray:
        """World points (n, 2), m, to canvas pixels (n, 2): the centre at mid-canvas, y up."""
        width, height = self._canvas.get_size()
        offset = (np.asarray(points, dtype=np.float64) - centre) * self._scale
        return np.column_stack((0.5 * width + offset[:, 0], 0.5 * height - offset[:, 1]))

    def _half_view(self) -> tuple[float, float]:
        """Half the view's width and height, m."""
        return (0.5 * self.width / self.pixels_per_metre,
                0.5 * self.height / self.pixels_per_metre)

    def _draw_grid(self, canvas: Any, centre: np.ndarray) -> None:
        """Lines at every whole metre of N.x and N.y; they scroll as the robot moves."""
        draw, (half_x, half_y) = self._pygame.draw, self._half_view()
        width, height = canvas.get_size()
        thickness = self.supersample
        for gx in range(math.ceil(centre[0] - half_x), math.floor(centre[0] + half_x) + 1):
            px = self._to_canvas(np.array([[gx, centre[1]]]), centre)[0, 0]
            draw.line(canvas, GRID_COLOUR, (px, 0), (px, height), thickness)
        for gy in range(math.ceil(centre[1] - half_y), math.floor(centre[1] + half_y) + 1):
            py = self._to_canvas(np.array([[centre[0], gy]]), centre)[0, 1]
            draw.line(canvas, GRID_COLOUR, (0, py), (width, py), thickness)

    def _line_geometry(self, centre: np.ndarray, line_point: np.ndarray,
                       line_heading: float) -> tuple[np.ndarray, np.ndarray, float, float]:
        """(foot of the perpendicular from the centre, unit direction, distance, reach), m."""
        direction = np.array([math.cos(line_heading), math.sin(line_heading)])
        along = float(np.dot(centre - line_point, direction))
        foot = line_point + along * direction
        reach = math.hypot(*self._half_view()) + 1.0
        return foot, direction, float(np.linalg.norm(centre - foot)), reach

    def _draw_line(self, canvas: Any, centre: np.ndarray, line_point: np.ndarray,
                   line_heading: float) -> bool:
        """The infinite line with chevrons pointing along its heading; False if off view."""
        pygame = self._pygame
        foot, direction, distance, reach = self._line_geometry(centre, line_point, line_heading)
        if distance > reach:
            return False
        ends = self._to_canvas(np.array([foot - reach * direction, foot + reach * direction]),
                               centre)
        clipped = canvas.get_rect().clipline(tuple(ends[0]), tuple(ends[1]))
        if not clipped:
            return False
        pygame.draw.line(canvas, LINE_COLOUR, ends[0], ends[1], 3 * self.supersample)
        # Chevrons every metre along the line, fixed in the world (they scroll with motion).
        normal = np.array([-direction[1], direction[0]])
        size = 7.0 / self.pixels_per_metre  # m, so the chevrons keep their size on screen
        along_line = float(np.dot(foot - line_point, direction))
        for k in range(math.ceil(along_line - reach), math.floor(along_line + reach) + 1):
            tip = line_point + (k + 0.5) * direction
            arms = np.array([tip - size * (direction + normal), tip, tip - size * (direction
                                                                                    - normal)])
            pygame.draw.lines(canvas, LINE_COLOUR, False, self._to_canvas(arms, centre),
                              2 * self.supersample)
        return True

    def _draw_path(self, canvas: Any, centre: np.ndarray, points: np.ndarray,
                   dot_spacing: float) -> bool:
        """The points within view as a polyline, with a dot every ``dot_spacing`` m of
        points; False if none is in view."""
        half_x, half_y = self._half_view()
        visible = (np.abs(points[:, 0] - centre[0]) <= half_x + 1.0) & \
            (np.abs(points[:, 1] - centre[1]) <= half_y + 1.0)
        if not visible.any():
            return False
        keep = visible | np.roll(visible, 1) | np.roll(visible, -1)
        runs = np.split(np.arange(len(points)), np.flatnonzero(np.diff(keep.astype(int))) + 1)
        for run in runs:
            if len(run) >= 2 and keep[run[0]]:
                self._pygame.draw.lines(canvas, LINE_COLOUR, False,
                                        self._to_canvas(points[run], centre),
                                        3 * self.supersample)
        step = max(1, round(dot_spacing / max(np.hypot(*(points[1] - points[0])), 1e-9)))
        for point in self._to_canvas(points[::step][visible[::step]], centre):
            self._pygame.draw.circle(canvas, LINE_COLOUR, point, 3 * self.supersample)
        return True

    def _draw_trail(self, canvas: Any, centre: np.ndarray) -> None:
        """The recent path of Cw, fading with age; segments far off the view are skipped."""
        if len(self._trail) < 2:
            return
        points = self._to_canvas(np.array(self._trail), centre)
        width, height = canvas.get_size()
        margin = 0.25 * max(width, height)
        inside = ((points[:, 0] > -margin) & (points[:, 0] < width + margin)
                  & (points[:, 1] > -margin) & (points[:, 1] < height + margin))
        age = np.linspace(0.25, 1.0, len(points) - 1)[:, None]  # 1 = newest segment
        colours = np.rint(np.add(BACKGROUND, age * np.subtract(TRAIL_COLOUR, BACKGROUND)))
        colours, points = colours.astype(int).tolist(), points.tolist()
        for i in np.flatnonzero(inside[:-1] | inside[1:]).tolist():
            self._pygame.draw.line(canvas, colours[i], points[i], points[i + 1],
                                   3 * self.supersample)

    def _draw_robot(self, canvas: Any, centre: np.ndarray, pose: np.ndarray,
                    wheel_angles: np.ndarray, w: float, r: float, thickness: float) -> None:
        """Shadow, wheels with tread, body, heading marker and the axle centre Cw."""
        draw, ss = self._pygame.draw, self.supersample
        inner = max(w - 0.5 * thickness - 0.25 * thickness, 0.5 * w)  # body half-width
        rear, front = -max(0.55 * w, 1.3 * r), max(0.95 * w, 1.3 * r)
        corner = 0.2 * min(front - rear, 2 * inner)
        body = _rounded_rectangle(rear, front, -inner, inner, corner)

        def to_canvas(points: np.ndarray) -> np.ndarray:
            return self._to_canvas(_body_to_world(points, pose), centre)

        shadow = to_canvas(body) + 2.0 * ss
        draw.polygon(canvas, SHADOW_COLOUR, shadow)
        for side, phi in ((-1.0, wheel_angles[0]), (1.0, wheel_angles[1])):
            self._draw_wheel(canvas, to_canvas, side * w, r, thickness, float(phi))
        outline = to_canvas(body)
        draw.polygon(canvas, BODY_COLOUR, outline)
        draw.polygon(canvas, BODY_EDGE, outline, ss)
        # Axle (hub to hub) and Cw, as on a drawing; a chevron marks the heading.
        hubs = to_canvas(np.array([(0.0, -w), (0.0, w)]))
        draw.line(canvas, _blend(BODY_COLOUR, BODY_MARK, 0.35), hubs[0], hubs[1], ss)
        arrow = np.array([(front - 0.12 * w, 0.0), (front - 0.42 * w, 0.3 * inner),
                          (front - 0.34 * w, 0.0), (front - 0.42 * w, -0.3 * inner)])
        draw.polygon(canvas, BODY_MARK, to_canvas(arrow))
        cw = to_canvas(np.zeros((1, 2)))[0]
        draw.circle(canvas, BODY_MARK, cw, 3.5 * ss)
        draw.circle(canvas, BODY_COLOUR, cw, 1.5 * ss)

    def _draw_wheel(self, canvas: Any, to_canvas: Any, hub_y: float, r: float,
                    thickness: float, phi: float) -> None:
        """A wheel seen from above, 2r long; tread stripes at r sin(phi + 2 pi k / n).

        A stripe at angle a from the top of the wheel is on the visible upper half when
        cos(a) > 0; it is drawn brighter the more it faces the viewer. Positive phi (about
        R.y) moves the top of the wheel forward, so the stripes run towards +R.x.
        """
        draw, ss = self._pygame.draw, self.supersample
        y0, y1 = hub_y - 0.5 * thickness, hub_y + 0.5 * thickness
        tyre = to_canvas(_rounded_rectangle(-r, r, y0, y1, 0.25 * min(r, thickness), 3))
        draw.polygon(canvas, WHEEL_COLOUR, tyre)
        inset = 0.12 * thickness
        for k in range(TREAD_STRIPES):
            angle = phi + 2.0 * math.pi * k / TREAD_STRIPES
            facing = math.cos(angle)
            if facing <= 0.05:
                continue
            x = 0.92 * r * math.sin(angle)
            ends = to_canvas(np.array([(x, y0 + inset), (x, y1 - inset)]))
            draw.line(canvas, _blend(WHEEL_COLOUR, TREAD_COLOUR, facing), ends[0], ends[1],
                      max(1, round(1.2 * ss)))

    def _downsample(self, canvas: Any) -> Any:
        """The canvas at the frame's size (smooth scaling = anti-aliasing)."""
        if self.supersample == 1:
            return canvas.copy()
        return self._pygame.transform.smoothscale(canvas, (self.width, self.height))

    # --------------------------------------------------------------- overlay (frame size)

    def _load_fonts(self) -> dict[str, Any] | None:
        """pygame's default font in two sizes, or None where fonts are unavailable."""
        try:
            font = self._pygame.font
            font.init()
            return {"text": font.Font(None, 19), "title": font.Font(None, 21)}
        except Exception:  # noqa: BLE001 - any font failure only costs the readout text
            return None

    def _text(self, frame: Any, text: str, position: tuple[float, float], colour: Sequence[int],
              style: str = "text", anchor: str = "topleft") -> tuple[int, int]:
        """Blit text; returns its (width, height) in pixels, (0, 0) without fonts."""
        if self._fonts is None:
            return (0, 0)
        try:
            image = self._fonts[style].render(text, True, colour)
        except Exception:  # noqa: BLE001 - never let text break a frame
            return (0, 0)
        rect = image.get_rect(**{anchor: (round(position[0]), round(position[1]))})
        frame.blit(image, rect)
        return image.get_size()

    def _draw_readout(self, frame: Any, title: str | None, rows: list[tuple[str, str]],
                      warning: str | None) -> None:
        """A translucent panel in the top-left corner: title, label/value rows, warning."""
        if self._fonts is None:
            return
        pygame, fonts = self._pygame, self._fonts
        pad, gap, left, top = 9, 18, 10, 10
        line = fonts["text"].get_linesize() + 2
        label_width = max(fonts["text"].size(label)[0] for label, _ in rows)
        value_width = max(fonts["text"].size(value)[0] for _, value in rows)
        headings = [(text, style) for text, style in ((title, "title"), (warning, "text"))
                    if text]
        width = max([label_width + gap + value_width]
                    + [fonts[style].size(str(text))[0] for text, style in headings]) + 2 * pad
        height = (len(rows) + len(headings)) * line + 2 * pad - 2
        panel = pygame.Surface((width, height), pygame.SRCALPHA)
        pygame.draw.rect(panel, PANEL_COLOUR, panel.get_rect(), border_radius=6)
        pygame.draw.rect(panel, PANEL_EDGE, panel.get_rect(), 1, border_radius=6)
        frame.blit(panel, (left, top))
        y = top + pad
        if title:
            self._text(frame, str(title), (left + pad, y), TEXT_COLOUR, "title")
            y += line
        for label, value in rows:
            self._text(frame, label, (left + pad, y), TEXT_MUTED)
            self._text(frame, value, (left + width - pad, y), TEXT_COLOUR, anchor="topright")
            y += line
        if warning:
            self._text(frame, warning, (left + pad, y), WARNING_COLOUR)

    def _draw_scale_bar(self, frame: Any) -> None:
        """A scale bar of 1, 2 or 5 times a power of ten metres, in the bottom-left corner."""
        draw = self._pygame.draw
        target = 0.25 * self.width / self.pixels_per_metre  # m, the longest bar wanted
        unit = 10.0 ** math.floor(math.log10(target))
        length_m = max(m * unit for m in (1.0, 2.0, 5.0) if m * unit <= target)
        length = length_m * self.pixels_per_metre
        x0, y = 14, self.height - 14
        draw.line(frame, TEXT_COLOUR, (x0, y), (x0 + length, y), 2)
        for x in (x0, x0 + length):
            draw.line(frame, TEXT_COLOUR, (x, y - 4), (x, y + 1), 2)
        self._text(frame, f"{length_m:g} m", (x0 + 0.5 * length, y - 5), TEXT_COLOUR,
                   anchor="midbottom")

    def _draw_axes(self, frame: Any) -> None:
        """World axes N.x (right) and N.y (up) in the bottom-right corner."""
        draw = self._pygame.draw
        ox, oy, size = self.width - 40, self.height - 16, 22
        for tip, label, anchor in (((ox + size, oy), "x", "midleft"),
                                   ((ox, oy - size), "y", "midbottom")):
            draw.line(frame, TEXT_MUTED, (ox, oy), tip, 2)
            dx, dy = np.sign(tip[0] - ox), np.sign(tip[1] - oy)
            head = [tip, (tip[0] - 6 * dx - 3 * dy, tip[1] - 6 * dy - 3 * dx),
                    (tip[0] - 6 * dx + 3 * dy, tip[1] - 6 * dy + 3 * dx)]
            draw.polygon(frame, TEXT_MUTED, head)
            self._text(frame, label, (tip[0] + 3 * abs(dx), tip[1] - 2 * abs(dy)), TEXT_MUTED,
                       anchor=anchor)

    def _draw_shape(self, canvas: Any, centre: np.ndarray, shape: Shape) -> bool:
        """Draw one shape; False if it is out of view."""
        if isinstance(shape, DirectedLine):
            return self._draw_line(canvas, centre, np.array(shape.point), shape.heading)
        if isinstance(shape, Polyline):
            return self._draw_path(canvas, centre, shape.points, shape.dot_spacing)
        return self._draw_pose_marker(canvas, centre, shape)

    def _draw_pose_marker(self, canvas: Any, centre: np.ndarray, marker: PoseMarker) -> bool:
        """A ring of the marker's radius (at least 6 px), a dot, and an arrow 0.4 m long
        along its heading; False if out of view."""
        half_x, half_y = self._half_view()
        target = np.array([marker.x, marker.y])
        if np.any(np.abs(target - centre) > np.array([half_x, half_y]) + 0.5):
            return False
        pygame, ss = self._pygame, self.supersample
        tip = target + 0.4 * np.array([math.cos(marker.theta), math.sin(marker.theta)])
        points = self._to_canvas(np.array([target, tip]), centre)
        radius = max(marker.radius * self._scale, 6 * ss)
        pygame.draw.circle(canvas, GOAL_COLOUR, points[0], radius, 2 * ss)
        pygame.draw.circle(canvas, GOAL_COLOUR, points[0], 3 * ss)
        pygame.draw.line(canvas, GOAL_COLOUR, points[0], points[1], 3 * ss)
        direction = (points[1] - points[0]) / max(np.linalg.norm(points[1] - points[0]), 1e-9)
        side = np.array([-direction[1], direction[0]])
        head = [points[1], points[1] - 10 * ss * direction + 6 * ss * side,
                points[1] - 10 * ss * direction - 6 * ss * side]
        pygame.draw.polygon(canvas, GOAL_COLOUR, head)
        return True

    def _draw_pointer(self, frame: Any, centre: np.ndarray, shape: Shape) -> None:
        """For a line or a marker out of view: an arrow at the frame's edge pointing to it
        (its nearest point), labelled with the distance."""
        if isinstance(shape, DirectedLine):
            target, _, _, _ = self._line_geometry(centre, np.array(shape.point), shape.heading)
            colour, label = LINE_COLOUR, shape.label
        elif isinstance(shape, PoseMarker):
            target, colour, label = np.array([shape.x, shape.y]), GOAL_COLOUR, shape.label
        else:
            return
        distance = float(np.linalg.norm(target - centre))
        if distance == 0.0:
            return
        towards = (target - centre) / distance
        screen = np.array([towards[0], -towards[1]])  # y down on screen
        half = np.array([0.5 * self.width - 30.0, 0.5 * self.height - 30.0])
        reach = float(np.min(half / np.maximum(np.abs(screen), 1e-12)))
        tip = np.array([0.5 * self.width, 0.5 * self.height]) + reach * screen
        side = np.array([-screen[1], screen[0]])
        head = [tip, tip - 14 * screen + 7 * side, tip - 14 * screen - 7 * side]
        self._pygame.draw.polygon(frame, colour, head)
        text = f"{label} {distance:.1f} m"
        width, height = self._fonts["text"].size(text) if self._fonts else (0, 0)
        extent = 0.5 * (abs(screen[0]) * width + abs(screen[1]) * height)  # half, along it
        self._text(frame, text, tuple(tip - (20 + extent) * screen), colour, anchor="center")


# --------------------------------------------------------------------------------- tiling


def tile_frames(frames: Sequence[np.ndarray], columns: int, *, gap: int = 0,
                fill: int = 255) -> np.ndarray:
    """Frames of equal shape (H, W, 3) uint8 in a grid, row by row (for vector envs).

    Args:
        frames: at least one frame; all of the same shape (H, W, 3) and dtype uint8.
        columns: frames per row, >= 1; more columns than frames means one row of all frames.
        gap: pixels between neighbouring frames, >= 0.
        fill: grey level (0..255) of the gaps and of the empty cells of the last row.

    Returns:
        uint8 (rows H + (rows - 1) gap, cols W + (cols - 1) gap, 3), with
        cols = min(columns, len(frames)) and rows = ceil(len(frames) / cols).
    """
    columns = _integer("columns", columns, 1)
    gap = _integer("gap", gap, 0)
    fill = _integer("fill", fill, 0)
    if fill > 255:
        raise ValueError(f"fill must be an integer in 0..255, got {fill!r}")
    frames = [np.asarray(frame) for frame in frames]
    if not frames:
        raise ValueError("frames must hold at least one frame, got an empty sequence")
    shape = frames[0].shape
    if len(shape) != 3 or shape[2] != 3:
        raise ValueError(f"frames must have shape (H, W, 3), got {shape}")
    for index, frame in enumerate(frames):
        if frame.shape != shape or frame.dtype != np.uint8:
            raise ValueError(f"frames[{index}] must be uint8 {shape} like frames[0], "
                             f"got {frame.dtype} {frame.shape}")
    cols = min(columns, len(frames))
    rows = -(-len(frames) // cols)
    height, width = shape[:2]
    grid = np.full((rows * height + (rows - 1) * gap, cols * width + (cols - 1) * gap, 3),
                   fill, dtype=np.uint8)
    for index, frame in enumerate(frames):
        row, col = divmod(index, cols)
        top, left = row * (height + gap), col * (width + gap)
        grid[top:top + height, left:left + width] = frame
    return grid
