"""Drawing the robot and its task: frames (``rgb_array``), a window (``human``).

:mod:`~diffdrive_gym.render.renderer` composes a frame from what :mod:`.world` (grid, the
task's shapes, trail), :mod:`.robot` and :mod:`.overlay` (readout, scale bar, axes) draw;
:mod:`.window` shows frames, :mod:`.tiling` puts a vector env's frames side by side. The
browser pages and replays are :mod:`.web` and :mod:`.replay`.
"""

from diffdrive_gym.render.renderer import Renderer
from diffdrive_gym.render.tiling import tile_frames
from diffdrive_gym.render.window import Window

__all__ = ["Renderer", "Window", "tile_frames"]
