"""What is drawn over the frame at its own size (not supersampled): the readout panel, the
scale bar, the world axes, and arrows at the frame's edge to shapes out of view."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

from diffdrive_gym.engine.shapes import DirectedLine, PoseMarker, Shape
from diffdrive_gym.render.palette import (
    GOAL_COLOUR,
    LINE_COLOUR,
    PANEL_COLOUR,
    PANEL_EDGE,
    TEXT_COLOUR,
    TEXT_MUTED,
    WARNING_COLOUR,
)
from diffdrive_gym.render.view import View
from diffdrive_gym.render.world import line_geometry


class Overlay:
    """Text and markers on a frame; without a usable font the text is left out.

    Args:
        pygame: the pygame module.
    """

    def __init__(self, pygame: Any) -> None:
        self._pygame = pygame
        self._fonts = self._load_fonts()

    @property
    def has_text(self) -> bool:
        """Whether a font could be loaded."""
        return self._fonts is not None

    def _load_fonts(self) -> dict[str, Any] | None:
        """pygame's default font in two sizes, or None where fonts are unavailable."""
        try:
            font = self._pygame.font
            font.init()
            return {"text": font.Font(None, 19), "title": font.Font(None, 21)}
        except Exception:  # noqa: BLE001 - any font failure only costs the readout text
            return None

    def text(self, frame: Any, text: str, position: tuple[float, float], colour: Sequence[int],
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

    def draw_readout(self, frame: Any, title: str | None, rows: list[tuple[str, str]],
                     warning: str | None) -> None:
        """A translucent panel in the top-left corner: title, label/value rows, warning."""
        if self._fonts is None or not (rows or title or warning):
            return
        pygame, fonts = self._pygame, self._fonts
        pad, gap, left, top = 9, 18, 10, 10
        line = fonts["text"].get_linesize() + 2
        label_width = max((fonts["text"].size(label)[0] for label, _ in rows), default=0)
        value_width = max((fonts["text"].size(value)[0] for _, value in rows), default=0)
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
            self.text(frame, str(title), (left + pad, y), TEXT_COLOUR, "title")
            y += line
        for label, value in rows:
            self.text(frame, label, (left + pad, y), TEXT_MUTED)
            self.text(frame, value, (left + width - pad, y), TEXT_COLOUR, anchor="topright")
            y += line
        if warning:
            self.text(frame, warning, (left + pad, y), WARNING_COLOUR)

    def draw_scale_bar(self, frame: Any, view: View) -> None:
        """A scale bar of 1, 2 or 5 times a power of ten metres, in the bottom-left corner."""
        draw = self._pygame.draw
        target = 0.25 * view.width / view.pixels_per_metre  # m, the longest bar wanted
        unit = 10.0 ** math.floor(math.log10(target))
        length_m = max(m * unit for m in (1.0, 2.0, 5.0) if m * unit <= target)
        length = length_m * view.pixels_per_metre
        x0, y = 14, view.height - 14
        draw.line(frame, TEXT_COLOUR, (x0, y), (x0 + length, y), 2)
        for x in (x0, x0 + length):
            draw.line(frame, TEXT_COLOUR, (x, y - 4), (x, y + 1), 2)
        self.text(frame, f"{length_m:g} m", (x0 + 0.5 * length, y - 5), TEXT_COLOUR,
                  anchor="midbottom")

    def draw_axes(self, frame: Any, view: View) -> None:
        """World axes N.x (right) and N.y (up) in the bottom-right corner."""
        draw = self._pygame.draw
        ox, oy, size = view.width - 40, view.height - 16, 22
        for tip, label, anchor in (((ox + size, oy), "x", "midleft"),
                                   ((ox, oy - size), "y", "midbottom")):
            draw.line(frame, TEXT_MUTED, (ox, oy), tip, 2)
            dx, dy = np.sign(tip[0] - ox), np.sign(tip[1] - oy)
            head = [tip, (tip[0] - 6 * dx - 3 * dy, tip[1] - 6 * dy - 3 * dx),
                    (tip[0] - 6 * dx + 3 * dy, tip[1] - 6 * dy + 3 * dx)]
            draw.polygon(frame, TEXT_MUTED, head)
            self.text(frame, label, (tip[0] + 3 * abs(dx), tip[1] - 2 * abs(dy)), TEXT_MUTED,
                      anchor=anchor)

    def draw_pointer(self, frame: Any, view: View, shape: Shape) -> None:
        """For a line or a marker out of view: an arrow at the frame's edge pointing to it
        (its nearest point), labelled with the distance."""
        if isinstance(shape, DirectedLine):
            target, _, _, _ = line_geometry(view, np.array(shape.point), shape.heading)
            colour, label = LINE_COLOUR, shape.label
        elif isinstance(shape, PoseMarker):
            target, colour, label = np.array([shape.x, shape.y]), GOAL_COLOUR, shape.label
        else:
            return
        distance = float(np.linalg.norm(target - view.centre))
        if distance == 0.0:
            return
        towards = (target - view.centre) / distance
        screen = np.array([towards[0], -towards[1]])  # y down on screen
        half = np.array([0.5 * view.width - 30.0, 0.5 * view.height - 30.0])
        reach = float(np.min(half / np.maximum(np.abs(screen), 1e-12)))
        tip = np.array([0.5 * view.width, 0.5 * view.height]) + reach * screen
        side = np.array([-screen[1], screen[0]])
        head = [tip, tip - 14 * screen + 7 * side, tip - 14 * screen - 7 * side]
        self._pygame.draw.polygon(frame, colour, head)
        text = f"{label} {distance:.1f} m"
        width, height = self._fonts["text"].size(text) if self._fonts else (0, 0)
        extent = 0.5 * (abs(screen[0]) * width + abs(screen[1]) * height)  # half, along it
        self.text(frame, text, tuple(tip - (20 + extent) * screen), colour, anchor="center")
