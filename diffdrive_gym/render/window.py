"""A pygame window that shows frames at a fixed rate (``render_mode="human"``)."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np
from gymnasium.error import DependencyNotInstalled

from diffdrive_gym.validation import positive_number


def import_pygame() -> Any:
    """pygame (or pygame-ce, which installs as ``pygame``), or a clear install hint."""
    os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")
    try:
        import pygame
    except ImportError as error:
        raise DependencyNotInstalled(
            'pygame is not installed; rendering needs it: pip install "diffdrive-gym[render]"'
        ) from error
    return pygame


def bounded_positive(name: str, value: Any, upper: float = math.inf) -> float:
    """``value`` as a float if it is finite, > 0 and <= ``upper``, else ValueError."""
    number = positive_number(name, value)
    if number > upper:
        raise ValueError(f"{name} must be a finite number > 0 and <= {upper:g}, got {value!r}")
    return number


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
        self.render_fps = bounded_positive("render_fps", render_fps)
        self.caption = str(caption)
        self._pygame = import_pygame()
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
