"""Drawing the robot and its task: frames (``rgb_array``), a window (``human``)."""

from diffdrive_gym.render.renderer import Renderer, Window, tile_frames

__all__ = ["Renderer", "Window", "tile_frames"]
